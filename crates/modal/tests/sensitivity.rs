//! Sensitivities.
//!
//! * Thesis Fig. 6.8 (§6.1.1): with every J and k reduced by 20 % one at a time, the 6th
//!   natural frequency of the 4WD car (≈ 46 Hz) is governed by k6 and J12.
//! * The exact eigenvalue derivatives agree with central finite differences: step h = 1e-4
//!   relative, so the truncation error is O(h²) ≈ 1e-8 relative and the rounding error
//!   ε/h ≈ 2e-12; elasticities are compared to 1e-6 absolute.

use driveline::Driveline;
use driveline::samples::{self, InertiaRule, thesis};

#[test]
fn fig_6_8_ranking_puts_k6_and_j12_first_for_the_6th_4wd_mode() {
    let line = Driveline::new(samples::rabeih_4wd(0.28, InertiaRule::Table)).unwrap();
    let s = modal::sensitivity(&line, None, thesis::RESONANCE_MODE, thesis::FIG_6_8_CHANGE).unwrap();
    let t = thesis::TABLE_4_4_HZ[thesis::RESONANCE_MODE - 1];
    assert!((s.base_frequency_hz - t.value).abs() <= t.last_digit);
    let top: Vec<&str> = s.entries.iter().take(2).map(|e| e.parameter.as_str()).collect();
    assert!(thesis::FIG_6_8_DOMINANT.iter().all(|d| top.contains(d)), "top two: {top:?}");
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

/// Thesis §6.3 and Table 4.2: the thesis varied its independent parameters J1…J14, k1…k15
/// with the front branch following them. In that set J12 is the differential inertia of
/// *both* axles (J17 = J12), and the length ratio x is a parameter of its own.
#[test]
fn thesis_parameter_set_moves_derived_values_and_ranks_j12_and_k6_first() {
    let line = Driveline::new(samples::rabeih_4wd(0.28, InertiaRule::Table)).unwrap();
    let s = modal::sensitivity_in_set(&line, None, 6, -0.2, samples::THESIS_PARAMETER_SET).unwrap();
    assert_eq!(s.parameter_set, "thesis");
    // J1…J14, k1…k15 and x.
    assert_eq!(s.entries.len(), 14 + 15 + 1);
    let get = |name: &str| s.entries.iter().find(|e| e.parameter == name).unwrap();
    assert_eq!(get("J12").moves, ["J12", "J17"]);
    assert_eq!(get("k9").moves, ["k9", "k16"]);
    assert_eq!(get("x").moves, ["J15", "J16", "k16", "k17", "k18"]);
    assert_eq!(get("x").kind, driveline::ParameterKind::Scalar);
    assert!(s.entries.iter().all(|e| !["J17", "J15", "k16", "k22"].contains(&e.parameter.as_str())));
    let top: Vec<&str> = s.entries.iter().take(2).map(|e| e.parameter.as_str()).collect();
    assert_eq!(top, ["J12", "k6"], "the thesis's two parameters, J12 first once it carries J17");

    // J12 −20 % in the thesis set is J12 and J17 −20 % together: the frequency equals that of
    // the driveline with both scaled by hand, to rounding (the same eigen solve).
    let both = line.with_scaled_parameter("J12", 0.8).unwrap().with_scaled_parameter("J17", 0.8).unwrap();
    let f_both = modal::Modes::undamped(&both.assemble(None).unwrap()).unwrap().frequency_hz(5);
    assert!((get("J12").frequency_hz - f_both).abs() < 1e-9 * f_both);
}

/// The chain-rule derivatives of the thesis set agree with central differences of the set's
/// own scaling (same step and tolerance as for the element set above), and Euler's theorem
/// still holds: the stiffness parameters of the set cover every stiffness once, the inertia
/// parameters every inertia, so their elasticities sum to +½ and −½.
#[test]
fn thesis_set_derivatives_agree_with_central_differences() {
    for rule in [InertiaRule::Table, InertiaRule::Text] {
        let line = Driveline::new(samples::rabeih_4wd(0.28, rule)).unwrap();
        let params = line.parameter_set("thesis").unwrap();
        for mode in [1, 6, 9] {
            let exact = modal::sensitivity_in_set(&line, None, mode, -0.2, "thesis").unwrap();
            let h = 1e-4;
            let f = |p: &driveline::Parameter, factor: f64| {
                let asm = line.with_scaled(p, factor).unwrap().assemble(None).unwrap();
                modal::Modes::undamped(&asm).unwrap().frequency_hz(mode - 1)
            };
            for e in &exact.entries {
                let p = params.iter().find(|p| p.name == e.parameter).unwrap();
                let fd = (f(p, 1.0 + h) - f(p, 1.0 - h)) / (2.0 * h * exact.base_frequency_hz);
                assert!(
                    (fd - e.elasticity).abs() < 1e-6,
                    "mode {mode} {}: exact {} vs fd {fd}",
                    e.parameter,
                    e.elasticity
                );
            }
            let sum = |kind| exact.entries.iter().filter(|e| e.kind == kind).map(|e| e.elasticity).sum::<f64>();
            assert!((sum(driveline::ParameterKind::Stiffness) - 0.5).abs() < 1e-9);
            assert!((sum(driveline::ParameterKind::Inertia) + 0.5).abs() < 1e-9);
        }
    }
}

/// A derived value edited by hand no longer follows its rule: the set refuses to run and
/// says which value and which rule, instead of varying a set that is not the thesis's.
#[test]
fn a_derived_value_that_no_longer_follows_its_rule_is_an_error() {
    let mut t = samples::rabeih_4wd(0.28, InertiaRule::Table);
    t.bodies.iter_mut().find(|b| b.name == "J15").unwrap().inertia_kg_m2 = 0.0714;
    let line = Driveline::new(t).unwrap();
    let err = modal::sensitivity_in_set(&line, None, 6, -0.2, "thesis").unwrap_err().to_string();
    assert!(err.contains("J15") && err.contains("J10/x") && err.contains("0.0714"), "{err}");
    // The element set still works on the same driveline.
    assert!(modal::sensitivity(&line, None, 6, -0.2).is_ok());
    let unknown = modal::sensitivity_in_set(&line, None, 6, -0.2, "rabeih").unwrap_err().to_string();
    assert!(unknown.contains("elements, thesis"), "{unknown}");
}
