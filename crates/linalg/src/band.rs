//! Eigenvectors of `K φ = λ M φ` for accurate eigenvalues, by inverse iteration along the
//! series-form tree ([`SeriesTree`]), many shifts at once.
//!
//! The eigenvalues come from the acyclic counts, accurate to a few `n ε` relative, so one
//! inverse-iteration step from a good start gives each vector. The shifts run in blocks of
//! [`LANES`] interleaved lanes (node-major storage, lane `l` of vertex `v` at `v · lanes + l`):
//! the elimination along a chain is one long chain of dependent divisions per shift, and
//! interleaving independent shifts hides their latency. Per block:
//!
//! 1. factor `K − λ_l M` for every lane ([`SeriesTree::factor_lanes`]);
//! 2. start each lane from the unit vector at the vertex where the diagonal of
//!    `(K − λ_l M)⁻¹` peaks (the twisted-factorisation idea of MRRR, see
//!    [`crate::forest_eigen`]); every lane but the first of a cluster (relative gap
//!    [`BAND_CLUSTER_RELATIVE_GAP`]) starts from a fixed pseudo-random vector instead:
//!    near-equal shifts would pick near-equal twisted starts, and the iterates of a cluster
//!    must span its invariant subspace;
//! 3. sweeps of `x ← (K − λM)⁻¹ M x`, `M`-normalised, and per cluster a Rayleigh–Ritz step
//!    (the iterates of a cluster converge as a subspace, not one by one: the 1000-body
//!    chain has clusters of 29 modes within 1e-9), until every lane passes its residual
//!    test ([`crate::BAND_RESIDUAL_FACTOR`]) or [`BAND_SWEEPS`] sweeps are spent (then
//!    `None`: the caller takes another route).
//!
//! A block always holds whole clusters, so Rayleigh–Ritz never reaches into another block.

use crate::acyclic::{SeriesTree, SpringTerm};
use crate::forest_eigen::{self, inverse_diagonal_peaks, scale_lanes, solve_lanes};
use crate::{BAND_RESIDUAL_FACTOR, DENSE_ERROR_FACTOR};
use faer::Mat;

/// Band vectors of eigenvalues closer than this (relative) form a cluster, solved together and
/// rotated to its Ritz vectors (numerical choice, the relative counterpart of LAPACK
/// `dstein`'s 1e-3‖A‖: outside a cluster inverse iteration leaves two vectors orthogonal to
/// about `(‖r_a‖ + ‖r_b‖)/gap`; measured on the 1000-body chain, 1e-3 gives 7e-10 where 1e-4
/// gave 1.5e-9, at the same cost).
pub(crate) const BAND_CLUSTER_RELATIVE_GAP: f64 = 1e-3;

/// Inverse-iteration sweeps per block before it is refused (numerical choice: one suffices
/// from a twisted start; tight clusters of a large model need a few more).
pub(crate) const BAND_SWEEPS: usize = 6;

/// Shifts per block (numerical choice: enough independent lanes to keep the divisions
/// pipelined, few enough that the five `n × LANES` work arrays of a 10 000-body model stay
/// at 13 MB). A cluster wider than this is one block of its own.
pub(crate) const LANES: usize = 32;

/// Vectors for the accurate ascending `values` (see the module documentation), `M`-normalised,
/// largest entry positive; `None` if a block fails its residual tests. `norm_bound` bounds
/// `‖M^{-1/2} K M^{-1/2}‖` (for the normwise test).
pub(crate) fn band_vectors(
    series: &SeriesTree,
    inertias: &[f64],
    springs: &[SpringTerm],
    values: &[f64],
    norm_bound: f64,
) -> Option<Mat<f64>> {
    use rayon::prelude::*;
    let n = inertias.len();
    let k = values.len();
    let mut vectors = Mat::zeros(n, k);
    let joined = cluster_links(values);
    // The blocks, each its own columns of `vectors`.
    let mut blocks = Vec::new();
    let mut rest = vectors.as_mut();
    let mut from = 0;
    while from < k {
        let mut to = from + 1;
        while to < k && (to - from < LANES || joined[to]) {
            to += 1;
        }
        let (columns, right) = rest.split_at_col_mut(to - from);
        blocks.push((from..to, columns));
        rest = right;
        from = to;
    }
    let solve = |work: &mut Work, (range, mut columns): (std::ops::Range<usize>, faer::MatMut<'_, f64>)| {
        let (values, joined) = (&values[range.clone()], &joined[range.clone()]);
        let op = Block { series, inertias, springs, values, first: range.start, joined, norm_bound, work };
        pulp::Arch::new().dispatch(op)?;
        // Node-major `x` is the column-major `lanes × n` matrix: transposed in one copy.
        columns.copy_from(faer::MatRef::from_column_major_slice(&work.x, range.len(), n).transpose());
        for l in 0..range.len() {
            let column = columns.as_mut().col_mut(l);
            // The first entry of largest magnitude (the maximum first: two passes that
            // vectorise instead of one that branches).
            let largest = column.as_ref().iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if column.as_ref().iter().find(|v| v.abs() == largest).is_some_and(|&v| v < 0.0) {
                column.iter_mut().for_each(|phi| *phi = -*phi);
            }
        }
        Some(())
    };
    // Blocks are independent: a large model's run on every core (each block computes the same
    // numbers on any thread, so the result does not depend on the thread count).
    if n * k >= PARALLEL_MIN_ENTRIES && blocks.len() > 1 {
        // A few runs of consecutive blocks per thread, of about equal lanes, each with its
        // own work arrays (one set per block would be fresh pages every time).
        let runs = (PARALLEL_RUNS_PER_THREAD * rayon::current_num_threads()).min(blocks.len());
        let mut groups: Vec<Vec<_>> = (0..runs).map(|_| Vec::new()).collect();
        for block in blocks {
            let group = (block.0.start * runs / k).min(runs - 1);
            groups[group].push(block);
        }
        groups
            .into_par_iter()
            .map(|group| {
                let mut work = Work::default();
                group.into_iter().try_for_each(|block| solve(&mut work, block))
            })
            .collect::<Option<Vec<()>>>()?;
    } else {
        let mut work = Work::default();
        for block in blocks {
            solve(&mut work, block)?;
        }
    }
    Some(vectors)
}

/// Vectors (`n × k` entries) from which the blocks run in parallel (numerical choice: a
/// block's work, `O(n · LANES)`, then outweighs handing it to another thread many times over;
/// the bundled drivelines, 19 bodies, stay on one thread).
const PARALLEL_MIN_ENTRIES: usize = 100_000;

/// Runs of blocks per thread (numerical choice: more than one, so that a thread whose run
/// holds the large clusters' Rayleigh–Ritz steps does not hold up the others for long).
const PARALLEL_RUNS_PER_THREAD: usize = 2;

/// Per value whether it joins the cluster of the one before: a relative gap of at most
/// [`BAND_CLUSTER_RELATIVE_GAP`], except that a run longer than [`BAND_MAX_CLUSTER`] is split
/// at its largest gaps until no piece is. (Near the top of a uniform shaft's spectrum every
/// gap is below 1e-3: a 3000-segment shaft chained its top ~900 modes into one cluster, whose
/// dense Rayleigh–Ritz step cost `O(c³)` and 3 s. Across a split the vectors are orthogonal
/// to the inverse iteration's `‖r‖/gap` at the run's largest gaps.)
fn cluster_links(values: &[f64]) -> Vec<bool> {
    let k = values.len();
    let gap = |j: usize| (values[j] - values[j - 1]).abs() / values[j].abs().max(f64::MIN_POSITIVE);
    let mut joined: Vec<bool> = (0..k).map(|j| j > 0 && gap(j) <= BAND_CLUSTER_RELATIVE_GAP).collect();
    // Runs [start, end): joined[start] false, joined[start + 1 .. end] true.
    let mut start = 0;
    while start < k {
        let mut end = start + 1;
        while end < k && joined[end] {
            end += 1;
        }
        let mut pieces = vec![(start, end)];
        while let Some((a, b)) = pieces.pop() {
            if b - a <= BAND_MAX_CLUSTER {
                continue;
            }
            let split = (a + 1..b).max_by(|&i, &j| gap(i).total_cmp(&gap(j))).unwrap_or(a + 1);
            joined[split] = false;
            pieces.extend([(a, split), (split, b)]);
        }
        start = end;
    }
    joined
}

/// The largest cluster solved together (numerical choice: the Rayleigh–Ritz step is `O(c³)`
/// plus `O(n c²)`, and 64 keeps it below the inverse iteration's own `O(n c)` per lane up to
/// thousands of bodies, while the 29-mode clusters of the 1000-body chain stay whole).
pub(crate) const BAND_MAX_CLUSTER: usize = 64;

/// The node-major work arrays of one block, reused from block to block.
#[derive(Default)]
struct Work {
    inverse_pivot: Vec<f64>,
    multiplier: Vec<f64>,
    /// The iterate, `M`-normalised after each sweep.
    x: Vec<f64>,
    /// Right-hand side and solution of a sweep; scratch for the factorisation and residuals.
    rhs: Vec<f64>,
    norms: Vec<f64>,
    scale: Vec<f64>,
    accepted: Vec<bool>,
    /// The Rayleigh–Ritz step's `c × n` matrices, reused from cluster to cluster (a fresh
    /// allocation of this size is fresh pages from the system, and on the 1000-body chain
    /// their first-touch faults were a third of the faults of the whole solve).
    ritz: RitzWork,
}

/// Scratch of [`rayleigh_ritz`]: `Qᵀ`, `Qᵀ M^{1/2}` and the strains `Qᵀ Gᵀ diag(√k)`.
#[derive(Default)]
struct RitzWork {
    q: Vec<f64>,
    weighted: Vec<f64>,
    strains: Vec<f64>,
}

/// [`block`] as a `pulp` operation, compiled for the widest vector registers the CPU offers
/// (AVX2 where present) with its lane loops inlined into it. (No contraction into fused
/// multiply-adds: the lane loops compute what a baseline build computes; faer's products in
/// the Rayleigh–Ritz step pick their kernels at run time as everywhere.)
struct Block<'a> {
    series: &'a SeriesTree,
    inertias: &'a [f64],
    springs: &'a [SpringTerm],
    values: &'a [f64],
    first: usize,
    joined: &'a [bool],
    norm_bound: f64,
    work: &'a mut Work,
}

impl pulp::WithSimd for Block<'_> {
    type Output = Option<()>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Option<()> {
        let Block { series, inertias, springs, values, first, joined, norm_bound, work } = self;
        block(series, inertias, springs, values, first, joined, norm_bound, work)
    }
}

/// Vectors for the block `values` (global indices from `first`; `joined[l]`: lane `l` is in
/// the cluster of lane `l − 1`, see [`cluster_links`]) into `work.x`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn block(
    series: &SeriesTree,
    inertias: &[f64],
    springs: &[SpringTerm],
    values: &[f64],
    first: usize,
    joined: &[bool],
    norm_bound: f64,
    work: &mut Work,
) -> Option<()> {
    let n = inertias.len();
    let lanes = values.len();
    let size = n * lanes;
    // The factorisation writes every pivot, multiplier and `rhs` entry before reading it; only
    // the iterate starts from zeros (a memset of all four cost the 1000-body chain 6%).
    for buffer in [&mut work.inverse_pivot, &mut work.multiplier, &mut work.rhs] {
        buffer.resize(size, 0.0);
    }
    work.x.clear();
    work.x.resize(size, 0.0);
    let Work { inverse_pivot, multiplier, x, rhs, norms, scale, accepted, ritz } = work;
    series.factor_lanes(values, inverse_pivot, multiplier, rhs);
    let peaks = inverse_diagonal_peaks(series.steps(), inverse_pivot, multiplier, lanes, rhs);
    // The pseudo-random starts row by row (contiguous writes; the same values as lane by lane).
    let random: Vec<usize> = (1..lanes).filter(|&l| joined[l]).collect();
    if !random.is_empty() {
        for (v, row) in x.chunks_exact_mut(lanes).enumerate() {
            for &l in &random {
                row[l] = forest_eigen::splitmix64((v * 7919 + first + l) as u64);
            }
        }
    }
    for l in (0..lanes).filter(|&l| l == 0 || !joined[l]) {
        x[peaks[l] * lanes + l] = 1.0;
    }
    norms.resize(lanes, 0.0);
    scale.resize(lanes, 0.0);
    accepted.clear();
    accepted.resize(lanes, false);
    for _ in 0..BAND_SWEEPS {
        for ((r, xv), m) in rhs.chunks_exact_mut(lanes).zip(x.chunks_exact(lanes)).zip(inertias) {
            r.iter_mut().zip(xv).for_each(|(r, x)| *r = m * x);
        }
        solve_lanes(series.steps(), inverse_pivot, multiplier, rhs, lanes, 0..lanes);
        std::mem::swap(x, rhs);
        // A lane that overflowed (growth through several vanishing pivots) is solved again on
        // its own by the series solve, which rescales as it goes.
        rescue_overflow(series, inertias, values, x, rhs, lanes);
        scale_lanes(x, lanes, norms, Some(inertias))?;
        let mut start = 0;
        let mut clusters = false;
        for l in 1..=lanes {
            if l < lanes && joined[l] {
                continue;
            }
            if l - start > 1 {
                rayleigh_ritz(inertias, springs, x, lanes, start..l, ritz)?;
                clusters = true;
            }
            start = l;
        }
        if clusters {
            // The Ritz vectors are `M`-orthonormal to the conditioning of the projected Gram
            // matrix; the norms to rounding again.
            scale_lanes(x, lanes, norms, Some(inertias))?;
        }
        residuals_accept(inertias, springs, values, x, rhs, scale, accepted, norm_bound);
        if accepted.iter().all(|&a| a) {
            return Some(());
        }
    }
    None
}

/// Replaces the lanes `cluster` of the node-major `x` by the Ritz vectors of `K φ = λ M φ` in
/// their span, ascending and `M`-orthonormal. Within a cluster the iterates converge as a
/// subspace (at the rate `δ / gap` to the rest of the spectrum) but not one by one, and the
/// Ritz vectors of an accurate subspace have residuals as small as the subspace's error.
/// The projected pencil is `H = (G Q)ᵀ diag(k) (G Q)` from the springs' strains (no
/// cancellation in `K`) against `Qᵀ M Q`, solved densely (`c × c`); an ill-conditioned basis
/// shows in the residual test that follows.
fn rayleigh_ritz(
    inertias: &[f64],
    springs: &[SpringTerm],
    x: &mut [f64],
    lanes: usize,
    cluster: std::ops::Range<usize>,
    work: &mut RitzWork,
) -> Option<()> {
    use faer::linalg::matmul::matmul;
    use faer::{Accum, MatMut, MatRef, Par};
    let (n, c, start) = (inertias.len(), cluster.len(), cluster.start);
    // The cluster's lanes as `c × n` column-major matrices (vertex `v` a column): `Qᵀ`, the
    // weighted `Qᵀ M^{1/2}` and the strains `Qᵀ Gᵀ diag(√k)`, every column one contiguous
    // run of a row of `x` (no transposition, no strided gather).
    let RitzWork { q, weighted, strains } = work;
    q.clear();
    weighted.clear();
    strains.clear();
    for (row, m) in x.chunks_exact(lanes).zip(inertias) {
        let lanes = &row[cluster.clone()];
        q.extend_from_slice(lanes);
        let root = m.sqrt();
        weighted.extend(lanes.iter().map(|v| root * v));
    }
    for spring in springs {
        let root = spring.stiffness.sqrt();
        let (i, a) = spring.first;
        let xi = &q[i * c..(i + 1) * c];
        match spring.second {
            None => strains.extend(xi.iter().map(|u| root * (a * u))),
            Some((j, b)) => {
                let xj = &q[j * c..(j + 1) * c];
                strains.extend(xi.iter().zip(xj).map(|(u, v)| root * (a * u + b * v)));
            }
        }
    }
    let q = MatRef::from_column_major_slice(q, c, n);
    let weighted = MatRef::from_column_major_slice(weighted, c, n);
    let strains = MatRef::from_column_major_slice(strains, c, springs.len());
    let h = strains * strains.transpose();
    let gram = weighted * weighted.transpose();
    let eig = crate::SymmetricDefiniteEigen::new(h.as_ref(), gram.as_ref()).ok()?;
    // The Ritz vectors `(Q V)ᵀ = Vᵀ Qᵀ`, written straight into the lanes (a `c × n` view of
    // `x` with column stride `lanes`).
    let rotated = MatMut::from_column_major_slice_with_stride_mut(&mut x[start..], c, n, lanes);
    matmul(rotated, Accum::Replace, eig.vectors().transpose(), q, 1.0, Par::Seq);
    x.chunks_exact(lanes).all(|row| row[cluster.clone()].iter().all(|v| v.is_finite())).then_some(())
}

/// Re-solves, one at a time, the lanes of the solution `x` that are not finite, from the
/// right-hand side `M x_prev` kept in `previous` (the iterate before the solve, which
/// `x` has just been swapped out of).
#[inline(always)]
fn rescue_overflow(
    series: &SeriesTree,
    inertias: &[f64],
    values: &[f64],
    x: &mut [f64],
    previous: &[f64],
    lanes: usize,
) {
    let n = inertias.len();
    // One contiguous pass (branch-free, so that it vectorises) finds the (rare) lanes to redo.
    let mut non_finite = vec![0usize; lanes];
    for row in x.chunks_exact(lanes) {
        non_finite.iter_mut().zip(row).for_each(|(count, v)| *count += usize::from(!v.is_finite()));
    }
    for l in (0..lanes).filter(|&l| non_finite[l] > 0) {
        let mut r: Vec<f64> = (0..n).map(|v| inertias[v] * previous[v * lanes + l]).collect();
        let (mut pivots, mut z) = (vec![0.0; n], vec![0.0; n]);
        series.solve(values[l], &mut r, &mut pivots, &mut z);
        for (v, value) in r.into_iter().enumerate() {
            x[v * lanes + l] = value;
        }
    }
}

/// Marks each lane of the `M`-normalised `x` whose residual `K y − λ M y` (from the springs,
/// into `r`) passes the componentwise test of [`BAND_RESIDUAL_FACTOR`] or the normwise one of
/// a dense solver, `‖r‖_{M⁻¹} ≤ DENSE_ERROR_FACTOR · n ε ‖A‖` (tight clusters of a large
/// model).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn residuals_accept(
    inertias: &[f64],
    springs: &[SpringTerm],
    values: &[f64],
    x: &[f64],
    r: &mut [f64],
    scale: &mut [f64],
    accepted: &mut [bool],
    norm_bound: f64,
) {
    let n = inertias.len();
    let lanes = values.len();
    scale.fill(0.0);
    for ((rv, xv), m) in r.chunks_exact_mut(lanes).zip(x.chunks_exact(lanes)).zip(inertias) {
        for (((r, x), lambda), s) in rv.iter_mut().zip(xv).zip(values).zip(scale.iter_mut()) {
            *r = -lambda * m * x;
            *s += lambda * m * x.abs();
        }
    }
    for spring in springs {
        let (i, a) = spring.first;
        let k = spring.stiffness;
        match spring.second {
            None => {
                let (xi, ri) = (&x[i * lanes..(i + 1) * lanes], &mut r[i * lanes..(i + 1) * lanes]);
                for ((r, x), s) in ri.iter_mut().zip(xi).zip(scale.iter_mut()) {
                    *r += k * a * a * x;
                    *s += k * a * a * x.abs();
                }
            }
            Some((j, b)) => {
                let (xi, xj) = (&x[i * lanes..(i + 1) * lanes], &x[j * lanes..(j + 1) * lanes]);
                let (ri, rj) = forest_eigen::rows(r, lanes, i, j);
                for ((((ri, rj), xi), xj), s) in ri.iter_mut().zip(rj.iter_mut()).zip(xi).zip(xj).zip(scale.iter_mut())
                {
                    let strain = a * xi + b * xj;
                    let size = a.abs() * xi.abs() + b.abs() * xj.abs();
                    *ri += k * a * strain;
                    *rj += k * b * strain;
                    *s += k * (a.abs() + b.abs()) * size;
                }
            }
        }
    }
    let componentwise = BAND_RESIDUAL_FACTOR * n as f64 * f64::EPSILON;
    let normwise = DENSE_ERROR_FACTOR * n as f64 * f64::EPSILON * norm_bound;
    let (mut l1, mut l2) = (vec![0.0; lanes], vec![0.0; lanes]);
    for (rv, m) in r.chunks_exact(lanes).zip(inertias) {
        for ((a, b), value) in l1.iter_mut().zip(l2.iter_mut()).zip(rv) {
            *a += value.abs();
            *b += value * value / m;
        }
    }
    for (((ok, a), b), s) in accepted.iter_mut().zip(&l1).zip(&l2).zip(scale.iter()) {
        *ok = *a <= componentwise * s || b.sqrt() <= normwise;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The blocks run in parallel on a large model, and the modes do not depend on how many
    /// threads share them: a 600-body periodic chain (clusters of near-equal modes, so
    /// Rayleigh–Ritz blocks too) on one thread and on two gives the same values and vectors,
    /// bit for bit; its counts (the confirmation of every value) run in parallel as well.
    #[test]
    fn the_modes_do_not_depend_on_the_thread_count() {
        let n = 600;
        let inertias: Vec<f64> = (0..n).map(|i| 0.01 * (1.0 + (i % 7) as f64 * 15.0)).collect();
        let mut springs = vec![SpringTerm { stiffness: 1e3, first: (0, 1.0), second: None }];
        springs.extend((1..n).map(|i| SpringTerm {
            stiffness: 1e4 * (1.0 + (i % 5) as f64 * 25.0),
            first: (i - 1, -1.0),
            second: Some((i, 1.0)),
        }));
        let solve = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                crate::SymmetricDefiniteEigen::of_springs_selected(&inertias, &springs, crate::Selection::All)
            })
            .unwrap()
        };
        let (one, two) = (solve(1), solve(2));
        assert_eq!(one.method(), crate::EigenMethod::ForestBand);
        assert!(n * n >= PARALLEL_MIN_ENTRIES, "the blocks run in parallel");
        assert_eq!(one.values(), two.values());
        assert!(one.vectors() == two.vectors(), "the vectors differ between one and two threads");
    }

    /// A run of 200 values 1e-4 apart (relative) is split into pieces of at most
    /// [`BAND_MAX_CLUSTER`], at its largest gaps: the one gap of 5e-4 first.
    #[test]
    fn a_long_cluster_is_split_at_its_largest_gaps() {
        let mut values = vec![1.0];
        for j in 1..200 {
            let gap = if j == 120 { 5e-4 } else { 1e-4 };
            values.push(values[j - 1] * (1.0 + gap));
        }
        values.push(values[199] * 1.01); // a separate value
        let joined = cluster_links(&values);
        assert!(!joined[0] && !joined[200]);
        assert!(!joined[120], "split at the largest gap");
        let mut run = 0;
        for &j in &joined[..200] {
            run = if j { run + 1 } else { 1 };
            assert!(run <= BAND_MAX_CLUSTER);
        }
        assert!(joined[1..120].iter().filter(|&&j| !j).count() >= 1, "the first 120 split again");
    }
}
