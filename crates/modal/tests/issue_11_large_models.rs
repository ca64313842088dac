//! Issue 11: models of thousands of bodies. A selection of the modes (the lowest k, or those
//! below a frequency) costs O(n) per mode on a tree: bisection on the acyclic counts and
//! inverse iteration along the series-form tree. Checked against the full solve on every
//! preset, and against faer's dense solver on a 1000-body chain and a 1000-body branched
//! tree (the same frequencies to the dense route's backward error).

use driveline::Driveline;
use modal::ModeSelection;

fn synthetic(n: usize, branch: bool) -> driveline::Topology {
    driveline::samples::lumped_chain(n, branch)
}

#[test]
fn a_selection_equals_the_full_solve_on_every_preset() {
    for (topology, _) in driveline::samples::presets() {
        let line = Driveline::new(topology).unwrap();
        let gear = (line.gear_count() > 0).then_some(1);
        let asm = line.assemble(gear).unwrap();
        let full = modal::Modes::new(&asm).unwrap();
        for selection in [ModeSelection::Lowest(7), ModeSelection::BelowHz(120.0)] {
            let part = modal::Modes::selected(&asm, selection).unwrap();
            assert!(part.len() >= 3 && part.len() < full.len());
            for i in 0..part.len() {
                // Both to the accurate route's few n ε.
                assert!((part.frequency_hz(i) / full.frequency_hz(i) - 1.0).abs() < 1e-12, "mode {}", i + 1);
                let (a, b) = (part.damped(i).eigenvalue, full.damped(i).eigenvalue);
                assert!((a - b).norm() <= 1e-10 * b.norm(), "damped mode {}: {a} vs {b}", i + 1);
                // Shapes: repeated pairs may rotate, single modes are the same up to rounding.
                let mac = modal::mac(
                    part.shapes().col(i).try_as_col_major().unwrap().as_slice(),
                    full.shapes().col(i).try_as_col_major().unwrap().as_slice(),
                );
                let repeated = (i > 0 && (full.frequency_hz(i) / full.frequency_hz(i - 1) - 1.0).abs() < 1e-9)
                    || (i + 1 < full.len() && (full.frequency_hz(i + 1) / full.frequency_hz(i) - 1.0).abs() < 1e-9);
                assert!(repeated || mac > 1.0 - 1e-10, "mode {} MAC {mac}", i + 1);
            }
            if let ModeSelection::BelowHz(f) = selection {
                assert!(part.frequency_hz(part.len() - 1) < f && full.frequency_hz(part.len()) >= f);
            }
        }
    }
}

#[test]
fn thousand_body_chain_and_tree_match_the_dense_solver() {
    for branch in [false, true] {
        let asm = Driveline::new(synthetic(1000, branch)).unwrap().assemble(None).unwrap();
        let part = modal::Modes::undamped_selected(&asm, ModeSelection::Lowest(30)).unwrap();
        let dense = linalg::SymmetricDefiniteEigen::dense(asm.stiffness().as_ref(), asm.mass().as_ref()).unwrap();
        let lmax = dense.values()[999];
        for i in 0..30 {
            // The dense route's backward error: a small multiple of n ε ‖A‖ (absolute).
            let tol = 64.0 * 1000.0 * f64::EPSILON * lmax;
            assert!((part.eigenvalue(i) - dense.values()[i]).abs() <= tol, "branch {branch}, mode {}", i + 1);
        }
        // M-orthonormal to rounding of the inverse iteration.
        let phi = part.shapes();
        for a in 0..30 {
            for b in 0..=a {
                let g: f64 = (0..1000).map(|r| phi[(r, a)] * asm.inertias()[r] * phi[(r, b)]).sum();
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((g - want).abs() < 1e-9, "branch {branch}: Φᵀ M Φ [{a}, {b}] = {g}");
            }
        }
    }
}

/// The whole spectrum of 600 bodies (the band route above 200 bodies: QL values confirmed
/// by the counts on a chain, bisection on a tree; tree inverse iteration for the vectors)
/// equals the dense solver's. The shapes are M-orthonormal to 1e-7: inverse iteration without
/// MRRR's representation trees leaves vectors of close eigenvalues orthogonal to about
/// ε‖A‖/gap (measured 5e-8 on the 1000-body chain, against 1e-14 of the forest route on the
/// presets); clusters within 1e-4 are orthogonalised.
#[test]
fn every_mode_of_a_large_chain_and_tree() {
    let n = 600;
    for branch in [false, true] {
        let asm = Driveline::new(synthetic(n, branch)).unwrap().assemble(None).unwrap();
        let modes = modal::Modes::undamped(&asm).unwrap();
        assert_eq!(modes.len(), n);
        let dense = linalg::SymmetricDefiniteEigen::dense(asm.stiffness().as_ref(), asm.mass().as_ref()).unwrap();
        let tol = 64.0 * n as f64 * f64::EPSILON * dense.values()[n - 1];
        for i in 0..n {
            assert!((modes.eigenvalue(i) - dense.values()[i]).abs() <= tol, "branch {branch}, mode {}", i + 1);
        }
        let phi = modes.shapes();
        let gram = phi.transpose() * (asm.mass() * phi);
        let mut worst = 0.0f64;
        for a in 0..n {
            for b in 0..n {
                worst = worst.max((gram[(a, b)] - if a == b { 1.0 } else { 0.0 }).abs());
            }
        }
        assert!(worst < 1e-7, "branch {branch}: |ΦᵀMΦ − I| = {worst:e}");
    }
}

/// Localising the vectors of a near-repeated cluster must not cost the values their accuracy:
/// the chain's localised modes (heavy and light bodies alternate with period 35) come in
/// clusters of relative width 1e-16 … 1e-9, and every mode keeps the value the accurate
/// solver found, to its stated relative accuracy (a few n ε, not the cluster's width).
#[test]
fn cluster_localisation_keeps_accurate_values() {
    let asm = Driveline::new(synthetic(1000, false)).unwrap().assemble(None).unwrap();
    let springs: Vec<linalg::SpringTerm> = asm.springs().iter().map(driveline::Spring::term).collect();
    let accurate =
        linalg::SymmetricDefiniteEigen::of_springs_selected(asm.inertias(), &springs, linalg::Selection::All).unwrap();
    let modes = modal::Modes::undamped(&asm).unwrap();
    for i in 0..modes.len() {
        let (ours, reference) = (modes.eigenvalue(i), accurate.values()[i]);
        let bound = accurate.relative_accuracy()[i] * reference;
        assert!((ours - reference).abs() <= bound, "mode {}: {ours:e} against {reference:e} ± {bound:e}", i + 1);
    }
}
