//! The plain (undeflated) iteration of [`TreeQep::iterate`] for many modes at once.
//!
//! Each step of one mode is an `O(n)` elimination along the tree whose pivots form one chain
//! of dependent complex divisions; on a long chain that latency, not the arithmetic, sets the
//! pace. Here [`LANES`] modes iterate side by side in structure-of-arrays form (per vertex,
//! the real and the imaginary parts of every lane together), so that their independent
//! chains overlap and fill the vector registers; `pulp` compiles the kernels for AVX2 where
//! the CPU has it. A lane whose mode has finished takes the next mode at once, so a slow mode
//! holds up no other.
//!
//! A mode that asks for the residual test leaves its lane at once (its vector parked in its
//! slot of the store) and the tests run [`LANES`] at a time: one product `Q(s) x` for a batch
//! instead of one for every step in which any lane asks (on the 19-body car 3 instead of 5).
//! A mode that fails its test resumes from its parked vector, in whatever lane is free next.
//!
//! The operations are `num_complex`'s, written out per lane in the same order and without
//! contraction, so every mode's result is the one [`TreeQep::iterate`] computes without
//! deflation, bit for bit, on every CPU (a test compares them). A lane meets a pivot that
//! the fast reciprocal cannot take (`|d|²` outside the safe range) only on models scaled far
//! beyond SI drivelines; its mode is then handed back for the scalar iteration.

use super::{
    MAX_ITERATIONS, RESCALE_ABOVE, SAFE_SQUARE_HIGH, SAFE_SQUARE_LOW, SQRT_RANGE, Sizes, StartValue, TreeQep,
    acceptable, modulus, nearest_root, step_outcome,
};
use linalg::c64;

/// Modes iterated together (numerical choice, as `integrate`'s harmonic lanes: eight
/// independent division chains fill two AVX2 registers per quantity).
pub(super) const LANES: usize = 8;

type Lane = [f64; LANES];

/// Jobs × entries from which the jobs run in parallel (numerical choice: ~10⁵ entries are
/// some 50 iterations' worth of a 1000-body solve, far more than handing a run to another
/// thread; the 19-body drivelines stay on one thread).
pub(super) const PARALLEL_MIN_ENTRIES: usize = 100_000;

/// Runs of jobs per thread (numerical choice: more than one, so that a run of slow modes, a
/// tight cluster's, does not hold up the other threads for long).
const PARALLEL_RUNS_PER_THREAD: usize = 2;

/// One complex number per lane.
#[derive(Clone, Copy, Default)]
struct Cl {
    re: Lane,
    im: Lane,
}

impl Cl {
    #[inline(always)]
    fn splat(z: c64) -> Self {
        Self { re: [z.re; LANES], im: [z.im; LANES] }
    }

    #[inline(always)]
    fn get(&self, j: usize) -> c64 {
        c64::new(self.re[j], self.im[j])
    }

    #[inline(always)]
    fn set(&mut self, j: usize, z: c64) {
        (self.re[j], self.im[j]) = (z.re, z.im);
    }

    /// `self · other` as `num_complex` multiplies.
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut out = Self::default();
        for j in 0..LANES {
            out.re[j] = self.re[j] * o.re[j] - self.im[j] * o.im[j];
            out.im[j] = self.re[j] * o.im[j] + self.im[j] * o.re[j];
        }
        out
    }

    /// `self · f` for a real `f` (`c64 * f64`).
    #[inline(always)]
    fn scale(self, f: f64) -> Self {
        let mut out = self;
        for j in 0..LANES {
            out.re[j] *= f;
            out.im[j] *= f;
        }
        out
    }

    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut out = self;
        for j in 0..LANES {
            out.re[j] += o.re[j];
            out.im[j] += o.im[j];
        }
        out
    }

    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut out = self;
        for j in 0..LANES {
            out.re[j] -= o.re[j];
            out.im[j] -= o.im[j];
        }
        out
    }

    /// `|re| + |im|` per lane (`damped::l1`).
    #[inline(always)]
    fn l1(&self) -> Lane {
        let mut out = [0.0; LANES];
        for j in 0..LANES {
            out[j] = self.re[j].abs() + self.im[j].abs();
        }
        out
    }
}

/// One mode's iteration in a lane.
#[derive(Clone, Copy)]
struct Running {
    job: usize,
    previous_step: f64,
    steps: usize,
}

/// A mode waiting for its residual test, its vector in its slot of the store: its iteration,
/// its eigenvalue, and whether the test may accept it before [`MAX_ITERATIONS`] (`try_it`).
#[derive(Clone, Copy)]
struct Parked {
    run: Running,
    s: c64,
    try_it: bool,
}

/// What the lanes computed for one mode: `None` where the scalar iteration must run it (a
/// pivot beyond the fast reciprocal's range), else [`TreeQep::iterate`]'s result — its
/// eigenvalue, with its vector in the job's slot of the store — and the vector's [`Sizes`].
pub(super) type Outcome = Option<Option<(c64, Sizes)>>;

/// The work vectors, `n` entries each, parts of one allocation.
struct Work<'a> {
    x: &'a mut [Cl],
    y: &'a mut [Cl],
    z: &'a mut [Cl],
    pivots: &'a mut [Cl],
}

impl TreeQep {
    /// Runs `iterate(start(job), &[], isolated[job])` for every job, [`LANES`] at a time
    /// (`start(job, x)` writes the start vector to `x` and returns its eigenvalue, or the
    /// quadratic whose root nearest a point it is, which the lanes take together); the
    /// vector of job `i` goes to `store[i n .. (i + 1) n]`.
    ///
    /// Every job's iteration is the same whichever lane and thread runs it, so a large model's
    /// jobs run as a few contiguous runs per thread (each with its own lanes).
    pub(super) fn iterate_many(
        &self,
        isolated: &[bool],
        start: &(dyn Fn(usize, &mut [c64]) -> StartValue + Sync),
        store: &mut [c64],
    ) -> Vec<Outcome> {
        use rayon::prelude::*;
        let (n, jobs) = (self.n, isolated.len());
        let runs = (PARALLEL_RUNS_PER_THREAD * rayon::current_num_threads()).min(jobs.div_ceil(LANES));
        if n * jobs < PARALLEL_MIN_ENTRIES || runs < 2 {
            return pulp::Arch::new().dispatch(Many { q: self, isolated, start, store });
        }
        let per_run = jobs.div_ceil(runs);
        store[..jobs * n]
            .par_chunks_mut(per_run * n)
            .enumerate()
            .flat_map_iter(|(run, store)| {
                let first = run * per_run;
                let isolated = &isolated[first..(first + per_run).min(jobs)];
                let start = |i: usize, x: &mut [c64]| start(first + i, x);
                pulp::Arch::new().dispatch(Many { q: self, isolated, start: &start, store })
            })
            .collect()
    }
}

/// [`iterate_many`] as a `pulp` operation (a closure would be called, not inlined, and run
/// without the wider registers).
struct Many<'a> {
    q: &'a TreeQep,
    isolated: &'a [bool],
    start: &'a dyn Fn(usize, &mut [c64]) -> StartValue,
    store: &'a mut [c64],
}

impl pulp::WithSimd for Many<'_> {
    type Output = Vec<Outcome>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Vec<Outcome> {
        iterate_many(self.q, self.isolated, self.start, self.store)
    }
}

#[inline(always)]
fn iterate_many(
    q: &TreeQep,
    isolated: &[bool],
    start: &dyn Fn(usize, &mut [c64]) -> StartValue,
    store: &mut [c64],
) -> Vec<Outcome> {
    let n = q.n;
    let jobs = isolated.len();
    assert!(store.len() >= jobs * n, "a slot of n entries per job");
    let mut out: Vec<Outcome> = vec![None; jobs];
    // The work vectors of the last solve on this thread, if small (`linalg::scratch`).
    let mut buffer = linalg::scratch::take(&KEPT_WORK);
    // Not cleared: each of the four vectors is written in full before it is read (the loaded
    // or repeated lanes of `x`, `apply`'s `y`, `solve`'s `z` and `pivots`, the tests' `z`), so
    // old contents never reach a result (test `kept_work_arrays_do_not_change_a_solve`).
    buffer.resize(4 * n, Cl::default());
    let (x, rest) = buffer.split_at_mut(n);
    let (y, rest) = rest.split_at_mut(n);
    let (z, pivots) = rest.split_at_mut(n);
    let mut work = Work { x, y, z, pivots };
    let mut lanes: [Option<Running>; LANES] = [None; LANES];
    // Each start is written here, then spread to its lane.
    let mut loaded = vec![c64::new(0.0, 0.0); n];
    let mut s = Cl::default();
    let mut next_job = 0;
    // Modes waiting for their residual test, and modes that failed it, to resume.
    let mut waiting: Vec<Parked> = Vec::with_capacity(2 * LANES);
    let mut resume: Vec<Parked> = Vec::new();
    loop {
        // The modal-damping roots `s² + c s + k = 0` of the starts loaded now, taken together
        // (the other lanes hold `s² + 1 = 0`: ordinary numbers, unread; `m` is 1 in every lane).
        let one = c64::new(1.0, 0.0);
        let (sm, mut sc, mut sk) = (Cl::splat(one), Cl::default(), Cl::splat(one));
        let mut near = Cl::splat(c64::new(0.0, 1.0));
        let mut pending = [false; LANES];
        for j in 0..LANES {
            if lanes[j].is_some() {
                continue;
            }
            if let Some(parked) = resume.pop() {
                let x = &store[parked.run.job * n..(parked.run.job + 1) * n];
                for (v, value) in x.iter().enumerate() {
                    work.x[v].set(j, *value);
                }
                s.set(j, parked.s);
                lanes[j] = Some(parked.run);
            } else if next_job < jobs {
                match start(next_job, &mut loaded) {
                    StartValue::Given(s0) => s.set(j, s0),
                    StartValue::Nearest { c, k, near: at } => {
                        pending[j] = true;
                        sc.set(j, c);
                        sk.set(j, k);
                        near.set(j, at);
                    }
                }
                for (v, value) in loaded.iter().enumerate() {
                    work.x[v].set(j, *value);
                }
                lanes[j] = Some(Running { job: next_job, previous_step: f64::INFINITY, steps: 0 });
                next_job += 1;
            }
        }
        if pending.contains(&true) {
            let taken = nearest_roots(sm, sc, sk, near);
            for j in (0..LANES).filter(|&j| pending[j]) {
                s.set(j, taken.get(j));
            }
        }
        let Some(first) = lanes.iter().position(Option::is_some) else {
            // Nothing left to step: the waiting tests decide, and a failed one resumes.
            if waiting.is_empty() {
                break;
            }
            let batch = waiting.len().min(LANES);
            residual_tests(q, waiting.drain(..batch), &mut work, store, &mut out, &mut resume);
            continue;
        };
        // An idle lane repeats a running one, so that its arithmetic stays ordinary.
        for j in (0..LANES).filter(|&j| lanes[j].is_none()) {
            for v in 0..n {
                let value = work.x[v].get(first);
                work.x[v].set(j, value);
            }
            s.set(j, s.get(first));
        }
        let live: [bool; LANES] = std::array::from_fn(|j| lanes[j].is_some());
        // y = Q'(s) x = (2s M + C) x, then y ← Q(s)⁻¹ y.
        let mut alpha = s;
        for j in 0..LANES {
            alpha.set(j, s.get(j) * 2.0);
        }
        apply(q, alpha, Cl::splat(c64::new(1.0, 0.0)), None, work.x, work.y);
        let unsafe_pivot = solve(q, s, work.y, work.pivots, work.z, live);
        // The norm and the entry of largest magnitude, per lane.
        let mut norm = [0.0; LANES];
        let (mut big, mut big_square) = (Cl::default(), [0.0; LANES]);
        for y in work.y.iter() {
            let size = y.l1();
            for j in 0..LANES {
                norm[j] += size[j];
                let square = y.re[j] * y.re[j] + y.im[j] * y.im[j];
                if square > big_square[j] {
                    (big_square[j], big.re[j], big.im[j]) = (square, y.re[j], y.im[j]);
                }
            }
        }
        let mut phase = Cl::splat(c64::new(1.0, 0.0));
        for j in 0..LANES {
            let Some(run) = lanes[j] else { continue };
            if unsafe_pivot[j] {
                lanes[j] = None; // out[run.job] stays None: the scalar iteration runs it
            } else if !(norm[j].is_finite() && norm[j] > 0.0) {
                out[run.job] = Some(None);
                lanes[j] = None;
            } else {
                let b = big.get(j);
                phase.set(j, b.conj() / (modulus(b) * norm[j]));
            }
        }
        for (x, y) in work.x.iter_mut().zip(work.y.iter()) {
            *x = y.mul(phase);
        }
        let (m, c, k) = forms(q, work.x);
        let roots = nearest_roots(m, c, k, s);
        for j in 0..LANES {
            let Some(run) = lanes[j].as_mut() else { continue };
            let (sj, next) = (s.get(j), roots.get(j));
            let (_, try_it) = step_outcome(sj, next, &mut run.previous_step, isolated[run.job]);
            s.set(j, next);
            run.steps += 1;
            if try_it || run.steps == MAX_ITERATIONS {
                // Parked for the residual test: the vector to its slot, the lane freed.
                let x = &mut store[run.job * n..(run.job + 1) * n];
                x.iter_mut().zip(work.x.iter()).for_each(|(v, w)| *v = w.get(j));
                waiting.push(Parked { run: *run, s: next, try_it });
                lanes[j] = None;
            }
        }
        // A full batch of tests at once (the rest wait for more, or for the end).
        while waiting.len() >= LANES {
            residual_tests(q, waiting.drain(..LANES), &mut work, store, &mut out, &mut resume);
        }
    }
    linalg::scratch::keep(&KEPT_WORK, buffer);
    out
}

thread_local! {
    /// The lanes' work buffer, kept for the thread's next solve (`linalg::scratch`).
    static KEPT_WORK: std::cell::Cell<Vec<Cl>> = const { std::cell::Cell::new(Vec::new()) };
}

/// Fills this thread's kept work buffer with `len` NaN entries (tests: nothing of it may reach
/// a result).
#[cfg(test)]
pub(super) fn poison_kept_work(len: usize) {
    let nan = Cl { re: [f64::NAN; LANES], im: [f64::NAN; LANES] };
    linalg::scratch::keep(&KEPT_WORK, vec![nan; len]);
}

/// The residual tests of up to [`LANES`] parked modes together, as [`TreeQep::iterate`]
/// decides them: a mode whose test may accept it and passes, or that has run
/// [`MAX_ITERATIONS`], gets its result in `out` (its vector stays in its slot); any other goes
/// to `resume`. `work.z` and `work.pivots` hold the vectors and the residuals.
#[inline(always)]
fn residual_tests(
    q: &TreeQep,
    batch: impl Iterator<Item = Parked>,
    work: &mut Work<'_>,
    store: &mut [c64],
    out: &mut [Outcome],
    resume: &mut Vec<Parked>,
) {
    let n = q.n;
    let mut parked: [Option<Parked>; LANES] = [None; LANES];
    let mut s = Cl::default();
    for (j, p) in batch.enumerate() {
        let x = &store[p.run.job * n..(p.run.job + 1) * n];
        for (v, value) in x.iter().enumerate() {
            work.z[v].set(j, *value);
        }
        s.set(j, p.s);
        parked[j] = Some(p);
    }
    // An unused lane repeats the first, so that its arithmetic stays ordinary.
    for j in 1..LANES {
        if parked[j].is_none() {
            for v in 0..n {
                let value = work.z[v].get(0);
                work.z[v].set(j, value);
            }
            s.set(j, s.get(0));
        }
    }
    apply(q, s.mul(s), s, Some(1.0), work.z, work.pivots);
    let (mut residual, mut x_norm) = ([0.0; LANES], [0.0; LANES]);
    for (r, x) in work.pivots.iter().zip(work.z.iter()) {
        let (a, b) = (r.l1(), x.l1());
        for j in 0..LANES {
            residual[j] += a[j];
            x_norm[j] += b[j];
        }
    }
    for (j, p) in parked.iter().enumerate() {
        let Some(p) = *p else { continue };
        let small = q.residual_passes(p.s, residual[j], x_norm[j]);
        if (p.try_it && small) || p.run.steps == MAX_ITERATIONS {
            let x = &store[p.run.job * n..(p.run.job + 1) * n];
            out[p.run.job] = Some((acceptable(p.s) && small).then(|| (p.s, Sizes::of(x))));
        } else {
            resume.push(p);
        }
    }
}

/// `y = (α M + β C + γ K) x` per lane, as [`TreeQep::apply`] (`γ` `None`: no springs).
/// (Helpers here are functions marked `inline(always)`, not closures: a closure is called,
/// compiled without the wider registers.)
#[inline(always)]
fn apply(q: &TreeQep, alpha: Cl, beta: Cl, gamma: Option<f64>, x: &[Cl], y: &mut [Cl]) {
    for ((y, x), &m) in y.iter_mut().zip(x).zip(&q.mass) {
        *y = x.mul(alpha).scale(m);
    }
    add_terms(&q.dampers, beta, x, y);
    if let Some(gamma) = gamma {
        add_terms(&q.springs, Cl::splat(c64::new(gamma, 0.0)), x, y);
    }
}

/// `y += factor · Σ k g gᵀ x` over `terms`.
#[inline(always)]
fn add_terms(terms: &super::Terms, factor: Cl, x: &[Cl], y: &mut [Cl]) {
    for &(k, (i, a), _) in terms.ground() {
        let force = x[i].scale(a).mul(factor).scale(k);
        y[i] = y[i].add(force.scale(a));
    }
    for &(k, (i, a), (j, b)) in terms.pairs() {
        let force = x[i].scale(a).add(x[j].scale(b)).mul(factor).scale(k);
        y[i] = y[i].add(force.scale(a));
        y[j] = y[j].add(force.scale(b));
    }
}

/// `(xᵀMx, xᵀCx, xᵀKx)` per lane, as [`TreeQep::forms`].
#[inline(always)]
fn forms(q: &TreeQep, x: &[Cl]) -> (Cl, Cl, Cl) {
    let mut m = Cl::default();
    for (x, &j) in x.iter().zip(&q.mass) {
        m = m.add(x.mul(*x).scale(j));
    }
    (m, energy(&q.dampers, x), energy(&q.springs, x))
}

/// `Σ k (gᵀx)²` over `terms`, bilinear.
#[inline(always)]
fn energy(terms: &super::Terms, x: &[Cl]) -> Cl {
    let mut acc = Cl::default();
    for &(k, (i, a), _) in terms.ground() {
        let strain = x[i].scale(a);
        acc = acc.add(strain.mul(strain).scale(k));
    }
    for &(k, (i, a), (j, b)) in terms.pairs() {
        let strain = x[i].scale(a).add(x[j].scale(b));
        acc = acc.add(strain.mul(strain).scale(k));
    }
    acc
}

/// [`nearest_root`] per lane: the same operations in the same order lane by lane, so the
/// scalar function's result bit for bit, with its branches as selects. (One mode's root is a
/// chain of two square roots and two divisions, ~40 ns; the lanes' eight chains overlap.) A
/// lane outside the plain formulas' range — the modulus or the square root beyond
/// [`linalg::HYPOT_RANGE`] or [`SQRT_RANGE`], or not finite — takes the scalar function.
#[inline(always)]
fn nearest_roots(m: Cl, c: Cl, k: Cl, near: Cl) -> Cl {
    let mut out = Cl::default();
    let mut plain = [true; LANES];
    for j in 0..LANES {
        let (cr, ci, mr, mi, kr, ki) = (c.re[j], c.im[j], m.re[j], m.im[j], k.re[j], k.im[j]);
        // z = c c − (m k) 4, as `num_complex` multiplies and subtracts.
        let (mkr, mki) = ((mr * kr - mi * ki) * 4.0, (mr * ki + mi * kr) * 4.0);
        let (a, b) = (cr * cr - ci * ci - mkr, cr * ci + ci * cr - mki);
        // `principal_sqrt(z)`, its modulus by `linalg::hypot`'s plain formula.
        let larger = a.abs().max(b.abs());
        let size = (a * a + b * b).sqrt();
        plain[j] = larger > linalg::HYPOT_RANGE.0
            && larger < linalg::HYPOT_RANGE.1
            && size > SQRT_RANGE.0
            && size < SQRT_RANGE.1;
        let t = ((a.abs() + size) * 0.5).sqrt();
        let (dr, di) = if a >= 0.0 { (t, b / (2.0 * t)) } else { (b.abs() / (2.0 * t), t.copysign(b)) };
        // q = −(c ± disc)/2, the sign that avoids cancellation; the roots q/m and k/q.
        let (qr, qi) = if cr * dr - (-ci) * di >= 0.0 {
            (-(cr + dr) * 0.5, -(ci + di) * 0.5)
        } else {
            (-(cr - dr) * 0.5, -(ci - di) * 0.5)
        };
        let m2 = mr * mr + mi * mi;
        let (r1r, r1i) = ((qr * mr + qi * mi) / m2, (qi * mr - qr * mi) / m2);
        let q2 = qr * qr + qi * qi;
        let (r2r, r2i) = ((kr * qr + ki * qi) / q2, (ki * qr - kr * qi) / q2);
        let (nr, ni) = (near.re[j], near.im[j]);
        let (e1r, e1i, e2r, e2i) = (r1r - nr, r1i - ni, r2r - nr, r2i - ni);
        let first = e1r * e1r + e1i * e1i <= e2r * e2r + e2i * e2i;
        (out.re[j], out.im[j]) = if first { (r1r, r1i) } else { (r2r, r2i) };
    }
    for j in (0..LANES).filter(|&j| !plain[j]) {
        out.set(j, nearest_root(m.get(j), c.get(j), k.get(j), near.get(j)));
    }
    out
}

/// [`TreeQep::solve`]'s guarded reciprocal per lane, its common (safe-square) branch; marks
/// in `out_of_range` the lanes where that branch does not apply.
#[inline(always)]
fn inverse_guarded(d: Cl, size: Lane, out_of_range: &mut [bool; LANES]) -> Cl {
    let mut inverse = Cl::default();
    for j in 0..LANES {
        let floor = f64::EPSILON * size[j];
        let (dr, di) = if d.re[j].abs() + d.im[j].abs() < floor { (floor, 0.0) } else { (d.re[j], d.im[j]) };
        let square = dr * dr + di * di;
        out_of_range[j] |= !(square > SAFE_SQUARE_LOW && square < SAFE_SQUARE_HIGH);
        let f = 1.0 / square;
        (inverse.re[j], inverse.im[j]) = (dr * f, -di * f);
    }
    inverse
}

/// Scales down the lanes of `r` whose entry `p` exceeds [`RESCALE_ABOVE`], of those `live`
/// and not `out_of_range`. (The common case, no lane above, is one compare per lane and one
/// test: the per-lane masks, built on every step, were 3 % of `damped_19`, and a maximum over
/// the lanes — NaN-aware, so a sequential chain per entry — cost its lanes' solves 5.5 µs
/// against 4.4 with the compares.)
#[inline(always)]
fn rescale(r: &mut [Cl], p: usize, live: [bool; LANES], out_of_range: &[bool; LANES]) {
    let size = r[p].l1();
    // Or-ed compares, one vector compare (a NaN lane is not above: `NaN > x` is false).
    let mut above = false;
    for &x in &size {
        above |= x > RESCALE_ABOVE;
    }
    if !above {
        return;
    }
    let mut over = [false; LANES];
    let mut any = false;
    for j in 0..LANES {
        over[j] = live[j] && !out_of_range[j] && size[j] > RESCALE_ABOVE;
        any |= over[j];
    }
    if any {
        for x in r.iter_mut() {
            for j in (0..LANES).filter(|&j| over[j]) {
                x.re[j] *= 1.0 / RESCALE_ABOVE;
                x.im[j] *= 1.0 / RESCALE_ABOVE;
            }
        }
    }
}

/// Solves `Q(s) y = r` in place per lane, as [`TreeQep::solve`]; per lane whether a pivot
/// fell outside the fast reciprocal's range (that lane's numbers are then not the scalar
/// solve's). Only `live` lanes are rescaled.
#[inline(always)]
fn solve(q: &TreeQep, s: Cl, r: &mut [Cl], pivots: &mut [Cl], z: &mut [Cl], live: [bool; LANES]) -> [bool; LANES] {
    let s2 = s.mul(s);
    for ((z, &(k, c)), &m) in z.iter_mut().zip(&q.ground).zip(&q.mass) {
        let mut value = s2.scale(m).add(s.scale(c));
        for j in 0..LANES {
            value.re[j] += k;
        }
        *z = value;
    }
    let mut out_of_range = [false; LANES];
    for &(v, p) in &q.steps {
        let (k, c, a, b) = q.edge[v];
        if v == p {
            let mut size = z[v].l1();
            size.iter_mut().for_each(|x| *x = x.max(f64::MIN_POSITIVE));
            pivots[v] = inverse_guarded(z[v], size, &mut out_of_range);
            continue;
        }
        let mut w = s.scale(c);
        for j in 0..LANES {
            w.re[j] += k;
        }
        let (zl1, wl1) = (z[v].l1(), w.l1());
        let mut size = [0.0; LANES];
        for j in 0..LANES {
            size[j] = (zl1[j] + wl1[j] * a * a).max(f64::MIN_POSITIVE);
        }
        let inverse = inverse_guarded(z[v].add(w.scale(a * a)), size, &mut out_of_range);
        pivots[v] = inverse;
        let wi = w.mul(inverse);
        z[p] = z[p].add(wi.scale(b * b).mul(z[v]));
        r[p] = r[p].sub(wi.scale(a * b).mul(r[v]));
        rescale(r, p, live, &out_of_range);
    }
    for &(v, p) in q.steps.iter().rev() {
        if v == p {
            r[v] = r[v].mul(pivots[v]);
        } else {
            let (k, c, a, b) = q.edge[v];
            let mut w = s.scale(c);
            for j in 0..LANES {
                w.re[j] += k;
            }
            r[v] = r[v].sub(w.scale(a * b).mul(r[p])).mul(pivots[v]);
        }
        rescale(r, v, live, &out_of_range);
    }
    out_of_range
}
