//! The steady state per order equals an independent route, the time integration at
//! constant speed (issue 4: within 1 % on every order above 1 % of the largest), and obeys
//! the static torque balance; sweeps do not depend on the thread count.

use engine::Load;
use linalg::c64;
use wheelspeed::{Car, SimulationOptions, SpeedProfile, Start, SteadyOptions};

fn a4() -> Car {
    let line = driveline::Driveline::new(driveline::samples::a4_tdi_quattro()).unwrap();
    let engine = engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap();
    Car::new(line, engine).unwrap()
}

/// Projects `wheel`'s simulated speed deviation on e^{−iωₙt} over `samples` output samples
/// (whole cycles: exact for the periodic part, the mean is orthogonal) and compares every
/// order above 1 % of the largest with the steady state to 1 % (issue 4; measured agreement
/// 1e-5 to 4e-4). Returns how many orders were compared.
fn compare_orders(
    sim: &wheelspeed::Simulation,
    ss: &wheelspeed::SteadyState,
    wheel: &str,
    rpm: f64,
    samples: usize,
) -> usize {
    let omega = units::rpm_to_rad_per_s(rpm);
    let w = sim.wheels.iter().find(|w| w.name == wheel).unwrap();
    let steady = ss.wheel(wheel).unwrap();
    let largest = steady.amplitudes().iter().cloned().fold(0.0, f64::max);
    let mut compared = 0;
    for (k, v) in steady.speed.iter().enumerate() {
        if v.norm() < 0.01 * largest {
            continue;
        }
        let wn = (k + 1) as f64 * omega / 2.0;
        let mut acc = c64::new(0.0, 0.0);
        for i in 0..samples {
            acc += (w.speed_rad_s[i] - steady.mean_speed_rad_s) * c64::from_polar(1.0, -wn * sim.times_s[i]);
        }
        let measured = acc * (2.0 / samples as f64);
        let rel = (measured - v).norm() / v.norm();
        assert!(rel < 0.01, "{wheel} order {}: steady {v} vs integrated {measured} ({rel:.2e})", ss.orders[k]);
        compared += 1;
    }
    compared
}

#[test]
fn time_integration_at_constant_speed_reproduces_every_order() {
    let car = a4();
    let rpm = 1500.0; // one cycle = 80 ms = 8000 steps of 10 µs
    let gear = Some(4);
    let ss = car.steady_state(gear, rpm, &Load::Preset, SteadyOptions::default()).unwrap();
    // Start on the steady-state orbit: the lightly damped 4.4 Hz mode (decay time ≈ 2–3 s)
    // is then excited only by the difference between the interpolated torque table and the
    // 720 harmonics, and 10 whole cycles are analysed.
    let opts = SimulationOptions { step_s: 1e-5, duration_s: 0.8, start: Start::SteadyState, ..Default::default() };
    let sim = car.simulate(gear, &SpeedProfile::constant(rpm).unwrap(), &Load::Preset, &opts, &mut |_| {}).unwrap();
    assert_eq!(sim.factorizations, 1);
    assert_eq!(sim.steps, 80_000);
    let cycle_samples = 800; // at the 10 kHz output rate
    let samples = 10 * cycle_samples;
    for wheel in ["rear_left", "front_right"] {
        let compared = compare_orders(&sim, &ss, wheel, rpm, samples);
        assert!(compared >= 3, "{wheel}: {compared} orders compared");
    }
}

#[test]
fn mean_wheel_torques_balance_the_engine_torque() {
    let car = a4();
    for gear in [1, 4, 6] {
        let ss = car.steady_state(Some(gear), 2000.0, &Load::MeanTorque(50.0), SteadyOptions::default()).unwrap();
        let total: f64 = ss.wheels.iter().map(|w| w.mean_torque_nm.unwrap()).sum();
        let ratio = car.overall_ratio(Some(gear)).unwrap();
        // Static equilibrium: Σ wheel torques = mean engine torque × overall ratio (rounding).
        assert!((total - 50.0 * ratio).abs() < 1e-6 * total, "gear {gear}: {total} vs {}", 50.0 * ratio);
        // Real wheel speed = engine speed / overall ratio.
        let w = &ss.wheels[0];
        assert!((w.mean_speed_rad_s - units::rpm_to_rad_per_s(2000.0) / ratio).abs() < 1e-9);
    }
}

#[test]
fn sweeps_are_deterministic_whatever_the_thread_count() {
    let car = a4();
    let gears = [Some(3), Some(4)];
    let speeds: Vec<f64> = (0..20).map(|i| 1200.0 + 100.0 * i as f64).collect();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| car.sweep(&gears, &speeds, &Load::MeanTorque(50.0), SteadyOptions::default()).unwrap())
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one, two, "bitwise identical results");
    assert_eq!(one.len(), 40);
    assert_eq!((one[0].gear, one[0].speed_rpm), (Some(3), 1200.0));
    assert_eq!((one[20].gear, one[20].speed_rpm), (Some(4), 1200.0));
}

#[test]
fn tyre_slip_damping_lowers_the_response() {
    let car = a4();
    let plain = car.steady_state(Some(2), 1500.0, &Load::Preset, SteadyOptions::default()).unwrap();
    let slip = car
        .steady_state(Some(2), 1500.0, &Load::Preset, SteadyOptions { tyre_slip_damping: true, ..Default::default() })
        .unwrap();
    let sum = |s: &wheelspeed::SteadyState| s.wheels[0].amplitudes().iter().sum::<f64>();
    assert!(sum(&slip) < sum(&plain), "{} vs {}", sum(&slip), sum(&plain));
}

#[test]
fn engine_and_driveline_must_fit() {
    let line = driveline::Driveline::new(driveline::samples::a4_tdi_quattro()).unwrap();
    let mut six = engine::samples::a4_2_0_tdi();
    six.cylinders = 6;
    let err = Car::new(line, engine::Engine::new(six).unwrap()).unwrap_err();
    assert!(err.to_string().contains("no excitation port for cylinder 5"), "{err}");
    let car = a4();
    assert!(car.steady_state(Some(4), 0.0, &Load::Preset, SteadyOptions::default()).is_err());
    assert!(car.steady_state(Some(9), 1500.0, &Load::Preset, SteadyOptions::default()).is_err());
}

/// Issue 11: a massless junction (the rear propeller-shaft spring k9 split in two through a
/// body of zero inertia) is handled exactly by the steady state — it equals the unsplit car's,
/// the two series springs being one — and by the time integration, whose massless row is the
/// trapezoidal rule on `K x = f` (no acceleration of its own).
#[test]
fn a_massless_junction_in_the_steady_state_and_the_time_integration() {
    let mut t = driveline::samples::a4_tdi_quattro();
    let i = t.elements.iter().position(|e| e.name == "k9").unwrap();
    let e = t.elements.remove(i);
    t.bodies.push(driveline::Body {
        assumed: false,
        name: "k9_junction".into(),
        inertia_kg_m2: 0.0,
        note: String::new(),
    });
    for (name, from, to, k) in [
        ("k9a", e.from.clone(), "k9_junction".to_owned(), e.stiffness_nm_per_rad / 0.4),
        ("k9b", "k9_junction".to_owned(), e.to.clone(), e.stiffness_nm_per_rad / 0.6),
    ] {
        t.elements.push(driveline::Element {
            assumed: false,
            name: name.into(),
            from,
            to,
            stiffness_nm_per_rad: k,
            damping_nm_s_per_rad: 0.0,
            ratio: None,
            note: String::new(),
        });
    }
    t.parameter_sets.clear();
    let engine = engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap();
    let split = Car::new(driveline::Driveline::new(t).unwrap(), engine).unwrap();
    let whole = a4();
    let (rpm, gear) = (1500.0, Some(4));
    let ss = split.steady_state(gear, rpm, &Load::Preset, SteadyOptions::default()).unwrap();
    let reference = whole.steady_state(gear, rpm, &Load::Preset, SteadyOptions::default()).unwrap();
    for (a, b) in ss.wheels.iter().zip(&reference.wheels) {
        for (x, y) in a.speed.iter().zip(&b.speed) {
            // Series springs recombine to the original within a few ulps; the solves differ by
            // rounding only (measured ≤ 1e-13 relative to the largest order).
            assert!(
                (x - y).norm() <= 1e-10 * b.amplitudes().iter().cloned().fold(0.0, f64::max),
                "{}: {x} vs {y}",
                a.name
            );
        }
    }
    let opts = SimulationOptions { step_s: 1e-5, duration_s: 0.8, start: Start::SteadyState, ..Default::default() };
    let sim = split.simulate(gear, &SpeedProfile::constant(rpm).unwrap(), &Load::Preset, &opts, &mut |_| {}).unwrap();
    let compared = compare_orders(&sim, &ss, "rear_left", rpm, 8000);
    assert!(compared >= 3);
}
