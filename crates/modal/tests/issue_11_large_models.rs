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

/// The whole spectrum of the 1000-body chain and comb stays on the band route (no silent
/// fallback to the dense O(n³) solve): every vector passes its residual test, including the
/// chain's clusters of up to 29 modes within 1e-9 (relative), which block inverse iteration
/// with a Rayleigh–Ritz step separates, and the values equal the dense solver's to its
/// backward error. Measured: |φᵀMφ − 1| ≤ 2.5e-15; within a cluster |φ_aᵀMφ_b| ≤ 1.7e-12
/// (the one-vector-at-a-time Gram–Schmidt before: 5.3e-8); between clusters at most 0.06 of
/// the Davis–Kahan bound. (The comb's seven-fold cluster at 1.18e6 rad²/s² is where faer's
/// divide-and-conquer dense solver returned two eigenpairs 3.5e-8 off, see
/// `dense_route_is_backward_stable_on_a_degenerate_cluster`.)
#[test]
fn thousand_body_spectrum_stays_on_the_band_route() {
    let n = 1000;
    for branch in [false, true] {
        let asm = Driveline::new(synthetic(n, branch)).unwrap().assemble(None).unwrap();
        let springs: Vec<linalg::SpringTerm> = asm.springs().iter().map(driveline::Spring::term).collect();
        let eig = linalg::SymmetricDefiniteEigen::of_springs_selected(asm.inertias(), &springs, linalg::Selection::All)
            .unwrap();
        assert_eq!(eig.method(), linalg::EigenMethod::ForestBand, "branch {branch}");
        let dense = linalg::SymmetricDefiniteEigen::dense(asm.stiffness().as_ref(), asm.mass().as_ref()).unwrap();
        let tol = 64.0 * n as f64 * f64::EPSILON * dense.values()[n - 1];
        for (i, (a, b)) in eig.values().iter().zip(dense.values()).enumerate() {
            assert!((a - b).abs() <= tol, "branch {branch}, mode {}: {a} against {b}", i + 1);
        }
        let phi = eig.vectors();
        let gram = phi.transpose() * (asm.mass() * phi);
        // Per pair: vectors with normwise residuals ‖r‖ ≤ 4 n ε ‖A‖ (the acceptance bound) are
        // orthogonal to within (‖r_a‖ + ‖r_b‖) / |λ_a − λ_b| (Davis–Kahan); within a cluster
        // (relative gap < 1e-3) the Rayleigh–Ritz vectors are orthogonal to rounding.
        let v = eig.values();
        let lmax = dense.values()[n - 1];
        let (mut worst_ratio, mut worst_cluster, mut worst_diagonal) = (0.0f64, 0.0f64, 0.0f64);
        for a in 0..n {
            worst_diagonal = worst_diagonal.max((gram[(a, a)] - 1.0).abs());
            for b in 0..a {
                let g = gram[(a, b)].abs();
                let gap = (v[a] - v[b]).abs();
                if gap <= 1e-3 * v[a] {
                    worst_cluster = worst_cluster.max(g);
                } else {
                    worst_ratio = worst_ratio.max(g / (8.0 * n as f64 * f64::EPSILON * lmax / gap));
                }
            }
        }
        assert!(worst_diagonal < 1e-12, "branch {branch}: |φᵀMφ − 1| = {worst_diagonal:e}");
        assert!(worst_cluster < 1e-10, "branch {branch}: within a cluster |φ_aᵀMφ_b| = {worst_cluster:e}");
        assert!(worst_ratio <= 1.0, "branch {branch}: orthogonality {worst_ratio} times its bound");
    }
}

/// The dense route is backward stable on a near-degenerate cluster: every eigenpair of the
/// 1000-body comb has `‖A y − λ y‖₂ ≤ 4 n ε ‖A‖` (the bound behind the dense route's stated
/// accuracy, `DENSE_ERROR_FACTOR`). faer's divide and conquer failed this by a factor 1e7 on
/// two modes of the comb's seven-fold cluster at 1.18e6 rad²/s² (residual 25 against
/// LAPACK's 6e-8 on the same matrix); the route now takes faer's QR iteration.
#[test]
fn dense_route_is_backward_stable_on_a_degenerate_cluster() {
    let n = 1000;
    let asm = Driveline::new(synthetic(n, true)).unwrap().assemble(None).unwrap();
    let dense = linalg::SymmetricDefiniteEigen::dense(asm.stiffness().as_ref(), asm.mass().as_ref()).unwrap();
    // A = M^{-1/2} K M^{-1/2}, y = M^{1/2} φ: ‖A y − λ y‖₂ = ‖M^{-1/2}(K φ − λ M φ)‖₂.
    let k = asm.stiffness();
    let m = asm.inertias();
    let phi = dense.vectors();
    let kphi = k * phi;
    let norm = (0..n).map(|i| (0..n).map(|j| k[(i, j)].abs() / (m[i] * m[j]).sqrt()).sum::<f64>()).fold(0.0, f64::max);
    let bound = linalg::DENSE_ERROR_FACTOR * n as f64 * f64::EPSILON * norm;
    for (c, &lambda) in dense.values().iter().enumerate() {
        let r: f64 = (0..n).map(|i| (kphi[(i, c)] - lambda * m[i] * phi[(i, c)]).powi(2) / m[i]).sum::<f64>().sqrt();
        assert!(r <= bound, "mode {}: residual {r:e} above {bound:e}", c + 1);
    }
}

/// The damped modes of the 1000-body chain and comb, all refined along the tree, are the
/// whole spectrum of the quadratic problem: its 2n roots are the pairs `s_k, s̄_k`, so
/// `Σ Re s_k = −½ tr(M⁻¹C)` (the first-order form's trace) and `Σ ln |s_k|² = ln det K −
/// ln det M = Σ ln λ_i` (its determinant; `λ_i` the undamped eigenvalues, to high relative
/// accuracy on a forest, see `issue_11_graded_models.rs`: the dense solver's absolute error
/// `n ε λ_max` would swamp the lowest modes' logarithms). A mode that lands on a neighbour's eigenpair, as the comb's six identical
/// teeth beside a seventh mode 1.4e-9 away once did, moves the sums by 0.18 and 2e-3. Tolerance
/// of the trace: each eigenvalue to ~1e-12 relative, summed over n modes, times the largest
/// |s|. The logarithms are held to 1e-6, a two-thousandth of what a repeated mode changes: the
/// refinement certifies a backward error normwise in ‖K‖, which allows the lowest modes'
/// |s|² a few 1e-12 relative each (measured: 1e-9 on the chain, 8.5e-9 on the comb summed).
#[test]
fn thousand_body_damped_spectrum_is_complete() {
    let n = 1000;
    for branch in [false, true] {
        let asm = Driveline::new(synthetic(n, branch)).unwrap().assemble(None).unwrap();
        let modes = modal::Modes::new(&asm).unwrap();
        assert_eq!(modes.damped_route(), modal::DampedRoute::TreeRefined, "branch {branch}");
        let s: Vec<linalg::c64> = (0..n).map(|i| modes.damped(i).eigenvalue).collect();
        let largest = s.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let trace: f64 = (0..n).map(|i| asm.damping()[(i, i)] / asm.inertias()[i]).sum();
        let sum_re: f64 = s.iter().map(|v| v.re).sum();
        let tol = n as f64 * 1e-12 * largest;
        assert!(
            (sum_re + 0.5 * trace).abs() <= tol,
            "branch {branch}: Σ Re s = {sum_re}, −½ tr(M⁻¹C) = {}",
            -0.5 * trace
        );
        let log_det: f64 = (0..n).map(|i| modes.eigenvalue(i).ln()).sum();
        let log_product: f64 = s.iter().map(|v| v.norm_sqr().ln()).sum();
        assert!(
            (log_product - log_det).abs() <= 1e-6,
            "branch {branch}: Σ ln|s|² = {log_product}, ln det K − ln det M = {log_det}"
        );
    }
}

/// Every mode of a 3000-body shaft (the steel example in 2999 segments): near the top of a
/// uniform shaft's spectrum every relative gap is below 1e-3, which once chained ~900 modes
/// into one cluster and one dense Rayleigh–Ritz step (3.1 s); clusters are now capped at 64
/// modes, split at their largest gaps (0.28 s). The band route still holds the spectrum, and
/// across the splits the vectors stay `M`-orthonormal to the inverse iteration's `‖r‖/gap`
/// (measured 3.2e-10; whole clusters gave 6.7e-11). Tolerance: 1e-9, three times that.
#[test]
fn a_long_shaft_splits_its_chained_clusters() {
    let asm = Driveline::new(driveline::samples::steel_shaft_fixed_free(2999)).unwrap().assemble(None).unwrap();
    let springs: Vec<linalg::SpringTerm> = asm.springs().iter().map(driveline::Spring::term).collect();
    let eig =
        linalg::SymmetricDefiniteEigen::of_springs_selected(asm.inertias(), &springs, linalg::Selection::All).unwrap();
    assert_eq!(eig.method(), linalg::EigenMethod::ForestBand);
    let phi = eig.vectors();
    let m = asm.inertias();
    let weighted = linalg::Mat::from_fn(phi.nrows(), phi.ncols(), |r, c| m[r] * phi[(r, c)]);
    let gram = phi.transpose() * &weighted;
    let n = gram.nrows();
    let worst = (0..n)
        .flat_map(|a| (0..n).map(move |b| (a, b)))
        .map(|(a, b)| (gram[(a, b)] - if a == b { 1.0 } else { 0.0 }).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-9, "|ΦᵀMΦ − I| = {worst:e}");
}
