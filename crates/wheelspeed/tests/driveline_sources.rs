//! Issue 14's driveline sources that are not engine orders: each line against a closed form
//! on a one-degree-of-freedom driveline, the tone-ring pitch pattern against the sensor
//! model, the presets' lines where the kinematics put them, and bad RON refused by name.

use linalg::c64;
use std::f64::consts::PI;
use wheelspeed::{Car, SourceKind, SteadyOptions};

/// The stiffness that holds the crank body still \[N m/rad\]: 1e8 times the shaft's, so the
/// closed forms below (crank fixed) hold to ~1e-8 relative.
const CLAMP: f64 = 1e12;
const SHAFT_K: f64 = 1e4;
const WHEEL_J: f64 = 0.5;

/// A crank body clamped to ground, a shaft to one wheel body, and `sources`: every line then
/// has the closed form of a single degree of freedom driven through the shaft or at the
/// wheel, `θ = F / (k − J ω²)` (undamped, referred ratio 1).
fn one_dof(sources: &str) -> Result<Car, String> {
    let ron = format!(
        r#"Topology(
    name: "one-dof",
    bodies: [
        Body(name: "crank", inertia_kg_m2: 1.0),
        Body(name: "wheel", inertia_kg_m2: {WHEEL_J}),
    ],
    elements: [Element(name: "shaft", from: "crank", to: "wheel", stiffness_nm_per_rad: {SHAFT_K})],
    grounds: [Ground(name: "clamp", body: "crank", stiffness_nm_per_rad: {CLAMP})],
    excitations: [
        Port(name: "cylinder_1", body: "crank"), Port(name: "cylinder_2", body: "crank"),
        Port(name: "cylinder_3", body: "crank"), Port(name: "cylinder_4", body: "crank"),
    ],
    outputs: [Port(name: "rear_left", body: "wheel")],
    sources: Some(DisturbanceSources({sources})),
)"#
    );
    let line = driveline::Driveline::from_ron_str(&ron).map_err(|e| e.to_string())?;
    Ok(Car::new(line, engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap()).unwrap())
}

fn lines(car: &Car, rpm: f64, kind: SourceKind) -> Vec<wheelspeed::SourceLine> {
    let solver = wheelspeed::SteadyStateSolver::new(car, None, SteadyOptions::default()).unwrap();
    solver.source_lines(rpm, &[kind]).unwrap()
}

/// The wheel's speed amplitude when the shaft's `from` end is held at a kinematic error `Δθ`
/// (complex amplitude) at `omega`: `θ = k Δθ / (k − J ω²)`, speed `i ω θ`.
fn through_shaft(delta: c64, omega: f64) -> c64 {
    c64::new(0.0, omega) * delta * SHAFT_K / (SHAFT_K - WHEEL_J * omega * omega)
}

fn close(a: c64, b: c64) -> bool {
    (a - b).norm() <= 1e-6 * b.norm()
}

/// A Cardan joint of angle β on the shaft: the 2nd order of the shaft's speed, the wheel
/// driven by `Δθ = (β²/4) sin 2θ`. Quadratic in β.
#[test]
fn a_cardan_joint_drives_the_second_order_of_its_shaft() {
    let rpm = 1200.0;
    let crank = rpm * 2.0 * PI / 60.0;
    for degrees in [2.0, 4.0] {
        let car = one_dof(&format!("cardan_joints: [CardanJoint(element: \"shaft\", angle_deg: {degrees})]")).unwrap();
        let l = lines(&car, rpm, SourceKind::Cardan);
        assert_eq!(l.len(), 1);
        assert_eq!(l[0].label, "cardan shaft");
        assert!((l[0].engine_order - 2.0).abs() < 1e-12);
        assert!((l[0].frequency_hz - 2.0 * crank / (2.0 * PI)).abs() < 1e-9);
        let beta: f64 = f64::to_radians(degrees);
        let expected = through_shaft(c64::new(0.0, -beta * beta / 4.0), 2.0 * crank);
        assert!(close(l[0].speed[0], expected), "{degrees}°: {} vs {expected}", l[0].speed[0]);
    }
}

/// A gear mesh of z teeth: order z of its gear's speed, `Δθ = TE cos zθ`; linear in TE.
#[test]
fn a_gear_mesh_drives_its_tooth_order() {
    let rpm = 900.0;
    let crank = rpm * 2.0 * PI / 60.0;
    let car = one_dof("gear_meshes: [GearMesh(element: \"shaft\", teeth: 7, transmission_error_rad: 3e-5)]").unwrap();
    let l = lines(&car, rpm, SourceKind::GearMesh);
    assert_eq!(l.len(), 1);
    assert!((l[0].engine_order - 7.0).abs() < 1e-12);
    let expected = through_shaft(c64::new(3e-5, 0.0), 7.0 * crank);
    assert!(close(l[0].speed[0], expected), "{} vs {expected}", l[0].speed[0]);
}

/// Tyre non-uniformity: a torque `F r₀` at the wheel at its 1st and 2nd order, `θ = F r₀ /
/// (k − J ω²)`; the exciting wheel is named.
#[test]
fn tyre_nonuniformity_drives_the_first_and_second_wheel_orders() {
    let rpm = 1500.0;
    let crank = rpm * 2.0 * PI / 60.0;
    let car =
        one_dof("tyre_nonuniformity: Some(TyreNonUniformity(first_order_n: 40.0, second_order_n: 10.0))").unwrap();
    let radius = car.data().rolling_radius_m;
    let l = lines(&car, rpm, SourceKind::Nonuniformity);
    assert_eq!(l.len(), 2);
    for (line, (order, force)) in l.iter().zip([(1.0, 40.0), (2.0, 10.0)]) {
        let omega = order * crank;
        assert_eq!(line.exciting_wheel, Some(0));
        assert_eq!(line.label, format!("nonuniformity {order} rear_left"));
        let expected = c64::new(0.0, omega) * force * radius / (SHAFT_K - WHEEL_J * omega * omega);
        assert!(close(line.speed[0], expected), "order {order}: {} vs {expected}", line.speed[0]);
    }
}

/// Each kind only when asked for; none without a `sources` section.
#[test]
fn kinds_switch_on_and_off() {
    let car = one_dof(
        "cardan_joints: [CardanJoint(element: \"shaft\", angle_deg: 2.0)], \
         gear_meshes: [GearMesh(element: \"shaft\", teeth: 7, transmission_error_rad: 3e-5)]",
    )
    .unwrap();
    let solver = wheelspeed::SteadyStateSolver::new(&car, None, SteadyOptions::default()).unwrap();
    assert_eq!(solver.source_lines(1000.0, &[]).unwrap().len(), 0);
    assert_eq!(solver.source_lines(1000.0, &SourceKind::ALL).unwrap().len(), 2);
    let plain = wheelspeed::Car::new(
        driveline::Driveline::new(driveline::samples::a4_tdi_quattro()).unwrap(),
        engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap(),
    )
    .unwrap();
    let plain = wheelspeed::SteadyStateSolver::new(&plain, Some(4), SteadyOptions::default()).unwrap();
    assert!(plain.source_lines(2000.0, &SourceKind::ALL).unwrap().is_empty());
}

/// Bad values and unknown elements are refused with the field and the fix.
#[test]
fn bad_sources_are_refused_by_name() {
    let err = one_dof("cardan_joints: [CardanJoint(element: \"nope\", angle_deg: 2.0)]").unwrap_err();
    assert!(err.contains("cardan_joints[0]") && err.contains("nope") && err.contains("shaft"), "{err}");
    let err = one_dof("cardan_joints: [CardanJoint(element: \"shaft\", angle_deg: 60.0)]").unwrap_err();
    assert!(err.contains("angle_deg = 60") && err.contains("0 … 45"), "{err}");
    let err =
        one_dof("gear_meshes: [GearMesh(element: \"shaft\", teeth: 0, transmission_error_rad: 1e-5)]").unwrap_err();
    assert!(err.contains("teeth = 0"), "{err}");
    let err =
        one_dof("tyre_nonuniformity: Some(TyreNonUniformity(first_order_n: -1.0, second_order_n: 0.0))").unwrap_err();
    assert!(err.contains("first_order_n = -1"), "{err}");
    let err = one_dof("tooth_pitch_error_rms_rad: Some(-1e-4)").unwrap_err();
    assert!(err.contains("tooth_pitch_error_rms_rad"), "{err}");
    let err = one_dof("cardan_joint: []").unwrap_err();
    assert!(err.contains("cardan_joint"), "{err}");
}

/// A ring whose pitch errors are one wheel-order-k cosine `A cos(2πkj/N)` at constant wheel
/// speed: the sensor's reports carry wheel order k at `ω k A` times the averaging gain
/// ([`wheelspeed::tooth_pitch_amplitude`]'s mechanism), measured by projecting the reports.
/// Tolerance 2 %: the error is first order in `A/pitch` (1e-3 here) and in the sensor's
/// report-to-edge lag, which scatters over the record.
#[test]
fn a_pitch_error_pattern_shows_as_its_wheel_order() {
    let teeth = 48;
    let (omega, amplitude) = (60.0, 1e-4);
    for k in [1usize, 3, 7] {
        let errors: Vec<f64> =
            (0..teeth).map(|j| amplitude * (2.0 * PI * (k * j) as f64 / teeth as f64).cos()).collect();
        let ring = spectral::ToneRing::new(teeth, 200.0).unwrap().with_pitch_errors(errors).unwrap();
        let fs = 5000.0;
        let duration = 2.0 * PI / omega * 40.0; // 40 wheel turns
        let n = (duration * fs) as usize;
        let times: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
        let angle: Vec<f64> = times.iter().map(|t| omega * t).collect();
        let speed = vec![omega; n];
        let reports = ring.measure(&times, &angle, &speed).unwrap();
        let f = k as f64 * omega / (2.0 * PI);
        let mut acc = c64::new(0.0, 0.0);
        for r in &reports {
            acc += (r.speed_rad_s - omega) * c64::from_polar(1.0, -2.0 * PI * f * r.time_s);
        }
        let measured = (acc * (2.0 / reports.len() as f64)).norm();
        // One cosine of amplitude A is the pattern with A_k = A; the RMS expectation's
        // 2σ/√N is replaced by A itself here (σ = 1: tooth_pitch_amplitude(A √N / 2, …)).
        let sigma = amplitude * (teeth as f64).sqrt() / 2.0;
        let expected = wheelspeed::tooth_pitch_amplitude(sigma, teeth, omega, k) * ring.averaging_gain(f);
        assert!((measured - expected).abs() <= 0.02 * expected, "order {k}: {measured:.4e} vs {expected:.4e}");
    }
}

/// Independent tooth errors of RMS σ give `E[A_k²] = 4σ²/N`: the mean over 4000 seeded rings
/// of every harmonic's squared amplitude agrees within 5 % (the mean of 4000 χ²₂/2 variables
/// has a relative standard deviation of 1.6 %).
#[test]
fn random_rings_have_the_expected_harmonic_amplitude() {
    let (teeth, sigma) = (48usize, 1e-4);
    let mut state = 7u64;
    let mut uniform = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let rings = 4000;
    for k in [1usize, 5, 23] {
        let mut mean_square = 0.0;
        for _ in 0..rings {
            // Uniform on ±a has RMS a/√3: a = σ√3.
            let e: Vec<f64> = (0..teeth).map(|_| 2.0 * uniform() * sigma * 3f64.sqrt()).collect();
            let dft: c64 = e
                .iter()
                .enumerate()
                .map(|(j, &x)| x * c64::from_polar(1.0, -2.0 * PI * (k * j) as f64 / teeth as f64))
                .sum();
            mean_square += (2.0 * dft.norm() / teeth as f64).powi(2) / rings as f64;
        }
        let expected = wheelspeed::tooth_pitch_amplitude(sigma, teeth, 1.0, 1).powi(2);
        assert!((mean_square - expected).abs() <= 0.05 * expected, "k = {k}: {mean_square:e} vs {expected:e}");
    }
}

/// On the A4 with tyres in 4th the Cardan joint sits at twice the propeller shaft's speed
/// (crank ÷ 0.971), the gearbox mesh at 35 × the input shaft's (the crank's), the pinion at
/// 11 × the propeller shaft's, and each tyre's non-uniformity excites its own wheel most.
#[test]
fn the_presets_lines_sit_where_the_kinematics_put_them() {
    let line = driveline::Driveline::new(driveline::samples::with_tyres(driveline::samples::a4_tdi_quattro())).unwrap();
    let car = Car::new(line, engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap()).unwrap();
    let solver = wheelspeed::SteadyStateSolver::new(&car, Some(4), SteadyOptions::default()).unwrap();
    let all = solver.source_lines(2000.0, &SourceKind::ALL).unwrap();
    let order = |label: &str| all.iter().find(|l| l.label == label).unwrap().engine_order;
    assert!((order("cardan k10") - 2.0 / 0.971).abs() < 1e-9);
    assert!((order("gear_mesh k8") - 35.0).abs() < 1e-9);
    assert!((order("gear_mesh k11") - 11.0 / 0.971).abs() < 1e-9);
    let overall = car.overall_ratio(Some(4)).unwrap();
    for (w, (name, _)) in car.wheels().iter().enumerate() {
        let l = all.iter().find(|l| l.label == format!("nonuniformity 1 {name}")).unwrap();
        assert!((l.engine_order - 1.0 / overall).abs() < 1e-9);
        let own = l.speed[w].norm();
        assert!(l.speed.iter().enumerate().all(|(i, v)| i == w || v.norm() < own), "{name}: {:?}", l.speed);
    }
}
