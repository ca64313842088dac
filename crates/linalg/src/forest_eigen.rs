//! Eigenvalues and eigenvectors of a symmetric matrix whose off-diagonal pattern is a forest.
//!
//! Every bundled driveline hangs from ground as a tree, so `A = M^{-1/2} K M^{-1/2}` has
//! `n − 1` or fewer couplings. The dense route (faer's Householder reduction with the
//! transformations accumulated, then implicit QR on the vectors) spends almost all of its
//! time on `O(n³)` work that this structure makes unnecessary:
//!
//! 1. **Eigenvalues.** Householder tridiagonalisation of `A` *without* accumulating the
//!    transformations; a column whose part below the subdiagonal is already zero (every
//!    vertex of a chain, when the degrees of freedom are numbered along it) costs nothing.
//!    Then the root-free QL iteration of Pal, Walker and Kahan (EISPACK `tqlrat`), `O(n²)`.
//!    Both are backward stable: each eigenvalue is exact for a matrix within
//!    `O(n ε ‖A‖)` of `A`, the same guarantee as the dense route.
//! 2. **Eigenvectors.** Inverse iteration on `A − λI` for every eigenvalue at once, each
//!    solve an `O(n)` elimination along the forest (leaves first, no fill-in), the `n`
//!    shifts interleaved so that their divisions pipeline. Vectors of eigenvalues closer
//!    than [`CLUSTER_RELATIVE_GAP`]` · ‖A‖` are orthogonalised against each other (LAPACK
//!    `dstein`'s rule), which also separates exactly repeated eigenvalues (two identical
//!    wheels). Each solve starts from the unit vector at the vertex where the diagonal of
//!    `(A − λI)⁻¹` peaks (one `O(n)` sweep on a tree), which holds a large share of the
//!    wanted vector, so one solve suffices. Every vector must pass a residual test
//!    ([`RESIDUAL_FACTOR`]); if one does not after [`MAX_SWEEPS`] solves, or anything is
//!    non-finite, the caller falls back to the dense route.
//!
//! The cost is `O(n²)` plus the Householder work on the part of `A` that is not a chain.

use crate::acyclic::SpringTerm;
use crate::tree::Forest;
use faer::{Mat, MatRef};

/// Eigenvalues closer than this fraction of `‖A‖∞` form a cluster whose inverse-iteration
/// vectors are Gram–Schmidt orthogonalised against each other (LAPACK `dstein` uses the same
/// 1e-3). Outside a cluster, inverse iteration alone leaves two vectors orthogonal to within
/// `(‖rᵢ‖ + ‖rⱼ‖) / gap` for residuals `r`, at most `2 · RESIDUAL_FACTOR · n ε / 1e-3`;
/// measured on the bundled presets: ≤ 4.4e-14 (faer's dense route ≤ 4e-15).
pub(crate) const CLUSTER_RELATIVE_GAP: f64 = 1e-3;

/// A unit eigenvector `y` of eigenvalue `λ` is accepted when
/// `‖A y − λ y‖₂ ≤ RESIDUAL_FACTOR · n · ε · ‖A‖∞`: a backward error of a few rounding
/// units per entry, the kind of bound a backward-stable dense solver guarantees (numerical
/// choice). Measured on every bundled preset and gear, in units of `n ε ‖A‖∞`: ≤ 0.23
/// (faer's dense route: 0.17–0.42), so the bound leaves a factor of 17.
pub(crate) const RESIDUAL_FACTOR: f64 = 4.0;

/// Inverse-iteration sweeps before giving up on the fast route (one suffices when the shift
/// is an eigenvalue to working precision; the second is for clusters and bad starts).
const MAX_SWEEPS: usize = 3;

/// QL iterations allowed per eigenvalue (EISPACK's limit).
const MAX_QL_ITERATIONS: usize = 30;

/// Eigen-decomposition of `A = S K S` with `S = diag(scale)`, `K` read from its lower
/// triangle. Returns ascending eigenvalues and `S`-scaled eigenvectors (`φ = S y`, so
/// `Φᵀ S⁻² Φ = I`), or `None` when `K`'s pattern is not a forest or a check fails.
pub(crate) fn solve(k: MatRef<'_, f64>, scale: &[f64]) -> Option<(Vec<f64>, Mat<f64>)> {
    let n = k.nrows();
    if n == 0 {
        return Some((Vec::new(), Mat::zeros(0, 0)));
    }
    let tree = ScaledForest::new(k, scale)?;
    let values = eigenvalues(&tree)?;
    let vectors = eigenvectors(&tree, &values, scale)?;
    Some((values, vectors))
}

/// [`solve`] for `K = Σ` the `springs` and `M = diag(inertias)` (all positive, every spring
/// finite and between two different bodies or to ground), `A` built from the springs along
/// their forest (no dense `K` to fill and scan: on the 19-body car that was ~1 µs of its
/// modes); also returns `‖A‖∞`.
/// The forest itself is returned too (its edges are the springs' pairs, sorted, each once).
pub(crate) fn solve_springs(inertias: &[f64], springs: &[SpringTerm]) -> Option<(Vec<f64>, Mat<f64>, f64, Forest)> {
    if inertias.is_empty() {
        return Some((Vec::new(), Mat::zeros(0, 0), 0.0, Forest::from_edges(0, &[])?));
    }
    let (tree, forest) = ScaledForest::of_springs(inertias, springs)?;
    let scale: Vec<f64> = inertias.iter().map(|j| 1.0 / j.sqrt()).collect();
    let values = eigenvalues(&tree)?;
    let vectors = eigenvectors(&tree, &values, &scale)?;
    Some((values, vectors, tree.norm, forest))
}

/// The eigenvalues only (QL, no vectors) of `K φ = λ M φ` for `K = Σ` the `springs` and
/// `M = diag(inertias)` (all positive), and `‖A‖∞`; `None` for a loop or a tree wider than
/// [`MAX_REDUCED_BANDWIDTH`] numbered breadth first (no dense reduction: the caller bisects).
/// `O(n)` storage and `O(n²)` time for a chain (numbered along itself it is tridiagonal),
/// `O(n b)` and `O(n² b)` for a band of width `b`.
pub(crate) fn eigenvalues_of_springs(inertias: &[f64], springs: &[SpringTerm]) -> Option<(Vec<f64>, f64)> {
    if inertias.is_empty() {
        return Some((Vec::new(), 0.0));
    }
    let (tree, _) = ScaledForest::of_springs(inertias, springs)?;
    let chain = tree.relabelled(Numbering::DepthFirst);
    let (mut d, mut e2) = match chain.tridiagonal() {
        Some(tridiagonal) => tridiagonal,
        // A branched tree numbered breadth first from a leaf is a narrow band (a comb of
        // single side bodies: bandwidth 2), reduced by Givens rotations in `O(n² b)`.
        None => tree.relabelled(Numbering::BreadthFirst).band_tridiagonal()?,
    };
    ql_ascending(&mut d, &mut e2)?;
    Some((d, tree.norm))
}

/// The widest band [`eigenvalues_of_springs`] reduces (numerical choice: the reduction costs
/// `O(n² b)` against bisection's `O(n²)` times the ~7 counts each eigenvalue takes; measured
/// on the 1000-body comb, bandwidth 2, 4 ms against bisection's 19; 2.5 ms now).
const MAX_REDUCED_BANDWIDTH: usize = 8;

/// How [`ScaledForest::relabelled`] numbers the vertices.
#[derive(Clone, Copy)]
enum Numbering {
    DepthFirst,
    BreadthFirst,
}

impl ScaledForest {
    /// The same matrix with its vertices renumbered from a leaf (each component in turn),
    /// depth first — a chain becomes tridiagonal — or breadth first (Cuthill–McKee: every
    /// coupling then joins labels less than two levels' widths apart, a narrow band for a
    /// tree with short side branches). Eigenvalues are unchanged (a permutation).
    fn relabelled(&self, numbering: Numbering) -> Self {
        let n = self.n;
        let mut adjacency = vec![Vec::new(); n];
        for &(v, p) in &self.steps {
            if v != p {
                adjacency[v].push(p);
                adjacency[p].push(v);
            }
        }
        let mut new_of = vec![usize::MAX; n];
        let mut next = 0;
        // Leaves first in the elimination order: start each component at its first leaf.
        for &(start, _) in &self.steps {
            if new_of[start] != usize::MAX {
                continue;
            }
            let mut pending = std::collections::VecDeque::from([start]);
            while let Some(v) = match numbering {
                Numbering::DepthFirst => pending.pop_back(),
                Numbering::BreadthFirst => pending.pop_front(),
            } {
                if new_of[v] != usize::MAX {
                    continue;
                }
                new_of[v] = next;
                next += 1;
                pending.extend(adjacency[v].iter().copied().filter(|&w| new_of[w] == usize::MAX));
            }
        }
        let mut diagonal = vec![0.0; n];
        let mut coupling = vec![0.0; n];
        for v in 0..n {
            diagonal[new_of[v]] = self.diagonal[v];
            coupling[new_of[v]] = self.coupling[v];
        }
        let steps = self.steps.iter().map(|&(v, p)| (new_of[v], new_of[p])).collect();
        Self { n, diagonal, steps, coupling, norm: self.norm }
    }
}

/// A-priori absolute error of the QL eigenvalues, in units of `n ε ‖A‖∞` (Householder and
/// QL are backward stable with a backward error of a few `n ε ‖A‖`; numerical bound with a
/// margin, the brackets the refinement starts from).
pub(crate) const QL_ERROR_FACTOR: f64 = 16.0;

/// `A = S K S` stored along its forest.
struct ScaledForest {
    n: usize,
    diagonal: Vec<f64>,
    /// `(vertex, parent)` in elimination order (children first); a root is its own parent.
    steps: Vec<(usize, usize)>,
    /// `A[v, parent(v)]`, 0 for roots.
    coupling: Vec<f64>,
    /// `‖A‖∞`.
    norm: f64,
}

impl ScaledForest {
    /// `A = S K S` along the forest of `K`'s off-diagonal pattern, or `None` if the pattern
    /// has a loop.
    fn new(k: MatRef<'_, f64>, scale: &[f64]) -> Option<Self> {
        let n = k.nrows();
        let mut diagonal = Vec::with_capacity(n);
        let mut edges = Vec::with_capacity(n);
        for j in 0..n {
            diagonal.push(k[(j, j)] * scale[j] * scale[j]);
            for i in j + 1..n {
                if k[(i, j)] != 0.0 {
                    edges.push((i, j));
                }
            }
        }
        let weights: Vec<f64> = edges.iter().map(|&(i, j)| k[(i, j)] * scale[i] * scale[j]).collect();
        Self::from_parts(diagonal, &edges, &weights).map(|(tree, _)| tree)
    }

    /// `A = M^{-1/2} K M^{-1/2}` for `K = Σ` the `springs` and `M = diag(inertias)`, and the
    /// forest of the springs' pairs (sorted, each once), or `None` if the springs between
    /// bodies have a loop.
    fn of_springs(inertias: &[f64], springs: &[SpringTerm]) -> Option<(Self, Forest)> {
        let n = inertias.len();
        let mut diagonal = vec![0.0; n];
        let mut couplings: Vec<((usize, usize), f64)> = Vec::with_capacity(springs.len());
        for s in springs {
            let (i, a) = s.first;
            diagonal[i] += s.stiffness * a * a / inertias[i];
            if let Some((j, b)) = s.second {
                diagonal[j] += s.stiffness * b * b / inertias[j];
                couplings.push(((i.min(j), i.max(j)), s.stiffness * a * b / (inertias[i] * inertias[j]).sqrt()));
            }
        }
        // Parallel springs on one pair of bodies add up to one coupling.
        couplings.sort_unstable_by_key(|&(edge, _)| edge);
        let mut edges: Vec<(usize, usize)> = Vec::with_capacity(couplings.len());
        let mut weights: Vec<f64> = Vec::with_capacity(couplings.len());
        for (edge, w) in couplings {
            if edges.last() == Some(&edge) {
                *weights.last_mut()? += w;
            } else {
                edges.push(edge);
                weights.push(w);
            }
        }
        Self::from_parts(diagonal, &edges, &weights)
    }

    /// `A` from its diagonal and its couplings `weights[e]` on `edges[e]` (each pair once),
    /// and the forest of the edges, or `None` if the edges have a loop.
    fn from_parts(diagonal: Vec<f64>, edges: &[(usize, usize)], weights: &[f64]) -> Option<(Self, Forest)> {
        let n = diagonal.len();
        let forest = Forest::from_edges(n, edges)?;
        let mut coupling = vec![0.0; n];
        let mut row_sums: Vec<f64> = diagonal.iter().map(|d| d.abs()).collect();
        for (&(i, j), &w) in edges.iter().zip(weights) {
            let child = if forest.parent(i) == Some(j) { i } else { j };
            coupling[child] = w;
            row_sums[i] += w.abs();
            row_sums[j] += w.abs();
        }
        let steps = forest.order().iter().map(|&v| (v, forest.parent(v).unwrap_or(v))).collect();
        let norm = row_sums.iter().copied().fold(0.0, f64::max);
        Some((Self { n, diagonal, steps, coupling, norm }, forest))
    }

    /// The diagonal and squared couplings `e2[i]` (of `i` and `i + 1`) when every coupling
    /// joins neighbouring labels (a chain numbered along itself), else `None`.
    fn tridiagonal(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        let mut e2 = vec![0.0; self.n];
        for &(v, p) in &self.steps {
            if v != p {
                if v.abs_diff(p) != 1 {
                    return None;
                }
                e2[v.min(p)] = self.coupling[v] * self.coupling[v];
            }
        }
        Some((self.diagonal.clone(), e2))
    }

    /// The diagonal and squared couplings of a tridiagonal matrix similar to `A`, by the
    /// Givens band reduction of Schwarz (1968; LAPACK `dsbtrd` without the vectors): column
    /// by column the entries below the subdiagonal are rotated away from the bottom up, and
    /// the bulge each rotation puts `b + 1` below the diagonal is chased off the end. `O(n² b)`
    /// for bandwidth `b` (the largest label difference of a coupling); `None` above
    /// [`MAX_REDUCED_BANDWIDTH`]. Backward stable, as the Householder route. The chases run
    /// pipelined, [`CHASE_LAG`] steps apart ([`Band::reduce`]).
    fn band_tridiagonal(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        self.band_tridiagonal_with_lag(CHASE_LAG)
    }

    /// [`Self::band_tridiagonal`] with the chases `lag` steps apart (`usize::MAX`: one after
    /// the other).
    fn band_tridiagonal_with_lag(&self, lag: usize) -> Option<(Vec<f64>, Vec<f64>)> {
        let n = self.n;
        let b = self.steps.iter().map(|&(v, p)| v.abs_diff(p)).max().unwrap_or(0);
        if b > MAX_REDUCED_BANDWIDTH {
            return None;
        }
        let mut band = Band::new(n, b);
        for (v, &d) in self.diagonal.iter().enumerate() {
            band.set(v, v, d);
        }
        for &(v, p) in &self.steps {
            if v != p {
                band.set(v.max(p), v.min(p), self.coupling[v]);
            }
        }
        band.reduce(lag);
        let d: Vec<f64> = (0..n).map(|i| band.get(i, i)).collect();
        let e2: Vec<f64> = (0..n).map(|i| if i + 1 < n { band.get(i + 1, i).powi(2) } else { 0.0 }).collect();
        d.iter().chain(&e2).all(|x| x.is_finite()).then_some((d, e2))
    }

    /// Writes `A` into `a` (dense, column-major, zero on entry).
    fn fill_dense(&self, a: &mut [f64]) {
        let n = self.n;
        for (v, &d) in self.diagonal.iter().enumerate() {
            a[v * n + v] = d;
        }
        for &(v, p) in &self.steps {
            if v != p {
                a[p * n + v] = self.coupling[v];
                a[v * n + p] = self.coupling[v];
            }
        }
    }
}

/// Ascending eigenvalues: Householder tridiagonalisation, then root-free QL.
fn eigenvalues(tree: &ScaledForest) -> Option<Vec<f64>> {
    let n = tree.n;
    // A chain numbered along itself is tridiagonal already: no dense copy, no reduction.
    let (mut d, mut e2) = tree.tridiagonal().unwrap_or_else(|| {
        // The dense copy of A and two work vectors in this thread's kept work array.
        let mut work = crate::scratch::take(&crate::scratch::WORK);
        work.clear();
        work.resize(n * n + 2 * n, 0.0);
        let (a, v_w) = work.split_at_mut(n * n);
        tree.fill_dense(a);
        let (mut d, mut e2) = (vec![0.0; n], vec![0.0; n]);
        tridiagonalize(a, n, &mut d, &mut e2, v_w);
        crate::scratch::keep(&crate::scratch::WORK, work);
        (d, e2)
    });
    ql_ascending(&mut d, &mut e2)?;
    Some(d)
}

/// The eigenvalues of the tridiagonal matrix with diagonal `d` and squared couplings `e2`
/// (`e2[i]` of `i` and `i + 1`), ascending into `d`, by root-free QL.
fn ql_ascending(d: &mut [f64], e2: &mut [f64]) -> Option<()> {
    let n = d.len();
    if n == 0 {
        return Some(());
    }
    // QL deflates at the top: start from the end with the smaller diagonal entry, as LAPACK
    // `dsterf` chooses between QL and QR (for a driveline numbered from the engine, the soft
    // wheel end; on the bundled 4WD car 252 QL steps instead of 338). Reversing the order is a
    // similarity transformation: the eigenvalues are unchanged.
    if d[n - 1].abs() < d[0].abs() {
        d.reverse();
        e2[..n - 1].reverse();
    }
    tql_rational(d, e2)?;
    d.iter().all(|x| x.is_finite()).then_some(())
}

/// A symmetric band matrix of bandwidth `b`, its lower triangle stored by rows with room for
/// one bulge (`b + 1` below the diagonal): entry `(i, j)`, `0 ≤ i − j ≤ b + 1`, at
/// `i · (b + 2) + (i − j)`.
struct Band {
    n: usize,
    b: usize,
    entries: Vec<f64>,
}

impl Band {
    fn new(n: usize, b: usize) -> Self {
        Self { n, b, entries: vec![0.0; n * (b + 2)] }
    }

    /// Entry `(i, j)` of the symmetric matrix (0 outside the stored band).
    #[inline]
    fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if i - j > self.b + 1 { 0.0 } else { self.entries[i * (self.b + 2) + (i - j)] }
    }

    #[inline]
    fn set(&mut self, i: usize, j: usize, value: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        debug_assert!(i - j <= self.b + 1, "({i}, {j}) outside the band");
        self.entries[i * (self.b + 2) + (i - j)] = value;
    }

    /// Rotates every entry below the subdiagonal away, chasing each bulge off the end
    /// ([`ScaledForest::band_tridiagonal`]). A chase is one entry's sequence of rotations:
    /// per column `j` the entries `(k, j)`, `k = j + b … j + 2`, each zeroed against `(k − 1, j)`
    /// and then the bulge it leaves `b + 1` below the diagonal at `(k + b, k − 1)`, `b` rows
    /// further down per step, until it falls off the end or is zero.
    ///
    /// Each rotation waits for the one before it in its chase (a square root and two
    /// divisions on the critical path), so one chase at a time leaves part of the core
    /// unused. With a `lag` of [`CHASE_LAG`] many chases are in flight, each `lag` steps
    /// behind the one started before it, all advanced by one rotation per round, oldest
    /// first: the rotations of a round are independent and overlap. That performs exactly the
    /// operations of one chase after the other (`lag = usize::MAX`) on the same values (every
    /// pair of operations it reorders touches disjoint entries), so the result is the same to
    /// the bit (test `the_pipelined_band_reduction_is_the_sequential_one`). Measured on the
    /// 1000-body comb (bandwidth 2, 250 000 rotations, builds run alternately): 2.85 ms one
    /// chase at a time, 2.5 ms pipelined (4.5 ms before the rotation computed its indices
    /// directly instead of through the symmetric band's accessors).
    fn reduce(&mut self, lag: usize) {
        let (n, b) = (self.n, self.b);
        let mut starts =
            (0..n.saturating_sub(2)).flat_map(move |j| (j + 2..=(j + b).min(n - 1)).rev().map(move |k| (k, j)));
        // (row, column) of the entry each chase zeros next, oldest chase first.
        let mut active: Vec<(usize, usize)> = Vec::new();
        let mut since_start = lag;
        loop {
            if (since_start >= lag || active.is_empty())
                && let Some(start) = starts.next()
            {
                active.push(start);
                since_start = 0;
            }
            if active.is_empty() {
                break;
            }
            let mut kept = 0;
            for i in 0..active.len() {
                let (row, col) = active[i];
                self.rotate_away(row, col);
                let bulge = row + b;
                if bulge < n && self.get(bulge, row - 1) != 0.0 {
                    active[kept] = (bulge, row - 1);
                    kept += 1;
                }
            }
            active.truncate(kept);
            since_start = since_start.saturating_add(1);
        }
    }

    /// The similarity `G A Gᵀ` by the rotation in the plane `(r − 1, r)` that zeros `(r, c)`
    /// against `(r − 1, c)`, `r − 1 − b ≤ c < r − 1`. It reaches the columns `t < r − 1` of the
    /// two rows (`t ≥ r − 1 − b`: further left row `r − 1` holds only its bulge slot, zero
    /// while no other chase is near) and the rows `t > r` of the two columns (`t ≤ r + b`:
    /// below, column `r` holds only its zero bulge slot); the new bulge appears at
    /// `(r + b, r − 1)`.
    fn rotate_away(&mut self, r: usize, c: usize) {
        let (b, w) = (self.b, self.b + 2);
        let (p, q) = (r - 1, r);
        let e = &mut self.entries;
        let (x, y) = (e[p * w + (p - c)], e[q * w + (q - c)]);
        if y == 0.0 {
            return;
        }
        debug_assert!(e[p * w + b + 1] == 0.0, "a bulge beside the rotation at ({r}, {c})");
        debug_assert!(q + b + 1 >= self.n || e[(q + b + 1) * w + b + 1] == 0.0, "a bulge below ({r}, {c})");
        let rho = crate::hypot(x, y);
        let (cs, sn) = (x / rho, y / rho);
        // Columns t = p − o < p: (p, t) at offset o of row p, (q, t) at o + 1 of row q.
        for o in 1..=b.min(p) {
            let (u, v) = (e[p * w + o], e[q * w + o + 1]);
            e[p * w + o] = cs * u + sn * v;
            e[q * w + o + 1] = cs * v - sn * u;
        }
        // Rows t = q + o > q: (t, p) at offset o + 1 and (t, q) at o, side by side in row t.
        for o in 1..=b.min(self.n - 1 - q) {
            let t = (q + o) * w;
            let (u, v) = (e[t + o + 1], e[t + o]);
            e[t + o + 1] = cs * u + sn * v;
            e[t + o] = cs * v - sn * u;
        }
        e[p * w + (p - c)] = rho;
        e[q * w + (q - c)] = 0.0;
        let (app, aqq, aqp) = (e[p * w], e[q * w], e[q * w + 1]);
        // [[c, s], [−s, c]] · [[app, aqp], [aqp, aqq]] · [[c, −s], [s, c]]
        e[p * w] = cs * cs * app + 2.0 * cs * sn * aqp + sn * sn * aqq;
        e[q * w] = sn * sn * app - 2.0 * cs * sn * aqp + cs * cs * aqq;
        e[q * w + 1] = (cs * cs - sn * sn) * aqp + cs * sn * (aqq - app);
    }
}

/// Steps a chase of [`Band::reduce`] runs ahead of the next one (derived, not tuned): a
/// rotation at row `r` touches entries with one index in `{r − 1, r}` and the other in
/// `[r − b − 2, r + b + 1]`, so two rotations at rows `r₁ < r₂` touch disjoint entries once
/// `r₂ − r₁ ≥ b + 3`. A chase moves `b` rows per step and the next one starts at most `b − 1`
/// rows further down, so the next one's step `t` and this one's steps `t + L + 1` and later
/// are disjoint when `(L + 1) b − (b − 1) ≥ b + 3`, i.e. `L ≥ 1 + 2/b`: 2 for every `b ≥ 2`
/// (a matrix of bandwidth 1 is tridiagonal and has no chases).
const CHASE_LAG: usize = 2;

/// Reduces the symmetric matrix `a` (full storage, column-major, overwritten) to tridiagonal
/// form by Householder reflections, without keeping them. On return `d` is the diagonal and
/// `e2[i]` the squared coupling of `i` and `i + 1` (`e2[n − 1] = 0`).
/// `work` holds `2n` scratch values.
fn tridiagonalize(a: &mut [f64], n: usize, d: &mut [f64], e2: &mut [f64], work: &mut [f64]) {
    let (v, w) = work.split_at_mut(n);
    for k in 0..n.saturating_sub(2) {
        let off = k + 1;
        let m = n - off;
        d[k] = a[k * n + k];
        let column = &a[k * n + off..(k + 1) * n];
        let alpha = column[0];
        let sigma: f64 = column[1..].iter().map(|x| x * x).sum();
        if sigma == 0.0 {
            // Already tridiagonal in this column (a chain vertex): nothing to annihilate.
            e2[k] = alpha * alpha;
            continue;
        }
        // x = column, v = x − βe₁ with β = −sign(α)‖x‖, so that (I − τvvᵀ)x = βe₁.
        let norm = (alpha * alpha + sigma).sqrt();
        e2[k] = norm * norm;
        let tau = 1.0 / (norm * (norm + alpha.abs()));
        let v = &mut v[..m];
        v.copy_from_slice(column);
        v[0] = alpha + norm.copysign(alpha);
        // p = τ B v for the trailing block B, then w = p − (τ/2)(vᵀp) v.
        let p = &mut w[..m];
        p.fill(0.0);
        for (j, &vj) in v.iter().enumerate() {
            let c = tau * vj;
            let bj = &a[(off + j) * n + off..(off + j + 1) * n];
            for (pi, bij) in p.iter_mut().zip(bj) {
                *pi += c * bij;
            }
        }
        let half = 0.5 * tau * v.iter().zip(p.iter()).map(|(x, y)| x * y).sum::<f64>();
        for (pi, vi) in p.iter_mut().zip(v.iter()) {
            *pi -= half * vi;
        }
        // B ← B − v wᵀ − w vᵀ
        for j in 0..m {
            let (vj, wj) = (v[j], p[j]);
            let bj = &mut a[(off + j) * n + off..(off + j + 1) * n];
            for ((bij, vi), wi) in bj.iter_mut().zip(v.iter()).zip(p.iter()) {
                *bij -= vi * wj + wi * vj;
            }
        }
    }
    if n >= 2 {
        d[n - 2] = a[(n - 2) * n + n - 2];
        let c = a[(n - 2) * n + n - 1];
        e2[n - 2] = c * c;
    }
    d[n - 1] = a[n * n - 1];
    e2[n - 1] = 0.0;
}

/// Eigenvalues of the symmetric tridiagonal matrix with diagonal `d` and squared couplings
/// `e2` (`e2[i]` couples `i` and `i + 1`), by the root-free QL iteration of Pal, Walker and
/// Kahan: EISPACK `tqlrat` (Reinsch's rational variant), rewritten for zero-based indices.
/// On return `d` holds the eigenvalues in ascending order; `None` if an eigenvalue needs
/// more than [`MAX_QL_ITERATIONS`].
fn tql_rational(d: &mut [f64], e2: &mut [f64]) -> Option<()> {
    /// The recurrence of a sweep's pivots is rescaled outside `[2⁻⁴⁰⁰, 2⁴⁰⁰]` (numerical
    /// choice: a step multiplies it by one pivot `g`, so it leaves the range by at most that
    /// factor, and 2⁶²² of headroom either way holds every pivot of a driveline in SI units —
    /// between about `ε λ_min` and `‖A‖/ε` for `λ` from 1e-10 to 1e20; a power of two scales
    /// exactly. A breakdown would show as a non-finite eigenvalue, which the caller refuses
    /// for another route).
    const P_SCALE_HIGH: f64 = f64::from_bits((1023 + 400) << 52);
    /// See [`P_SCALE_HIGH`].
    const P_SCALE_LOW: f64 = f64::from_bits((1023 - 400) << 52);
    let n = d.len();
    let (mut f, mut t, mut b, mut c) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    e2[n - 1] = 0.0;
    for l in 0..n {
        let h = d[l].abs() + e2[l].sqrt();
        if t < h {
            t = h;
            b = f64::EPSILON * t;
            c = b * b;
        }
        // Look for a negligible squared coupling; e2[n − 1] = 0 ends the search.
        let mut m = l;
        while e2[m] > c {
            m += 1;
        }
        if m != l {
            let mut iterations = 0;
            loop {
                iterations += 1;
                if iterations > MAX_QL_ITERATIONS {
                    return None;
                }
                // Shift: the eigenvalue of the leading 2 × 2 block nearer d[l].
                let s = e2[l].sqrt();
                let g = d[l];
                let p = (d[l + 1] - g) / (2.0 * s);
                let r = (p * p + 1.0).sqrt();
                d[l] = s / (p + r.copysign(p));
                let h = g - d[l];
                for di in &mut d[l + 1..] {
                    *di -= h;
                }
                f += h;
                // Rational QL sweep from m − 1 up to l, in the form that keeps divisions off
                // its critical path (tqlrat's own form, p = g h, r = p + e, h = g p / r, waits
                // for one division per step): with the products `p` carried as w = 1/p,
                // h = g τ and w ← (1 + e w)/g² for τ = 1/(1 + e w); the pivots g of the
                // continued fraction g ← d − e/g as the ratios P/P' of its three-term
                // recurrence P ← d P − e P'', whose steps are exact for relatively perturbed
                // d and e as the fraction's are. Both divisions of a step then hang off the
                // recurrences instead of lying on them.
                let mut g = d[m];
                if g == 0.0 {
                    g = b;
                }
                let mut h = g;
                let mut s = 0.0;
                // P of the step after this one and of this one (g = here/next), 1/here, 1/p.
                let (mut next, mut here, mut inv_here) = (1.0, g, 1.0 / g);
                let mut w = inv_here * inv_here;
                for i in (l..m).rev() {
                    let e = e2[i];
                    let p = g * h;
                    let t = 1.0 + e * w;
                    let tau = 1.0 / t;
                    e2[i + 1] = s * (p + e);
                    s = e * w * tau;
                    d[i + 1] = h + s * (h + d[i]);
                    let mut pivot = d[i] * here - e * next;
                    if pivot == 0.0 {
                        pivot = b * here;
                    }
                    let inv_pivot = 1.0 / pivot;
                    g = pivot * inv_here;
                    let inv_g = here * inv_pivot;
                    h = g * tau;
                    w = t * inv_g * inv_g;
                    (next, here, inv_here) = (here, pivot, inv_pivot);
                    if !(P_SCALE_LOW..=P_SCALE_HIGH).contains(&here.abs()) {
                        // Scale the recurrence by a power of two: its ratios are unchanged.
                        let f = if here.abs() > P_SCALE_HIGH { P_SCALE_LOW } else { P_SCALE_HIGH };
                        (next, here, inv_here) = (next * f, here * f, inv_here / f);
                    }
                }
                e2[l] = s * g;
                d[l] = h;
                // Convergence, guarding against underflow in the test.
                if h == 0.0 || e2[l].abs() <= (c / h).abs() {
                    break;
                }
                e2[l] *= h;
                if e2[l] == 0.0 {
                    break;
                }
            }
        }
        // Insert d[l] + f among the sorted eigenvalues found so far.
        let p = d[l] + f;
        let mut i = l;
        while i > 0 && p < d[i - 1] {
            d[i] = d[i - 1];
            i -= 1;
        }
        d[i] = p;
    }
    Some(())
}

/// Eigenvectors by inverse iteration along the forest, all shifts at once: unit vectors `y`
/// of `A`, returned scaled as `φ = S y` (column `j` for `values[j]`).
///
/// Compiled for the CPU's widest vectors (`pulp`'s dispatch; AVX2 runs four shifts per
/// instruction where the baseline's SSE2 runs two). The operations are the same, in the
/// same order and without contraction, so the vectors are the same to the bit on any CPU.
fn eigenvectors(tree: &ScaledForest, values: &[f64], scale: &[f64]) -> Option<Mat<f64>> {
    let mut work = crate::scratch::take(&crate::scratch::VECTORS_WORK);
    let vectors = pulp::Arch::new().dispatch(Eigenvectors { tree, values, scale, work: &mut work });
    crate::scratch::keep(&crate::scratch::VECTORS_WORK, work);
    vectors
}

/// [`eigenvectors`] as a `pulp` operation (a closure would be called, not inlined, and run
/// without the wider registers).
struct Eigenvectors<'a> {
    tree: &'a ScaledForest,
    values: &'a [f64],
    scale: &'a [f64],
    work: &'a mut Vec<f64>,
}

impl pulp::WithSimd for Eigenvectors<'_> {
    type Output = Option<Mat<f64>>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Option<Mat<f64>> {
        eigenvectors_inline(self.tree, self.values, self.scale, self.work)
    }
}

/// The body of [`eigenvectors`], inlined into its vector-compiled dispatch.
#[inline(always)]
fn eigenvectors_inline(tree: &ScaledForest, values: &[f64], scale: &[f64], work: &mut Vec<f64>) -> Option<Mat<f64>> {
    let n = tree.n;
    // Node-major work arrays: row v holds vertex v for every shift (lane), so the
    // elimination's inner loops run over independent shifts. One allocation for all.
    let lanes = n;
    // Not cleared: every entry read below is written first (the roots' multipliers are never
    // read), so a kept array's old contents never reach a result (test
    // `kept_work_array_does_not_change_a_solve` fills it with NaN) and ~12 KB of zeros a solve
    // of the 19-body car are not written for nothing.
    work.resize(4 * n * lanes + lanes, 0.0);
    let (inverse_pivot, rest) = work.split_at_mut(n * lanes);
    let (multiplier, rest) = rest.split_at_mut(n * lanes);
    let (rhs, rest) = rest.split_at_mut(n * lanes);
    let (scratch, rest) = rest.split_at_mut(n * lanes);
    let norms = rest;
    let pivot_floor = f64::EPSILON * tree.norm.max(f64::MIN_POSITIVE);
    for (v, &dv) in tree.diagonal.iter().enumerate() {
        for (x, &lambda) in inverse_pivot[v * lanes..(v + 1) * lanes].iter_mut().zip(values) {
            *x = dv - lambda;
        }
    }
    // A pivot below ε‖A‖ is raised to it: the shift is then an eigenvalue of the subtree
    // below v, and the resulting growth is what inverse iteration wants.
    let guard = |x: f64| if x.abs() < pivot_floor { pivot_floor.copysign(x) } else { x };
    for &(v, p) in &tree.steps {
        if v == p {
            for x in &mut inverse_pivot[v * lanes..(v + 1) * lanes] {
                *x = 1.0 / guard(*x);
            }
            continue;
        }
        let b = tree.coupling[v];
        let (row, parent) = rows(inverse_pivot, lanes, v, p);
        let mult = &mut multiplier[v * lanes..(v + 1) * lanes];
        for ((x, l), pp) in row.iter_mut().zip(mult.iter_mut()).zip(parent.iter_mut()) {
            let inv = 1.0 / guard(*x);
            *l = b * inv;
            *x = inv;
            *pp -= *l * b;
        }
    }

    let tolerance = RESIDUAL_FACTOR * n as f64 * f64::EPSILON * tree.norm;
    start_vectors(tree, inverse_pivot, multiplier, values, tolerance, rhs, scratch);
    let cluster_gap = CLUSTER_RELATIVE_GAP * tree.norm;
    for _ in 0..MAX_SWEEPS {
        solve_lanes(&tree.steps, inverse_pivot, multiplier, rhs, lanes, 0..lanes);
        let x = &mut *rhs;
        scale_lanes(x, lanes, norms, None)?;
        let mut cluster_start = 0;
        for j in 1..n {
            if values[j] - values[j - 1] > cluster_gap {
                cluster_start = j;
                continue;
            }
            orthogonalize(x, lanes, cluster_start, j, None)?;
            if values[j] - values[j - 1] <= tolerance {
                // The twin of a repeated eigenvalue started from noise: once made orthogonal
                // to its twin, one more solve of this lane alone brings its residual down to
                // that of a twisted start (and with it its orthogonality to everything else).
                solve_lanes(&tree.steps, inverse_pivot, multiplier, x, lanes, j..j + 1);
                orthogonalize(x, lanes, cluster_start, j, None)?;
            }
        }
        if residuals_within(tree, x, values, scratch, norms, tolerance) {
            return Some(Mat::from_fn(n, n, |v, j| scale[v] * x[v * lanes + j]));
        }
    }
    None
}

/// Node-major start vectors for inverse iteration, one lane per shift.
///
/// Lane `j` starts from the unit vector `e_r` at the vertex `r` where the diagonal of
/// `(A − λ_j I)⁻¹` is largest: that diagonal is ≈ `y_r² / (λ − λ_j)` for the wanted
/// eigenvector `y`, so `e_r` carries at least the component `1/√n` of it and one solve
/// leaves a residual as small as a dense solver's (the idea of the twisted factorisations
/// of the MRRR algorithm; on a tree the diagonal of the inverse is one `O(n)` sweep from the
/// roots, `Σ_vv = 1/d_v + l_v² Σ_pp`). A shift equal to the previous one to within the
/// acceptance tolerance (an exactly repeated eigenvalue) would pick the same `r`; such a lane
/// starts instead from a fixed pseudo-random vector (SplitMix64, shifted by the lane
/// number), which Gram–Schmidt then makes orthogonal to its twin before one more solve. Structured starts would
/// fail there: all ones is orthogonal to every antisymmetric wheel mode, and a Weyl
/// sequence's constant increments give two identical wheels equal differences.
///
/// Writes the start vectors into `start`; `sigma` (same size) is scratch.
#[inline(always)]
fn start_vectors(
    tree: &ScaledForest,
    inverse_pivot: &[f64],
    multiplier: &[f64],
    values: &[f64],
    tolerance: f64,
    start: &mut [f64],
    sigma: &mut [f64],
) {
    let lanes = values.len();
    let n = tree.n;
    let at = inverse_diagonal_peaks(&tree.steps, inverse_pivot, multiplier, lanes, sigma);
    start.fill(0.0);
    for j in 0..lanes {
        if j > 0 && values[j] - values[j - 1] <= tolerance {
            for v in 0..n {
                start[v * lanes + j] = splitmix64((v + j) as u64);
            }
        } else {
            start[at[j] * lanes + j] = 1.0;
        }
    }
}

/// Per lane of the node-major factors (`1/d_v` and `l_v` of the elimination along `steps`),
/// the vertex where the diagonal of the inverse is largest in magnitude:
/// `Σ_vv = 1/d_v + l_v² Σ_pp`, one sweep from the roots (see [`start_vectors`]). `sigma`
/// (`n × lanes`) is scratch.
#[inline(always)]
pub(crate) fn inverse_diagonal_peaks(
    steps: &[(usize, usize)],
    inverse_pivot: &[f64],
    multiplier: &[f64],
    lanes: usize,
    sigma: &mut [f64],
) -> Vec<usize> {
    for &(v, p) in steps.iter().rev() {
        let inv = &inverse_pivot[v * lanes..(v + 1) * lanes];
        if v == p {
            sigma[v * lanes..(v + 1) * lanes].copy_from_slice(inv);
        } else {
            let (row, parent) = rows(sigma, lanes, v, p);
            let mult = &multiplier[v * lanes..(v + 1) * lanes];
            for (((s, i), l), sp) in row.iter_mut().zip(inv).zip(mult).zip(parent.iter()) {
                *s = i + l * l * sp;
            }
        }
    }
    // Arg-max per lane, branch-free so that it vectorises across lanes.
    let mut largest = vec![0.0f64; lanes];
    let mut at = vec![0usize; lanes];
    for (v, row) in sigma.chunks_exact(lanes).enumerate() {
        for ((m, a), s) in largest.iter_mut().zip(at.iter_mut()).zip(row) {
            let bigger = s.abs() > *m;
            *m = if bigger { s.abs() } else { *m };
            *a = if bigger { v } else { *a };
        }
    }
    at
}

/// Modified Gram–Schmidt of lane `j` of the node-major `x` against lanes `from..j` (unit
/// vectors) in the inner product `Σ_v w_v x_v y_v` (`weight` `None`: all `w_v = 1`), then
/// normalisation; a second pass if the first cancelled most of the vector ("twice is
/// enough"). `None` if nothing is left.
#[inline(always)]
pub(crate) fn orthogonalize(x: &mut [f64], lanes: usize, from: usize, j: usize, weight: Option<&[f64]>) -> Option<()> {
    let w = |v: usize| weight.map_or(1.0, |w| w[v]);
    for _ in 0..2 {
        for q in from..j {
            let dot: f64 = x.chunks_exact(lanes).enumerate().map(|(v, row)| w(v) * row[q] * row[j]).sum();
            x.chunks_exact_mut(lanes).for_each(|row| row[j] -= dot * row[q]);
        }
        let norm = x.chunks_exact(lanes).enumerate().map(|(v, row)| w(v) * row[j] * row[j]).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        x.chunks_exact_mut(lanes).for_each(|row| row[j] /= norm);
        if norm > std::f64::consts::FRAC_1_SQRT_2 {
            break;
        }
    }
    Some(())
}

/// Scales every lane (column) of the node-major `x` to unit norm in the inner product of
/// [`orthogonalize`]; `None` if one is zero or not finite.
#[inline(always)]
pub(crate) fn scale_lanes(x: &mut [f64], lanes: usize, norms: &mut [f64], weight: Option<&[f64]>) -> Option<()> {
    norms.fill(0.0);
    for (v, row) in x.chunks_exact(lanes).enumerate() {
        let w = weight.map_or(1.0, |w| w[v]);
        for (s, x) in norms.iter_mut().zip(row) {
            *s += w * x * x;
        }
    }
    for s in norms.iter_mut() {
        let norm = s.sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        *s = 1.0 / norm;
    }
    for row in x.chunks_exact_mut(lanes) {
        for (v, s) in row.iter_mut().zip(norms.iter()) {
            *v *= s;
        }
    }
    Some(())
}

/// Whether `‖A x_j − λ_j x_j‖₂ ≤ tolerance` for every lane `j` of the node-major `x`.
#[inline(always)]
fn residuals_within(
    tree: &ScaledForest,
    x: &[f64],
    values: &[f64],
    r: &mut [f64],
    sums: &mut [f64],
    tolerance: f64,
) -> bool {
    let lanes = values.len();
    for ((rrow, xrow), d) in r.chunks_exact_mut(lanes).zip(x.chunks_exact(lanes)).zip(&tree.diagonal) {
        for ((ri, xi), lambda) in rrow.iter_mut().zip(xrow).zip(values) {
            *ri = (d - lambda) * xi;
        }
    }
    for &(v, p) in &tree.steps {
        if v != p {
            let b = tree.coupling[v];
            let (rv, rp) = rows(r, lanes, v, p);
            let (xv, xp) = (&x[v * lanes..(v + 1) * lanes], &x[p * lanes..(p + 1) * lanes]);
            for (((a, c), xa), xc) in rv.iter_mut().zip(rp.iter_mut()).zip(xv).zip(xp) {
                *a += b * xc;
                *c += b * xa;
            }
        }
    }
    sums.fill(0.0);
    for row in r.chunks_exact(lanes) {
        for (s, v) in sums.iter_mut().zip(row) {
            *s += v * v;
        }
    }
    sums.iter().all(|&s| s <= tolerance * tolerance)
}

/// Solves `(A − λ_j I) x_j = b_j` for the lanes `j` in `range` with the node-major factors
/// `1/d_v`, `l_v` of the elimination along `steps` (from [`eigenvectors`], or the series form's).
#[inline(always)]
pub(crate) fn solve_lanes(
    steps: &[(usize, usize)],
    inverse_pivot: &[f64],
    multiplier: &[f64],
    b: &mut [f64],
    lanes: usize,
    range: std::ops::Range<usize>,
) {
    let lane_rows = |v: usize| (v * lanes + range.start)..(v * lanes + range.end);
    for &(v, p) in steps {
        if v != p {
            let mult = &multiplier[lane_rows(v)];
            let (row, parent) = rows(b, lanes, v, p);
            let (row, parent) = (&row[range.clone()], &mut parent[range.clone()]);
            for ((pp, x), l) in parent.iter_mut().zip(row.iter()).zip(mult) {
                *pp -= l * x;
            }
        }
    }
    for &(v, p) in steps.iter().rev() {
        let inv = &inverse_pivot[lane_rows(v)];
        if v == p {
            let row = lane_rows(v);
            for (x, i) in b[row].iter_mut().zip(inv) {
                *x *= i;
            }
        } else {
            let mult = &multiplier[lane_rows(v)];
            let (row, parent) = rows(b, lanes, v, p);
            let (row, parent) = (&mut row[range.clone()], &parent[range.clone()]);
            for (((x, i), l), pp) in row.iter_mut().zip(inv).zip(mult).zip(parent.iter()) {
                *x = *x * i - l * pp;
            }
        }
    }
}

/// SplitMix64 (Steele, Lea and Flood 2014) of `i`, mapped to `[−1, 1)`.
pub(crate) fn splitmix64(i: u64) -> f64 {
    let mut z = i.wrapping_add(1).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 * (2.0 / (1u64 << 53) as f64) - 1.0
}

/// Rows `v` and `p ≠ v` of a row-major array with `lanes` columns, both mutable.
#[inline(always)]
pub(crate) fn rows(buf: &mut [f64], lanes: usize, v: usize, p: usize) -> (&mut [f64], &mut [f64]) {
    if v < p {
        let (lo, hi) = buf.split_at_mut(p * lanes);
        (&mut lo[v * lanes..(v + 1) * lanes], &mut hi[..lanes])
    } else {
        let (lo, hi) = buf.split_at_mut(v * lanes);
        (&mut hi[..lanes], &mut lo[p * lanes..(p + 1) * lanes])
    }
}

#[cfg(test)]
mod tests {
    use crate::{EigenMethod, SymmetricDefiniteEigen};
    use faer::Mat;

    /// A driveline-like problem: `K` assembled from springs `(a, b, k)` (`b = None`:
    /// to ground) and a diagonal `M`.
    fn problem(masses: &[f64], springs: &[(usize, Option<usize>, f64)]) -> (Mat<f64>, Mat<f64>) {
        let n = masses.len();
        let mut k = Mat::<f64>::zeros(n, n);
        for &(a, b, s) in springs {
            k[(a, a)] += s;
            if let Some(b) = b {
                k[(b, b)] += s;
                k[(a, b)] -= s;
                k[(b, a)] -= s;
            }
        }
        let m = Mat::from_fn(n, n, |i, j| if i == j { masses[i] } else { 0.0 });
        (k, m)
    }

    /// `‖M^{-1/2} K M^{-1/2}‖∞`, the scale of every rounding bound below.
    fn scaled_norm(k: &Mat<f64>, m: &Mat<f64>) -> f64 {
        let n = k.nrows();
        (0..n)
            .map(|i| (0..n).map(|j| (k[(i, j)] / (m[(i, i)] * m[(j, j)]).sqrt()).abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    /// Checks the forest route against the dense route and against its own guarantees:
    /// eigenvalues within both routes' backward errors, residuals within the acceptance
    /// test, and orthogonality within the inverse-iteration bound
    /// `|yᵢᵀ yⱼ| ≤ (‖rᵢ‖ + ‖rⱼ‖) / gap` with `gap ≥ CLUSTER_RELATIVE_GAP ‖A‖` outside clusters
    /// (inside a cluster Gram–Schmidt leaves rounding only).
    fn check(k: &Mat<f64>, m: &Mat<f64>) -> SymmetricDefiniteEigen {
        let n = k.nrows();
        let fast = SymmetricDefiniteEigen::new(k.as_ref(), m.as_ref()).unwrap();
        assert_eq!(fast.method(), EigenMethod::Forest);
        let dense = SymmetricDefiniteEigen::dense(k.as_ref(), m.as_ref()).unwrap();
        assert_eq!(dense.method(), EigenMethod::Dense);
        let norm = scaled_norm(k, m);
        let eps = f64::EPSILON;
        let residual_bound = super::RESIDUAL_FACTOR * n as f64 * eps * norm;
        for (a, b) in fast.values().iter().zip(dense.values()) {
            assert!((a - b).abs() <= 2.0 * residual_bound, "eigenvalues {a} vs {b}");
        }
        let phi = fast.vectors();
        for j in 0..n {
            // ‖M^{-1/2}(K − λM)φ‖ = ‖(A − λ)y‖, the quantity the acceptance test bounds.
            let r: f64 = (0..n)
                .map(|i| {
                    let ki: f64 = (0..n).map(|c| k[(i, c)] * phi[(c, j)]).sum();
                    ((ki - fast.values()[j] * m[(i, i)] * phi[(i, j)]) / m[(i, i)].sqrt()).powi(2)
                })
                .sum::<f64>()
                .sqrt();
            assert!(r <= residual_bound * 1.01, "residual {r:e} > {residual_bound:e}");
        }
        let orthogonality_bound = 2.0 * residual_bound / (super::CLUSTER_RELATIVE_GAP * norm) + 8.0 * n as f64 * eps;
        for i in 0..n {
            for j in 0..n {
                let g: f64 = (0..n).map(|r| phi[(r, i)] * m[(r, r)] * phi[(r, j)]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((g - want).abs() <= orthogonality_bound, "ΦᵀMΦ[{i},{j}] = {g}");
            }
        }
        fast
    }

    struct Rng(u64);
    impl Rng {
        fn unit(&mut self) -> f64 {
            self.0 += 1;
            (super::splitmix64(self.0) + 1.0) / 2.0
        }
        /// Log-uniform in [lo, hi].
        fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
            lo * (hi / lo).powf(self.unit())
        }
    }

    #[test]
    fn random_graded_trees_agree_with_the_dense_route() {
        // Seeded trees of 1 … 40 bodies; inertias over 3 and stiffnesses over 6 decades,
        // about a third of the bodies also tied to ground.
        let mut rng = Rng(7);
        for n in (1..=40).chain([19, 19, 19, 14, 14]) {
            let masses: Vec<f64> = (0..n).map(|_| rng.log_uniform(0.01, 10.0)).collect();
            let mut springs = vec![(0, None, rng.log_uniform(1e2, 1e5))];
            for v in 1..n {
                let parent = ((rng.unit() * v as f64) as usize).min(v - 1);
                springs.push((v, Some(parent), rng.log_uniform(1e2, 1e8)));
                if rng.unit() < 0.3 {
                    springs.push((v, None, rng.log_uniform(1e2, 1e6)));
                }
            }
            let (k, m) = problem(&masses, &springs);
            check(&k, &m);
        }
    }

    #[test]
    fn identical_branches_give_an_orthonormal_repeated_eigenspace() {
        // A hub with four identical grounded leaves: the leaves' three antisymmetric
        // combinations share the eigenvalue (k_leaf + k_ground)/m_leaf exactly.
        let mut springs = vec![(0, None, 50.0)];
        for leaf in 1..=4 {
            springs.push((leaf, Some(0), 400.0));
            springs.push((leaf, None, 100.0));
        }
        let (k, m) = problem(&[2.0, 0.5, 0.5, 0.5, 0.5], &springs);
        let eig = check(&k, &m);
        let repeated = eig.values().iter().filter(|&&l| (l - 1000.0).abs() <= 1e-12 * 1000.0).count();
        assert_eq!(repeated, 3, "{:?}", eig.values());
    }

    #[test]
    fn two_identical_components_double_every_eigenvalue() {
        let chain = [(0, None, 10.0), (1, Some(0), 30.0), (2, Some(1), 20.0)];
        let mut springs: Vec<_> = chain.to_vec();
        springs.extend(chain.iter().map(|&(a, b, s)| (a + 3, b.map(|b| b + 3), s)));
        let (k, m) = problem(&[1.0, 2.0, 3.0, 1.0, 2.0, 3.0], &springs);
        let eig = check(&k, &m);
        for pair in eig.values().chunks_exact(2) {
            assert!((pair[0] - pair[1]).abs() <= 1e-13 * pair[1]);
        }
    }

    #[test]
    fn free_free_chain_has_a_rigid_mode() {
        // No ground: λ₀ = 0 to rounding and φ₀ = 1/√(Σm) on every body.
        let springs: Vec<_> = (1..6).map(|v| (v, Some(v - 1), 1e4 * v as f64)).collect();
        let masses = [1.0, 0.2, 3.0, 0.5, 0.7, 2.0];
        let (k, m) = problem(&masses, &springs);
        let eig = check(&k, &m);
        let norm = scaled_norm(&k, &m);
        assert!(eig.values()[0].abs() <= 6.0 * f64::EPSILON * norm);
        let want = 1.0 / masses.iter().sum::<f64>().sqrt();
        let sign = eig.vectors()[(0, 0)].signum();
        for i in 0..6 {
            assert!((sign * eig.vectors()[(i, 0)] - want).abs() <= 1e-9 * want);
        }
    }

    #[test]
    fn chain_matches_the_toeplitz_closed_form() {
        // Unit masses, unit springs, both ends grounded: λ_j = 2 − 2 cos(jπ/(n + 1)).
        let n = 25;
        let mut springs: Vec<_> = (1..n).map(|v| (v, Some(v - 1), 1.0)).collect();
        springs.push((0, None, 1.0));
        springs.push((n - 1, None, 1.0));
        let (k, m) = problem(&vec![1.0; n], &springs);
        let eig = check(&k, &m);
        for (j, l) in eig.values().iter().enumerate() {
            let want = 2.0 - 2.0 * ((j + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).cos();
            // Backward stable: |Δλ| ≤ c n ε ‖A‖ with ‖A‖∞ = 4.
            assert!((l - want).abs() <= super::RESIDUAL_FACTOR * n as f64 * f64::EPSILON * 4.0);
        }
    }

    #[test]
    fn degenerate_sizes_and_a_zero_matrix() {
        // One body on a spring: λ = k/m.
        let (k, m) = problem(&[2.0], &[(0, None, 8.0)]);
        // (1/√2)² rounds: two ulps.
        assert!((check(&k, &m).values()[0] - 4.0).abs() <= 2.0 * f64::EPSILON * 4.0);
        // Two free bodies on a spring: λ = 0 and k (1/m₁ + 1/m₂).
        let (k, m) = problem(&[1.0, 3.0], &[(1, Some(0), 3.0)]);
        let eig = check(&k, &m);
        assert!(eig.values()[0].abs() <= 1e-15 * 4.0 && (eig.values()[1] - 4.0).abs() <= 1e-14 * 4.0);
        // No springs at all: every eigenvalue is 0 and any M-orthonormal basis will do;
        // whichever route answers, the answer must be exact and finite.
        let (k, m) = problem(&[1.0, 2.0, 4.0], &[]);
        let eig = SymmetricDefiniteEigen::new(k.as_ref(), m.as_ref()).unwrap();
        assert!(eig.values().iter().all(|&l| l == 0.0));
        let phi = eig.vectors();
        for i in 0..3 {
            for j in 0..3 {
                let g: f64 = (0..3).map(|r| phi[(r, i)] * m[(r, r)] * phi[(r, j)]).sum();
                assert!((g - f64::from(u8::from(i == j))).abs() <= 1e-15);
            }
        }
    }

    /// A tree matrix from its edges `(child, parent)`: couplings `−w`, a stiffness-like
    /// diagonal (the row's couplings plus a ground term), pseudo-random weights over two
    /// decades.
    fn tree_matrix(n: usize, edges: &[(usize, usize)]) -> super::ScaledForest {
        let weights: Vec<f64> = (0..edges.len()).map(|e| -10f64.powf(1.0 + super::splitmix64(e as u64))).collect();
        let mut diagonal: Vec<f64> = (0..n).map(|v| 1.0 + super::splitmix64(1000 + v as u64).abs()).collect();
        for (&(i, j), w) in edges.iter().zip(&weights) {
            diagonal[i] -= w;
            diagonal[j] -= w;
        }
        super::ScaledForest::from_parts(diagonal, edges, &weights).unwrap().0
    }

    /// The Givens band reduction keeps every eigenvalue of a branched tree to the a-priori
    /// bound the counts' refinement starts from (`QL_ERROR_FACTOR · n ε ‖A‖`), against faer's
    /// dense solve of the same matrix: a comb (side bodies on every fourth, as
    /// `samples::lumped_chain(n, true)`, bandwidth 2) and a caterpillar with side branches of
    /// two bodies and of two in series (bandwidth 4).
    #[test]
    fn the_band_reduction_keeps_every_eigenvalue() {
        let comb: Vec<(usize, usize)> = (1..300).map(|i| (i, if i % 4 == 3 { i - 2 } else { i - 1 })).collect();
        let mut caterpillar = Vec::new();
        let mut spine = 0;
        let mut next = 1;
        for segment in 0..60 {
            caterpillar.push((next, spine));
            spine = next;
            next += 1;
            for _ in 0..(1 + segment % 2) {
                caterpillar.push((next, spine));
                next += 1;
            }
            if segment % 3 == 0 {
                caterpillar.push((next, next - 1));
                next += 1;
            }
        }
        for (name, n, edges, widest) in [("comb", 300, comb, 2), ("caterpillar", next, caterpillar, 4)] {
            let tree = tree_matrix(n, &edges).relabelled(super::Numbering::BreadthFirst);
            let band = tree.steps.iter().map(|&(v, p)| v.abs_diff(p)).max().unwrap();
            assert!(band <= widest, "{name}: bandwidth {band}");
            let (mut d, mut e2) = tree.band_tridiagonal().expect("a narrow band");
            super::ql_ascending(&mut d, &mut e2).unwrap();
            let mut dense = vec![0.0; n * n];
            tree.fill_dense(&mut dense);
            let (reference, _) = crate::symmetric_eigen(faer::MatRef::from_column_major_slice(&dense, n, n)).unwrap();
            let bound = super::QL_ERROR_FACTOR * n as f64 * f64::EPSILON * tree.norm;
            let worst = d.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(worst <= bound, "{name}: {worst:e} > {bound:e}");
        }
    }

    /// The pipelined chases of the band reduction give the sequential order's result to the
    /// bit, for every bandwidth the reduction takes: random caterpillars whose side branches
    /// (up to seven bodies) give bandwidths 2 … 8 numbered breadth first. A lag one step too
    /// short (`CHASE_LAG = 1`) reorders dependent rotations, and the test fails (checked).
    #[test]
    fn the_pipelined_band_reduction_is_the_sequential_one() {
        let mut widths = std::collections::BTreeSet::new();
        for case in 0..40u64 {
            let branch_max = 1 + (case % 7) as usize;
            let mut edges = Vec::new();
            let (mut spine, mut next) = (0, 1);
            for segment in 0..(30 + 7 * case as usize) {
                edges.push((next, spine));
                spine = next;
                next += 1;
                let side = (super::splitmix64(case * 1000 + segment as u64).abs() * (branch_max + 1) as f64) as usize;
                for s in 0..side.min(branch_max) {
                    // Side bodies in series (a branch) or all on the spine (a fan).
                    edges.push((next, if case % 2 == 0 && s > 0 { next - 1 } else { spine }));
                    next += 1;
                }
            }
            let tree = tree_matrix(next, &edges).relabelled(super::Numbering::BreadthFirst);
            let b = tree.steps.iter().map(|&(v, p)| v.abs_diff(p)).max().unwrap();
            let Some(sequential) = tree.band_tridiagonal_with_lag(usize::MAX) else {
                assert!(b > super::MAX_REDUCED_BANDWIDTH, "case {case}: bandwidth {b} refused");
                continue;
            };
            widths.insert(b);
            let pipelined = tree.band_tridiagonal().unwrap();
            let bits = |(d, e2): &(Vec<f64>, Vec<f64>)| d.iter().chain(e2).map(|x| x.to_bits()).collect::<Vec<_>>();
            let differing = bits(&sequential).iter().zip(&bits(&pipelined)).filter(|(a, b)| a != b).count();
            assert_eq!(differing, 0, "case {case}: bandwidth {b}, {next} bodies: entries differ");
        }
        assert_eq!(widths.len(), super::MAX_REDUCED_BANDWIDTH - 1, "bandwidths covered: {widths:?}");
    }

    /// A star is a wide band in any numbering: no reduction (bisection takes it).
    #[test]
    fn a_wide_tree_is_not_reduced() {
        let star: Vec<(usize, usize)> = (1..40).map(|i| (i, 0)).collect();
        let tree = tree_matrix(40, &star).relabelled(super::Numbering::BreadthFirst);
        assert!(tree.band_tridiagonal().is_none());
    }

    #[test]
    fn a_failed_check_falls_back_to_the_dense_route() {
        // Stiffnesses near 1e160 overflow the squared couplings of the root-free QL: the
        // forest route reports failure and faer (which scales) solves it.
        let springs = [(0, None, 3e160), (1, Some(0), 1e160), (2, Some(1), 2e160)];
        let (k, m) = problem(&[1.0, 1.0, 1.0], &springs);
        let eig = SymmetricDefiniteEigen::new(k.as_ref(), m.as_ref()).unwrap();
        assert_eq!(eig.method(), EigenMethod::Dense);
        let (k1, _) = problem(&[1.0, 1.0, 1.0], &springs.map(|(a, b, s)| (a, b, s / 1e160)));
        let unit = SymmetricDefiniteEigen::new(k1.as_ref(), m.as_ref()).unwrap();
        for (a, b) in eig.values().iter().zip(unit.values()) {
            assert!((a / 1e160 - b).abs() <= 1e-14 * b.abs().max(1.0));
        }
    }

    #[test]
    fn loops_and_coupled_masses_take_the_dense_route() {
        // A ring is not a forest; a non-diagonal M is not a scaled forest either.
        let springs = [(0, None, 5.0), (1, Some(0), 10.0), (2, Some(1), 10.0), (0, Some(2), 10.0)];
        let (k, m) = problem(&[1.0, 2.0, 3.0], &springs);
        let ring = SymmetricDefiniteEigen::new(k.as_ref(), m.as_ref()).unwrap();
        assert_eq!(ring.method(), EigenMethod::Dense);
        let (k, mut m) = problem(&[1.0, 2.0, 3.0], &springs[..3]);
        m[(0, 1)] = 0.1;
        m[(1, 0)] = 0.1;
        let coupled = SymmetricDefiniteEigen::new(k.as_ref(), m.as_ref()).unwrap();
        assert_eq!(coupled.method(), EigenMethod::Dense);
    }
}
