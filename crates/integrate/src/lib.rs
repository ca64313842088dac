//! # integrate — steady state per harmonic and time integration of `M ẍ + C ẋ + K x = f`
//!
//! Two independent routes to the response of a linear torsional system (MODEL.md §6):
//!
//! * **Steady state, harmonic by harmonic.** A periodic force `f(t) = Re(Σ Fₙ e^{iωₙt})` has
//!   the periodic response `Re(Σ Xₙ e^{iωₙt})` with `(K − ωₙ² M + i ωₙ C) Xₙ = Fₙ`. Exact for the
//!   linear model; one solve per harmonic ([`HarmonicSolver`]).
//! * **Time stepping** with the Newmark average-acceleration rule (β = ¼, γ = ½, the
//!   trapezoidal rule) ([`Newmark`]): unconditionally stable, second-order accurate, no
//!   numerical damping (an undamped linear system keeps its energy exactly, up to rounding),
//!   and for a fixed step the effective matrix `K + (2/h) C + (4/h²) M` is factored once.
//!   An exact (matrix-exponential) discretization would also be exact for piecewise-constant
//!   forces, but it needs a dense `2n × 2n` propagator per step size and loses the sparsity
//!   that makes each Newmark step `O(n)`; with steps far below the shortest period of
//!   interest, Newmark's period error `(ωh)²/12` is negligible (1e-5 at 140 Hz and h = 10 µs).
//!
//! Both use the structure of the matrices: when the off-diagonal pattern of `M`, `C`, `K`
//! is a forest (every bundled driveline), each solve is an `O(n)` leaf-to-root elimination
//! ([`linalg::tree`]); otherwise a dense factorization.
//!
//! ```
//! use integrate::{HarmonicSolver, LinearSystem};
//! use linalg::{Mat, c64};
//! // One inertia J on a spring k with damper c: X = F / (k − ω²J + iωc).
//! let (j, c, k) = (0.5, 2.0, 800.0);
//! let sys = LinearSystem::new(&Mat::from_fn(1, 1, |_, _| j), &Mat::from_fn(1, 1, |_, _| c), &Mat::from_fn(1, 1, |_, _| k))?;
//! let mut solver = HarmonicSolver::new(&sys);
//! let omega = 30.0;
//! let mut x = [c64::new(1.0, 0.0)];
//! solver.solve(omega, &mut x)?;
//! let expected = c64::new(1.0, 0.0) / c64::new(k - omega * omega * j, omega * c);
//! assert!((x[0] - expected).norm() < 1e-15);
//! # Ok::<(), integrate::Error>(())
//! ```

use linalg::tree::{Forest, TREE_PIVOT_TOLERANCE, TreeSystem};
use linalg::{ComplexLu, Mat, c64};

/// Errors of the response computations.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A system matrix is not `n × n` (`n` from M).
    #[error("invalid system: {matrix} is {rows}×{columns}, expected {n}×{n}")]
    Shape {
        /// `M`, `C` or `K`.
        matrix: &'static str,
        /// Its rows.
        rows: usize,
        /// Its columns.
        columns: usize,
        /// The size of M.
        n: usize,
    },
    /// A system matrix entry is not usable.
    #[error("invalid system: {matrix}[{row}, {column}] {defect}")]
    Entry {
        /// `M`, `C` or `K`.
        matrix: &'static str,
        /// Row.
        row: usize,
        /// Column.
        column: usize,
        /// What is wrong (`is not finite`, `breaks the symmetry`, …).
        defect: &'static str,
    },
    /// The system matrix at this frequency (or the effective matrix of a time step) is
    /// singular: e.g. an undamped resonance hit exactly, or a static solve of a driveline
    /// without ground.
    #[error("the system is singular at ω = {omega_rad_s} rad/s: {reason}")]
    Singular {
        /// The angular frequency \[rad/s\] (0 for a static solve, NaN for a time step).
        omega_rad_s: f64,
        /// What the solver reported.
        reason: String,
    },
    /// A time step is not positive and finite.
    #[error("time step {0} s must be positive and finite")]
    Step(f64),
}

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A symmetric matrix as its diagonal and its non-zero upper off-diagonal entries: the
/// products of a time step touch only the couplings that exist (two relative dampers in the
/// thesis's driveline, not the 18 edges of its tree).
#[derive(Debug, Clone)]
struct SparseSymmetric {
    diagonal: Vec<f64>,
    upper: Vec<(usize, usize, f64)>,
}

impl SparseSymmetric {
    fn of(a: &Mat<f64>) -> Self {
        let n = a.nrows();
        let diagonal = (0..n).map(|i| a[(i, i)]).collect();
        let upper = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .filter(|&(i, j)| a[(i, j)] != 0.0)
            .map(|(i, j)| (i, j, a[(i, j)]))
            .collect();
        Self { diagonal, upper }
    }

    /// `y += scale · A x`.
    fn multiply_add(&self, x: &[f64], scale: f64, y: &mut [f64]) {
        for ((yi, &d), &xi) in y.iter_mut().zip(&self.diagonal).zip(x) {
            *yi += scale * d * xi;
        }
        self.add_upper(x, scale, y);
    }

    fn add_upper(&self, x: &[f64], scale: f64, y: &mut [f64]) {
        for &(i, j, a) in &self.upper {
            y[i] += scale * a * x[j];
            y[j] += scale * a * x[i];
        }
    }
}

/// `M ẍ + C ẋ + K x = f` with symmetric `M` (positive definite), `C`, `K`; the structure
/// (forest or dense) is found once.
#[derive(Debug, Clone)]
pub struct LinearSystem {
    mass: Mat<f64>,
    damping: Mat<f64>,
    stiffness: Mat<f64>,
    forest: Option<Forest>,
}

fn tree_of(forest: &Forest, a: &Mat<f64>) -> TreeSystem<f64> {
    let mut t = TreeSystem::new(forest);
    for v in 0..a.nrows() {
        t.diagonal_mut()[v] = a[(v, v)];
        if let Some(p) = forest.parent(v) {
            t.coupling_mut()[v] = a[(v, p)];
        }
    }
    t
}

impl LinearSystem {
    /// Checks sizes, finiteness and symmetry, and detects a forest pattern.
    pub fn new(mass: &Mat<f64>, damping: &Mat<f64>, stiffness: &Mat<f64>) -> Result<Self> {
        let n = mass.nrows();
        for (name, a) in [("M", mass), ("C", damping), ("K", stiffness)] {
            if a.nrows() != n || a.ncols() != n {
                return Err(Error::Shape { matrix: name, rows: a.nrows(), columns: a.ncols(), n });
            }
            for i in 0..n {
                for j in 0..n {
                    if !a[(i, j)].is_finite() {
                        return Err(Error::Entry { matrix: name, row: i, column: j, defect: "is not finite" });
                    }
                    let tol = 1e-12 * (a[(i, i)].abs() + a[(j, j)].abs()).max(f64::MIN_POSITIVE);
                    if (a[(i, j)] - a[(j, i)]).abs() > tol {
                        return Err(Error::Entry {
                            matrix: name,
                            row: i,
                            column: j,
                            defect: "differs from its transpose: the matrix must be symmetric",
                        });
                    }
                }
            }
        }
        for i in 0..n {
            if mass[(i, i)].is_nan() || mass[(i, i)] < 0.0 {
                return Err(Error::Entry {
                    matrix: "M",
                    row: i,
                    column: i,
                    defect: "is negative or NaN: an inertia must be positive (or 0 for a massless degree of freedom)",
                });
            }
        }
        let mut edges = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                if mass[(i, j)] != 0.0 || damping[(i, j)] != 0.0 || stiffness[(i, j)] != 0.0 {
                    edges.push((i, j));
                }
            }
        }
        let forest = Forest::from_edges(n, &edges);
        Ok(Self { mass: mass.clone(), damping: damping.clone(), stiffness: stiffness.clone(), forest })
    }

    /// Number of degrees of freedom.
    pub fn len(&self) -> usize {
        self.mass.nrows()
    }

    /// True for an empty system.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True when the `O(n)` tree route is used.
    pub fn is_tree(&self) -> bool {
        self.forest.is_some()
    }

    /// `M`.
    pub fn mass(&self) -> &Mat<f64> {
        &self.mass
    }

    /// `C`.
    pub fn damping(&self) -> &Mat<f64> {
        &self.damping
    }

    /// `K`.
    pub fn stiffness(&self) -> &Mat<f64> {
        &self.stiffness
    }

    /// A copy with `extra` added to the diagonal of `C` (e.g. tyre slip damping).
    pub fn with_added_damping(&self, extra: &[f64]) -> Self {
        let mut s = self.clone();
        for (i, &c) in extra.iter().enumerate() {
            s.damping[(i, i)] += c;
        }
        s
    }

    /// The static response `K x = f` (the mean twist under a mean torque).
    pub fn static_response(&self, force: &[f64]) -> Result<Vec<f64>> {
        let mut solver = HarmonicSolver::new(self);
        let mut x: Vec<c64> = force.iter().map(|&f| c64::new(f, 0.0)).collect();
        solver.solve(0.0, &mut x)?;
        Ok(x.iter().map(|z| z.re).collect())
    }

    /// Kinetic plus strain energy `½ vᵀ M v + ½ xᵀ K x` \[J\].
    pub fn energy(&self, x: &[f64], v: &[f64]) -> f64 {
        let n = self.len();
        let mut e = 0.0;
        for i in 0..n {
            for j in 0..n {
                e += 0.5 * (v[i] * self.mass[(i, j)] * v[j] + x[i] * self.stiffness[(i, j)] * x[j]);
            }
        }
        e
    }
}

/// Frequencies [`HarmonicSolver::solve_many`] eliminates together (numerical choice: the
/// elimination along a tree is one chain of dependent divisions per frequency; eight
/// independent chains in structure-of-arrays form fill two AVX2 registers per quantity,
/// which `pulp` selects at run time where the CPU has them).
pub const LANES: usize = 8;

/// Solves `(K − ω² M + i ω C) X = F` for many frequencies, reusing its workspace.
#[derive(Debug, Clone)]
pub struct HarmonicSolver<'a> {
    system: &'a LinearSystem,
    /// Added to the diagonal of `C` (tyre slip damping), on both routes.
    extra_damping: Vec<f64>,
    tree: Option<TreeSystem<c64>>,
    /// (vertex, parent or itself) in elimination order (empty without a forest).
    steps: Vec<(usize, usize)>,
    /// Per vertex: (m, c, k) of the diagonal and of the coupling to its parent.
    diagonal: Vec<(f64, f64, f64)>,
    coupling: Vec<(f64, f64, f64)>,
    lanes: Lanes,
}

/// One value per lane.
type Lane = [f64; LANES];

/// The work arrays of [`HarmonicSolver::solve_many`]: per vertex, real and imaginary parts
/// per lane.
#[derive(Debug, Clone, Default)]
struct Lanes {
    pivot: (Vec<Lane>, Vec<Lane>),
    coupling: (Vec<Lane>, Vec<Lane>),
    inverse: (Vec<Lane>, Vec<Lane>),
    multiplier: (Vec<Lane>, Vec<Lane>),
    x: (Vec<Lane>, Vec<Lane>),
}

impl<'a> HarmonicSolver<'a> {
    /// A solver for `system`.
    pub fn new(system: &'a LinearSystem) -> Self {
        Self::with_added_damping(system, &[])
    }

    /// A solver for `system` with `extra` added to the diagonal of `C` (the same numbers as
    /// [`LinearSystem::with_added_damping`], without copying the matrices); `extra` empty
    /// adds nothing.
    ///
    /// # Panics
    /// If `extra` is neither empty nor of the system's size.
    #[track_caller]
    pub fn with_added_damping(system: &'a LinearSystem, extra: &[f64]) -> Self {
        let n = system.len();
        assert!(extra.is_empty() || extra.len() == n, "extra damping: {} values for {n} bodies", extra.len());
        let extra_damping = if extra.is_empty() { vec![0.0; n] } else { extra.to_vec() };
        let (m, c, k) = (&system.mass, &system.damping, &system.stiffness);
        let diagonal = (0..n).map(|v| (m[(v, v)], c[(v, v)] + extra_damping[v], k[(v, v)])).collect();
        let (tree, steps, coupling) = match &system.forest {
            Some(f) => (
                Some(TreeSystem::new(f)),
                f.order().iter().map(|&v| (v, f.parent(v).unwrap_or(v))).collect(),
                (0..n).map(|v| f.parent(v).map_or((0.0, 0.0, 0.0), |p| (m[(v, p)], c[(v, p)], k[(v, p)]))).collect(),
            ),
            None => (None, Vec::new(), Vec::new()),
        };
        Self { system, extra_damping, tree, steps, diagonal, coupling, lanes: Lanes::default() }
    }

    /// Overwrites `rhs` (the force amplitudes `F`) with the response amplitudes `X` at
    /// angular frequency `omega` \[rad/s\].
    pub fn solve(&mut self, omega: f64, rhs: &mut [c64]) -> Result<()> {
        let w2 = omega * omega;
        let z = |(m, c, k): (f64, f64, f64)| c64::new(k - w2 * m, omega * c);
        if let Some(tree) = &mut self.tree {
            for (d, &p) in tree.diagonal_mut().iter_mut().zip(&self.diagonal) {
                *d = z(p);
            }
            for (d, &p) in tree.coupling_mut().iter_mut().zip(&self.coupling) {
                *d = z(p);
            }
            if tree.factor().is_ok() {
                tree.solve_in_place(rhs);
                return Ok(());
            }
            // A zero pivot of the unpivoted elimination: let the pivoting LU decide.
        }
        let s = self.system;
        let n = s.len();
        let extra = &self.extra_damping;
        let a = Mat::from_fn(n, n, |i, j| {
            let c = if i == j { s.damping[(i, j)] + extra[i] } else { s.damping[(i, j)] };
            z((s.mass[(i, j)], c, s.stiffness[(i, j)]))
        });
        let lu =
            ComplexLu::new(a.as_ref()).map_err(|e| Error::Singular { omega_rad_s: omega, reason: e.to_string() })?;
        let x = lu.solve(Mat::from_fn(n, 1, |i, _| rhs[i]).as_ref());
        for i in 0..n {
            rhs[i] = x[(i, 0)];
        }
        Ok(())
    }

    /// Solves at every angular frequency of `omegas` at once: `rhs` holds one right-hand
    /// side of the system's size per frequency, one after the other, and is overwritten with
    /// the responses. The same numbers as [`HarmonicSolver::solve`] frequency by frequency,
    /// bit for bit: on a forest the eliminations of [`LANES`] frequencies run interleaved
    /// (the same operations in the same order per frequency); a block with a zero pivot, and
    /// every frequency of a system that is not a forest, takes `solve`'s route.
    ///
    /// # Panics
    /// If `rhs.len()` is not `omegas.len()` times the system's size.
    #[track_caller]
    pub fn solve_many(&mut self, omegas: &[f64], rhs: &mut [c64]) -> Result<()> {
        let n = self.system.len();
        assert_eq!(rhs.len(), omegas.len() * n, "solve_many: one right-hand side of {n} per frequency");
        if n == 0 {
            return Ok(());
        }
        for (ws, xs) in omegas.chunks(LANES).zip(rhs.chunks_mut(LANES * n)) {
            if self.tree.is_none() || !self.solve_lanes(ws, xs) {
                for (&w, x) in ws.iter().zip(xs.chunks_mut(n)) {
                    self.solve(w, x)?;
                }
            }
        }
        Ok(())
    }

    /// One block of up to [`LANES`] frequencies along the forest (unused lanes repeat the
    /// first frequency with a zero right-hand side); `false`, with `xs` untouched, when a
    /// pivot of a used lane fails [`TreeSystem::factor`]'s test.
    fn solve_lanes(&mut self, ws: &[f64], xs: &mut [c64]) -> bool {
        let n = self.system.len();
        let mut omega = [ws[0]; LANES];
        omega[..ws.len()].copy_from_slice(ws);
        let l = &mut self.lanes;
        for (re, im) in [&mut l.pivot, &mut l.coupling, &mut l.inverse, &mut l.multiplier, &mut l.x] {
            re.resize(n, [0.0; LANES]);
            im.resize(n, [0.0; LANES]);
        }
        for (j, x) in xs.chunks(n).enumerate() {
            for v in 0..n {
                (l.x.0[v][j], l.x.1[v][j]) = (x[v].re, x[v].im);
            }
        }
        for j in ws.len()..LANES {
            for v in 0..n {
                (l.x.0[v][j], l.x.1[v][j]) = (0.0, 0.0);
            }
        }
        let (steps, diagonal, coupling) = (&self.steps, &self.diagonal, &self.coupling);
        // Compiled for the widest vector unit the CPU has (AVX2 + FMA where present); the
        // arithmetic is written out as IEEE operations without contraction, so every CPU
        // computes the same bits.
        let ok = pulp::Arch::new().dispatch(Eliminate { steps, diagonal, coupling, omega: &omega, lanes: l });
        if ok {
            for (j, x) in xs.chunks_mut(n).enumerate() {
                for v in 0..n {
                    x[v] = c64::new(l.x.0[v][j], l.x.1[v][j]);
                }
            }
        }
        ok
    }
}

/// [`eliminate`] as a `pulp` operation: `with_simd` and everything below it are inlined into
/// the function `pulp` compiles per instruction set (a closure would be called, not inlined,
/// and run without the wider registers).
struct Eliminate<'s> {
    steps: &'s [(usize, usize)],
    diagonal: &'s [(f64, f64, f64)],
    coupling: &'s [(f64, f64, f64)],
    omega: &'s Lane,
    lanes: &'s mut Lanes,
}

impl pulp::WithSimd for Eliminate<'_> {
    type Output = bool;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> bool {
        eliminate(self.steps, self.diagonal, self.coupling, self.omega, self.lanes)
    }
}

/// The kernel of [`HarmonicSolver::solve_lanes`]: `num_complex`'s operations written out per
/// lane in structure-of-arrays form (the same roundings as `TreeSystem::factor` and
/// `solve_in_place` on `c64`, so the result is [`HarmonicSolver::solve`]'s bit for bit).
/// Factor and forward elimination run in one pass (one right-hand side per matrix): when
/// vertex v is eliminated, its children are, so its pivot and entry are final. Roots are
/// their own parent with a zero coupling.
#[inline(always)]
fn eliminate(
    steps: &[(usize, usize)],
    diagonal: &[(f64, f64, f64)],
    coupling: &[(f64, f64, f64)],
    omega: &Lane,
    l: &mut Lanes,
) -> bool {
    // Whole lanes are read into locals and written back (indexing the work vectors lane by
    // lane would leave the compiler unsure that they do not alias, and it would not vectorize).
    let w2 = omega.map(|w| w * w);
    // The dynamic stiffness per lane, and TreeSystem::factor's scale: the largest |diagonal|.
    let mut scale = [0.0f64; LANES];
    for (v, (&(m, c, k), &(mc, cc, kc))) in diagonal.iter().zip(coupling).enumerate() {
        let (mut dr, mut di, mut cr, mut ci) = ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for j in 0..LANES {
            (dr[j], di[j]) = (k - w2[j] * m, omega[j] * c);
            (cr[j], ci[j]) = (kc - w2[j] * mc, omega[j] * cc);
            scale[j] = scale[j].max((dr[j] * dr[j] + di[j] * di[j]).sqrt());
        }
        (l.pivot.0[v], l.pivot.1[v], l.coupling.0[v], l.coupling.1[v]) = (dr, di, cr, ci);
    }
    let limit = scale.map(|s| TREE_PIVOT_TOLERANCE * s.max(f64::MIN_POSITIVE));
    for &(v, p) in steps {
        let (dr, di) = (l.pivot.0[v], l.pivot.1[v]);
        // Unused lanes repeat lane 0's matrix, so testing every lane tests the used ones.
        let mut bad = false;
        for j in 0..LANES {
            let size = (dr[j] * dr[j] + di[j] * di[j]).sqrt();
            bad |= size.is_nan() || size <= limit[j];
        }
        if bad {
            return false;
        }
        let (cr, ci) = (l.coupling.0[v], l.coupling.1[v]);
        let (xr, xi) = (l.x.0[v], l.x.1[v]);
        let (mut ir, mut ii, mut mr, mut mi) = ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for j in 0..LANES {
            // 1 / d as num_complex divides (1 + 0i) by d.
            let norm = dr[j] * dr[j] + di[j] * di[j];
            ir[j] = (1.0 * dr[j] + 0.0 * di[j]) / norm;
            ii[j] = (0.0 * dr[j] - 1.0 * di[j]) / norm;
            mr[j] = cr[j] * ir[j] - ci[j] * ii[j];
            mi[j] = cr[j] * ii[j] + ci[j] * ir[j];
        }
        let (mut pr, mut pi, mut yr, mut yi) = (l.pivot.0[p], l.pivot.1[p], l.x.0[p], l.x.1[p]);
        for j in 0..LANES {
            pr[j] -= mr[j] * cr[j] - mi[j] * ci[j];
            pi[j] -= mr[j] * ci[j] + mi[j] * cr[j];
            yr[j] -= mr[j] * xr[j] - mi[j] * xi[j];
            yi[j] -= mr[j] * xi[j] + mi[j] * xr[j];
        }
        (l.pivot.0[p], l.pivot.1[p], l.x.0[p], l.x.1[p]) = (pr, pi, yr, yi);
        (l.inverse.0[v], l.inverse.1[v], l.multiplier.0[v], l.multiplier.1[v]) = (ir, ii, mr, mi);
    }
    for &(v, p) in steps.iter().rev() {
        let (xpr, xpi, mut xr, mut xi) = (l.x.0[p], l.x.1[p], l.x.0[v], l.x.1[v]);
        let (ir, ii) = (l.inverse.0[v], l.inverse.1[v]);
        let (mr, mi) = (l.multiplier.0[v], l.multiplier.1[v]);
        for j in 0..LANES {
            let (a, b) = (xr[j], xi[j]);
            xr[j] = (a * ir[j] - b * ii[j]) - (mr[j] * xpr[j] - mi[j] * xpi[j]);
            xi[j] = (a * ii[j] + b * ir[j]) - (mr[j] * xpi[j] + mi[j] * xpr[j]);
        }
        (l.x.0[v], l.x.1[v]) = (xr, xi);
    }
    true
}

/// Position and velocity of every degree of freedom.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Positions \[rad\].
    pub position: Vec<f64>,
    /// Velocities \[rad/s\].
    pub velocity: Vec<f64>,
}

impl State {
    /// At rest at the origin.
    pub fn rest(n: usize) -> Self {
        Self { position: vec![0.0; n], velocity: vec![0.0; n] }
    }
}

/// The Newmark average-acceleration integrator with a fixed step and the effective matrix
/// factored once.
#[derive(Debug)]
pub struct Newmark {
    step: f64,
    time: f64,
    x: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    mass: SparseSymmetric,
    damping: SparseSymmetric,
    effective: Effective,
    rhs: Vec<f64>,
    y1: Vec<f64>,
    y2: Vec<f64>,
    factorizations: usize,
    steps: usize,
}

#[derive(Debug)]
enum Effective {
    Tree(TreeSystem<f64>),
    Dense(ComplexLu),
}

/// Solves with a factored effective matrix in place.
fn solve_effective(effective: &Effective, b: &mut [f64]) {
    match effective {
        Effective::Tree(t) => t.solve_in_place(b),
        Effective::Dense(lu) => {
            let n = b.len();
            let sol = lu.solve(Mat::from_fn(n, 1, |i, _| c64::new(b[i], 0.0)).as_ref());
            for i in 0..n {
                b[i] = sol[(i, 0)].re;
            }
        }
    }
}

impl Newmark {
    /// Starts at `state` at time 0 with step `step_s`; `force` is the force at time 0 (it
    /// sets the initial acceleration `M a₀ = f₀ − C v₀ − K x₀`).
    pub fn new(system: &LinearSystem, step_s: f64, state: State, force: &[f64]) -> Result<Self> {
        if !(step_s.is_finite() && step_s > 0.0) {
            return Err(Error::Step(step_s));
        }
        let n = system.len();
        let h = step_s;
        let (m, c, k) = (&system.mass, &system.damping, &system.stiffness);
        let eff = Mat::from_fn(n, n, |i, j| k[(i, j)] + 2.0 / h * c[(i, j)] + 4.0 / (h * h) * m[(i, j)]);
        let effective = match &system.forest {
            Some(f) => {
                let mut t = tree_of(f, &eff);
                t.factor().map_err(|e| Error::Singular { omega_rad_s: f64::NAN, reason: e.to_string() })?;
                Effective::Tree(t)
            }
            None => {
                let z = Mat::from_fn(n, n, |i, j| c64::new(eff[(i, j)], 0.0));
                let lu = ComplexLu::new(z.as_ref())
                    .map_err(|e| Error::Singular { omega_rad_s: f64::NAN, reason: e.to_string() })?;
                Effective::Dense(lu)
            }
        };
        let (mass, damping, stiffness) = (SparseSymmetric::of(m), SparseSymmetric::of(c), SparseSymmetric::of(k));
        // Initial acceleration from the equation of motion. A diagonal M (every driveline)
        // divides; a massless degree of freedom has no acceleration of its own (its row of the
        // step is `C v + K x = f`, the trapezoidal rule on a first-order or algebraic equation),
        // so its entry is 0 and never read. Otherwise a dense solve, once.
        let mut r = force.to_vec();
        damping.multiply_add(&state.velocity, -1.0, &mut r);
        stiffness.multiply_add(&state.position, -1.0, &mut r);
        let diagonal = (0..n).all(|i| (0..n).all(|j| i == j || m[(i, j)] == 0.0));
        let a = if diagonal {
            (0..n).map(|i| if m[(i, i)] > 0.0 { r[i] / m[(i, i)] } else { 0.0 }).collect()
        } else {
            let mc = Mat::from_fn(n, n, |i, j| c64::new(m[(i, j)], 0.0));
            let lu = ComplexLu::new(mc.as_ref())
                .map_err(|e| Error::Singular { omega_rad_s: f64::NAN, reason: e.to_string() })?;
            let sol = lu.solve(Mat::from_fn(n, 1, |i, _| c64::new(r[i], 0.0)).as_ref());
            (0..n).map(|i| sol[(i, 0)].re).collect()
        };
        Ok(Self {
            step: h,
            time: 0.0,
            x: state.position,
            v: state.velocity,
            a,
            mass,
            damping,
            effective,
            rhs: vec![0.0; n],
            y1: vec![0.0; n],
            y2: vec![0.0; n],
            factorizations: 1,
            steps: 0,
        })
    }

    /// Advances one step; `force` is the force at the new time `t + h`.
    pub fn step(&mut self, force: &[f64]) {
        let h = self.step;
        let (a0, a1, a2) = (4.0 / (h * h), 4.0 / h, 2.0 / h);
        // rhs = f + M (4/h² x + 4/h v + a) + C (2/h x + v), diagonals fused in one pass
        // (zipped iterators: no bounds checks in the hot loop).
        let state = self.x.iter().zip(&self.v).zip(&self.a);
        let diagonals = self.mass.diagonal.iter().zip(&self.damping.diagonal);
        let out = self.rhs.iter_mut().zip(self.y1.iter_mut()).zip(self.y2.iter_mut());
        for ((((r, y1), y2), ((&xi, &vi), &ai)), ((&md, &cd), &fi)) in out.zip(state).zip(diagonals.zip(force)) {
            let p = a0 * xi + a1 * vi + ai;
            let q = a2 * xi + vi;
            *y1 = p;
            *y2 = q;
            *r = fi + md * p + cd * q;
        }
        self.mass.add_upper(&self.y1, 1.0, &mut self.rhs);
        self.damping.add_upper(&self.y2, 1.0, &mut self.rhs);
        let (x, v, a) = (&mut self.x, &mut self.v, &mut self.a);
        let mut update = |i: usize, x_new: f64| {
            let dx = x_new - x[i];
            let v_new = a2 * dx - v[i];
            a[i] = a0 * dx - a1 * v[i] - a[i];
            v[i] = v_new;
            x[i] = x_new;
        };
        match &self.effective {
            // The update is fused into the back substitution: one pass less over the state.
            Effective::Tree(t) => t.solve_in_place_with(&mut self.rhs, update),
            other => {
                solve_effective(other, &mut self.rhs);
                for (i, &x_new) in self.rhs.iter().enumerate() {
                    update(i, x_new);
                }
            }
        }
        self.time += h;
        self.steps += 1;
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Step size \[s\].
    pub fn step_size(&self) -> f64 {
        self.step
    }

    /// Positions.
    pub fn position(&self) -> &[f64] {
        &self.x
    }

    /// Velocities.
    pub fn velocity(&self) -> &[f64] {
        &self.v
    }

    /// Accelerations.
    pub fn acceleration(&self) -> &[f64] {
        &self.a
    }

    /// Factorizations of the effective matrix so far (always 1: it is factored once).
    pub fn factorizations(&self) -> usize {
        self.factorizations
    }

    /// Steps taken.
    pub fn steps(&self) -> usize {
        self.steps
    }
}
