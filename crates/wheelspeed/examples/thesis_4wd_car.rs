//! The thesis's four-wheel-drive car, end to end: Table 4.4's sixth natural frequency, what
//! that mode is made of (Fig. 6.8: k6 and J12), and the wheel-speed disturbance it causes
//! when the 3rd half order of the diesel meets it.
//!
//! `cargo run --release -p wheelspeed --example thesis_4wd_car`

use driveline::samples;
use engine::Load;
use wheelspeed::{Car, SteadyOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let line =
        driveline::Driveline::new(samples::rabeih_4wd(samples::THESIS_LENGTH_RATIO, samples::InertiaRule::Table))?;
    let modes = modal::Modes::new(&line.assemble(None)?)?;
    let f6 = modes.frequency_hz(5);
    let t = samples::thesis::TABLE_4_4_HZ[5];
    println!("mode 6: {f6:.3} Hz (thesis Table 4.4: {} Hz)", t.text);
    assert!((f6 - t.value).abs() <= t.last_digit);
    let (spring, share) = modes.dominant_spring(5).expect("elastic mode");
    let (body, body_share) = modes.dominant_body(5);
    println!(
        "most strain energy in {spring} ({:.0} %), most kinetic energy in {body} ({:.0} %)",
        100.0 * share,
        100.0 * body_share
    );
    assert_eq!((spring, body), ("k6", "J12"));

    // The A4 with its diesel in 4th gear: where does order 1.5 meet that mode?
    let car = Car::new(
        driveline::Driveline::new(samples::a4_tdi_quattro())?,
        engine::Engine::new(engine::samples::a4_2_0_tdi())?,
    )?;
    let speeds: Vec<f64> = (0..=100).map(|i| 1500.0 + 5.0 * i as f64).collect();
    let sweep = car.sweep(&[Some(4)], &speeds, &Load::Preset, SteadyOptions::default())?;
    let amplitude = |s: &wheelspeed::SteadyState| s.amplitude("front_left", 1.5).expect("order 1.5 at the front wheel");
    let best = sweep.iter().max_by(|a, b| amplitude(a).total_cmp(&amplitude(b))).expect("speeds");
    println!(
        "front wheel, order 1.5 peaks at {:.0} rpm ({:.2} Hz): {:.2e} rad/s",
        best.speed_rpm,
        best.frequency_hz(1.5).expect("order 1.5"),
        amplitude(best)
    );
    assert!((best.frequency_hz(1.5).expect("order 1.5") - 45.9).abs() < 1.0);
    Ok(())
}
