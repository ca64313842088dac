//! Closed forms the modal solver must reproduce to rounding.
//!
//! * Thesis §5.1 / MODEL.md: the 9.42 Hz mode of the 2WD car is the wheels swinging against
//!   each other with the differential at rest, f = √((k13 + k15)/J13)/2π; the 4WD car has it
//!   twice (rear and front), an exactly repeated eigenvalue.
//! * Two inertias joined by a spring, free-free: ω² = 0 and ω² = k (1/J1 + 1/J2); with a
//!   ratio r = ω1/ω2 on the spring, ω² = k (1/(r² J1) + 1/J2) (MODEL.md §5.3 energy).
//! * One grounded inertia with a damper: s = −ζω ± iω√(1−ζ²), ζ = c/(2√(kJ)).
//!
//! Tolerances: relative 1e-12 (the eigen solver's backward error is ~n·ε·‖A‖; these small
//! problems have no cancellation).

use driveline::samples::{self, InertiaRule};
use driveline::{Body, Driveline, Element, Ground, Topology};
use std::f64::consts::PI;

fn two_inertias(j1: f64, j2: f64, k: f64, ratio: Option<f64>) -> Topology {
    Topology {
        name: "two".into(),
        description: String::new(),
        bodies: vec![
            Body { assumed: false, name: "J1".into(), inertia_kg_m2: j1, note: String::new() },
            Body { assumed: false, name: "J2".into(), inertia_kg_m2: j2, note: String::new() },
        ],
        elements: vec![Element {
            assumed: false,
            name: "k1".into(),
            from: "J1".into(),
            to: "J2".into(),
            stiffness_nm_per_rad: k,
            damping_nm_s_per_rad: 0.0,
            ratio,
            note: String::new(),
        }],
        ..Default::default()
    }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(f64::MIN_POSITIVE)
}

/// What a backward-stable symmetric eigensolver guarantees for frequency `f` of `modes`:
/// |δλ| ≤ n ε ‖A‖ with ‖A‖ = λ_max, so |δf|/f ≤ ½ n ε λ_max/λ.
fn eigen_tolerance(modes: &modal::Modes, f: f64) -> f64 {
    let f_max = modes.frequency_hz(modes.len() - 1);
    0.5 * modes.len() as f64 * f64::EPSILON * (f_max / f).powi(2)
}

#[test]
fn wheel_mode_closed_form_9_42_hz() {
    let t = samples::rabeih_2wd();
    let want = ((5.0e3 + 2.0e3) / 2.0f64).sqrt() / (2.0 * PI);
    let modes = modal::Modes::new(&Driveline::new(t).unwrap().assemble(None).unwrap()).unwrap();
    let tol = eigen_tolerance(&modes, want);
    assert!(close(modes.frequency_hz(1), want, tol), "{} vs {want} (tolerance {tol:e})", modes.frequency_hz(1));
    // The differential (J12) is at rest: no kinetic energy there.
    let j12 = modes.body_names().iter().position(|b| b == "J12").unwrap();
    assert!(modes.kinetic_energy_shares(1)[j12] < 1e-20);
}

#[test]
fn repeated_wheel_modes_of_the_4wd_car_are_separated_rear_and_front() {
    let t = samples::rabeih_4wd(0.28, InertiaRule::Table);
    let want = (3500.0f64).sqrt() / (2.0 * PI);
    let modes = modal::Modes::new(&Driveline::new(t).unwrap().assemble(None).unwrap()).unwrap();
    let names = modes.body_names();
    let share = |mode: usize, bodies: &[&str]| -> f64 {
        let s = modes.kinetic_energy_shares(mode);
        bodies.iter().map(|b| s[names.iter().position(|n| n == b).unwrap()]).sum()
    };
    let (rear, front) = (["J13", "J14"], ["J18", "J19"]);
    for mode in [2, 3] {
        assert!(close(modes.frequency_hz(mode), want, eigen_tolerance(&modes, want)));
    }
    // One of the pair lives in the rear wheels, the other in the front wheels (to rounding).
    assert!(close(share(2, &rear), 1.0, 1e-9) && close(share(3, &front), 1.0, 1e-9));
    // Both are proper M-orthonormal modes and damped ones are found for both.
    for mode in [2, 3] {
        let d = modes.damped(mode);
        assert!(d.damping_ratio.unwrap() > 0.0 && d.frequency_hz < want);
    }
}

#[test]
fn two_inertia_free_free() {
    let (j1, j2, k) = (0.7, 1.9, 3.0e4);
    let modes =
        modal::Modes::new(&Driveline::new(two_inertias(j1, j2, k, None)).unwrap().assemble(None).unwrap()).unwrap();
    assert_eq!(modes.eigenvalue(0), 0.0, "exactly one rigid-body mode at 0 Hz");
    assert!(modes.damped(0).damping_ratio.is_none());
    assert_eq!(modes.strain_energy_shares(0), vec![0.0]);
    assert!(close(modes.eigenvalue(1), k * (1.0 / j1 + 1.0 / j2), 1e-12));
    assert!(modes.frequencies_hz().iter().all(|f| f.is_finite()));
}

#[test]
fn two_inertia_with_a_gear_ratio() {
    let (j1, j2, k, r) = (0.7, 1.9, 3.0e4, 3.778);
    let asm = Driveline::new(two_inertias(j1, j2, k, Some(r))).unwrap().assemble(None).unwrap();
    let modes = modal::Modes::new(&asm).unwrap();
    assert!(close(modes.eigenvalue(1), k * (1.0 / (r * r * j1) + 1.0 / j2), 1e-12));
    // The rigid-body mode turns with the gear: θ1 = r θ2.
    let s = modes.shapes();
    assert!(close(s[(0, 0)] / s[(1, 0)], r, 1e-12));
}

#[test]
fn free_free_thesis_chain_has_one_zero_mode() {
    let mut t = samples::rabeih_2wd();
    t.grounds.clear();
    let modes = modal::Modes::new(&Driveline::new(t).unwrap().assemble(None).unwrap()).unwrap();
    let zeros = modes.frequencies_hz().iter().filter(|&&f| f == 0.0).count();
    assert_eq!(zeros, 1);
    assert!(modes.frequency_hz(1) > 1.0);
    assert!((0..modes.len()).all(|i| modes.frequency_hz(i).is_finite()));
}

#[test]
fn single_damped_oscillator() {
    let (j, k, c) = (2.0, 8.0e3, 12.0);
    let t = Topology {
        name: "sdof".into(),
        description: String::new(),
        bodies: vec![Body { assumed: false, name: "J".into(), inertia_kg_m2: j, note: String::new() }],
        elements: vec![],
        grounds: vec![Ground {
            assumed: false,
            name: "k".into(),
            body: "J".into(),
            stiffness_nm_per_rad: k,
            damping_nm_s_per_rad: c,
            note: String::new(),
        }],
        ..Default::default()
    };
    let modes = modal::Modes::new(&Driveline::new(t).unwrap().assemble(None).unwrap()).unwrap();
    let wn = (k / j).sqrt();
    let zeta = c / (2.0 * (k * j).sqrt());
    let d = modes.damped(0);
    assert!(close(d.damping_ratio.unwrap(), zeta, 1e-12));
    assert!(close(d.frequency_hz, wn * (1.0 - zeta * zeta).sqrt() / (2.0 * PI), 1e-12));
}
