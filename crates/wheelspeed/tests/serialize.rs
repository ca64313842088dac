//! With the `serde` feature the results serialise as the data they are (issue 12): a steady
//! state keeps its operating point and its complex amplitudes as `[re, im]` pairs, a search
//! pattern its options and disturbances.
#![cfg(feature = "serde")]

use engine::Load;
use wheelspeed::{Car, SearchOptions, SteadyOptions};

fn car() -> Car {
    let line = driveline::Driveline::new(driveline::samples::a4_tdi_quattro()).unwrap();
    Car::new(line, engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap()).unwrap()
}

#[test]
fn results_serialise_as_data() {
    let c = car();
    let ss = c.steady_state(Some(4), 1750.0, &Load::MeanTorque(50.0), SteadyOptions::default()).unwrap();
    let v = serde_json::to_value(&ss).unwrap();
    assert_eq!(v["speed_rpm"], 1750.0);
    let op = ss.operating_point.unwrap();
    assert_eq!(v["operating_point"]["lambda"], op.lambda);
    let k = ss.order_index(2.0).unwrap();
    let z = &v["wheels"][0]["speed"][k];
    let amplitude = z[0].as_f64().unwrap().hypot(z[1].as_f64().unwrap());
    assert_eq!(amplitude, ss.amplitude(&ss.wheels[0].name, 2.0).unwrap());
    let p = c.search_pattern(&[Some(4)], &[1750.0], &Load::Preset, &SearchOptions::default()).unwrap();
    let v = serde_json::to_value(&p).unwrap();
    assert_eq!(v["options"]["sensor"]["teeth"], 48);
    assert_eq!(v["disturbances"].as_array().unwrap().len(), p.disturbances.len());
}
