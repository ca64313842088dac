//! The search pattern on cases known by hand (issue 6): an 8-cylinder engine with 4
//! deactivated at 1200 rpm disturbs at 40 Hz; at 3600 rpm with 4 active cylinders the
//! 120 Hz firing order is seen at 80 Hz by a 200 Hz sensor; and the thesis's 4WD car names
//! k6 and J12 as the make-up of its ≈ 46 Hz mode (Fig. 6.8).

use engine::{CylinderState, Engine, Load};
use wheelspeed::{Car, SearchOptions};

fn v8_car(deactivated: bool) -> Car {
    let line = driveline::Driveline::new(driveline::samples::rabeih(&driveline::samples::RabeihOptions {
        name: "v8-test".into(),
        description: "8 crank throws on Rabeih's 2WD driveline".into(),
        cylinders: 8,
        front: None,
        gear_ratios: None,
        final_drive: None,
        vehicle: None,
    }))
    .unwrap();
    let mut spec = engine::samples::a5_2_0_tfsi();
    spec.cylinders = 8;
    if deactivated {
        let order = crank::default_firing_order(8);
        let mut states = vec![CylinderState::Firing; 8];
        for &c in order.iter().skip(1).step_by(2) {
            states[c - 1] = CylinderState::Deactivated;
        }
        spec.cylinder_states = Some(states);
    }
    Car::new(line, Engine::new(spec).unwrap()).unwrap()
}

fn strongest(car: &Car, rpm: f64) -> wheelspeed::Disturbance {
    let opts = SearchOptions { threshold_rad_s: 0.0, ..SearchOptions::default() };
    let p = car.search_pattern(&[None], &[rpm], &Load::Preset, &opts).unwrap();
    // Strongest at the wheel (divide out the sensor gain).
    p.disturbances
        .into_iter()
        .max_by(|a, b| (a.max_amplitude_rad_s() / a.sensor_gain).total_cmp(&(b.max_amplitude_rad_s() / b.sensor_gain)))
        .unwrap()
}

#[test]
fn eight_cylinders_with_four_deactivated() {
    let opts = SearchOptions { threshold_rad_s: 0.0, ..SearchOptions::default() };
    let d = strongest(&v8_car(true), 1200.0);
    assert_eq!(d.order, 2.0);
    assert!((d.frequency_hz - 40.0).abs() < 1e-9, "{}", d.frequency_hz);
    // At 3600 rpm the firing order of the 4 active cylinders is at 120 Hz and seen at
    // 200 − 120 = 80 Hz with the one-interval averaging gain |sinc(0.6π)| = 0.505. (Here it
    // is not the strongest line: order 1.5 at 90 Hz sits on a mode of this 8-throw driveline
    // and is excited through the elastic crankshaft.)
    let p = v8_car(true).search_pattern(&[None], &[3600.0], &Load::Preset, &opts).unwrap();
    let d = p.disturbances.iter().find(|d| d.order == 2.0).unwrap();
    assert!((d.frequency_hz - 120.0).abs() < 1e-9);
    assert!((d.sensor_frequency_hz - 80.0).abs() < 1e-9, "aliased to 200 − 120");
    let x = std::f64::consts::PI * 0.6;
    assert!((d.sensor_gain - (x.sin() / x).abs()).abs() < 1e-12);
    assert!(d.max_amplitude_rad_s() > 0.0);
    // All eight firing: the firing order is 4, at 80 Hz at 1200 rpm, and no order 2 at 40 Hz
    // comes from the engine torque any more (only the elastic-crank residual, far smaller).
    let p = v8_car(false).search_pattern(&[None], &[1200.0], &Load::Preset, &opts).unwrap();
    let o4 = p.disturbances.iter().find(|d| d.order == 4.0).unwrap();
    assert!((o4.frequency_hz - 80.0).abs() < 1e-9);
    let o2 = p.disturbances.iter().find(|d| d.order == 2.0).map_or(0.0, |d| d.max_amplitude_rad_s());
    let deactivated_o2 = strongest(&v8_car(true), 1200.0).max_amplitude_rad_s();
    assert!(o2 < 0.05 * deactivated_o2, "{o2} vs {deactivated_o2}");
}

#[test]
fn the_46_hz_mode_is_made_of_k6_and_j12() {
    let line = driveline::Driveline::new(driveline::samples::a4_tdi_quattro()).unwrap();
    let car = Car::new(line, Engine::new(engine::samples::a4_2_0_tdi()).unwrap()).unwrap();
    let makeup = wheelspeed::mode_makeup(car.driveline(), Some(4)).unwrap();
    let m = makeup.iter().find(|m| (m.frequency_hz - 46.0).abs() < 1.0).expect("the ≈ 46 Hz mode");
    assert_eq!(m.springs[0].0, "k6", "{:?}", m.springs);
    assert_eq!(m.bodies[0].0, "J12", "{:?}", m.bodies);
    // The search pattern attributes the order crossing it to that mode and flags the resonance.
    let speeds: Vec<f64> = (0..=200).map(|i| 1000.0 + 10.0 * i as f64).collect();
    let p = car.search_pattern(&[Some(4)], &speeds, &Load::Preset, &SearchOptions::default()).unwrap();
    assert!(p.disturbances.iter().any(|d| d.nearest_mode == m.mode && d.resonance && d.in_band));
    assert!(p.disturbances.iter().all(|d| d.max_amplitude_rad_s() >= wheelspeed::DEFAULT_THRESHOLD_RAD_S));
    // Free bands are speed ranges inside the sweep, in order.
    for b in &p.free_bands {
        assert!(b.from_rpm <= b.to_rpm && b.from_rpm >= 1000.0 && b.to_rpm <= 3000.0);
    }
}

/// The driveline sources of the A4 with tyres join the pattern under their names, at the
/// orders their kinematics give and with the sensor-seen amplitude of their lines; with no
/// source kinds asked for, only the engine's orders remain.
#[test]
fn driveline_sources_join_the_pattern_by_name() {
    let line = driveline::Driveline::new(driveline::samples::with_tyres(driveline::samples::a4_tdi_quattro())).unwrap();
    let car = Car::new(line, engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap()).unwrap();
    let gear = Some(4);
    let options = SearchOptions { threshold_rad_s: 0.0, ..Default::default() };
    let p = car.search_pattern(&[gear], &[2000.0], &Load::Preset, &options).unwrap();
    let find = |source: &str| p.disturbances.iter().find(|d| d.source == source).unwrap();
    let cardan = find("cardan k10");
    assert!((cardan.order - 2.0 / 0.971).abs() < 1e-9);
    let solver = wheelspeed::SteadyStateSolver::new(&car, gear, wheelspeed::SteadyOptions::default()).unwrap();
    let l = solver.source_lines(2000.0, &[wheelspeed::SourceKind::Cardan]).unwrap();
    let seen = l[0].speed[0].norm() * options.sensor.averaging_gain(l[0].frequency_hz);
    assert!((cardan.amplitudes_rad_s[0].1 - seen).abs() <= 1e-12 * seen);
    // One line per tooth-pitch wheel order 1 … 24, one per non-uniformity order.
    assert_eq!(p.disturbances.iter().filter(|d| d.source.starts_with("tooth_pitch ")).count(), 24);
    assert!(find("nonuniformity 1").frequency_hz > 0.0 && find("nonuniformity 2").frequency_hz > 0.0);
    let engine_only = SearchOptions { sources: vec![], ..options };
    let q = car.search_pattern(&[gear], &[2000.0], &Load::Preset, &engine_only).unwrap();
    assert!(q.disturbances.iter().all(|d| d.source == wheelspeed::ENGINE_SOURCE));
    assert_eq!(q.disturbances.len(), p.disturbances.iter().filter(|d| d.source == wheelspeed::ENGINE_SOURCE).count());
}
