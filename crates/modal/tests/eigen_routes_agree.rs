//! Every bundled driveline, in every gear, is solved by the structured (forest) eigen route,
//! and that route agrees with the dense faer route: eigenvalues to both routes' backward
//! errors, each mode shape to the perturbation bound `ε‖A‖/gap` (Davis–Kahan), and the
//! repeated 9.42 Hz wheel pair of the 4WD cars as a subspace.

use driveline::{Driveline, samples};
use linalg::{EigenMethod, SymmetricDefiniteEigen};

/// Every bundled preset assembled in each of its gears (or once, without a gearbox).
fn every_preset_and_gear() -> Vec<(String, Option<usize>, driveline::Assembly)> {
    let mut out = Vec::new();
    for (topology, _) in samples::presets() {
        let name = topology.name.clone();
        let driveline = Driveline::new(topology).unwrap();
        let gears: Vec<Option<usize>> =
            if driveline.gear_count() == 0 { vec![None] } else { (1..=driveline.gear_count()).map(Some).collect() };
        for gear in gears {
            out.push((name.clone(), gear, driveline.assemble(gear).unwrap()));
        }
    }
    out
}

#[test]
fn structured_and_dense_routes_agree_on_every_preset_and_gear() {
    for (name, gear, asm) in every_preset_and_gear() {
        let (k, m) = (asm.stiffness(), asm.mass());
        let fast = SymmetricDefiniteEigen::new(k.as_ref(), m.as_ref()).unwrap();
        assert_eq!(fast.method(), EigenMethod::Forest, "{name} gear {gear:?}");
        let dense = SymmetricDefiniteEigen::dense(k.as_ref(), m.as_ref()).unwrap();
        let n = asm.len();
        let lmax = dense.values()[n - 1];
        // ‖A‖₂ = λmax; both routes are backward stable to a small multiple of n ε ‖A‖.
        let eig_tol = 64.0 * n as f64 * f64::EPSILON * lmax;
        for (a, b) in fast.values().iter().zip(dense.values()) {
            assert!((a - b).abs() <= eig_tol, "{name} gear {gear:?}: {a} vs {b}");
        }
        // Group eigenvalues that are equal to rounding; compare each group's subspace via
        // the M-inner products of the two bases: Σ (φ_fᵀ M φ_d)² = group size.
        let mut start = 0;
        while start < n {
            let mut end = start + 1;
            while end < n && dense.values()[end] - dense.values()[end - 1] <= 1e3 * eig_tol {
                end += 1;
            }
            let below = start.checked_sub(1).map(|o| dense.values()[start] - dense.values()[o]);
            let above = (end < n).then(|| dense.values()[end] - dense.values()[end - 1]);
            let gap = below.into_iter().chain(above).fold(f64::INFINITY, f64::min);
            let captured: f64 = (start..end)
                .flat_map(|i| (start..end).map(move |j| (i, j)))
                .map(|(i, j)| {
                    let (a, b) = (fast.vectors(), dense.vectors());
                    (0..n).map(|r| a[(r, i)] * m[(r, r)] * b[(r, j)]).sum::<f64>().powi(2)
                })
                .sum();
            // sin²θ ≤ (c n ε ‖A‖ / gap)² per vector, summed over the group.
            let bound = (end - start) as f64 * (eig_tol / gap).powi(2) * 4.0 + 1e-13;
            assert!(
                ((end - start) as f64 - captured).abs() <= bound,
                "{name} gear {gear:?}, modes {start}..{end}: captured {captured}, bound {bound:e}"
            );
            start = end;
        }
    }
}

/// Issue 11: the damped modes refined on the quadratic problem along the tree agree with the
/// dense first-order route on every preset and gear. The refined eigenvalues pass a residual
/// test at rounding level inside `Modes::new`; the first-order route solves a non-symmetric
/// `2n × 2n` problem whose eigenvalue errors are its backward error times condition numbers
/// above one. Measured: at most 2.3e-9 |s| apart; the tolerance 1e-8 |s| leaves a factor 4.
#[test]
fn damped_modes_by_tree_refinement_agree_with_the_first_order_form() {
    let mut worst = 0.0f64;
    for (name, gear, asm) in every_preset_and_gear() {
        let tree = modal::Modes::new(&asm).unwrap();
        assert_eq!(tree.damped_route(), modal::DampedRoute::TreeRefined, "{name} gear {gear:?}");
        let dense = modal::Modes::new_first_order(&asm).unwrap();
        assert_eq!(dense.damped_route(), modal::DampedRoute::FirstOrder);
        for i in 0..asm.len() {
            let (s, d) = (tree.damped(i).eigenvalue, dense.damped(i).eigenvalue);
            let rel = (s - d).norm() / d.norm();
            worst = worst.max(rel);
            assert!(rel <= 1e-8, "{name} gear {gear:?} mode {}: {s} vs {d} ({rel:e})", i + 1);
            assert!(tree.damped(i).damping_ratio.is_some());
        }
    }
    eprintln!("largest relative difference {worst:e}");
}

/// Issue 11: the tree refinement also holds in the tight clusters of a long periodic chain
/// and comb (`driveline::samples::lumped_chain`: a damper on every element, localised modes
/// whose undamped eigenvalues agree to 1e-9 … 1e-16), where separate starts run onto one
/// eigenvector unless deflated against each other. No mode falls back, and the damped
/// spectrum equals the first-order form's as a set (sorted by frequency: inside a cluster
/// the pairing with undamped modes is a choice), to the tolerance of the preset test above.
/// The first-order form of the chain is also the 400 × 400 matrix on which faer 0.24's
/// blocked Schur iteration never returned (`linalg::general_eigen` now takes the unblocked
/// one): this test hangs, rather than fails, if that comes back.
#[test]
fn damped_tree_refinement_holds_in_tight_clusters() {
    for branched in [false, true] {
        let asm =
            driveline::Driveline::new(driveline::samples::lumped_chain(200, branched)).unwrap().assemble(None).unwrap();
        let tree = modal::Modes::new(&asm).unwrap();
        assert_eq!(tree.damped_route(), modal::DampedRoute::TreeRefined, "branched {branched}");
        let dense = modal::Modes::new_first_order(&asm).unwrap();
        let sorted = |m: &modal::Modes| {
            let mut s: Vec<linalg::c64> = (0..m.len()).map(|i| m.damped(i).eigenvalue).collect();
            s.sort_by(|a, b| a.im.total_cmp(&b.im));
            s
        };
        for (i, (s, d)) in sorted(&tree).iter().zip(sorted(&dense)).enumerate() {
            let rel = (s - d).norm() / d.norm();
            assert!(rel <= 1e-8, "branched {branched}, mode {}: {s} vs {d} ({rel:e})", i + 1);
        }
    }
}
