//! Eigenvalue counts of `K φ = λ M φ` to high relative accuracy when `K` is a sum of springs
//! whose bodies form a forest (Demmel and Gragg, *On computing accurate singular values and
//! eigenvalues of matrices with acyclic graphs*, Linear Algebra Appl. 185, 1993).
//!
//! With `M = diag(J)` and `K = Σ_e k_e g_e g_eᵀ` (a spring's strain `g_eᵀθ` has one or two
//! nonzeros: `a θ_i + b θ_j`, or `a θ_i` for a spring to ground), the eigenvalues are the
//! squared singular values of `G = diag(√k) · B · diag(J)^{-1/2}`, `B` holding the strain
//! coefficients. `G`'s bipartite graph (springs against bodies) is acyclic exactly when the
//! springs between bodies form a forest: ground springs touch one body and close no loop.
//! Then every singular value is determined to high *relative* accuracy by the entries, however
//! they are graded (1e-12 kg m² against 10 kg m², 1 against 1e14 N m/rad), and the number of
//! them below `σ` follows from the signs of the pivots of the Jordan–Wielandt matrix
//! `[[−σI, G], [Gᵀ, −σI]]` eliminated leaves first along its forest:
//! `#{λ < σ²} = #{negative pivots} − m` for `m` springs. The recurrence
//! `d_p = −σ − Σ_children g²/d_c` uses only `g² = k b²/J` (no square root, no difference of
//! large numbers), and its rounding errors are relative perturbations of the entries, so
//! bisection on the count converges to every eigenvalue with a relative error of a few
//! `n ε` ([`RELATIVE_ACCURACY_FACTOR`]) — where the dense QL's absolute error `n ε ‖A‖` can
//! wipe out the small eigenvalues of a badly scaled model entirely.

use crate::tree::Forest;

/// Eigenvalues from bisection on the count are accurate to `RELATIVE_ACCURACY_FACTOR · n · ε`
/// relative, `n` the number of bodies: each of the roughly three roundings per pivot is a
/// relative perturbation of one entry of `G`, and relative entry perturbations `η` of an
/// acyclic matrix move its singular values by at most a factor `(1 + η)^{2n}` (Demmel–Gragg),
/// so `σ` moves by ~`6 n ε` and `λ = σ²` by ~`12 n ε` (numerical bound, with no margin taken
/// beyond the count's own rounding).
pub const RELATIVE_ACCURACY_FACTOR: f64 = 12.0;

/// Shifts counted together in one pass along the forest (numerical choice: enough to keep the
/// divisions pipelined, few enough that the `lanes × slots` pivots of a narrow tree stay in
/// cache, see `AcyclicCount::slots`).
const COUNT_BLOCK: usize = 64;

/// Elimination steps × shifts from which the blocks of a count run in parallel (numerical
/// choice: ~10⁵ divisions, some 50 µs, far more than handing a block to another thread; the
/// 19-body drivelines' counts, ~40 × 40, stay on one thread).
const PARALLEL_MIN_COUNT_STEPS: usize = 200_000;

/// One spring of `K = Σ k g gᵀ`: stiffness and the strain coefficients `(body, coefficient)`
/// of its one or two ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringTerm {
    /// Stiffness `k > 0`.
    pub stiffness: f64,
    /// First end: body index and strain coefficient.
    pub first: (usize, f64),
    /// Second end, `None` for a spring to ground.
    pub second: Option<(usize, f64)>,
}

impl SpringTerm {
    /// The strain `gᵀx = a x_i + b x_j` (`a x_i` for a spring to ground) of the displacement `x`.
    pub fn strain(&self, x: &[f64]) -> f64 {
        let (i, a) = self.first;
        a * x[i] + self.second.map_or(0.0, |(j, b)| b * x[j])
    }

    /// The strain coefficient at `body` (0 if the spring does not touch it).
    pub fn coefficient_at(&self, body: usize) -> f64 {
        match (self.first, self.second) {
            ((i, a), _) if i == body => a,
            (_, Some((j, b))) if j == body => b,
            _ => 0.0,
        }
    }

    /// Adds `k g gᵀ` to the dense matrix `a`.
    pub fn add_to(&self, a: &mut faer::Mat<f64>) {
        let (i, x) = self.first;
        a[(i, i)] += self.stiffness * x * x;
        if let Some((j, y)) = self.second {
            a[(j, j)] += self.stiffness * y * y;
            a[(i, j)] += self.stiffness * x * y;
            a[(j, i)] += self.stiffness * x * y;
        }
    }
}

/// The Jordan–Wielandt elimination of `G` along its (acyclic) bipartite graph.
#[derive(Debug, Clone)]
pub(crate) struct AcyclicCount {
    /// Number of bodies.
    n: usize,
    /// Number of (merged) springs.
    m: usize,
    /// The elimination over the `m + n` vertices (springs, then bodies), leaves first.
    steps: Vec<CountStep>,
    /// Rows of pivots alive at once during the elimination: a vertex's row is opened when it
    /// is first touched (as a leaf or as a parent) and reused once it is eliminated, so the
    /// sweep's memory is `slots × lanes` instead of `(m + n) × lanes` — three rows for a
    /// chain, four for the comb and three for a star (rooted at its hub), one per branch
    /// waiting for its junction in a wider tree; test
    /// `the_count_rows_are_the_vertices_alive_at_once`.
    slots: usize,
}

/// One step of [`AcyclicCount`]'s elimination, on the compact rows ([`AcyclicCount::slots`]).
#[derive(Debug, Clone, Copy)]
struct CountStep {
    /// The row of the vertex eliminated.
    row: usize,
    /// Its parent's row; `row` itself for a root.
    parent: usize,
    /// `g²` of the edge to the parent (0 for a root).
    weight: f64,
    /// The vertex is a leaf: its row starts at `−σ` here.
    open_row: bool,
    /// The parent is touched for the first time: its row starts at `−σ` here.
    open_parent: bool,
}

/// One block of [`AcyclicCount::sweep`] as a `pulp` operation (a closure would be called,
/// not inlined, and run without the wider registers).
struct SweepBlock<'a, const NEWTON: bool> {
    count: &'a AcyclicCount,
    lambdas: &'a [f64],
    counts: &'a mut [usize],
    newton: &'a mut [f64],
    work: &'a mut Vec<f64>,
}

impl<const NEWTON: bool> pulp::WithSimd for SweepBlock<'_, NEWTON> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        self.count.sweep_block::<NEWTON>(self.lambdas, self.counts, self.newton, self.work);
    }
}

impl AcyclicCount {
    /// The elimination for `inertias` (all positive) and `springs`, or `None` when the
    /// springs between bodies form a loop. Parallel springs whose strains are proportional
    /// (two ground springs on one body, two elements with the same ratio) are merged first,
    /// `k₁ g gᵀ + k₂ (c g)(c g)ᵀ = (k₁ + c² k₂) g gᵀ`: they add no loop to the physics.
    pub(crate) fn new(inertias: &[f64], springs: &[SpringTerm]) -> Option<Self> {
        let mut pairs: Vec<(usize, usize)> = Vec::with_capacity(springs.len());
        pairs.extend(
            springs
                .iter()
                .filter(|s| s.stiffness > 0.0)
                .filter_map(|s| s.second.map(|(j, _)| (s.first.0.min(j), s.first.0.max(j)))),
        );
        pairs.sort_unstable();
        pairs.dedup();
        Self::along(inertias, springs, &Forest::from_edges(inertias.len(), &pairs)?)
    }

    /// [`Self::new`] along `forest`, a forest of the bodies whose edges include every pair a
    /// spring joins (it may have more: the undamped route's, whose edges are every element's
    /// pair); `None` if a spring's pair is not an edge of it.
    ///
    /// The bipartite forest of `G` is `forest` with each sprung edge split by its (merged)
    /// spring's vertex and each body's (merged) ground springs hanging from it as a leaf, so
    /// its elimination follows `forest`'s order: per body, its ground spring, the body, then
    /// the spring to its parent (a body whose edge to its parent has no spring is a root). That
    /// is `O(n + m)`, where building the bipartite forest from its edges (a forest of `n + m`
    /// vertices, rooted at its centres) was ~6 % of the 19-body car's damped modes.
    pub(crate) fn along(inertias: &[f64], springs: &[SpringTerm], forest: &Forest) -> Option<Self> {
        let n = inertias.len();
        debug_assert_eq!(forest.len(), n);
        // Per body, the merged spring to ground and the merged spring to its parent (indices
        // into `merged`; the first spring seen leads its group).
        let (mut ground, mut up) = (vec![None; n], vec![None; n]);
        let mut merged: Vec<SpringTerm> = Vec::with_capacity(springs.len());
        for s in springs.iter().filter(|s| s.stiffness > 0.0) {
            let i = s.first.0;
            let slot = match s.second {
                None => &mut ground[i],
                Some((j, _)) if forest.parent(i) == Some(j) => &mut up[i],
                Some((j, _)) if j != i && forest.parent(j) == Some(i) => &mut up[j],
                Some(_) => return None,
            };
            match *slot {
                Some(e) => {
                    let t: &mut SpringTerm = &mut merged[e];
                    // The coefficients of `s` at `t`'s first and second body.
                    let c = s.coefficient_at(t.first.0) / t.first.1;
                    if let Some((j, b)) = t.second {
                        let proportional = (s.coefficient_at(j) - c * b).abs() <= 4.0 * f64::EPSILON * (c * b).abs();
                        if !proportional {
                            return None;
                        }
                    }
                    t.stiffness += c * c * s.stiffness;
                }
                None => {
                    *slot = Some(merged.len());
                    merged.push(*s);
                }
            }
        }
        let m = merged.len();
        // The weight `k c² / J` of the edge between spring `e` and body `b`, `c` the spring's
        // coefficient there.
        let weight = |e: usize, body: usize| {
            let c = merged[e].coefficient_at(body);
            merged[e].stiffness * c * c / inertias[body]
        };
        // Compact rows: a vertex (springs `0..m`, bodies `m..m + n`) holds one from its first
        // touch until it is eliminated.
        let mut row_of: Vec<Option<usize>> = vec![None; m + n];
        let (mut free, mut slots) = (Vec::with_capacity(m + n), 0);
        let mut steps = Vec::with_capacity(m + n);
        // Eliminates vertex `v` into `parent` (`None`: a root), the edge's weight `w`.
        let mut eliminate = |v: usize, parent: Option<usize>, w: f64| {
            let mut open = |v: usize, free: &mut Vec<usize>| match row_of[v] {
                Some(r) => (r, false),
                None => {
                    let r = free.pop().unwrap_or_else(|| {
                        slots += 1;
                        slots - 1
                    });
                    row_of[v] = Some(r);
                    (r, true)
                }
            };
            let (row, open_row) = open(v, &mut free);
            let (parent, open_parent) = match parent {
                None => (row, false),
                Some(p) => open(p, &mut free),
            };
            steps.push(CountStep { row, parent, weight: w, open_row, open_parent });
            free.push(row);
        };
        for &b in forest.order() {
            let body = m + b;
            if let Some(g) = ground[b] {
                eliminate(g, Some(body), weight(g, b));
            }
            match up[b] {
                Some(e) => {
                    eliminate(body, Some(e), weight(e, b));
                    let p = forest.parent(b).expect("a spring to the parent");
                    eliminate(e, Some(m + p), weight(e, p));
                }
                None => eliminate(body, None, 0.0),
            }
        }
        Some(Self { n, m, steps, slots })
    }

    /// For every shift `λ ≥ 0` in `lambdas`, the number of eigenvalues below it, written to
    /// `counts`. All shifts run through the elimination together (lane-interleaved, so their
    /// divisions overlap). `work` is scratch.
    pub(crate) fn counts_below(&self, lambdas: &[f64], counts: &mut [usize], work: &mut Vec<f64>) {
        self.sweep::<false>(lambdas, counts, &mut [], work);
    }

    /// As [`Self::counts_below`], and per shift `λ = σ²` the Newton step of the Jordan–Wielandt
    /// determinant `f(σ) = det(J − σI) = Π d_v` in `σ`: `newton = −f/f' = −1 / Σ_v d_v'/d_v`,
    /// with `d_v'` carried through the same recurrence (`d_p' = −1 + Σ_children g² d_c'/d_c²`).
    /// Near a simple eigenvalue `σ_i`, `σ + newton` converges to it quadratically.
    fn counts_and_newton(&self, lambdas: &[f64], counts: &mut [usize], newton: &mut [f64], work: &mut Vec<f64>) {
        self.sweep::<true>(lambdas, counts, newton, work);
    }

    /// The elimination behind [`Self::counts_below`] and [`Self::counts_and_newton`].
    fn sweep<const NEWTON: bool>(
        &self,
        lambdas: &[f64],
        counts: &mut [usize],
        newton: &mut [f64],
        work: &mut Vec<f64>,
    ) {
        // Blocks of lanes: the work array stays small (cache-resident for a driveline, and
        // bounded for a model of thousands of bodies with thousands of wanted modes).
        if lambdas.len() > COUNT_BLOCK {
            // The blocks are independent: on every core for a large model (each block counts
            // the same on any thread), each with its own small work array.
            if self.steps.len() * lambdas.len() >= PARALLEL_MIN_COUNT_STEPS {
                use rayon::prelude::*;
                let blocks = lambdas.len().div_ceil(COUNT_BLOCK);
                let newton_blocks: Vec<&mut [f64]> = if NEWTON {
                    newton.chunks_mut(COUNT_BLOCK).collect()
                } else {
                    (0..blocks).map(|_| &mut [][..]).collect()
                };
                lambdas
                    .par_chunks(COUNT_BLOCK)
                    .zip(counts.par_chunks_mut(COUNT_BLOCK))
                    .zip(newton_blocks)
                    .for_each(|((l, c), newton)| self.sweep::<NEWTON>(l, c, newton, &mut Vec::new()));
                return;
            }
            for (i, (l, c)) in lambdas.chunks(COUNT_BLOCK).zip(counts.chunks_mut(COUNT_BLOCK)).enumerate() {
                let newton = if NEWTON { &mut newton[i * COUNT_BLOCK..i * COUNT_BLOCK + l.len()] } else { &mut [][..] };
                self.sweep::<NEWTON>(l, c, newton, work);
            }
            return;
        }
        pulp::Arch::new().dispatch(SweepBlock::<NEWTON> { count: self, lambdas, counts, newton, work });
    }

    /// One block of [`Self::sweep`], inlined into its vector-compiled dispatch (AVX2 runs four
    /// shifts per instruction where the baseline's SSE2 runs two; the same operations in the
    /// same order, so the same counts and steps on any CPU).
    #[inline(always)]
    fn sweep_block<const NEWTON: bool>(
        &self,
        lambdas: &[f64],
        counts: &mut [usize],
        newton: &mut [f64],
        work: &mut Vec<f64>,
    ) {
        let lanes = lambdas.len();
        if lanes == 0 {
            return;
        }
        let size = self.slots;
        // Every work array in one (per-lane vectors allocated per sweep were 8 of the 90
        // allocations of the 19-body car's damped modes): the rows, their slopes, and per lane
        // σ, the nudge, the count of negative pivots (an `f64`, exact far beyond any count)
        // and the log-derivative.
        let rows_len = size * lanes * if NEWTON { 2 } else { 1 };
        work.clear();
        work.resize(rows_len + 4 * lanes, 0.0);
        let (work, per_lane) = work.split_at_mut(rows_len);
        let (work, slopes) = work.split_at_mut(size * lanes);
        let (sigma, per_lane) = per_lane.split_at_mut(lanes);
        let (nudge, per_lane) = per_lane.split_at_mut(lanes);
        let (negative, log_slope) = per_lane.split_at_mut(lanes);
        let log_slope = if NEWTON { log_slope } else { &mut log_slope[..0] };
        sigma.iter_mut().zip(lambdas).for_each(|(s, l)| *s = l.max(0.0).sqrt());
        let sigma = &*sigma;
        // A row opened: pivots at `−σ`, their slopes `d/dσ` at `−1`.
        let open = |work: &mut [f64], slopes: &mut [f64], r: usize| {
            work[r * lanes..(r + 1) * lanes].iter_mut().zip(sigma).for_each(|(d, s)| *d = -s);
            if NEWTON {
                slopes[r * lanes..(r + 1) * lanes].iter_mut().for_each(|d| *d = -1.0);
            }
        };
        // `rows(a)` is vertex `v`'s lanes and its parent's in `a` (`None` for a root).
        fn rows(a: &mut [f64], v: usize, p: usize, lanes: usize) -> (&mut [f64], Option<&mut [f64]>) {
            if v == p {
                (&mut a[v * lanes..(v + 1) * lanes], None)
            } else {
                let (row, parent) = crate::forest_eigen::rows(a, lanes, v, p);
                (row, Some(parent))
            }
        }
        // An exactly zero pivot is moved off zero by a relative ε of its shift (Kahan's
        // device): the count is then that of a shift within rounding of the one asked for.
        // (Selected, not branched on, so that the lanes vectorise.)
        nudge.iter_mut().zip(sigma).for_each(|(z, s)| *z = -f64::EPSILON * s.max(f64::MIN_POSITIVE));
        let nudge = &*nudge;
        let off_zero = |d: f64, nudge: f64| if d == 0.0 { nudge } else { d };
        for step in &self.steps {
            let (v, p, w) = (step.row, step.parent, step.weight);
            if step.open_row {
                open(work, slopes, v);
            }
            if step.open_parent {
                open(work, slopes, p);
            }
            let (row, parent) = rows(work, v, p, lanes);
            let lanes_of = row.iter_mut().zip(nudge).zip(negative.iter_mut());
            match (NEWTON, parent) {
                (false, Some(parent)) => {
                    for (((d, &z), c), dp) in lanes_of.zip(parent.iter_mut()) {
                        *d = off_zero(*d, z);
                        *c += f64::from(u8::from(*d < 0.0));
                        *dp -= w / *d;
                    }
                }
                (false, None) => {
                    for ((d, &z), c) in lanes_of {
                        *d = off_zero(*d, z);
                        *c += f64::from(u8::from(*d < 0.0));
                    }
                }
                (true, parent) => {
                    let (slope, parent_slope) = rows(slopes, v, p, lanes);
                    let lanes_of = lanes_of.zip(slope.iter()).zip(log_slope.iter_mut());
                    if let (Some(parent), Some(parent_slope)) = (parent, parent_slope) {
                        for (((((d, &z), c), &ds), g), (dp, dsp)) in
                            lanes_of.zip(parent.iter_mut().zip(parent_slope.iter_mut()))
                        {
                            *d = off_zero(*d, z);
                            *c += f64::from(u8::from(*d < 0.0));
                            let r = 1.0 / *d;
                            let t = w * r;
                            *g += ds * r;
                            *dp -= t;
                            *dsp += t * r * ds;
                        }
                    } else {
                        for ((((d, &z), c), &ds), g) in lanes_of {
                            *d = off_zero(*d, z);
                            *c += f64::from(u8::from(*d < 0.0));
                            *g += ds / *d;
                        }
                    }
                }
            }
        }
        for (c, &neg) in counts.iter_mut().zip(&*negative) {
            *c = (neg as usize).saturating_sub(self.m);
        }
        if NEWTON {
            for (step, g) in newton.iter_mut().zip(log_slope) {
                *step = -1.0 / *g;
            }
        }
    }

    /// Makes the ascending approximations `values` (absolute error below `bound` each, e.g.
    /// QL's `O(n ε ‖A‖)`) accurate to relative [`Self::relative_accuracy`]: every value the
    /// counts confirm is kept, every other one is found again by the Newton/bisection search of
    /// [`Self::eigenvalues`] from a bracket widened from `bound` — or, where `known` holds it
    /// (the lowest eigenvalues, found beforehand by [`Self::eigenvalues`]), taken from there.
    /// The exactly zero eigenvalues (rigid-body modes: as many as the count finds below the
    /// smallest normal shift) are set to 0. Returns `None` if the counts contradict themselves
    /// (non-finite input).
    pub(crate) fn refine(&self, values: &mut [f64], known: &[f64], bound: f64) -> Option<()> {
        let mut work = crate::scratch::take(&crate::scratch::WORK);
        let refined = self.refine_with(values, known, bound, &mut work);
        crate::scratch::keep(&crate::scratch::WORK, work);
        refined
    }

    /// [`Self::refine`] with the sweeps' work array `work`.
    fn refine_with(&self, values: &mut [f64], known: &[f64], bound: f64, work: &mut Vec<f64>) -> Option<()> {
        let n = values.len();
        debug_assert_eq!(n, self.n);
        let delta = self.relative_accuracy();
        let low = |l: f64| l.max(0.0) * (1.0 - delta);
        let high = |l: f64| l.max(0.0) * (1.0 + delta);
        // Confirm all at once: N(λ(1 − δ)) ≤ j < N(λ(1 + δ)) for the value j, or for a group
        // of consecutive values j … j + c − 1 whose intervals [λ(1 − δ), λ(1 + δ)] share the
        // stretch [lo, hi] = [λ_{j+c−1}(1 − δ), λ_j(1 + δ)] (a tight cluster: the localised
        // modes of a long periodic chain agree to 1e-16), N(lo) ≤ j and N(hi) ≥ j + c: the
        // exact eigenvalues j … j + c − 1 then all lie in [lo, hi], inside every member's own
        // interval. Two counts per group instead of two per value (the 1000-body chain's
        // 1000 values form 382 groups); the members of a group the counts do not confirm are
        // tried one by one.
        // The count of rigid-body modes (below the smallest normal shift) rides along with the
        // first confirming sweep, whose groups assume the values within `bound` of zero are
        // those modes; if the count says otherwise the groups are formed and counted again.
        // (A sweep of its own for one shift is a chain of dependent divisions along the whole
        // forest: ~1 % of the 19-body car's damped modes.)
        let guess = values.iter().take_while(|&&v| v <= bound).count();
        let mut groups = consecutive_groups(&values[guess..], low, high);
        let mut shifts = vec![f64::MIN_POSITIVE.sqrt()];
        shifts.extend(group_shifts(&values[guess..], &groups, low, high));
        let mut counts = vec![0usize; shifts.len()];
        self.counts_below(&shifts, &mut counts, work);
        let rigid = counts[0].min(n);
        if rigid != guess {
            groups = consecutive_groups(&values[rigid..], low, high);
            shifts = group_shifts(&values[rigid..], &groups, low, high);
            counts = vec![0; shifts.len()];
            self.counts_below(&shifts, &mut counts, work);
        } else {
            counts.remove(0);
        }
        values[..rigid].iter_mut().for_each(|v| *v = 0.0);
        let rest = &values[rigid..];
        let confirmed_by = |groups: &[std::ops::Range<usize>], counts: &[usize]| -> Vec<bool> {
            groups
                .iter()
                .enumerate()
                .map(|(i, g)| {
                    counts[2 * i] <= rigid + g.start && counts[2 * i + 1] >= rigid + g.end && rest[g.start] > 0.0
                })
                .collect()
        };
        let confirm = |groups: &[std::ops::Range<usize>], work: &mut Vec<f64>| -> Vec<bool> {
            let shifts = group_shifts(rest, groups, low, high);
            let mut counts = vec![0usize; shifts.len()];
            self.counts_below(&shifts, &mut counts, work);
            confirmed_by(groups, &counts)
        };
        let confirmed = confirmed_by(&groups, &counts);
        let mut failing = Vec::with_capacity(rest.len());
        let mut retry = Vec::new();
        for (g, ok) in groups.into_iter().zip(confirmed) {
            match (ok, g.len()) {
                (true, _) => {}
                (false, 1) => failing.push(g.start),
                (false, _) => retry.extend(g.map(|k| k..k + 1)),
            }
        }
        if !retry.is_empty() {
            let confirmed = confirm(&retry, work);
            failing.extend(retry.into_iter().zip(confirmed).filter(|(_, ok)| !ok).map(|(k, _)| k.start));
            failing.sort_unstable();
        }
        let mut refined: Vec<f64> = rest.to_vec();
        // A confirmed value is kept even where a known one exists: QL's are usually closer
        // than the search's, which stops within the stated accuracy.
        failing.retain(|&k| match known.get(rigid + k) {
            Some(&value) => {
                refined[k] = value;
                false
            }
            None => true,
        });
        // The values the counts do not confirm (the lowest modes of a long chain, whose
        // absolute error from QL is a large part of them): brackets [lo, hi] with
        // N(lo) ≤ j < N(hi), widened from the a-priori bound, every failing value in the same
        // interleaved sweeps.
        if !failing.is_empty() {
            let f = failing.len();
            let mut e = vec![bound.max(f64::MIN_POSITIVE); f];
            let mut lanes: Vec<Lane> = failing
                .iter()
                .map(|&k| Lane { index: rigid + k, lo: 0.0, hi: 0.0, lo_count: 0, hi_count: 0, phase: Phase::Bisect })
                .collect();
            let mut open: Vec<usize> = (0..f).collect();
            let mut bracket_counts = Vec::new();
            for _ in 0..400 {
                if open.is_empty() {
                    break;
                }
                let mut ends = Vec::with_capacity(2 * open.len());
                for &i in &open {
                    let l = rest[failing[i]];
                    (lanes[i].lo, lanes[i].hi) = ((l - e[i]).max(0.0), l.max(0.0) + e[i]);
                    ends.extend([lanes[i].lo, lanes[i].hi]);
                }
                bracket_counts.clear();
                bracket_counts.resize(ends.len(), 0);
                self.counts_below(&ends, &mut bracket_counts, work);
                let mut still = Vec::new();
                for (a, &i) in open.iter().enumerate() {
                    let (below, above) = (bracket_counts[2 * a], bracket_counts[2 * a + 1]);
                    if below <= lanes[i].index && above > lanes[i].index {
                        (lanes[i].lo_count, lanes[i].hi_count) = (below, above);
                    } else {
                        e[i] *= 8.0;
                        if !e[i].is_finite() {
                            return None;
                        }
                        still.push(i);
                    }
                }
                open = still;
            }
            if !open.is_empty() {
                return None;
            }
            // Then the searches of `Self::eigenvalues` from those brackets (Newton steps from
            // the approximation where the bracket holds one eigenvalue, else bisection), every
            // failing value in the same interleaved sweeps.
            for (lane, &k) in lanes.iter_mut().zip(&failing) {
                let x = rest[k];
                if x > lane.lo && x < lane.hi {
                    lane.phase = lane.next_search(x, delta);
                }
            }
            for (&k, value) in failing.iter().zip(self.search(lanes, work)) {
                refined[k] = value;
            }
        }
        values[rigid..].copy_from_slice(&refined);
        // Each value is within δ of its own eigenvalue; two equal eigenvalues (identical
        // wheels) may come out in either order by rounding.
        values.sort_by(f64::total_cmp);
        values.iter().all(|v| v.is_finite()).then_some(())
    }

    /// The relative accuracy of refined eigenvalues: [`RELATIVE_ACCURACY_FACTOR`]` · n · ε`.
    pub(crate) fn relative_accuracy(&self) -> f64 {
        RELATIVE_ACCURACY_FACTOR * self.n.max(1) as f64 * f64::EPSILON
    }
}

/// [`AcyclicCount::refine`]'s groups of the ascending `values`: runs of consecutive values
/// whose intervals `[low(λ), high(λ)]` overlap the first one's.
fn consecutive_groups(
    values: &[f64],
    low: impl Fn(f64) -> f64,
    high: impl Fn(f64) -> f64,
) -> Vec<std::ops::Range<usize>> {
    let mut groups = Vec::with_capacity(values.len());
    let mut from = 0;
    while from < values.len() {
        let mut to = from + 1;
        while to < values.len() && low(values[to]) < high(values[from]) {
            to += 1;
        }
        groups.push(from..to);
        from = to;
    }
    groups
}

/// The two shifts that confirm each group of [`consecutive_groups`]: the low end of its last
/// member's interval and the high end of its first's.
fn group_shifts(
    values: &[f64],
    groups: &[std::ops::Range<usize>],
    low: impl Fn(f64) -> f64,
    high: impl Fn(f64) -> f64,
) -> Vec<f64> {
    groups.iter().flat_map(|g| [low(values[g.end - 1]), high(values[g.start])]).collect()
}

/// Entries above this are scaled down during a series solve (far below overflow).
const RESCALE_ABOVE: f64 = 1e150;

/// Where one eigenvalue's search in [`AcyclicCount::eigenvalues`] stands.
#[derive(Debug, Clone, Copy)]
enum Phase {
    /// Bisection: the bracket may hold more than this eigenvalue.
    Bisect,
    /// A Newton iterate inside a bracket that holds this eigenvalue alone.
    Newton(f64),
    /// A converged Newton iterate, to be confirmed by the counts at `x (1 ∓ δ/2)`.
    Certify(f64),
    /// The bracket is within the relative accuracy.
    Done,
}

/// One eigenvalue's search: its index, the bracket `lo < λ ≤ hi` with the counts at both ends.
#[derive(Debug, Clone, Copy)]
struct Lane {
    index: usize,
    lo: f64,
    hi: f64,
    lo_count: usize,
    hi_count: usize,
    phase: Phase,
}

impl Lane {
    /// The bracket's midpoint: geometric while it spans more than a factor 4, so the relative
    /// width halves in the exponent first.
    fn midpoint(&self) -> f64 {
        if self.lo > 0.0 && self.hi / self.lo > 4.0 { (self.lo * self.hi).sqrt() } else { 0.5 * (self.lo + self.hi) }
    }

    /// Narrows the bracket by the count at `x`; `false` if `x` is not inside it.
    fn narrow(&mut self, x: f64, count: usize) -> bool {
        if !(x > self.lo && x < self.hi) {
            return false;
        }
        if count > self.index {
            (self.hi, self.hi_count) = (x, count);
        } else {
            (self.lo, self.lo_count) = (x, count);
        }
        true
    }

    /// The bracket holds this eigenvalue and no other.
    fn isolated(&self) -> bool {
        self.lo_count == self.index && self.hi_count == self.index + 1
    }

    /// Newton steps apply: the bracket holds this eigenvalue alone, or a group of eigenvalues
    /// within [`GROUP_NEWTON_WIDTH`] of each other, taken as one repeated eigenvalue.
    fn newton_applies(&self) -> bool {
        self.isolated() || (self.lo_count <= self.index && self.hi - self.lo <= GROUP_NEWTON_WIDTH * self.hi)
    }

    /// The phase after a bisection step at `mid`.
    fn next_search(&self, mid: f64, delta: f64) -> Phase {
        if self.hi - self.lo <= delta * self.hi {
            Phase::Done
        } else if self.newton_applies() {
            Phase::Newton(mid)
        } else {
            Phase::Bisect
        }
    }

    /// Same bracket and phase as `other`: the two lanes search with the same shifts.
    fn same_search(&self, other: &Lane) -> bool {
        let phase = match (self.phase, other.phase) {
            (Phase::Bisect, Phase::Bisect) | (Phase::Done, Phase::Done) => true,
            (Phase::Newton(a), Phase::Newton(b)) | (Phase::Certify(a), Phase::Certify(b)) => a == b,
            _ => false,
        };
        phase && self.lo == other.lo && self.hi == other.hi && self.lo_count == other.lo_count
    }
}

/// A bracket this narrow (relative) that still holds several eigenvalues is searched as one
/// repeated eigenvalue, by Newton steps `g` times the simple step (quadratic for an exact
/// multiplicity `g`); the counts' certificate decides, and bisection resumes if it was not
/// (numerical choice: far below any physical split of identical branches' modes, far above
/// the certificate's few `n ε`).
const GROUP_NEWTON_WIDTH: f64 = 1e-10;

/// `K − λM` along the forest of the springs between bodies, kept as its physical terms (per
/// body its inertia and ground stiffness, per edge the spring to its parent with its two
/// strain coefficients), so that elimination combines a subtree with its edge in series,
/// `k b² Z / (Z + k a²)`, and never forms the difference of two large matrix entries that a
/// stiff spring would cancel. Inverse iteration with it gives eigenvectors whose strains
/// across stiff springs are as accurate as the rest.
#[derive(Debug, Clone)]
pub(crate) struct SeriesTree {
    /// `(vertex, parent)` in elimination order; a root is its own parent.
    steps: Vec<(usize, usize)>,
    inertias: Vec<f64>,
    ground: Vec<f64>,
    /// Per vertex, its edge to the parent: `(k, own coefficient, parent's coefficient)`.
    edge: Vec<(f64, f64, f64)>,
}

impl SeriesTree {
    /// The series form, or `None` when the springs between bodies have a loop or two springs
    /// on one edge strain it differently.
    pub(crate) fn new(inertias: &[f64], springs: &[SpringTerm]) -> Option<Self> {
        let n = inertias.len();
        let mut edges: Vec<(usize, usize)> =
            springs.iter().filter_map(|s| s.second.map(|(j, _)| (s.first.0.min(j), s.first.0.max(j)))).collect();
        edges.sort_unstable();
        edges.dedup();
        let forest = Forest::from_edges(n, &edges)?;
        let mut ground = vec![0.0; n];
        let mut edge: Vec<Option<(f64, f64, f64)>> = vec![None; n];
        for s in springs.iter().filter(|s| s.stiffness > 0.0) {
            let (i, a) = s.first;
            let Some((j, b)) = s.second else {
                ground[i] += s.stiffness * a * a;
                continue;
            };
            let (child, own, other) = if forest.parent(i) == Some(j) { (i, a, b) } else { (j, b, a) };
            let e = edge[child].get_or_insert((0.0, own, other));
            let factor = own / e.1;
            if (other - factor * e.2).abs() > 4.0 * f64::EPSILON * (factor * e.2).abs() {
                return None;
            }
            e.0 += s.stiffness * factor * factor;
        }
        let steps = forest.order().iter().map(|&v| (v, forest.parent(v).unwrap_or(v))).collect();
        Some(Self {
            steps,
            inertias: inertias.to_vec(),
            ground,
            edge: edge.into_iter().map(|e| e.unwrap_or((0.0, 1.0, 0.0))).collect(),
        })
    }

    /// The elimination order `(vertex, parent)`, children first; a root is its own parent.
    pub(crate) fn steps(&self) -> &[(usize, usize)] {
        &self.steps
    }

    /// Factors `K − λ_l M` for every shift `λ_l` of `lambdas` at once (node-major, lane `l`
    /// of row `v` at `v · lanes + l`): `inverse_pivot` gets `1/d_v`, `multiplier` the
    /// elimination multiplier `l_v = k a b / d_v` of the edge to the parent — the factors
    /// [`Self::solve`] forms one shift at a time, with the same guard on vanishing pivots.
    /// `z` (same size) is scratch.
    #[inline(always)]
    pub(crate) fn factor_lanes(
        &self,
        lambdas: &[f64],
        inverse_pivot: &mut [f64],
        multiplier: &mut [f64],
        z: &mut [f64],
    ) {
        let lanes = lambdas.len();
        for (v, row) in z.chunks_exact_mut(lanes).enumerate() {
            for (x, &lambda) in row.iter_mut().zip(lambdas) {
                *x = self.ground[v] - lambda * self.inertias[v];
            }
        }
        let guard = |d: f64, size: f64| {
            let floor = f64::EPSILON * size.max(f64::MIN_POSITIVE);
            if d.abs() < floor { floor.copysign(d) } else { d }
        };
        for &(v, p) in &self.steps {
            let inv = &mut inverse_pivot[v * lanes..(v + 1) * lanes];
            if v == p {
                for (i, &x) in inv.iter_mut().zip(&z[v * lanes..(v + 1) * lanes]) {
                    *i = 1.0 / guard(x, x.abs());
                }
                continue;
            }
            let (k, a, b) = self.edge[v];
            let (ka2, kab, kb2) = (k * a * a, k * a * b, k * b * b);
            let mult = &mut multiplier[v * lanes..(v + 1) * lanes];
            let (row, parent) = crate::forest_eigen::rows(z, lanes, v, p);
            for (((i, l), zv), zp) in inv.iter_mut().zip(mult.iter_mut()).zip(row.iter()).zip(parent.iter_mut()) {
                let inverse = 1.0 / guard(zv + ka2, zv.abs() + ka2);
                *i = inverse;
                *l = kab * inverse;
                *zp += kb2 * (zv * inverse);
            }
        }
    }

    /// Solves `(K − λM) y = r` in place; a vanishing pivot (λ an eigenvalue to working
    /// precision) is raised to ε times the terms it sums, which is what inverse iteration
    /// wants. `pivots` and `z` are scratch of length `n`.
    pub(crate) fn solve(&self, lambda: f64, r: &mut [f64], pivots: &mut [f64], z: &mut [f64]) {
        for (v, zv) in z.iter_mut().enumerate() {
            *zv = self.ground[v] - lambda * self.inertias[v];
        }
        // "Zero" against the size of the terms the pivot sums (local, so that a stiff spring
        // elsewhere does not swamp it).
        let guard = |d: f64, size: f64| {
            let floor = f64::EPSILON * size.max(f64::MIN_POSITIVE);
            if d.abs() < floor { floor.copysign(d) } else { d }
        };
        for &(v, p) in &self.steps {
            if v == p {
                pivots[v] = guard(z[v], z[v].abs());
                continue;
            }
            let (k, a, b) = self.edge[v];
            let pivot = guard(z[v] + k * a * a, z[v].abs() + k * a * a);
            pivots[v] = pivot;
            z[p] += k * b * b * (z[v] / pivot);
            r[p] -= k * a * b / pivot * r[v];
            // Near an eigenvalue the eliminated right-hand side grows level by level; inverse
            // iteration needs its direction only, so it is scaled down before it can overflow.
            if r[p].abs() > RESCALE_ABOVE {
                r.iter_mut().for_each(|x| *x *= 1.0 / RESCALE_ABOVE);
            }
        }
        for &(v, p) in self.steps.iter().rev() {
            if v == p {
                r[v] /= pivots[v];
            } else {
                let (k, a, b) = self.edge[v];
                r[v] = (r[v] - k * a * b * r[p]) / pivots[v];
            }
            if r[v].abs() > RESCALE_ABOVE {
                r.iter_mut().for_each(|x| *x *= 1.0 / RESCALE_ABOVE);
            }
        }
    }
}

impl AcyclicCount {
    /// The eigenvalues with indices `from..to` (ascending, 0-based), each to relative
    /// [`Self::relative_accuracy`]: bisection on the counts until a bracket holds one
    /// eigenvalue, or a tight group of `g` (a repeated eigenvalue: identical branches), then
    /// safeguarded Newton steps on the Jordan–Wielandt determinant ([`Self::counts_and_newton`],
    /// `g` times the step for a group), certified by the counts at `λ(1 ∓ δ/2)` — so each
    /// result carries the same guarantee as bisection to the end, in a handful of sweeps
    /// instead of thirty or more. Lanes with the same bracket share their shifts; all run in
    /// one lane-interleaved sweep per step. `upper` bounds the spectrum from above. Indices
    /// below the number of zero eigenvalues come out exactly 0.
    pub(crate) fn eigenvalues(&self, from: usize, to: usize, upper: f64) -> Option<Vec<f64>> {
        let mut work = Vec::new();
        let mut zero = [0usize];
        self.counts_below(&[f64::MIN_POSITIVE.sqrt()], &mut zero, &mut work);
        let rigid = zero[0];
        let lanes: Vec<Lane> = (from..to)
            .filter(|&j| j >= rigid)
            .map(|j| Lane { index: j, lo: 0.0, hi: upper, lo_count: rigid, hi_count: self.n, phase: Phase::Bisect })
            .collect();
        let mut out = vec![0.0; to - from];
        for (lane, value) in lanes.iter().zip(self.search(lanes.clone(), &mut work)) {
            out[lane.index - from] = value;
        }
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    /// Runs the searches `lanes` (ascending in their index, each bracket holding its
    /// eigenvalue) to relative width [`Self::relative_accuracy`], all in the same interleaved
    /// sweeps; the midpoint of each final bracket, in the order of `lanes`.
    fn search(&self, mut lanes: Vec<Lane>, work: &mut Vec<f64>) -> Vec<f64> {
        let delta = self.relative_accuracy();
        // Per lane the index of its first shift in `bisect` (counts only: bisection and the two
        // of a certificate) or `newton`.
        let mut slot = vec![0usize; lanes.len()];
        let (mut bisect, mut bisect_counts) = (Vec::new(), Vec::new());
        let (mut newton, mut newton_counts, mut steps) = (Vec::new(), Vec::new(), Vec::new());
        // Every step halves a bracket (in the exponent once away from zero) or takes a Newton
        // step inside it: at most a few hundred sweeps from [0, upper] in double precision.
        for _ in 0..2200 {
            bisect.clear();
            newton.clear();
            for l in 0..lanes.len() {
                let lane = lanes[l];
                // Lanes of one group (and all lanes in the first steps) share their bracket
                // and so their shifts: each distinct one is counted once. Brackets are
                // monotone in the eigenvalue index, so equal ones are neighbours.
                if l > 0 && lanes[l - 1].same_search(&lane) {
                    slot[l] = slot[l - 1];
                    continue;
                }
                match lane.phase {
                    Phase::Done => {}
                    Phase::Bisect => {
                        slot[l] = bisect.len();
                        bisect.push(lane.midpoint());
                    }
                    Phase::Newton(x) => {
                        slot[l] = newton.len();
                        newton.push(x);
                    }
                    Phase::Certify(x) => {
                        slot[l] = bisect.len();
                        bisect.extend([x * (1.0 - 0.5 * delta), x * (1.0 + 0.5 * delta)]);
                    }
                }
            }
            if bisect.is_empty() && newton.is_empty() {
                break;
            }
            bisect_counts.resize(bisect.len(), 0);
            self.counts_below(&bisect, &mut bisect_counts, work);
            newton_counts.resize(newton.len(), 0);
            steps.resize(newton.len(), 0.0);
            self.counts_and_newton(&newton, &mut newton_counts, &mut steps, work);
            for (lane, &a) in lanes.iter_mut().zip(&slot) {
                lane.phase = match lane.phase {
                    Phase::Done => Phase::Done,
                    Phase::Bisect => {
                        let mid = bisect[a];
                        if !lane.narrow(mid, bisect_counts[a]) {
                            lane.lo = lane.hi; // no room left between the ends
                        }
                        lane.next_search(mid, delta)
                    }
                    Phase::Newton(x) => {
                        lane.narrow(x, newton_counts[a]);
                        let g = (lane.hi_count - lane.lo_count) as f64;
                        let next = (x.sqrt() + g * steps[a]).powi(2);
                        if lane.hi - lane.lo <= delta * lane.hi {
                            Phase::Done
                        } else if !lane.newton_applies() {
                            Phase::Bisect
                        } else if !(next > lane.lo && next < lane.hi) {
                            Phase::Newton(lane.midpoint()) // outside the bracket: bisect instead
                        } else if (next - x).abs() <= 0.25 * delta * next {
                            Phase::Certify(next)
                        } else {
                            Phase::Newton(next)
                        }
                    }
                    Phase::Certify(x) => {
                        let (below, above) = (bisect_counts[a], bisect_counts[a + 1]);
                        if below <= lane.index && above > lane.index {
                            lane.lo = lane.lo.max(x * (1.0 - 0.5 * delta));
                            lane.hi = lane.hi.min(x * (1.0 + 0.5 * delta));
                            Phase::Done
                        } else {
                            // Not within δ/2 after all (a neighbour just outside the bracket,
                            // or a group that is not one repeated value): what the counts say
                            // narrows the bracket, and a bisection step guarantees progress.
                            lane.narrow(bisect[a], below);
                            lane.narrow(bisect[a + 1], above);
                            Phase::Bisect
                        }
                    }
                };
            }
        }
        lanes.iter().map(|lane| 0.5 * (lane.lo + lane.hi)).collect()
    }

    /// The number of eigenvalues below `lambda`.
    pub(crate) fn count_below(&self, lambda: f64) -> usize {
        let mut one = [0usize];
        self.counts_below(&[lambda], &mut one, &mut Vec::new());
        one[0]
    }
}

/// An upper bound on the spectrum of `K φ = λ M φ` from the springs: Gershgorin on
/// `M^{-1/2} K M^{-1/2}`, row sums of `|k a b| / √(J_i J_j)`.
pub(crate) fn spectrum_bound(inertias: &[f64], springs: &[SpringTerm]) -> f64 {
    let mut rows = vec![0.0f64; inertias.len()];
    for s in springs {
        let ends: Vec<(usize, f64)> = std::iter::once(s.first).chain(s.second).collect();
        for &(p, x) in &ends {
            for &(q, y) in &ends {
                rows[p] += (s.stiffness * x * y).abs() / (inertias[p] * inertias[q]).sqrt();
            }
        }
    }
    rows.iter().copied().fold(0.0, f64::max) * (1.0 + 1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spring(stiffness: f64, first: usize, second: Option<usize>) -> SpringTerm {
        SpringTerm { stiffness, first: (first, 1.0), second: second.map(|j| (j, -1.0)) }
    }

    /// A uniform chain fixed at one end, `n` bodies `J` and springs `k` (the first to ground):
    /// `λ_j = 4 (k/J) sin²((2j − 1) π / (2 (2n + 1)))`. Bisection, Newton and the counts'
    /// certificate give every one to the stated relative accuracy, here with the inertias
    /// scaled by 1e-9 (the relative accuracy does not care). Tolerance: the stated
    /// `12 n ε` plus the closed form's own rounding, a few ε.
    #[test]
    fn eigenvalues_of_a_fixed_free_chain_to_relative_accuracy() {
        let (n, j, k) = (200, 1e-9, 3e4);
        let inertias = vec![j; n];
        let springs: Vec<SpringTerm> = (0..n).map(|i| spring(k, i, i.checked_sub(1))).collect();
        let count = AcyclicCount::new(&inertias, &springs).unwrap();
        let values = count.eigenvalues(0, n, spectrum_bound(&inertias, &springs)).unwrap();
        let tol = count.relative_accuracy() + 16.0 * f64::EPSILON;
        for (i, v) in values.iter().enumerate() {
            let angle = (2 * i + 1) as f64 * std::f64::consts::PI / (2 * (2 * n + 1)) as f64;
            let exact = 4.0 * k / j * angle.sin().powi(2);
            assert!((v - exact).abs() <= tol * exact, "λ_{i}: {v} against {exact}");
        }
    }

    /// `refine` keeps what the counts confirm and finds the rest again: on the fixed-free
    /// chain above (closed form), exact values come back unchanged; a value moved onto its
    /// neighbour's interval (a group whose common stretch does not hold both eigenvalues,
    /// so its members are tried one by one), a value 1e-6 off (a Newton search from the
    /// bracket) and one 1e-3 off (brackets widened from the bound) come back to the stated
    /// relative accuracy; lowest values found beforehand by [`AcyclicCount::eigenvalues`]
    /// replace the approximations the counts do not confirm and leave the confirmed ones.
    /// Tolerance as above.
    #[test]
    fn refine_confirms_groups_and_finds_the_values_it_cannot_confirm() {
        let (n, j, k) = (50, 2.0, 3e4);
        let inertias = vec![j; n];
        let springs: Vec<SpringTerm> = (0..n).map(|i| spring(k, i, i.checked_sub(1))).collect();
        let count = AcyclicCount::new(&inertias, &springs).unwrap();
        let exact: Vec<f64> = (0..n)
            .map(|i| {
                let angle = (2 * i + 1) as f64 * std::f64::consts::PI / (2 * (2 * n + 1)) as f64;
                4.0 * k / j * angle.sin().powi(2)
            })
            .collect();
        let delta = count.relative_accuracy();
        let tol = delta + 16.0 * f64::EPSILON;
        let bound = 1e-3 * exact[n - 1];
        let mut values = exact.clone();
        count.refine(&mut values, &[], bound).unwrap();
        assert_eq!(values, exact, "confirmed values are kept");
        let mut values = exact.clone();
        values[10] = values[9] * (1.0 + 0.5 * delta);
        values[0] *= 1.0 + 1e-6;
        values[30] *= 1.0 - 1e-3;
        count.refine(&mut values, &[], bound).unwrap();
        for (i, (v, e)) in values.iter().zip(&exact).enumerate() {
            assert!((v - e).abs() <= tol * e, "λ_{i}: {v} against {e}");
        }
        assert_eq!(values[9], exact[9], "the group's confirmed member is kept");
        let known = count.eigenvalues(0, 5, 2.0 * exact[n - 1]).unwrap();
        let mut values = exact.clone();
        values[..3].iter_mut().for_each(|v| *v *= 1.0 + 1e-2);
        values[30] *= 1.0 - 1e-3;
        count.refine(&mut values, &known, bound).unwrap();
        assert_eq!(values[..3], known[..3], "the unconfirmed values are the known ones");
        assert_eq!(values[3..5], exact[3..5], "the confirmed ones are kept");
        for (i, (v, e)) in values.iter().zip(&exact).enumerate() {
            assert!((v - e).abs() <= tol * e, "λ_{i}: {v} against {e}");
        }
    }

    /// The sweep's rows are the vertices alive at once, not all `m + n`: a chain of 200 bodies
    /// (its 200 springs the other vertices) needs three, a comb (every fourth body hanging
    /// off the body two before) four, and a star three: rooted at its hub, each pendant and
    /// then its spring are eliminated into the hub's row before the next pendant opens one.
    /// (The bipartite forest's own breadth-first order, which this replaced, eliminated every
    /// pendant before any spring: one row per spring.)
    #[test]
    fn the_count_rows_are_the_vertices_alive_at_once() {
        let n = 200;
        let tree = |parent: &dyn Fn(usize) -> usize| -> Vec<SpringTerm> {
            (0..n).map(|i| spring(1e4, i, (i > 0).then(|| parent(i)))).collect()
        };
        let slots = |springs: Vec<SpringTerm>| AcyclicCount::new(&vec![1.0; n], &springs).unwrap().slots;
        assert_eq!(slots(tree(&|i| i - 1)), 3);
        assert_eq!(slots(tree(&|i| if i % 4 == 3 { i - 2 } else { i - 1 })), 4);
        assert_eq!(slots(tree(&|_| 0)), 3);
    }

    /// The count along a forest with more edges than the springs have (the undamped route's,
    /// whose edges include every element's pair) is the count along the springs' own forest:
    /// a body whose edge to its parent carries no spring is a root of the elimination. Shifts
    /// at and between the eigenvalues (from the dense route) give equal counts. A spring
    /// whose pair is not an edge of the forest is refused.
    #[test]
    fn the_count_along_a_wider_forest_is_the_springs_own() {
        let inertias = [0.4, 0.02, 1.5, 0.3, 0.07, 2.0];
        // Two components by the springs (0–1–2 grounded at 0, 3–4–5 grounded at 5); the
        // forest also joins 2 and 3, with no spring there.
        let springs = [
            spring(3e4, 0, None),
            spring(8e3, 1, Some(0)),
            spring(2e5, 1, Some(2)),
            spring(5e2, 3, Some(4)),
            spring(9e4, 4, Some(5)),
            spring(1e3, 5, None),
            spring(4e3, 5, None),
        ];
        let wider = Forest::from_edges(6, &[(0, 1), (1, 2), (2, 3), (3, 4), (4, 5)]).unwrap();
        let own = AcyclicCount::new(&inertias, &springs).unwrap();
        let along = AcyclicCount::along(&inertias, &springs, &wider).unwrap();
        let mut k = faer::Mat::zeros(6, 6);
        springs.iter().for_each(|s| s.add_to(&mut k));
        let scale: Vec<f64> = inertias.iter().map(|j| 1.0 / j.sqrt()).collect();
        let (values, _, _) = crate::dense_diagonal(k.as_ref(), &scale).unwrap();
        let mut shifts = vec![0.0, 1e-3];
        for w in values.windows(2) {
            shifts.extend([w[0] * (1.0 - 1e-9), w[0] * (1.0 + 1e-9), (w[0] * w[1]).sqrt()]);
        }
        shifts.push(2.0 * values[5]);
        let (mut a, mut b) = (vec![0; shifts.len()], vec![0; shifts.len()]);
        own.counts_below(&shifts, &mut a, &mut Vec::new());
        along.counts_below(&shifts, &mut b, &mut Vec::new());
        assert_eq!(a, b);
        assert_eq!(*b.last().unwrap(), 6);
        // k(1, 2) is not an edge of this forest.
        let other = Forest::from_edges(6, &[(0, 1), (0, 2), (2, 3), (3, 4), (4, 5)]).unwrap();
        assert!(AcyclicCount::along(&inertias, &springs, &other).is_none());
    }

    /// A grounded hub carrying `g` identical pendants: `k/J` is an eigenvalue `g − 1` times
    /// exactly (the pendants moving against each other, the hub still), found as one group by
    /// the Newton steps `g` times the simple one, and certified. The other two are the roots of
    /// the hub–pendant pair's quadratic. Tolerance as above.
    #[test]
    fn a_repeated_eigenvalue_of_identical_branches() {
        let (g, jh, kh, jp, kp) = (6, 2.0, 5e3, 0.3, 7e4);
        let mut inertias = vec![jh];
        inertias.extend(std::iter::repeat_n(jp, g));
        let mut springs = vec![spring(kh, 0, None)];
        springs.extend((1..=g).map(|b| spring(kp, b, Some(0))));
        let count = AcyclicCount::new(&inertias, &springs).unwrap();
        let n = g + 1;
        let values = count.eigenvalues(0, n, spectrum_bound(&inertias, &springs)).unwrap();
        let tol = count.relative_accuracy() + 16.0 * f64::EPSILON;
        // The in-phase motion: hub J_h with g pendants on springs k_p, det of
        // [[k_h + g k_p − λ J_h, −√g k_p], [−√g k_p, k_p − λ J_p]] = 0.
        let (a, b, c) = (jh * jp, -(jh * kp + jp * (kh + g as f64 * kp)), kh * kp);
        let disc = (b * b - 4.0 * a * c).sqrt();
        let (low, high) = (2.0 * c / (-b + disc), (-b + disc) / (2.0 * a)); // no cancellation
        let mut exact = vec![low, high];
        exact.extend(std::iter::repeat_n(kp / jp, g - 1));
        exact.sort_by(f64::total_cmp);
        for (i, (v, e)) in values.iter().zip(&exact).enumerate() {
            assert!((v - e).abs() <= tol * e, "λ_{i}: {v} against {e}");
        }
    }
}
