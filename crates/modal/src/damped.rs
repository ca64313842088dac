//! Damped modes of a tree-structured driveline by refining the undamped ones on the
//! quadratic eigenproblem `Q(s) x = (s² M + s C + K) x = 0`.
//!
//! `Q(s)` is complex symmetric with the sparsity of the driveline's tree, so every step is
//! an `O(n)` elimination along it. From each undamped mode `(ω, φ)` the iteration starts at
//! the root of `φᵀ Q(s) φ = 0` (modal damping) and alternates an inverse-iteration step
//! `x ← Q(s)⁻¹ Q'(s) x` with the two-sided Rayleigh functional — `s` the root of
//! `xᵀ Q(s) x = 0` nearest the current one (for a complex-symmetric `Q` the left eigenvector
//! is the transposed right one) — which converges cubically to a simple eigenvalue. A
//! cluster of near-equal modes (the localised modes of a long periodic chain agree to 1e-9 …
//! 1e-16) starts from the damped Ritz pairs of its undamped shapes, which are close enough
//! that each runs to its own eigenpair; a start that runs onto an eigenpair another mode
//! already holds runs again, each step deflated against the cluster's modes and those near
//! that eigenvalue, in the indefinite inner product in which the QEP's eigenvectors are
//! orthogonal (deflating every step of every mode cost the 1000-body chain a third of its
//! time and was needed by none). A result is
//! accepted only when its residual is at rounding level and no two modes hold the same
//! eigenvector; otherwise the caller takes the dense first-order route, as the undamped
//! forest route does.
//!
//! The plain (undeflated) iteration of every mode runs first, [`lanes::LANES`] modes side by
//! side ([`lanes`]); the deflated reruns, few, one by one.

use crate::DampedMode;
use driveline::Assembly;
use linalg::tree::Forest;
use linalg::{MatRef, c64};

use std::f64::consts::PI;

mod lanes;

/// Iterations per mode before giving up (numerical choice: cubic convergence needs three or
/// four from the modal-damping start of a lightly damped driveline; a mode of a tight cluster
/// needs plain steps after its deflated ones, more than ten for one mode of the 1000-body
/// chain).
const MAX_ITERATIONS: usize = 20;

/// Convergence: successive eigenvalue estimates within this relative distance (numerical
/// choice: the Rayleigh functional of a converged vector still moves by rounding, a few
/// hundred ε for the most damped mode). The eigenvalue converges cubically but the vector
/// only linearly per step, so stopping earlier would fail the residual test below, which is
/// the real check (the dense route takes over when it fails).
const CONVERGENCE_RELATIVE: f64 = 1e-13;

/// On a graded model the functional's rounding noise is larger (a stiff spring's strain from
/// two nearly equal angles carries `ε |x|` and its energy `k ε² |x|²`): the iteration also
/// stops once the steps no longer shrink and are below this (relative).
const STAGNATION_RELATIVE: f64 = 1e-9;

/// A mode whose undamped eigenvalue is at least [`CLUSTER_RELATIVE_GAP`] from its
/// neighbours tries the residual test once a step is this small (relative): the two-sided
/// Rayleigh iteration converges cubically with a constant of about the squared inverse gap,
/// so the eigenvalue's error is then ~`step³/gap² ≤ 1e-18` (numerical choice). Inside a
/// cluster the convergence is slower and only the full [`CONVERGENCE_RELATIVE`] counts: the
/// normwise residual test alone let real parts 1e-4 off through there (measured on the
/// 1000-body chain).
const ISOLATED_TRY_RELATIVE: f64 = 1e-8;

/// Entries above this are scaled down during a solve (far below overflow, far above any
/// value a solve of a well-posed system produces).
const RESCALE_ABOVE: f64 = 1e150;

/// `|d|²` strictly between these is computed without overflow or harmful underflow and its
/// reciprocal is a normal number, so `1/d = conj(d)/|d|²` takes one division; outside
/// (far beyond any pivot of a driveline in SI units), a scaled form.
const SAFE_SQUARE_LOW: f64 = 1e-290;
/// See [`SAFE_SQUARE_LOW`].
const SAFE_SQUARE_HIGH: f64 = 1e290;

/// The modulus `|z|` by [`linalg::hypot`]: `num_complex`'s `norm` is the library `hypot`
/// everywhere, a call that was 5 % of `damped_19` (the iteration takes moduli per mode per
/// step).
fn modulus(z: c64) -> f64 {
    linalg::hypot(z.re, z.im)
}

/// Magnitude `|re| + |im|`: within a factor √2 of the modulus and free of square roots, for
/// norms that only scale and compare.
fn l1(z: c64) -> f64 {
    z.re.abs() + z.im.abs()
}

/// Accept `(s, x)` when `‖Q(s) x‖₁ ≤ RESIDUAL_FACTOR · n ε (|s|²‖M‖ + |s|‖C‖ + ‖K‖) ‖x‖₁`,
/// a backward error of a few rounding units (numerical choice, as for the undamped route).
const RESIDUAL_FACTOR: f64 = 16.0;

/// Two refined modes with eigenvalues this close and complex MAC above [`SAME_VECTOR_MAC`]
/// converged to one eigenpair: the result is refused (the dense route takes over).
const SAME_EIGENVALUE_RELATIVE: f64 = 1e-6;

/// See [`SAME_EIGENVALUE_RELATIVE`]: parallel to rounding (two independent vectors of a
/// repeated eigenvalue are never that close).
const SAME_VECTOR_MAC: f64 = 1.0 - 1e-8;

/// One spring or damper term: `(coefficient, (i, a), (j, b))`, strain `a xᵢ + b xⱼ` (`b = 0`
/// and `j = i` for ground).
type Term = (f64, (usize, f64), (usize, f64));

/// An accepted eigenpair `(s_k, x_k)` of a cluster in the form [`TreeQep::deflate`] uses:
/// `(x_k, a, b)` with `a = (C + s_k M) x_k / τ`, `b = M x_k / τ`, `τ = x_kᵀ(C + 2 s_k M)x_k`,
/// so that the component of `x` along `x_k` at the shift `s` is `aᵀx + s bᵀx`.
type Accepted<'a> = (&'a [c64], &'a [c64], &'a [c64]);

/// The vectors `(a, b)` of [`Accepted`] for the eigenpair `(s_k, x_k)`, computed once per
/// mode; `None` if `τ` vanishes.
type Deflator = Option<(Vec<c64>, Vec<c64>)>;

/// `Q(s) = s² M + s C + K` along a forest, kept as its physical terms: per body its inertia
/// and what ties it to ground, per edge the spring and damper to its parent. The elimination
/// then combines a subtree with its edge in series, `w b² Z / (Z + w a²)`, and never forms
/// the difference of two large matrix entries that a stiff spring would cancel.
struct TreeQep {
    n: usize,
    /// `(vertex, parent)` in elimination order; a root is its own parent.
    steps: Vec<(usize, usize)>,
    mass: Vec<f64>,
    /// Ground spring and damper per body (`Σ k a²`, `Σ c a²`).
    ground: Vec<(f64, f64)>,
    /// Per vertex, its edge to the parent: spring, damper, own and parent's coefficient.
    edge: Vec<(f64, f64, f64, f64)>,
    norms: (f64, f64, f64),
    /// The springs and dampers themselves, for products and quadratic forms.
    springs: Terms,
    dampers: Terms,
}

/// Springs or dampers as [`Term`]s, those to ground (`b = 0`) first: their strain is `a xᵢ`
/// alone, without a product by zero in every form and product of every step (17 of the
/// 19-body car's 19 dampers and 4 of its 22 springs).
struct Terms {
    list: Vec<Term>,
    ground: usize,
}

impl Terms {
    /// The terms of `list`, those to ground first, each group in its own order.
    fn of(list: &[driveline::Spring]) -> Self {
        let term = |s: &driveline::Spring| -> Term { (s.coefficient, s.first, s.second.unwrap_or((s.first.0, 0.0))) };
        let mut terms: Vec<Term> = Vec::with_capacity(list.len());
        terms.extend(list.iter().map(term).filter(|t| t.2.1 == 0.0));
        let ground = terms.len();
        terms.extend(list.iter().map(term).filter(|t| t.2.1 != 0.0));
        Self { list: terms, ground }
    }

    /// Every term.
    fn all(&self) -> &[Term] {
        &self.list
    }

    /// The terms to ground: strain `a xᵢ`.
    fn ground(&self) -> &[Term] {
        &self.list[..self.ground]
    }

    /// The terms between two bodies: strain `a xᵢ + b xⱼ`, `b ≠ 0`.
    fn pairs(&self) -> &[Term] {
        &self.list[self.ground..]
    }
}

impl TreeQep {
    /// `along`: the forest of the springs' pairs that the undamped route eliminated along
    /// ([`linalg::SymmetricDefiniteEigen::forest`]), if any.
    fn new(asm: &Assembly, along: Option<&Forest>) -> Option<Self> {
        let n = asm.len();
        let (springs, dampers) = (Terms::of(asm.springs()), Terms::of(asm.dampers()));
        // The undamped route's forest serves when every damper joins a pair of bodies it
        // already joins: the pairs of springs and dampers are then the springs' own, and that
        // forest is the one `from_edges` builds from them (ascending, each once), so the
        // elimination is the same; building it again was 2 % of `damped_19` (its edge list,
        // sort and `from_edges`: 7.8k of 337k instructions).
        let joined = |f: &Forest, (i, j): (usize, usize)| f.parent(i) == Some(j) || f.parent(j) == Some(i);
        let shared = along.filter(|f| f.len() == n && dampers.pairs().iter().all(|t| joined(f, (t.1.0, t.2.0))));
        let built;
        let forest = match shared {
            Some(forest) => forest,
            None => {
                // Sized first: vectors filled from filters, grown push by push, were a fifth
                // of `damped_19`'s allocations.
                let mut edges: Vec<(usize, usize)> = Vec::with_capacity(springs.all().len() + dampers.all().len());
                edges.extend(
                    springs.pairs().iter().chain(dampers.pairs()).map(|t| (t.1.0.min(t.2.0), t.1.0.max(t.2.0))),
                );
                edges.sort_unstable();
                edges.dedup();
                built = Forest::from_edges(n, &edges)?;
                &built
            }
        };
        let steps: Vec<(usize, usize)> = forest.order().iter().map(|&v| (v, forest.parent(v).unwrap_or(v))).collect();
        let mut ground = vec![(0.0, 0.0); n];
        // (k, c, a, b) per child vertex; the coefficients are fixed by the first term seen.
        let mut edge: Vec<Option<(f64, f64, f64, f64)>> = vec![None; n];
        for (is_damper, list) in [(false, &springs), (true, &dampers)] {
            for &(value, (i, a), (j, b)) in list.all() {
                if b == 0.0 {
                    let g = &mut ground[i];
                    if is_damper {
                        g.1 += value * a * a
                    } else {
                        g.0 += value * a * a
                    }
                    continue;
                }
                // Orient: the child's coefficient first.
                let (child, own, other) = if forest.parent(i) == Some(j) { (i, a, b) } else { (j, b, a) };
                let e = edge[child].get_or_insert((0.0, 0.0, own, other));
                // A second term on the same edge must strain it the same way (up to a factor).
                let factor = own / e.2;
                if (other - factor * e.3).abs() > 4.0 * f64::EPSILON * (factor * e.3).abs() {
                    return None;
                }
                if is_damper { e.1 += value * factor * factor } else { e.0 += value * factor * factor }
            }
        }
        let norm1 = |list: &[Term]| list.iter().map(|t| t.0 * (t.1.1.abs() + t.2.1.abs()).powi(2)).fold(0.0, f64::max);
        Some(Self {
            n,
            steps,
            mass: asm.inertias().to_vec(),
            ground,
            edge: edge.into_iter().map(|e| e.unwrap_or((0.0, 0.0, 1.0, 0.0))).collect(),
            norms: (asm.inertias().iter().copied().fold(0.0, f64::max), norm1(dampers.all()), norm1(springs.all())),
            springs,
            dampers,
        })
    }

    /// `(xᵀMx, xᵀCx, xᵀKx)`, bilinear (no conjugation), summed over bodies, dampers and
    /// springs.
    fn forms(&self, x: &[c64]) -> (c64, c64, c64) {
        let zero = c64::new(0.0, 0.0);
        let m = self.mass.iter().zip(x).fold(zero, |acc, (&j, &xi)| acc + xi * xi * j);
        let energy = |terms: &Terms| {
            let ground = terms.ground().iter().fold(zero, |acc, &(k, (i, a), _)| {
                let strain = x[i] * a;
                acc + strain * strain * k
            });
            terms.pairs().iter().fold(ground, |acc, &(k, (i, a), (j, b))| {
                let strain = x[i] * a + x[j] * b;
                acc + strain * strain * k
            })
        };
        (m, energy(&self.dampers), energy(&self.springs))
    }

    /// `xᵀ C x` of a real vector (an undamped shape), summed over the dampers.
    fn damping_form(&self, x: &[f64]) -> f64 {
        let ground = self.dampers.ground().iter().fold(0.0, |acc, &(k, (i, a), _)| {
            let strain = x[i] * a;
            acc + strain * strain * k
        });
        self.dampers.pairs().iter().fold(ground, |acc, &(k, (i, a), (j, b))| {
            let strain = x[i] * a + x[j] * b;
            acc + strain * strain * k
        })
    }

    /// The residual test: `‖Q(s) x‖₁ ≤ RESIDUAL_FACTOR · n ε (|s|²‖M‖ + |s|‖C‖ + ‖K‖) ‖x‖₁`
    /// (`r` is scratch).
    fn residual_small(&self, s: c64, x: &[c64], r: &mut [c64]) -> bool {
        self.apply(s * s, s, 1.0, x, r);
        let residual: f64 = r.iter().map(|&v| l1(v)).sum();
        let x_norm: f64 = x.iter().map(|&v| l1(v)).sum();
        self.residual_passes(s, residual, x_norm)
    }

    /// The bound of [`Self::residual_small`] for `‖Q(s) x‖₁ = residual`, `‖x‖₁ = x_norm`.
    fn residual_passes(&self, s: c64, residual: f64, x_norm: f64) -> bool {
        let scale = s.norm_sqr() * self.norms.0 + modulus(s) * self.norms.1 + self.norms.2;
        residual <= RESIDUAL_FACTOR * self.n as f64 * f64::EPSILON * scale * x_norm
    }

    /// `(uᵀMv, uᵀCv)`, bilinear.
    fn cross(&self, u: &[c64], v: &[c64]) -> (c64, c64) {
        let zero = c64::new(0.0, 0.0);
        let m = self.mass.iter().zip(u.iter().zip(v)).fold(zero, |acc, (&j, (&a, &b))| acc + a * b * j);
        let ground = self.dampers.ground().iter().fold(zero, |acc, &(d, (i, a), _)| acc + (u[i] * a) * (v[i] * a) * d);
        let c = self
            .dampers
            .pairs()
            .iter()
            .fold(ground, |acc, &(d, (i, a), (j, b))| acc + (u[i] * a + u[j] * b) * (v[i] * a + v[j] * b) * d);
        (m, c)
    }

    /// Removes from `x` its components along the accepted eigenpairs `(s_k, x_k)` of its
    /// cluster in the indefinite inner product of the linearization, in which eigenvectors of
    /// distinct eigenvalues are orthogonal: `x_kᵀ (C + (s_k + s_j) M) x_j = 0`. The QEP's
    /// counterpart of Gram–Schmidt within a cluster of inverse iteration: without it two
    /// starts in a tight cluster run to the same eigenvector. Each accepted pair comes as its
    /// [`Accepted`] vectors, normalised by its own nonzero `x_kᵀ (C + 2 s_k M) x_k`.
    fn deflate(&self, x: &mut [c64], s: c64, accepted: &[Accepted<'_>]) {
        let zero = c64::new(0.0, 0.0);
        for &(xk, a, b) in accepted {
            let (ax, bx) =
                a.iter().zip(b).zip(x.iter()).fold((zero, zero), |(p, q), ((a, b), x)| (p + a * x, q + b * x));
            let factor = ax + s * bx;
            x.iter_mut().zip(xk).for_each(|(v, &w)| *v -= factor * w);
        }
    }

    /// The [`Deflator`] of the eigenpair `(sk, x)`.
    fn deflator(&self, sk: c64, x: &[c64]) -> Deflator {
        let (m, c) = self.cross(x, x);
        let scale = c + m * (sk * 2.0);
        if scale.norm_sqr() == 0.0 {
            return None;
        }
        let zero = c64::new(0.0, 0.0);
        let mut a = vec![zero; self.n];
        self.apply(sk, c64::new(1.0, 0.0), 0.0, x, &mut a);
        let inverse = scale.inv();
        a.iter_mut().for_each(|v| *v *= inverse);
        let b = x.iter().zip(&self.mass).map(|(v, &j)| v * (inverse * j)).collect();
        Some((a, b))
    }

    /// `y = (α M + β C + γ K) x`.
    fn apply(&self, alpha: c64, beta: c64, gamma: f64, x: &[c64], y: &mut [c64]) {
        for v in 0..self.n {
            y[v] = x[v] * alpha * self.mass[v];
        }
        for (factor, terms) in [(beta, &self.dampers), (c64::new(gamma, 0.0), &self.springs)] {
            if factor == c64::new(0.0, 0.0) {
                continue;
            }
            for &(k, (i, a), _) in terms.ground() {
                let force = (x[i] * a) * factor * k;
                y[i] += force * a;
            }
            for &(k, (i, a), (j, b)) in terms.pairs() {
                let force = (x[i] * a + x[j] * b) * factor * k;
                y[i] += force * a;
                y[j] += force * b;
            }
        }
    }

    /// Solves `Q(s) y = r` in place by elimination along the forest, in series form; a pivot
    /// that vanishes (the shift is an eigenvalue to working precision) is raised to
    /// `ε`-level, which is what inverse iteration wants. `pivots` (the reciprocal pivots) and
    /// `z` are scratch.
    fn solve(&self, s: c64, r: &mut [c64], pivots: &mut [c64], z: &mut [c64]) {
        let s2 = s * s;
        for v in 0..self.n {
            let (k, c) = self.ground[v];
            z[v] = s2 * self.mass[v] + s * c + k;
        }
        // A pivot is "zero" against the size of the terms it sums, not against the stiffest
        // spring of the driveline (which would swamp every ordinary pivot of a graded model).
        // Sizes are `|re| + |im|` (no square root; within √2 of the modulus, which an
        // ε-level floor does not care about). `pivots` keeps the reciprocals: one real
        // division per vertex instead of two complex ones.
        let inverse_guarded = |d: c64, size: f64| {
            let floor = f64::EPSILON * size;
            let d = if l1(d) < floor { c64::new(floor, 0.0) } else { d };
            let square = d.norm_sqr();
            if square > SAFE_SQUARE_LOW && square < SAFE_SQUARE_HIGH {
                // 1/d = conj(d) / |d|²: one division.
                return d.conj() * (1.0 / square);
            }
            // 1/d = conj(e) / (|e|² · |d|₁) with e = d / |d|₁: no overflow or underflow of |d|².
            let inverse_size = 1.0 / l1(d);
            let e = d * inverse_size;
            e.conj() * (inverse_size / e.norm_sqr())
        };
        for &(v, p) in &self.steps {
            let (k, c, a, b) = self.edge[v];
            if v == p {
                pivots[v] = inverse_guarded(z[v], l1(z[v]).max(f64::MIN_POSITIVE));
                continue;
            }
            let w = s * c + k;
            let inverse = inverse_guarded(z[v] + w * (a * a), (l1(z[v]) + l1(w) * a * a).max(f64::MIN_POSITIVE));
            pivots[v] = inverse;
            // The subtree below v in series with its edge, seen from p.
            let wi = w * inverse;
            z[p] += wi * (b * b) * z[v];
            r[p] -= wi * (a * b) * r[v];
            // Near an eigenvalue the eliminated right-hand side grows level by level (that is
            // the wanted solution's size); inverse iteration needs its direction only, so it
            // is scaled down before it can overflow.
            if l1(r[p]) > RESCALE_ABOVE {
                r.iter_mut().for_each(|x| *x *= 1.0 / RESCALE_ABOVE);
            }
        }
        for &(v, p) in self.steps.iter().rev() {
            if v == p {
                r[v] *= pivots[v];
            } else {
                let (k, c, a, b) = self.edge[v];
                let w = s * c + k;
                r[v] = (r[v] - w * (a * b) * r[p]) * pivots[v];
            }
            if l1(r[v]) > RESCALE_ABOVE {
                r.iter_mut().for_each(|x| *x *= 1.0 / RESCALE_ABOVE);
            }
        }
    }
}

/// The root of `m s² + c s + k = 0` nearest `near`.
fn nearest_root(m: c64, c: c64, k: c64, near: c64) -> c64 {
    let disc = principal_sqrt(c * c - m * k * 4.0);
    // The larger-magnitude root first (no cancellation), the other from the product k/m.
    let q = if (c.conj() * disc).re >= 0.0 { -(c + disc) * 0.5 } else { -(c - disc) * 0.5 };
    let (r1, r2) = (q / m, k / q);
    if (r1 - near).norm_sqr() <= (r2 - near).norm_sqr() { r1 } else { r2 }
}

/// The principal square root of `z` (`Re ≥ 0`; on the negative real axis the sign of
/// `Im z`), algebraically: `t = √((|a| + |z|)/2)` for `z = a + ib`, then `(t, b/2t)` for
/// `a ≥ 0` and `(|b|/2t, ±t)` otherwise, no cancellation in either (Kahan 1987, "Branch
/// cuts for complex elementary functions"). `num_complex`'s `sqrt` goes through the polar
/// form — `atan2`, `sin`, `cos` — at several times the cost, and this runs for every mode at
/// every step (measured: `damped_19` 38.4 → 36.4 µs). Where `|z|` is beyond
/// [`SQRT_RANGE`] the polar form, which cannot overflow, is used.
fn principal_sqrt(z: c64) -> c64 {
    let (a, b) = (z.re, z.im);
    let size = modulus(z);
    if !(size > SQRT_RANGE.0 && size < SQRT_RANGE.1) {
        return if size == 0.0 { c64::new(0.0, b) } else { z.sqrt() };
    }
    let t = ((a.abs() + size) * 0.5).sqrt();
    if a >= 0.0 { c64::new(t, b / (2.0 * t)) } else { c64::new(b.abs() / (2.0 * t), t.copysign(b)) }
}

/// `|z|` strictly between these keeps `(|a| + |z|)/2` a normal number in [`principal_sqrt`]
/// (far beyond the discriminant of any driveline in SI units).
const SQRT_RANGE: (f64, f64) = (1e-300, 1e300);

/// Damped modes refined from the undamped `(eigenvalues, shapes)`, one per mode (`None` for a
/// mode that failed its checks), or `None` altogether when the pattern is not a forest.
/// `forest`: the undamped route's forest of the springs, if it has one (see [`TreeQep::new`]).
pub(crate) fn refine(
    asm: &Assembly,
    eigenvalues: &[f64],
    shapes: MatRef<'_, f64>,
    forest: Option<&Forest>,
) -> Option<Vec<Option<DampedMode>>> {
    if asm.dampers().is_empty() {
        // No damping at all: every damped mode is its undamped one, ζ = 0, exactly.
        return Some(
            eigenvalues
                .iter()
                .map(|&l| {
                    Some(DampedMode {
                        frequency_hz: l.sqrt() / (2.0 * PI),
                        damping_ratio: (l > 0.0).then_some(0.0),
                        eigenvalue: c64::new(0.0, l.sqrt()),
                    })
                })
                .collect(),
        );
    }
    let q = TreeQep::new(asm, forest)?;
    let n = q.n;
    let mut out: Vec<Option<DampedMode>> = Vec::with_capacity(n);
    // For the scalar iterations (a rerun, or a pivot beyond the lanes' range), which most
    // models never need: made at the first.
    let mut scratch: Option<Scratch> = None;
    let starts = cluster_starts(&q, eigenvalues, shapes)?;
    let mut deflators: Vec<Option<Deflator>> = Vec::with_capacity(n);
    let mut by_frequency = ByFrequency(Vec::with_capacity(n));
    let start = |mode: usize| start_of(&q, &starts, eigenvalues, shapes, mode);
    let load = |mode: usize, x: &mut [c64]| start_into(&q, &starts, eigenvalues, shapes, mode, x);
    let isolated = |mode: usize| {
        let lambda = eigenvalues[mode];
        [mode.checked_sub(1), Some(mode + 1)].iter().all(|&other| {
            other
                .and_then(|o| eigenvalues.get(o))
                .is_none_or(|&l| (l - lambda).abs() > CLUSTER_RELATIVE_GAP * lambda.max(l))
        })
    };
    // Every mode's plain iteration, many modes side by side (`lanes`); the deflated reruns
    // below stay one by one.
    let mut jobs: Vec<usize> = Vec::with_capacity(eigenvalues.len());
    jobs.extend((0..eigenvalues.len()).filter(|&m| eigenvalues[m] != 0.0));
    let job_isolated: Vec<bool> = jobs.iter().map(|&m| isolated(m)).collect();
    let mut vectors = Vectors::new(n, eigenvalues.len());
    let mut plain = q.iterate_many(&job_isolated, &|i, x| load(jobs[i], x), &mut vectors.store).into_iter();
    // Each vector's sizes once, for the repeat check and the index.
    let with_sizes = |r: Option<(c64, Vec<c64>)>| {
        r.map(|(s, x)| {
            let sizes = Sizes::of(&x);
            (s, x, sizes)
        })
    };
    let mut job = 0;
    let mut cluster_first = 0;
    for (mode, &lambda) in eigenvalues.iter().enumerate() {
        if mode > 0 && lambda - eigenvalues[mode - 1] > DEFLATION_RELATIVE_GAP * lambda {
            cluster_first = mode;
        }
        if lambda == 0.0 {
            out.push(Some(DampedMode { frequency_hz: 0.0, damping_ratio: None, eigenvalue: c64::new(0.0, 0.0) }));
            continue;
        }
        // This mode's slot in the store: where the lanes left its vector.
        let slot = job;
        job += 1;
        let mut result = match plain.next().flatten() {
            Some(result) => result.map(|(s, sizes)| (s, Candidate::Stored(slot), sizes)),
            // A pivot beyond the lanes' fast reciprocal: the scalar iteration.
            None => {
                let (x, s) = start(mode);
                with_sizes(q.iterate(x, s, &[], isolated(mode), scratch.get_or_insert_with(|| Scratch::new(n))))
                    .map(|(s, x, sizes)| (s, Candidate::Owned(x), sizes))
            }
        };
        // No two modes on one eigenvector: equal eigenvalues (two identical wheels) need
        // independent vectors. A start that ran onto an eigenpair an earlier mode already
        // holds runs again, deflated against the accepted modes of its cluster and those near
        // that eigenvalue; if it still repeats one, the mode is refused.
        if let Some(s1) = result
            .as_ref()
            .filter(|(s, x, sizes)| by_frequency.duplicate_of(&out, &vectors, *s, vectors.of(x), *sizes).is_some())
            .map(|r| r.0)
        {
            // The repeated mode, within `SAME_EIGENVALUE_RELATIVE` of `s1`, is among these.
            let near = (0..mode).filter(|&i| {
                out[i].is_some_and(|d| (d.eigenvalue - s1).norm_sqr() <= DEFLATION_RELATIVE_GAP.powi(2) * s1.norm_sqr())
            });
            let accepted = q.accepted(&out, &vectors, &mut deflators, (cluster_first..mode).chain(near));
            let (x, s) = start(mode);
            result = with_sizes(q.iterate(x, s, &accepted, false, scratch.get_or_insert_with(|| Scratch::new(n))))
                .filter(|(s2, x2, sizes)| by_frequency.duplicate_of(&out, &vectors, *s2, x2, *sizes).is_none())
                .map(|(s, x, sizes)| (s, Candidate::Owned(x), sizes));
        }
        match result {
            Some((s, x, sizes)) => {
                by_frequency.insert(s, mode, sizes);
                out.push(Some(DampedMode {
                    frequency_hz: s.im / (2.0 * PI),
                    damping_ratio: Some(-s.re / modulus(s)),
                    eigenvalue: s,
                }));
                vectors.keep(mode, slot, x);
            }
            None => out.push(None),
        }
    }
    Some(out)
}

/// Mode `mode`'s start: its cluster's Ritz pair, or for an isolated mode its undamped
/// shape with the root of `φᵀQ(s)φ = 0` nearest `iω` (modal damping).
fn start_of(q: &TreeQep, starts: &[Option<Start>], eigenvalues: &[f64], shapes: MatRef<'_, f64>, mode: usize) -> Start {
    let mut x = vec![c64::new(0.0, 0.0); q.n];
    let s = start_into(q, starts, eigenvalues, shapes, mode, &mut x).value();
    (x, s)
}

/// A start's eigenvalue: given (a cluster's Ritz value), or the root of `s² + c s + k = 0`
/// (an M-normalised shape's modal damping) nearest `near` still to be taken — the lanes take the roots of the starts they load
/// together ([`lanes`]'s `nearest_roots`, bit for bit [`nearest_root`]).
#[derive(Clone, Copy)]
enum StartValue {
    Given(c64),
    Nearest { c: c64, k: c64, near: c64 },
}

impl StartValue {
    fn value(self) -> c64 {
        match self {
            Self::Given(s) => s,
            Self::Nearest { c, k, near } => nearest_root(c64::new(1.0, 0.0), c, k, near),
        }
    }
}

/// [`start_of`] with the vector written to `x` (`n` entries) and the eigenvalue as a
/// [`StartValue`]: the lanes load every mode's start through one buffer (a vector allocated
/// per start was 19 of the ~185 allocations of `damped_19`).
fn start_into(
    q: &TreeQep,
    starts: &[Option<Start>],
    eigenvalues: &[f64],
    shapes: MatRef<'_, f64>,
    mode: usize,
    x: &mut [c64],
) -> StartValue {
    match &starts[mode] {
        Some((start, s)) => {
            x.copy_from_slice(start);
            StartValue::Given(*s)
        }
        None => {
            let column = shapes.col(mode);
            let gathered: Vec<f64>;
            let shape = match column.try_as_col_major() {
                Some(contiguous) => contiguous.as_slice(),
                None => {
                    gathered = column.iter().copied().collect();
                    &gathered
                }
            };
            // The shape is M-normalised (`φᵀMφ = 1`) and `φᵀKφ` is its eigenvalue, which the
            // undamped route has to high relative accuracy — better than summing the strains
            // again, each a difference of nearly equal angles across a stiff spring: only the
            // damping form is summed (three forms per start before).
            x.iter_mut().zip(shape).for_each(|(x, &p)| *x = c64::new(p, 0.0));
            let real = |v: f64| c64::new(v, 0.0);
            let (lambda, c) = (eigenvalues[mode], q.damping_form(shape));
            StartValue::Nearest { c: real(c), k: real(lambda), near: c64::new(0.0, lambda.sqrt()) }
        }
    }
}

/// The refined modes' vectors, `n` entries each in one contiguous store with a slot per
/// non-rigid mode (in mode order), where the lanes write them and a rerun's vector replaces
/// its mode's. One allocation instead of one per mode: on the 1000-body chain the thousand
/// 16 KB vectors were fresh heap pages on every solve (glibc returns the freed top of the
/// heap to the system), ~4600 page faults and 13 ms of its 104 ms.
struct Vectors {
    n: usize,
    store: Vec<c64>,
    /// Per mode, the slot of its accepted vector (`None`: rigid, or refused).
    slot: Vec<Option<usize>>,
}

impl Drop for Vectors {
    /// Keeps a small store for the thread's next solve.
    fn drop(&mut self) {
        linalg::scratch::keep(&KEPT_STORE, std::mem::take(&mut self.store));
    }
}

thread_local! {
    /// The refined vectors' store, kept for the thread's next solve (`linalg::scratch`).
    static KEPT_STORE: std::cell::Cell<Vec<c64>> = const { std::cell::Cell::new(Vec::new()) };
}

/// A refined vector before it is accepted: in its slot of the store (the lanes'), or owned (a
/// scalar run or a deflated rerun).
enum Candidate {
    Stored(usize),
    Owned(Vec<c64>),
}

impl Vectors {
    /// The store in this thread's kept one, if any (`linalg::scratch`).
    fn new(n: usize, modes: usize) -> Self {
        let mut store = linalg::scratch::take(&KEPT_STORE);
        // Not cleared: a slot is read only for a vector the lanes or `keep` wrote to it, so old
        // contents never reach a result (test `kept_work_arrays_do_not_change_a_solve`).
        store.resize(n * modes, c64::new(0.0, 0.0));
        Self { n, store, slot: Vec::with_capacity(modes) }
    }

    /// The accepted vector of `mode`, if it has one.
    fn get(&self, mode: usize) -> Option<&[c64]> {
        self.slot.get(mode).copied().flatten().map(|slot| self.at(slot))
    }

    fn at(&self, slot: usize) -> &[c64] {
        &self.store[slot * self.n..(slot + 1) * self.n]
    }

    /// The vector of a candidate.
    fn of<'a>(&'a self, candidate: &'a Candidate) -> &'a [c64] {
        match candidate {
            Candidate::Stored(slot) => self.at(*slot),
            Candidate::Owned(x) => x,
        }
    }

    /// Accepts `x` as the vector of `mode` (whose slot is `slot`).
    fn keep(&mut self, mode: usize, slot: usize, x: Candidate) {
        if let Candidate::Owned(x) = x {
            self.store[slot * self.n..(slot + 1) * self.n].copy_from_slice(&x);
        }
        self.slot.resize(mode, None);
        self.slot.push(Some(slot));
    }
}

/// Scratch vectors of one refinement.
struct Scratch {
    y: Vec<c64>,
    pivots: Vec<c64>,
    z: Vec<c64>,
    r: Vec<c64>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        let zero = c64::new(0.0, 0.0);
        Self { y: vec![zero; n], pivots: vec![zero; n], z: vec![zero; n], r: vec![zero; n] }
    }
}

/// The accepted modes' eigenvalues ordered by imaginary part, `(Im s, mode, sizes)` (the
/// vector's norm and largest entry for [`parallel`]), so that a repeat is looked for among
/// the few within [`SAME_EIGENVALUE_RELATIVE`] only (a scan over every earlier mode made the
/// 1000-body chain's check `O(n²)`, 8% of its time).
struct ByFrequency(Vec<(f64, usize, Sizes)>);

/// A vector's `‖x‖²` and the index of its (first) largest entry, for [`parallel`].
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sizes {
    norm2: f64,
    peak: usize,
}

impl Sizes {
    fn of(x: &[c64]) -> Self {
        let (mut norm2, mut peak, mut largest) = (0.0, 0, -1.0);
        for (i, v) in x.iter().enumerate() {
            let size = v.norm_sqr();
            norm2 += size;
            if size > largest {
                (peak, largest) = (i, size);
            }
        }
        Self { norm2, peak }
    }
}

/// Whether the complex MAC of `x` and `y` exceeds `threshold` (as [`mac_exceeds`]), most
/// pairs decided by two entries. If it does, `x = α* y + e` with `α* = yᴴx / ‖y‖²` and
/// `‖e‖ = ‖x‖ √(1 − MAC) < ρ = ‖x‖ √(1 − threshold)`; then `α̂ = x_k / y_k` at `y`'s largest
/// entry `k` is within `ρ / |y_k|` of `α*`, and at any `j`, `|x_j − α̂ y_j| ≤ |e_j| +
/// |α* − α̂| |y_j| < 2ρ` (as `|y_j| ≤ |y_k|`). So a miss of `2ρ` or more at `x`'s own largest
/// entry proves the MAC below the threshold; otherwise the sum decides. (On the 1000-body
/// chain, 10 725 pairs of one damped solve are close in eigenvalue — its clusters of 29 —
/// and the filter leaves 567 to the sum: 9.8 → 7.3 ms per solve, the rest reading each new
/// vector's sizes.)
fn parallel(x: &[c64], y: &[c64], (xs, ys): (Sizes, Sizes), threshold: f64) -> bool {
    let (k, j) = (ys.peak, xs.peak);
    if y[k].norm_sqr() > 0.0 {
        let alpha = x[k] / y[k];
        let miss = modulus(x[j] - alpha * y[j]);
        // A relative margin of 1e-6 for the rounding of `α̂` and the miss.
        let rho = (xs.norm2 * (1.0 - threshold)).sqrt();
        if miss > 2.0 * rho * (1.0 + 1e-6) {
            return false;
        }
    }
    mac_exceeds(x, y, (xs.norm2, ys.norm2), threshold)
}

impl ByFrequency {
    fn insert(&mut self, s: c64, mode: usize, sizes: Sizes) {
        let at = self.0.partition_point(|&(im, _, _)| im < s.im);
        self.0.insert(at, (s.im, mode, sizes));
    }

    /// The earlier mode whose eigenpair `(s, x)` repeats (eigenvalue within
    /// [`SAME_EIGENVALUE_RELATIVE`] and complex MAC above [`SAME_VECTOR_MAC`]), if any;
    /// `x_sizes` is `Sizes::of(x)`.
    fn duplicate_of(
        &self,
        out: &[Option<DampedMode>],
        vectors: &Vectors,
        s: c64,
        x: &[c64],
        x_sizes: Sizes,
    ) -> Option<usize> {
        // |a − s| ≤ r |a| implies |a| ≤ |s| / (1 − r), so |Im a − Im s| ≤ r |s| / (1 − r).
        let r = SAME_EIGENVALUE_RELATIVE;
        let window = r * modulus(s) / (1.0 - r);
        let from = self.0.partition_point(|&(im, _, _)| im < s.im - window);
        self.0[from..].iter().take_while(|&&(im, _, _)| im <= s.im + window).find_map(|&(_, i, sizes)| {
            out[i]
                .is_some_and(|d| {
                    let a = d.eigenvalue;
                    a.norm_sqr() > 0.0
                        && (a - s).norm_sqr() <= r.powi(2) * a.norm_sqr()
                        && vectors.get(i).is_some_and(|y| parallel(x, y, (x_sizes, sizes), SAME_VECTOR_MAC))
                })
                .then_some(i)
        })
    }
}

impl TreeQep {
    /// The accepted eigenpairs of the modes `indices` (those that have one), for deflation;
    /// each mode's [`Deflator`] is computed the first time it is asked for.
    fn accepted<'a>(
        &self,
        out: &[Option<DampedMode>],
        vectors: &'a Vectors,
        deflators: &'a mut Vec<Option<Deflator>>,
        indices: impl Iterator<Item = usize> + Clone,
    ) -> Vec<Accepted<'a>> {
        deflators.resize(out.len(), None);
        for k in indices.clone() {
            if deflators[k].is_none()
                && let (Some(sk), Some(x)) = (out[k].map(|d| d.eigenvalue), vectors.get(k))
            {
                deflators[k] = Some(self.deflator(sk, x));
            }
        }
        let deflators: &'a [Option<Deflator>] = deflators;
        indices
            .filter_map(|k| {
                let (a, b) = deflators[k].as_ref()?.as_ref()?;
                Some((vectors.get(k)?, a.as_slice(), b.as_slice()))
            })
            .collect()
    }

    /// Two-sided Rayleigh-quotient iteration from `(x, s)`, deflated against `accepted`;
    /// `Some((s, x))` if it ends on an eigenpair that passes the checks (finite, in the upper
    /// half-plane, passive, residual at rounding level).
    fn iterate(
        &self,
        mut x: Vec<c64>,
        mut s: c64,
        accepted: &[Accepted<'_>],
        isolated: bool,
        w: &mut Scratch,
    ) -> Option<(c64, Vec<c64>)> {
        let mut previous_step = f64::INFINITY;
        // Deflation keeps the iteration off the cluster's accepted eigenvectors, but subtracts
        // their own rounding errors; once converged, plain steps at the converged shift
        // (which amplify this mode over its neighbours by their relative distance to it)
        // bring the residual back to rounding level.
        let mut deflating = !accepted.is_empty();
        let mut certified = false;
        for _ in 0..MAX_ITERATIONS {
            // y = Q'(s) x = (2s M + C) x, then x ← Q(s)⁻¹ y normalised.
            self.apply(s * 2.0, c64::new(1.0, 0.0), 0.0, &x, &mut w.y);
            self.solve(s, &mut w.y, &mut w.pivots, &mut w.z);
            if deflating {
                self.deflate(&mut w.y, s, accepted);
            }
            let norm = w.y.iter().map(|&v| l1(v)).sum::<f64>();
            if !(norm.is_finite() && norm > 0.0) {
                return None;
            }
            // A fixed phase: the entry of largest magnitude real and positive.
            let big =
                w.y.iter().copied().fold(c64::new(0.0, 0.0), |a, v| if v.norm_sqr() > a.norm_sqr() { v } else { a });
            let phase = big.conj() / (modulus(big) * norm);
            x.iter_mut().zip(&w.y).for_each(|(xi, yi)| *xi = yi * phase);
            let (m, c, k) = self.forms(&x);
            let next = nearest_root(m, c, k, s);
            let (done, try_residual) = step_outcome(s, next, &mut previous_step, isolated);
            s = next;
            if done && deflating {
                deflating = false;
            } else if try_residual && self.residual_small(s, &x, &mut w.r) {
                // Certified. (A converged shift with a failing residual is a vector still mixed
                // within a tight cluster, whose Rayleigh functional barely moves: plain steps
                // go on separating it.) An isolated mode converges cubically, so once its step
                // is below ISOLATED_TRY_RELATIVE the functional is already far more accurate
                // than the step and the residual is tried without one more solve.
                certified = true;
                break;
            }
        }
        // The residual is the certificate: an iteration that ran out of steps still counts if
        // it ended on an eigenpair; one that cycles does not pass it. No MAC test against the
        // undamped shape: near-repeated modes (identical branches) mix under damping and
        // legitimately rotate within their cluster.
        (acceptable(s) && (certified || self.residual_small(s, &x, &mut w.r))).then_some((s, x))
    }
}

/// One step of the Rayleigh iteration from `s` to `next`: whether it has converged (a step
/// below [`CONVERGENCE_RELATIVE`], or below [`STAGNATION_RELATIVE`] and no longer shrinking)
/// and whether the residual test is worth trying (converged, or an `isolated` mode's step
/// below [`ISOLATED_TRY_RELATIVE`]); `previous_step` becomes this step.
fn step_outcome(s: c64, next: c64, previous_step: &mut f64, isolated: bool) -> (bool, bool) {
    // Squared moduli: no square root in the loop.
    let (step, size) = ((next - s).norm_sqr(), next.norm_sqr());
    let done = step <= CONVERGENCE_RELATIVE.powi(2) * size
        || (step <= STAGNATION_RELATIVE.powi(2) * size && step >= 0.25 * *previous_step);
    *previous_step = step;
    (done, done || (isolated && step <= ISOLATED_TRY_RELATIVE.powi(2) * size))
}

/// Whether a converged `s` is an eigenvalue of this problem: in the upper half-plane and, a
/// passive driveline (C positive semi-definite) having no growing mode, `Re s ≤ 0` to the
/// iteration's accuracy.
fn acceptable(s: c64) -> bool {
    s.im > 0.0 && s.re <= CONVERGENCE_RELATIVE * modulus(s)
}

/// Modes whose undamped eigenvalues are closer than this (relative) are deflated against each
/// other during refinement ([`TreeQep::deflate`]; numerical choice, as the undamped band
/// route's cluster gap: beyond it inverse iteration separates them on its own).
const DEFLATION_RELATIVE_GAP: f64 = 1e-3;

/// A start for one mode's iteration: vector and eigenvalue.
type Start = (Vec<c64>, c64);

/// Undamped modes closer than this (relative) start from the damped Ritz pairs of their
/// cluster instead of from themselves: damping mixes near-equal modes (identical branches),
/// and separate starts from the undamped shapes could run to the same damped mode (numerical
/// choice, far wider than the mixing a light damping causes).
const CLUSTER_RELATIVE_GAP: f64 = 1e-3;

/// Eigenvalues this close are one repeated eigenvalue (as in `crate::REPEATED_EIGENVALUE_RELATIVE_GAP`).
const REPEATED_RELATIVE_GAP: f64 = crate::REPEATED_EIGENVALUE_RELATIVE_GAP;

/// Start vectors and eigenvalues for the modes in clusters: the quadratic problem projected
/// on the cluster's undamped shapes `V` (`VᵀMV = I`, `VᵀKV = diag λ`, `VᵀCV` from the
/// dampers), solved densely in first-order form (`2c × 2c`), its upper-half-plane Ritz pairs
/// `(s, V y)` assigned to the cluster's modes in ascending `Im s`. `None` per isolated mode.
fn cluster_starts(q: &TreeQep, eigenvalues: &[f64], shapes: MatRef<'_, f64>) -> Option<Vec<Option<Start>>> {
    let n_modes = eigenvalues.len();
    let mut starts = vec![None; n_modes];
    let mut start = 0;
    while start < n_modes {
        let mut end = start + 1;
        while end < n_modes
            && eigenvalues[end - 1] > 0.0
            && (eigenvalues[end] / eigenvalues[end - 1] - 1.0) <= CLUSTER_RELATIVE_GAP
        {
            end += 1;
        }
        let c = end - start;
        // An exactly repeated eigenvalue (symmetric branches) keeps its localised undamped
        // shapes as starts: damping that respects the symmetry cannot mix them. Repeated
        // means one value as the undamped modes report it (a group within the values' own
        // accuracy comes out as one mean).
        let repeated = eigenvalues[start..end].windows(2).all(|w| w[1] == w[0]);
        if c > 1 && eigenvalues[start] > 0.0 && !repeated {
            let col = |p: usize| shapes.col(start + p);
            // `Vᵀ T V` for the terms `T = Σ k g gᵀ` (dampers or springs), as one product
            // `Gᵀ (D G)` of their strains `G` (terms × c): a triple loop over the dampers cost
            // the 1000-body chain 8 % of its damped modes.
            let projected = |terms: &[Term]| {
                let strain = |p: usize, t: &Term| {
                    let v = col(p);
                    t.1.1 * v[t.1.0] + t.2.1 * v[t.2.0]
                };
                let g = linalg::Mat::from_fn(terms.len(), c, |d, p| strain(p, &terms[d]));
                let dg = linalg::Mat::from_fn(terms.len(), c, |d, p| terms[d].0 * g[(d, p)]);
                g.transpose() * &dg
            };
            let cc = projected(q.dampers.all());
            // `VᵀKV = diag λ` for eigenvectors, but not for a group of near-equal eigenvalues
            // that the undamped modes rotated to a localised basis (distinct values within
            // `REPEATED_RELATIVE_GAP`: the 1000-body chain's 28 modes at 566 Hz within 1.4e-9,
            // distinct to their accuracy of 3e-12). Their Ritz problem takes the projected
            // stiffness itself; with `diag λ` it mixed distinct eigenvectors, and 16 of those 28
            // starts ran onto an eigenpair another mode already held (deflated reruns, 14 % of
            // that chain's damped time).
            let rotated =
                eigenvalues[start..end].windows(2).any(|w| w[1] != w[0] && w[1] / w[0] - 1.0 <= REPEATED_RELATIVE_GAP);
            let kk = rotated.then(|| projected(q.springs.all()));
            // The projected stiffness, `VᵀKV`.
            let stiffness = |i: usize, j: usize| match &kk {
                Some(kk) => kk[(i, j)],
                None if i == j => eigenvalues[start + i],
                None => 0.0,
            };
            // First-order form in `(y, s y / ω̄)`, `ω̄` the cluster's mean undamped frequency:
            // `[[0, ω̄ I], [−Λ/ω̄, −VᵀCV]]`, balanced. In `(y, s y)` the blocks are 1 and ω²
            // apart, so the QR iteration's backward error, `ε ω²`, swamps the damping terms
            // that split the cluster, and the Ritz vectors came out mixed: on the 1000-body
            // chain the starts that then ran onto another mode's eigenpair took 140 ms of
            // reruns, 35 ms balanced. Same eigenvalues; the first `c` entries of an
            // eigenvector are still `y`.
            let omega = (eigenvalues[start..end].iter().sum::<f64>() / c as f64).sqrt();
            let a = linalg::Mat::from_fn(2 * c, 2 * c, |i, j| match (i < c, j < c) {
                (true, true) => 0.0,
                (true, false) => omega * f64::from(u8::from(j - c == i)),
                (false, true) => -stiffness(i - c, j) / omega,
                (false, false) => -cc[(i - c, j - c)],
            });
            // A repeated Ritz value (identical teeth of a comb beside a mode that damping mixes
            // with them) has eigenvectors from the Schur form that are close to dependent, and
            // starts from them run onto one eigenvector, or off to another cluster once
            // deflated: its eigenspace is spanned instead by the null space of `A − μI`,
            // orthonormal. Groups of Ritz values within `REPEATED_RELATIVE_GAP`, in ascending
            // `Im s`, of the upper half-plane ones (`None`: an overdamped pair in the cluster,
            // which the dense route handles).
            let groups = |values: &[c64]| {
                let mut upper: Vec<usize> = (0..2 * c).filter(|&i| values[i].im > 0.0).collect();
                if upper.len() != c {
                    return None;
                }
                upper.sort_by(|&x, &y| values[x].im.total_cmp(&values[y].im));
                let mut groups = Vec::new();
                let mut first = 0;
                while first < c {
                    let mu = values[upper[first]];
                    let mut last = first + 1;
                    while last < c && (values[upper[last]] - mu).norm() <= REPEATED_RELATIVE_GAP * mu.norm() {
                        last += 1;
                    }
                    groups.push(first..last);
                    first = last;
                }
                Some((upper, groups))
            };
            // A tight cluster's Ritz values usually form such groups only (the chain's 28 at
            // 566 Hz are one): the eigenvalues alone then, a third of the cost with vectors.
            let alone = if rotated { Some(linalg::general_eigenvalues(a.as_ref()).ok()?) } else { None };
            let (values, vectors) = match alone {
                Some(values) if groups(&values)?.1.iter().all(|g| g.len() > 1) => (values, None),
                _ => {
                    let (values, vectors) = linalg::general_eigen(a.as_ref()).ok()?;
                    (values, Some(vectors))
                }
            };
            let (upper, groups) = groups(&values)?;
            let mut coefficients: Vec<Vec<c64>> = upper
                .iter()
                .map(|&i| (0..c).map(|m| vectors.as_ref().map_or(c64::new(0.0, 0.0), |v| v[(m, i)])).collect())
                .collect();
            // `(A − μI)(y, z) = 0` says `z = μ y / ω̄` (first block row) and `(μ² I + μ VᵀCV +
            // VᵀKV) y = 0` (second): the null space is that of the `c × c` quadratic, whose SVD
            // costs an eighth of the `2c × 2c` one's, and its orthonormal `y` are the same
            // starts up to one common scale.
            for group in groups.into_iter().filter(|g| g.len() > 1) {
                let mu = values[upper[group.start]];
                let quadratic = linalg::Mat::from_fn(c, c, |i, j| {
                    mu * cc[(i, j)] + stiffness(i, j) + if i == j { mu * mu } else { c64::new(0.0, 0.0) }
                });
                let basis = linalg::null_space(quadratic.as_ref(), group.len()).ok()?;
                for (p, y) in coefficients[group].iter_mut().enumerate() {
                    y.iter_mut().enumerate().for_each(|(m, v)| *v = basis[(m, p)]);
                }
            }
            // The starts `V y` for every Ritz pair at once: two real products `V Re Y`, `V Im Y`
            // (a fold per entry cost the 1000-body chain a sixth of its damped time).
            let cluster = shapes.subcols(start, c);
            let re = cluster * linalg::Mat::from_fn(c, c, |m, p| coefficients[p][m].re);
            let im = cluster * linalg::Mat::from_fn(c, c, |m, p| coefficients[p][m].im);
            for (p, &i) in upper.iter().enumerate() {
                let x: Vec<c64> = re.col(p).iter().zip(im.col(p).iter()).map(|(&a, &b)| c64::new(a, b)).collect();
                starts[start + p] = Some((x, values[i]));
            }
        }
        start = end;
    }
    Some(starts)
}

/// Whether the complex MAC `|xᴴy|² / (‖x‖² ‖y‖²)` exceeds `threshold`, given `‖x‖²` and
/// `‖y‖²`. The sum stops as soon as the entries not yet summed cannot lift it there: after a
/// prefix with partial product `p` and energies `a`, `b`, Cauchy–Schwarz bounds the whole
/// product by `|p| + √((‖x‖² − a)(‖y‖² − b))`. Two different modes of a cluster (the 29
/// modes within 1e-9 of the 1000-body chain) show that after a few entries, so the check
/// against each neighbour costs `O(1)` instead of `O(n)` (it was 12 % of that chain's damped
/// modes).
fn mac_exceeds(x: &[c64], y: &[c64], (x_norm2, y_norm2): (f64, f64), threshold: f64) -> bool {
    /// Entries summed between two bound checks (numerical choice: the check costs a square root).
    const CHUNK: usize = 8;
    let wanted = threshold * x_norm2 * y_norm2;
    // A zero vector (or NaN) resembles nothing.
    if wanted.is_nan() || wanted <= 0.0 {
        return false;
    }
    let (mut dot, mut a, mut b) = (c64::new(0.0, 0.0), 0.0, 0.0);
    for (xs, ys) in x.chunks(CHUNK).zip(y.chunks(CHUNK)) {
        for (p, q) in xs.iter().zip(ys) {
            dot += p.conj() * q;
            a += p.norm_sqr();
            b += q.norm_sqr();
        }
        // A margin of 1e-12 (relative) for the sums' rounding: bail out only when clearly below.
        let rest = ((x_norm2 - a).max(0.0) * (y_norm2 - b).max(0.0)).sqrt();
        let bound = dot.norm() + rest;
        if bound * bound < wanted * (1.0 - 1e-12) {
            return false;
        }
    }
    dot.norm_sqr() > wanted
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `‖x‖²`.
    fn norm2(x: &[c64]) -> f64 {
        x.iter().map(|v| v.norm_sqr()).sum()
    }

    /// The two-entry filter of [`parallel`] never refuses a pair whose MAC exceeds the
    /// threshold: a rotated copy of `y` plus an error of norm just inside `ρ` (MAC just above
    /// the threshold) split between `y`'s largest entry and `x`'s — where it moves `α̂` and the
    /// miss most (`√2 ρ`, so a filter at `ρ` instead of `2ρ` fails here) — or spread over the
    /// vector; and it decides exactly as the full sum on pairs just outside, and on unrelated
    /// vectors (where it does decide alone).
    #[test]
    fn the_two_entry_filter_decides_as_the_full_mac() {
        let n = 200;
        let random = |i: u64| 2.0 * linalg::random::uniform(23, 0, i) - 1.0;
        let mut y: Vec<c64> = (0..n).map(|i| c64::new(random(2 * i as u64), random(2 * i as u64 + 1)) * 0.5).collect();
        // Two entries of (nearly) equal largest size: `k` (y's peak) and `j`.
        let (k, j) = (37, 121);
        y[k] = c64::new(0.8, 0.6);
        y[j] = c64::new(-0.6, 0.8) * (1.0 - 1e-9);
        let alpha = c64::new(0.3, -1.7);
        let full = |x: &[c64], y: &[c64]| {
            let dot: c64 = x.iter().zip(y).map(|(p, q)| p.conj() * q).sum();
            dot.norm_sqr() / (norm2(x) * norm2(y))
        };
        let gap = 1.0 - SAME_VECTOR_MAC;
        for factor in [0.9, 0.99, 1.01, 1.1] {
            for spread in [false, true] {
                let base: Vec<c64> = y.iter().map(|v| alpha * v).collect();
                let scale = (norm2(&base) * gap * factor).sqrt();
                let mut error = vec![c64::new(0.0, 0.0); n];
                if spread {
                    for (i, e) in error.iter_mut().enumerate() {
                        *e = c64::new(random(1000 + i as u64), random(5000 + i as u64));
                    }
                } else {
                    // Against the copy's own entries, so that `x`'s peak stays at `j`.
                    error[k] = -base[k] / base[k].norm();
                    error[j] = base[j] / base[j].norm();
                }
                let size = norm2(&error).sqrt();
                let x: Vec<c64> = base.iter().zip(&error).map(|(b, e)| b + e * (scale / size)).collect();
                let mac = full(&x, &y);
                if (mac - SAME_VECTOR_MAC).abs() < 1e-12 {
                    continue;
                }
                let sizes = (Sizes::of(&x), Sizes::of(&y));
                assert_eq!(
                    parallel(&x, &y, sizes, SAME_VECTOR_MAC),
                    mac > SAME_VECTOR_MAC,
                    "factor {factor}, mac {mac}"
                );
            }
        }
        let unrelated: Vec<c64> = (0..n).map(|i| c64::new(random(9000 + i as u64), 0.0)).collect();
        assert!(!parallel(&unrelated, &y, (Sizes::of(&unrelated), Sizes::of(&y)), SAME_VECTOR_MAC));
        assert!(parallel(&y, &y, (Sizes::of(&y), Sizes::of(&y)), SAME_VECTOR_MAC));
    }

    /// The early-exit MAC test decides exactly as the full sum: for pairs whose MAC straddles
    /// the threshold (a rotated copy plus a perturbation of size δ, placed at the start, the
    /// middle or the end of the vector, where the bound can or cannot stop early), and for
    /// unrelated vectors. Pairs within 1e-10 of the threshold are skipped (rounding decides).
    #[test]
    fn the_early_exit_mac_decides_as_the_full_sum() {
        let n = 300;
        let random = |i: u64| 2.0 * linalg::random::uniform(11, 0, i) - 1.0;
        let x: Vec<c64> = (0..n).map(|i| c64::new(random(2 * i as u64), random(2 * i as u64 + 1))).collect();
        let full = |x: &[c64], y: &[c64]| {
            let dot = x.iter().zip(y).fold(c64::new(0.0, 0.0), |a, (p, q)| a + p.conj() * q);
            dot.norm_sqr() / (norm2(x) * norm2(y))
        };
        let phase = c64::from_polar(1.0, 0.7);
        let mut decided = [0usize; 2];
        for place in [0..10, 145..155, 290..300] {
            for exponent in -120..=-20 {
                let delta = 10f64.powf(exponent as f64 / 20.0);
                let y: Vec<c64> = x
                    .iter()
                    .enumerate()
                    .map(|(i, v)| {
                        v * phase + if place.contains(&i) { c64::new(delta, -delta) } else { c64::new(0.0, 0.0) }
                    })
                    .collect();
                let reference = full(&x, &y);
                if (reference - SAME_VECTOR_MAC).abs() < 1e-10 {
                    continue;
                }
                let fast = mac_exceeds(&x, &y, (norm2(&x), norm2(&y)), SAME_VECTOR_MAC);
                assert_eq!(fast, reference > SAME_VECTOR_MAC, "δ = {delta:e} at {place:?}: MAC {reference}");
                decided[usize::from(fast)] += 1;
            }
        }
        assert!(decided[0] > 10 && decided[1] > 10, "both outcomes exercised: {decided:?}");
        let unrelated: Vec<c64> = (0..n).map(|i| c64::new(random(7 * i as u64 + 5), 0.0)).collect();
        assert!(!mac_exceeds(&x, &unrelated, (norm2(&x), norm2(&unrelated)), SAME_VECTOR_MAC));
        assert!(mac_exceeds(&x, &x, (norm2(&x), norm2(&x)), SAME_VECTOR_MAC));
    }

    /// The algebraic square root is the principal one to a few rounding units (against
    /// `num_complex`'s polar form) over 40 decades of magnitude and every direction, the
    /// negative real axis from both sides, the imaginary axis, zero and the range's edges.
    #[test]
    fn the_algebraic_square_root_is_the_principal_one() {
        let mut zs = vec![c64::new(0.0, 0.0), c64::new(-4.0, 0.0), c64::new(-4.0, -0.0), c64::new(0.0, -9.0)];
        for decade in -20..=20 {
            for step in 0..48 {
                let angle = -std::f64::consts::PI + step as f64 * std::f64::consts::PI / 24.0;
                zs.push(c64::from_polar(10f64.powi(decade) * 1.7, angle));
            }
        }
        zs.extend([c64::new(1e-305, 1e-305), c64::new(-1e305, 1e305), c64::new(-3.0, 1e-300)]);
        for z in zs {
            let (ours, polar) = (principal_sqrt(z), z.sqrt());
            assert!(ours.re >= 0.0, "{z}: {ours}");
            // Both are a few ulp from the root; the polar form's angle halving is the looser.
            let tolerance = 8.0 * f64::EPSILON * polar.norm();
            assert!((ours - polar).norm() <= tolerance, "{z}: {ours} against {polar}");
            if z.im == 0.0 && z.re < 0.0 {
                assert_eq!(ours.im.is_sign_negative(), z.im.is_sign_negative(), "{z}: the side of the cut");
            }
        }
    }

    /// A large model's refinements run in parallel, and its damped modes do not depend on how
    /// many threads share them: a 400-body chain on one thread and on two gives the same
    /// eigenvalues bit for bit (the jobs are split into runs by the thread count).
    #[test]
    fn the_damped_modes_do_not_depend_on_the_thread_count() {
        use driveline::{Driveline, samples};
        let asm = Driveline::new(samples::lumped_chain(400, false)).unwrap().assemble(None).unwrap();
        assert!(asm.len() * asm.len() >= lanes::PARALLEL_MIN_ENTRIES, "the jobs run in parallel");
        let solve = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let modes = pool.install(|| crate::Modes::new(&asm)).unwrap();
            assert_eq!(modes.damped_route(), crate::DampedRoute::TreeRefined);
            (0..modes.len()).map(|i| modes.damped(i).eigenvalue).collect::<Vec<_>>()
        };
        assert_eq!(solve(1), solve(2));
    }

    /// The work arrays kept between solves on a thread (`linalg::scratch`) carry nothing from
    /// one solve to the next: a solve after another of a different model, and one after the
    /// modal crate's kept arrays were filled with NaN, give what a first solve on a fresh thread
    /// gives, bit for bit (undamped shapes and damped eigenvalues). (linalg's own array:
    /// `linalg`'s test `kept_work_array_does_not_change_a_solve`.)
    #[test]
    fn kept_work_arrays_do_not_change_a_solve() {
        use driveline::{Driveline, samples};
        let car =
            Driveline::new(samples::rabeih_4wd(0.28, samples::InertiaRule::Table)).unwrap().assemble(None).unwrap();
        let other = Driveline::new(samples::rabeih_2wd()).unwrap().assemble(None).unwrap();
        let result = |m: &crate::Modes| {
            let shapes: Vec<f64> =
                (0..m.len()).flat_map(|c| m.shapes().col(c).iter().copied().collect::<Vec<_>>()).collect();
            let damped: Vec<_> = (0..m.len()).map(|i| m.damped(i).eigenvalue).collect();
            (shapes, damped)
        };
        let fresh = std::thread::spawn({
            let car = car.clone();
            move || result(&crate::Modes::new(&car).unwrap())
        })
        .join()
        .unwrap();
        crate::Modes::new(&other).unwrap();
        crate::Modes::new(&car).unwrap();
        assert_eq!(result(&crate::Modes::new(&car).unwrap()), fresh);
        let n = car.len();
        lanes::poison_kept_work(4 * n + 3);
        linalg::scratch::keep(&KEPT_STORE, vec![c64::new(f64::NAN, f64::NAN); n * n + 3]);
        assert_eq!(result(&crate::Modes::new(&car).unwrap()), fresh, "after NaN in the kept arrays");
    }

    /// The undamped route's forest, handed to the refinement, is the one the refinement builds
    /// from the springs and dampers itself: the same elimination order, so the same damped
    /// modes to the bit, on the bundled cars (every damper on a sprung pair); a damper on a
    /// pair no spring joins (a new edge) makes the refinement build its own forest.
    #[test]
    fn the_undamped_forest_is_the_one_the_refinement_builds() {
        use driveline::{Driveline, samples};
        let mut extra = samples::rabeih_2wd();
        // A damper between J1 and J3, which no spring joins directly: a loop with k1 and k2.
        extra.elements.push(driveline::Element {
            name: "c1_3".into(),
            from: "J1".into(),
            to: "J3".into(),
            stiffness_nm_per_rad: 0.0,
            damping_nm_s_per_rad: 1.0,
            ratio: None,
            note: String::new(),
            assumed: true,
        });
        for topology in [
            samples::rabeih_2wd(),
            samples::rabeih_4wd(0.28, samples::InertiaRule::Table),
            samples::a4_tdi_quattro(),
            extra,
        ] {
            let name = topology.name.clone();
            let line = Driveline::new(topology).unwrap();
            let asm = line.assemble((line.gear_count() > 0).then_some(3)).unwrap();
            let undamped = crate::undamped(&asm, crate::ModeSelection::All).unwrap();
            let forest = undamped.forest.as_ref().expect("the forest route");
            let dampers_on_springs = asm.dampers().iter().all(|d| {
                d.second.is_none_or(|(j, _)| forest.parent(d.first.0) == Some(j) || forest.parent(j) == Some(d.first.0))
            });
            let (values, shapes) = (&undamped.values, undamped.shapes.as_ref());
            let shared = TreeQep::new(&asm, Some(forest));
            let own = TreeQep::new(&asm, None);
            if dampers_on_springs {
                assert_eq!(shared.as_ref().map(|q| &q.steps), own.as_ref().map(|q| &q.steps), "{name}");
                assert_eq!(refine(&asm, values, shapes, Some(forest)), refine(&asm, values, shapes, None), "{name}");
            } else {
                // The loop through the extra damper: no forest, whichever is offered.
                assert!(shared.is_none() && own.is_none(), "{name}");
            }
        }
    }

    /// The lanes run each mode's plain iteration exactly as the scalar one: the same
    /// eigenvalue and vector bit for bit (`assert_eq!`, no tolerance), on the 2WD car, the A4
    /// with and without its tyre model (repeated wheel modes), on a chain and a comb of 150
    /// bodies (clusters, isolated modes, more modes than lanes and a last block with idle
    /// lanes), on a stiff model (k7 = 1e16) and on one with a massless junction (J1 = 0).
    #[test]
    fn the_lanes_iterate_as_the_scalar_iteration() {
        use driveline::{Driveline, samples};
        let mut stiff = samples::rabeih_2wd();
        stiff.elements.iter_mut().find(|e| e.name == "k7").unwrap().stiffness_nm_per_rad = 1e16;
        let mut massless = samples::rabeih_2wd();
        massless.bodies.iter_mut().find(|b| b.name == "J1").unwrap().inertia_kg_m2 = 0.0;
        let models = [
            massless,
            samples::rabeih_2wd(),
            samples::a4_tdi_quattro(),
            samples::with_tyres(samples::a4_tdi_quattro()),
            samples::lumped_chain(150, false),
            samples::lumped_chain(150, true),
            stiff,
        ];
        for topology in models {
            let name = topology.name.clone();
            let line = Driveline::new(topology).unwrap();
            let asm = line.assemble((line.gear_count() > 0).then_some(3)).unwrap();
            let crate::Undamped { values: eigenvalues, shapes, .. } =
                crate::undamped(&asm, crate::ModeSelection::All).unwrap();
            let q = TreeQep::new(&asm, None).unwrap();
            let starts = cluster_starts(&q, &eigenvalues, shapes.as_ref()).unwrap();
            let jobs: Vec<usize> = (0..eigenvalues.len()).filter(|&m| eigenvalues[m] != 0.0).collect();
            let start = |mode: usize| start_of(&q, &starts, &eigenvalues, shapes.as_ref(), mode);
            let load = |mode: usize, x: &mut [c64]| start_into(&q, &starts, &eigenvalues, shapes.as_ref(), mode, x);
            // Alternate the flag so that both kinds of stopping rule run in the lanes.
            let isolated: Vec<bool> = (0..jobs.len()).map(|i| i % 3 != 0).collect();
            let mut store = vec![c64::new(0.0, 0.0); jobs.len() * q.n];
            let many = q.iterate_many(&isolated, &|i, x| load(jobs[i], x), &mut store);
            assert_eq!(many.len(), jobs.len());
            let mut scratch = Scratch::new(q.n);
            let mut converged = 0;
            for (i, &mode) in jobs.iter().enumerate() {
                let (x, s) = start(mode);
                let scalar = q.iterate(x, s, &[], isolated[i], &mut scratch);
                let lanes = many[i].unwrap_or_else(|| panic!("{name}, mode {mode}: not run in the lanes"));
                let x = &store[i * q.n..(i + 1) * q.n];
                if let Some((_, sizes)) = &lanes {
                    assert_eq!(*sizes, Sizes::of(x), "{name}, mode {mode}");
                }
                assert_eq!(lanes.map(|(s, _)| (s, x.to_vec())), scalar, "{name}, mode {mode}");
                converged += usize::from(scalar.is_some());
            }
            assert!(converged * 10 >= jobs.len() * 9, "{name}: {converged} of {} converged", jobs.len());
        }
    }

    /// The series-form solve of a stiff model converges to the rigid limit as the spring
    /// stiffens: the solutions for k7 = 1e12, 1e16, 1e20 agree with the one for 1e24 to
    /// O(k/k7) relative, k ≤ 2e6 N m/rad the springs next to k7 (Table 4.1) — where an
    /// elimination on matrix entries loses everything to cancellation.
    #[test]
    fn series_solve_is_accurate_on_a_stiff_model() {
        let solve = |k7: f64| {
            let mut t = driveline::samples::rabeih_2wd();
            t.elements.iter_mut().find(|e| e.name == "k7").unwrap().stiffness_nm_per_rad = k7;
            let asm = driveline::Driveline::new(t).unwrap().assemble(None).unwrap();
            let q = TreeQep::new(&asm, None).unwrap();
            let n = q.n;
            let s = c64::new(-3.0, 25.0);
            let mut y: Vec<c64> = (0..n).map(|i| c64::new(1.0 + i as f64, 0.5 * i as f64)).collect();
            let (mut p, mut z) = (vec![c64::new(0.0, 0.0); n], vec![c64::new(0.0, 0.0); n]);
            q.solve(s, &mut y, &mut p, &mut z);
            y
        };
        let limit = solve(1e24);
        for k7 in [1e12, 1e16, 1e20] {
            let y = solve(k7);
            let err: f64 = y.iter().zip(&limit).map(|(a, b)| (a - b).norm()).sum::<f64>();
            let size: f64 = limit.iter().map(|v| v.norm()).sum();
            assert!(err <= (1e7 / k7 + 1e-13) * size, "k7 = {k7}: {err:e} against {size}");
        }
    }
}
