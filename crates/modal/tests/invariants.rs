//! Invariants of every modal solution: K Φ = M Φ Λ, Φᵀ M Φ = I (residuals scaled by
//! 1e3·ε·n·‖·‖, faer's habit), energy shares that sum to one, ascending order, and the
//! generator for any number of cylinders.

use driveline::Driveline;
use driveline::samples::{self, FrontBranch, InertiaRule, RabeihOptions};

fn check(t: driveline::Topology, gear: Option<usize>) {
    let asm = Driveline::new(t).unwrap().assemble(gear).unwrap();
    let modes = modal::Modes::new(&asm).unwrap();
    let n = asm.len();
    let (k, m, phi) = (asm.stiffness(), asm.mass(), modes.shapes());
    let tol = 1e3 * f64::EPSILON * n as f64;
    let kn = k.norm_max();
    let kp = k * phi;
    let mp = m * phi;
    for j in 0..n {
        for i in 0..n {
            assert!((kp[(i, j)] - modes.eigenvalue(j) * mp[(i, j)]).abs() <= tol * kn);
        }
    }
    let g = phi.transpose() * &mp;
    for j in 0..n {
        for i in 0..n {
            assert!((g[(i, j)] - f64::from(u8::from(i == j))).abs() <= tol);
        }
        let ke: f64 = modes.kinetic_energy_shares(j).iter().sum();
        let se: f64 = modes.strain_energy_shares(j).iter().sum();
        assert!((ke - 1.0).abs() <= tol, "kinetic shares sum to {ke}");
        assert!((se - 1.0).abs() <= tol * kn / modes.eigenvalue(j).max(1.0), "strain shares sum to {se}");
    }
    assert!(modes.frequencies_hz().windows(2).all(|w| w[0] <= w[1]));
}

#[test]
fn presets_satisfy_the_modal_invariants() {
    check(samples::rabeih_2wd(), None);
    check(samples::rabeih_4wd(0.28, InertiaRule::Table), None);
    check(samples::rabeih_4wd(0.28, InertiaRule::Text), None);
    for gear in 1..=6 {
        check(samples::a4_tdi_quattro(), Some(gear));
    }
}

#[test]
fn generator_handles_any_number_of_cylinders() {
    for cylinders in [1, 3, 6, 8, 12, 16] {
        let t = samples::rabeih(&RabeihOptions {
            name: format!("c{cylinders}"),
            description: String::new(),
            cylinders,
            front: Some(FrontBranch { length_ratio: 0.5, inertia_rule: InertiaRule::Text }),
            gear_ratios: None,
            final_drive: None,
            vehicle: None,
        });
        assert_eq!(t.bodies.len(), 15 + cylinders);
        assert_eq!(t.excitations.len(), cylinders);
        check(t, None);
    }
}

#[test]
fn a_higher_gear_ratio_lowers_the_driveline_modes() {
    // Referred to the wheel side, the engine inertias grow with r²: in 1st gear
    // (r = 3.778) the lowest mode must be lower than in 6th (r = 0.625).
    let line = Driveline::new(samples::a4_tdi_quattro()).unwrap();
    let f = |g| modal::Modes::undamped(&line.assemble(Some(g)).unwrap()).unwrap().frequency_hz(0);
    assert!(f(1) < f(6));
}
