//! Sensitivities.
//!
//! * Thesis Fig. 6.8 (§6.1.1): with every J and k reduced by 20 % one at a time, the 6th
//!   natural frequency of the 4WD car (≈ 46 Hz) is governed by k6 and J12.
//! * The exact eigenvalue derivatives agree with central finite differences: step h = 1e-4
//!   relative, so the truncation error is O(h²) ≈ 1e-8 relative and the rounding error
//!   ε/h ≈ 2e-12; elasticities are compared to 1e-6 absolute.

use driveline::Driveline;
use driveline::samples::{self, InertiaRule};

#[test]
fn fig_6_8_ranking_puts_k6_and_j12_first_for_the_6th_4wd_mode() {
    let line = Driveline::new(samples::rabeih_4wd(0.28, InertiaRule::Table)).unwrap();
    let s = modal::sensitivity(&line, None, 6, -0.2).unwrap();
    assert!((s.base_frequency_hz - 46.34).abs() < 0.05);
    let top: Vec<&str> = s.entries.iter().take(2).map(|e| e.parameter.as_str()).collect();
    assert!(top.contains(&"k6") && top.contains(&"J12"), "top two: {top:?}");
    // Fig. 6.8's reading: neither the wheels nor the engine move it much.
    for e in &s.entries {
        if ["J13", "J14", "J18", "J19", "J1", "J2", "J3", "J4", "J5"].contains(&e.parameter.as_str()) {
            assert!(e.change_percent.abs() < 1.0, "{} moves it by {} %", e.parameter, e.change_percent);
        }
    }
    // A softer spring lowers, a lighter body raises the frequency.
    let get = |name: &str| s.entries.iter().find(|e| e.parameter == name).unwrap();
    assert!(get("k6").change_percent < 0.0 && get("J12").change_percent > 0.0);
    assert!(s.entries.iter().all(|e| e.mac > 0.9));
    assert_eq!(s.entries.len(), 19 + 22);
}

#[test]
fn exact_derivatives_agree_with_central_differences() {
    let line = Driveline::new(samples::rabeih_4wd(0.28, InertiaRule::Table)).unwrap();
    for mode in [1, 6, 9] {
        let exact = modal::sensitivity(&line, None, mode, -0.2).unwrap();
        let h = 1e-4;
        let f = |name: &str, factor: f64| {
            let asm = line.with_scaled_parameter(name, factor).unwrap().assemble(None).unwrap();
            modal::Modes::undamped(&asm).unwrap().frequency_hz(mode - 1)
        };
        for e in &exact.entries {
            let fd = (f(&e.parameter, 1.0 + h) - f(&e.parameter, 1.0 - h)) / (2.0 * h * exact.base_frequency_hz);
            assert!((fd - e.elasticity).abs() < 1e-6, "mode {mode} {}: exact {} vs fd {fd}", e.parameter, e.elasticity);
        }
        // Euler's theorem for homogeneous functions: f(αK, αM) = f, so Σ elasticities over
        // stiffnesses = ½ and over inertias = −½.
        let sum = |kind| exact.entries.iter().filter(|e| e.kind == kind).map(|e| e.elasticity).sum::<f64>();
        assert!((sum(driveline::ParameterKind::Stiffness) - 0.5).abs() < 1e-9);
        assert!((sum(driveline::ParameterKind::Inertia) + 0.5).abs() < 1e-9);
    }
}

#[test]
fn unknown_mode_is_an_error() {
    let line = Driveline::new(samples::rabeih_2wd()).unwrap();
    assert!(matches!(modal::sensitivity(&line, None, 15, -0.2), Err(modal::Error::NoSuchMode { mode: 15, count: 14 })));
}
