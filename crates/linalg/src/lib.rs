//! # linalg — the dense linear-algebra core of `wheelspeed`
//!
//! A thin, documented layer over [faer] with exactly the operations the torsional
//! model needs, so that the physics crates never touch a factorization directly:
//!
//! * [`SymmetricDefiniteEigen`] — the undamped modal problem `K φ = ω² M φ` with `K`
//!   symmetric positive semi-definite and `M` symmetric positive definite. faer 0.24
//!   has no high-level symmetric-definite generalized solver, so it is reduced to a
//!   standard symmetric one: `M^{-1/2} K M^{-1/2}` when `M` is diagonal (lumped
//!   inertias, the usual case), `L^{-1} K L^{-ᵀ}` with the Cholesky factor `M = L Lᵀ`
//!   otherwise. Eigenvalues come sorted in nondecreasing order and the vectors are
//!   `M`-orthonormal: `Φᵀ M Φ = I`, `Φᵀ K Φ = diag(λ)`. With a diagonal `M` and a forest-
//!   patterned `K` (every bundled driveline) the solve takes an `O(n²)` route built on
//!   that structure instead of faer's dense `O(n³)` one; [`SymmetricDefiniteEigen::method`]
//!   says which ran and [`SymmetricDefiniteEigen::dense`] forces the dense one.
//! * [`general_eigen`] — eigenvalues and vectors of a real non-symmetric matrix
//!   (the first-order form of a damped system).
//! * [`ComplexLu`] — a partial-pivoting LU of a complex matrix, reused for many
//!   right-hand sides (the dynamic stiffness `K − ω²M + iωC`).
//!
//! * [`tree`] — `O(n)` factor and solve of symmetric (real or complex) matrices whose
//!   off-diagonal pattern is a forest: every bundled driveline, for the dynamic stiffness
//!   per engine order and the effective matrix of an implicit time step.
//!
//! Everything runs single-threaded (`faer` is built without its `rayon` feature):
//! callers parallelise over operating points, never inside one small solve.
//!
//! ```
//! use linalg::{Mat, SymmetricDefiniteEigen};
//! // Two unit inertias joined by a unit spring, the first one also grounded by a unit spring:
//! // K = [[2, -1], [-1, 1]], M = I, so λ = (3 ∓ √5)/2.
//! let k = Mat::from_fn(2, 2, |i, j| [[2.0, -1.0], [-1.0, 1.0]][i][j]);
//! let m = Mat::<f64>::identity(2, 2);
//! let eig = SymmetricDefiniteEigen::new(k.as_ref(), m.as_ref()).unwrap();
//! let expected = [(3.0 - 5f64.sqrt()) / 2.0, (3.0 + 5f64.sqrt()) / 2.0];
//! for (got, want) in eig.values().iter().zip(expected) {
//!     assert!((got - want).abs() < 1e-14);
//! }
//! ```

use faer::Side;

mod acyclic;
mod band;
mod forest_eigen;
pub mod random;
pub mod scratch;
pub mod tree;
pub use acyclic::{RELATIVE_ACCURACY_FACTOR, SpringTerm};
pub use faer::{Mat, MatMut, MatRef, c64};

/// A backward-stable dense eigensolver's eigenvalue error, in units of `n ε ‖A‖` (absolute,
/// `A` the reduced standard matrix): the a-priori bound behind
/// [`SymmetricDefiniteEigen::relative_accuracy`] on the dense route (numerical bound with a
/// margin of a few over what faer's Householder–QR achieves).
pub const DENSE_ERROR_FACTOR: f64 = 4.0;

/// Errors of the linear-algebra core. Shape mismatches are programmer errors and panic.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// The mass matrix has a non-positive pivot: some degree of freedom has no inertia.
    #[error("the mass matrix is not positive definite (pivot {index} is {value:e})")]
    MassNotPositiveDefinite {
        /// Zero-based index of the offending degree of freedom (diagonal case) or pivot.
        index: usize,
        /// The diagonal entry or pivot found there.
        value: f64,
    },
    /// A matrix entry is NaN or infinite.
    #[error("matrix `{matrix}` has a non-finite entry at ({row}, {col})")]
    NonFinite {
        /// Which matrix ("K", "M", "A", …).
        matrix: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
    },
    /// The eigenvalue iteration did not converge.
    #[error("the eigenvalue iteration did not converge")]
    NoConvergence,
    /// A complex system is singular to working precision.
    #[error("the complex system matrix is singular to working precision")]
    Singular,
    /// The tree route failed its checks on a model too large for the dense route.
    #[error(
        "the tree eigen route failed its accuracy checks on this {n}-body model and the dense route is limited to \
         {limit} bodies: ask for fewer modes (--modes K) or a band (--max-frequency), or report the model"
    )]
    TooLargeForDense {
        /// Bodies.
        n: usize,
        /// The dense route's limit.
        limit: usize,
    },
    /// A tree elimination met a (near-)zero pivot; a pivoting dense solve may still work.
    #[error("zero pivot at degree of freedom {index} in the tree elimination")]
    ZeroPivot {
        /// The vertex whose pivot vanished.
        index: usize,
    },
}

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

fn check_finite(a: MatRef<'_, f64>, matrix: &'static str) -> Result<()> {
    for j in 0..a.ncols() {
        let column = a.col(j);
        let bad = match column.try_as_col_major() {
            // A branch-free scan first (it vectorises); the position only when something is wrong.
            Some(c) if c.as_slice().iter().fold(true, |ok, x| ok & x.is_finite()) => None,
            Some(c) => c.as_slice().iter().position(|x| !x.is_finite()),
            None => (0..a.nrows()).position(|i| !column[i].is_finite()),
        };
        if let Some(row) = bad {
            return Err(Error::NonFinite { matrix, row, col: j });
        }
    }
    Ok(())
}

fn is_diagonal(a: MatRef<'_, f64>) -> bool {
    (0..a.ncols()).all(|j| {
        let column = a.col(j);
        match column.try_as_col_major() {
            Some(c) => c.as_slice().iter().enumerate().fold(true, |zero, (i, &x)| zero & (i == j || x == 0.0)),
            None => (0..a.nrows()).all(|i| i == j || column[i] == 0.0),
        }
    })
}

/// Solution of the symmetric-definite generalized eigenproblem `K φ = λ M φ`.
///
/// Invariants: `values()` is sorted in nondecreasing order; column `i` of `vectors()`
/// belongs to `values()[i]`; the vectors are `M`-orthonormal.
#[derive(Debug, Clone)]
pub struct SymmetricDefiniteEigen {
    values: Vec<f64>,
    vectors: Mat<f64>,
    method: EigenMethod,
    relative_accuracy: Vec<f64>,
    /// The forest [`Self::of_springs`] solved along ([`Self::forest`]).
    forest: Option<tree::Forest>,
}

/// Which algorithm produced a [`SymmetricDefiniteEigen`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum EigenMethod {
    /// Diagonal `M`, forest-patterned `K`: tridiagonal eigenvalues and `O(n)` inverse
    /// iteration along the forest.
    Forest,
    /// Reduction to a standard problem and faer's dense symmetric eigensolver.
    Dense,
    /// [`EigenMethod::Forest`] with every eigenvalue refined to high relative accuracy by
    /// acyclic bisection counts (Demmel–Gragg) on the springs themselves.
    ForestAccurate,
    /// The dense solver on the problem and on its inverse `M φ = μ K φ`, each eigenvalue
    /// taken from the one with the smaller error bound (a grounded driveline with a loop).
    DenseInverted,
    /// A selection of the spectrum on a forest: eigenvalues by bisection on acyclic counts,
    /// vectors by inverse iteration along the series-form tree, `O(n)` per mode.
    ForestBand,
}

/// Which eigenpairs [`SymmetricDefiniteEigen::of_springs_selected`] computes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Selection {
    /// Every one.
    All,
    /// The lowest `k` (or all, if there are fewer).
    Lowest(usize),
    /// Every eigenvalue `λ < bound` (`bound = ω²` of a frequency limit).
    Below(f64),
}

impl SymmetricDefiniteEigen {
    /// Solves `K φ = λ M φ`. Only the lower triangles of `k` and `m` are read.
    ///
    /// With a diagonal `M` and a `K` whose off-diagonal pattern is a forest (every bundled
    /// driveline) the solve exploits that structure: Householder tridiagonalisation without
    /// accumulated transformations, root-free QL for the eigenvalues and `O(n)` inverse
    /// iteration along the forest for the vectors, each vector checked by its residual. Any
    /// other problem, or a check that fails, takes the dense route of [`Self::dense`]. Both
    /// are backward stable; their results agree to rounding (eigenvector signs aside).
    ///
    /// # Panics
    /// If `k` and `m` are not square matrices of the same size.
    #[track_caller]
    pub fn new(k: MatRef<'_, f64>, m: MatRef<'_, f64>) -> Result<Self> {
        Self::solve(k, m, true)
    }

    /// Solves `K φ = λ M φ` by the dense route only: reduction to a standard problem and
    /// faer's symmetric eigensolver, whatever the sparsity. For matrices known to be dense
    /// (no forest to look for), cross-checks and benchmarks.
    /// Its residuals are as small as the forest route's; its vectors are orthogonal to a few
    /// ε, the forest route's to a few 1e-14 (measured on the bundled drivelines).
    ///
    /// # Panics
    /// If `k` and `m` are not square matrices of the same size.
    #[track_caller]
    pub fn dense(k: MatRef<'_, f64>, m: MatRef<'_, f64>) -> Result<Self> {
        Self::solve(k, m, false)
    }

    #[track_caller]
    fn solve(k: MatRef<'_, f64>, m: MatRef<'_, f64>, structured: bool) -> Result<Self> {
        let n = k.nrows();
        assert!(k.ncols() == n && m.nrows() == n && m.ncols() == n, "K and M must be square and of the same size");
        check_finite(k, "K")?;
        check_finite(m, "M")?;
        if is_diagonal(m) {
            let mut scale = Vec::with_capacity(n);
            for i in 0..n {
                let mi = m[(i, i)];
                if mi <= 0.0 {
                    return Err(Error::MassNotPositiveDefinite { index: i, value: mi });
                }
                scale.push(1.0 / mi.sqrt());
            }
            if structured && let Some((values, vectors)) = forest_eigen::solve(k, &scale) {
                let relative_accuracy = norm_bounds(&values, forest_eigen::QL_ERROR_FACTOR, scaled_norm(k, &scale));
                return Ok(Self { values, vectors, method: EigenMethod::Forest, relative_accuracy, forest: None });
            }
            let (values, vectors, norm) = dense_diagonal(k, &scale)?;
            let relative_accuracy = norm_bounds(&values, DENSE_ERROR_FACTOR, norm);
            Ok(Self { values, vectors, method: EigenMethod::Dense, relative_accuracy, forest: None })
        } else {
            let llt = m.llt(Side::Lower).map_err(|e| match e {
                faer::linalg::solvers::LltError::NonPositivePivot { index } => {
                    Error::MassNotPositiveDefinite { index, value: f64::NAN }
                }
            })?;
            let l = llt.L();
            // A = L⁻¹ K L⁻ᵀ, formed as L⁻¹ (L⁻¹ K)ᵀ using symmetry of K.
            let mut ksym = Mat::from_fn(n, n, |i, j| if i >= j { k[(i, j)] } else { k[(j, i)] });
            faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, ksym.as_mut(), faer::Par::Seq);
            let mut a = ksym.transpose().to_owned();
            faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, a.as_mut(), faer::Par::Seq);
            let (values, mut vectors) = symmetric_eigen(a.as_ref())?;
            // φ = L⁻ᵀ y
            faer::linalg::triangular_solve::solve_upper_triangular_in_place(
                l.transpose(),
                vectors.as_mut(),
                faer::Par::Seq,
            );
            let relative_accuracy = norm_bounds(&values, DENSE_ERROR_FACTOR, a.norm_max() * n as f64);
            Ok(Self { values, vectors, method: EigenMethod::Dense, relative_accuracy, forest: None })
        }
    }

    /// Solves `K φ = λ M φ` for `M = diag(inertias)` and `K = Σ k g gᵀ` given as its springs,
    /// to high relative accuracy where the structure allows it:
    ///
    /// * springs between bodies forming a forest (every bundled driveline): the forest route
    ///   of [`Self::new`], every eigenvalue then confirmed or re-found by bisection and
    ///   Newton steps on Demmel–Gragg counts computed from the springs themselves, so that
    ///   each is accurate to [`RELATIVE_ACCURACY_FACTOR`]` · n · ε` relative whatever the
    ///   spread of inertias and stiffnesses ([`EigenMethod::ForestAccurate`]); rigid-body
    ///   eigenvalues come out exactly 0;
    /// * otherwise the dense route, and where its a-priori bound `n ε ‖A‖ / λ` is poor and
    ///   `K` is positive definite, the inverted problem `M φ = μ K φ` as well, each mode
    ///   taken from the one whose bound is smaller ([`EigenMethod::DenseInverted`]).
    ///
    /// [`Self::relative_accuracy`] reports the bound per eigenvalue, so a caller can say how
    /// many digits it can trust.
    ///
    /// # Panics
    /// If a spring names a body `≥ inertias.len()`.
    #[track_caller]
    pub fn of_springs(inertias: &[f64], springs: &[SpringTerm]) -> Result<Self> {
        let n = inertias.len();
        for (index, &value) in inertias.iter().enumerate() {
            if !value.is_finite() {
                return Err(Error::NonFinite { matrix: "M", row: index, col: index });
            }
            if value <= 0.0 {
                return Err(Error::MassNotPositiveDefinite { index, value });
            }
        }
        for s in springs {
            let (i, _) = s.first;
            assert!(i < n && s.second.is_none_or(|(j, _)| j < n), "spring on a body out of range");
        }
        // The forest route builds `A` from the springs themselves; a spring that is not finite
        // or joins a body to itself goes to the dense route, which reports or handles it.
        let plain = springs.iter().all(|s| {
            s.stiffness.is_finite()
                && s.first.1.is_finite()
                && s.second.is_none_or(|(j, b)| j != s.first.0 && b.is_finite())
        });
        let fast = if plain { forest_eigen::solve_springs(inertias, springs) } else { None };
        // The counts along the fast route's forest when there is one (no second forest built).
        let count = match &fast {
            Some((.., forest)) => acyclic::AcyclicCount::along(inertias, springs, forest),
            None => acyclic::AcyclicCount::new(inertias, springs),
        };
        if let Some(count) = &count
            && let Some((ql, mut vectors, norm, forest)) = fast
        {
            // The Rayleigh quotient of each vector from the springs themselves is accurate to
            // the square of the vector's error; the counts then confirm it, or bisection and
            // Newton steps find the eigenvalue again (a graded model, whose vectors the scaled
            // route gets wrong).
            let mut values = rayleigh_quotients(inertias, springs, vectors.as_ref(), &ql);
            let bound = forest_eigen::QL_ERROR_FACTOR * n as f64 * f64::EPSILON * norm;
            if count.refine(&mut values, &[], bound).is_some() {
                let relative_accuracy = vec![count.relative_accuracy(); n];
                let smallest = values.iter().copied().find(|&l| l > 0.0).unwrap_or(0.0);
                if norm > GRADED_CONDITION * smallest
                    && let Some(series) = acyclic::SeriesTree::new(inertias, springs)
                {
                    polish_vectors(&series, inertias, &values, &mut vectors);
                }
                let forest = Some(forest);
                return Ok(Self { values, vectors, method: EigenMethod::ForestAccurate, relative_accuracy, forest });
            }
        }
        let mut k = Mat::zeros(n, n);
        springs.iter().for_each(|s| s.add_to(&mut k));
        check_finite(k.as_ref(), "K")?;
        let scale: Vec<f64> = inertias.iter().map(|j| 1.0 / j.sqrt()).collect();
        let (mut values, mut vectors, norm) = dense_diagonal(k.as_ref(), &scale)?;
        let mut relative_accuracy = norm_bounds(&values, DENSE_ERROR_FACTOR, norm);
        let mut method = EigenMethod::Dense;
        if let Some(count) = &count {
            // Acyclic but the fast vectors failed their check: dense vectors, accurate values.
            if count.refine(&mut values, &[], DENSE_ERROR_FACTOR * n as f64 * f64::EPSILON * norm).is_some() {
                relative_accuracy = vec![count.relative_accuracy(); n];
                method = EigenMethod::ForestAccurate;
            }
        } else if relative_accuracy.iter().any(|&b| b > DENSE_INVERSION_THRESHOLD)
            && let Some((mu, psi, mu_norm)) = dense_inverted(k.as_ref(), inertias)
        {
            // μ = 1/λ ascending in λ means descending in μ: pair mode i with μ[n − 1 − i].
            for i in 0..n {
                let (m, bound) = (mu[n - 1 - i], DENSE_ERROR_FACTOR * n as f64 * f64::EPSILON * mu_norm);
                if m > 0.0 && bound / m < relative_accuracy[i] {
                    values[i] = 1.0 / m;
                    relative_accuracy[i] = bound / m;
                    for r in 0..n {
                        vectors[(r, i)] = psi[(r, n - 1 - i)];
                    }
                    method = EigenMethod::DenseInverted;
                }
            }
            // Both routes sort; mixing them keeps the order unless two bounds overlap.
            if !values.windows(2).all(|w| w[0] <= w[1]) {
                let mut order: Vec<usize> = (0..n).collect();
                order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
                let v = order.iter().map(|&i| values[i]).collect();
                let r = order.iter().map(|&i| relative_accuracy[i]).collect();
                let phi = Mat::from_fn(n, n, |row, c| vectors[(row, order[c])]);
                (values, relative_accuracy, vectors) = (v, r, phi);
            }
        }
        Ok(Self { values, vectors, method, relative_accuracy, forest: None })
    }

    /// Eigenvalues `λ = ω²`, nondecreasing.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// `M`-orthonormal eigenvectors, one column per eigenvalue.
    pub fn vectors(&self) -> MatRef<'_, f64> {
        self.vectors.as_ref()
    }

    /// As [`Self::of_springs`], for a [`Selection`] of the spectrum. On a forest with every
    /// inertia positive a selection costs `O(n)` per eigenpair and no `n × n` storage:
    /// eigenvalues by bisection on the acyclic counts (all wanted ones in one interleaved
    /// sweep per step, to [`RELATIVE_ACCURACY_FACTOR`]` · n · ε` relative; for the whole
    /// spectrum of a chain, QL's values confirmed by the counts), the vectors by inverse
    /// iteration along the series-form tree, blocks of shifts interleaved, from twisted starts
    /// (within a cluster of relative gap 1e-3, pseudo-random ones and a Rayleigh–Ritz step per
    /// sweep), each accepted only after a componentwise residual test
    /// ([`BAND_RESIDUAL_FACTOR`]) or the normwise one of a dense solver. Anything else, or a failed test, solves the whole
    /// problem by [`Self::of_springs`] and keeps the selection (above [`DENSE_EIGEN_BODIES`]
    /// an error instead). Above [`BAND_ROUTE_BODIES`] the whole spectrum takes this route too.
    ///
    /// # Panics
    /// As [`Self::of_springs`].
    #[track_caller]
    pub fn of_springs_selected(inertias: &[f64], springs: &[SpringTerm], selection: Selection) -> Result<Self> {
        let n = inertias.len();
        let truncate = |full: Self, k: usize| -> Self {
            let k = k.min(full.values.len());
            if k == full.values.len() {
                return full;
            }
            Self {
                values: full.values[..k].to_vec(),
                vectors: full.vectors.subcols(0, k).to_owned(),
                method: full.method,
                relative_accuracy: full.relative_accuracy[..k].to_vec(),
                forest: full.forest,
            }
        };
        let wanted = |values: &[f64]| match selection {
            Selection::All => values.len(),
            Selection::Lowest(k) => k.min(values.len()),
            Selection::Below(bound) => values.iter().take_while(|&&v| v < bound).count(),
        };
        // Above this size the whole spectrum is also cheaper by bisection and tree inverse
        // iteration (O(n²)) than by the tridiagonal route, whose Gram–Schmidt within dense
        // clusters grows as n³ on long chains.
        let selection = match selection {
            Selection::All if n > BAND_ROUTE_BODIES => Selection::Lowest(n),
            other => other,
        };
        if selection == Selection::All || inertias.iter().any(|&j| !(j.is_finite() && j > 0.0)) {
            let full = Self::of_springs(inertias, springs)?;
            let k = wanted(&full.values);
            return Ok(truncate(full, k));
        }
        let fast = (|| {
            let count = acyclic::AcyclicCount::new(inertias, springs)?;
            let series = acyclic::SeriesTree::new(inertias, springs)?;
            let k = match selection {
                Selection::Lowest(k) => k.min(n),
                Selection::Below(bound) => count.count_below(bound).min(n),
                Selection::All => n,
            };
            let bound = acyclic::spectrum_bound(inertias, springs);
            // The whole spectrum of a chain or a narrow tree: QL's eigenvalues, confirmed or
            // re-found by the counts, are far cheaper than bisection from scratch. (Numbered
            // depth first a chain is tridiagonal and needs no reduction; a branched tree
            // numbered breadth first is a narrow band, reduced by Givens rotations; a wide one
            // would fill in, and bisection is cheaper.)
            // QL's absolute error is too large a part of the lowest values for the counts to
            // confirm them all, and those they do not confirm must be searched: the lowest are
            // searched by the counts from scratch on another core while QL runs (QL is one
            // sequential chain of a few milliseconds on a 1000-body chain, on which everything
            // after it waits), and refine takes them for the ones it does not confirm.
            let from_ql = (k == n)
                .then(|| {
                    let low = count.count_below(LOW_SEARCH_FACTOR * bound / n as f64).min(n / LOW_SEARCH_SHARE);
                    let (ql, known) = rayon::join(
                        || forest_eigen::eigenvalues_of_springs(inertias, springs),
                        || count.eigenvalues(0, low, bound),
                    );
                    let ((mut values, norm), known) = (ql?, known?);
                    let error = forest_eigen::QL_ERROR_FACTOR * n as f64 * f64::EPSILON * norm;
                    count.refine(&mut values, &known, error)?;
                    Some(values)
                })
                .flatten();
            let values = match from_ql {
                Some(values) => values,
                None => count.eigenvalues(0, k, bound)?,
            };
            let vectors = band::band_vectors(&series, inertias, springs, &values, bound)?;
            Some(Self {
                values,
                vectors,
                method: EigenMethod::ForestBand,
                relative_accuracy: vec![count.relative_accuracy(); k],
                forest: None,
            })
        })();
        match fast {
            Some(result) => Ok(result),
            None if n > DENSE_EIGEN_BODIES => Err(Error::TooLargeForDense { n, limit: DENSE_EIGEN_BODIES }),
            None => {
                let full = Self::of_springs(inertias, springs)?;
                let k = wanted(&full.values);
                Ok(truncate(full, k))
            }
        }
    }

    /// The algorithm that produced this solution.
    pub fn method(&self) -> EigenMethod {
        self.method
    }

    /// The forest of the springs between bodies that [`Self::of_springs`] eliminated along
    /// (its edges the springs' pairs, each once, in ascending order, as [`tree::Forest::from_edges`]
    /// builds it), for a caller that solves along the same tree; `None` where no forest route
    /// produced the solution.
    pub fn forest(&self) -> Option<&tree::Forest> {
        self.forest.as_ref()
    }

    /// [`Self::forest`], moved out (no copy; [`Self::forest`] is `None` afterwards).
    pub fn take_forest(&mut self) -> Option<tree::Forest> {
        self.forest.take()
    }

    /// A bound on the relative error of each eigenvalue, `|λ̂ − λ| / λ` (in the order of
    /// [`Self::values`]; infinite for a zero eigenvalue the dense route could not resolve,
    /// 0 for an exact rigid-body one of the accurate route).
    pub fn relative_accuracy(&self) -> &[f64] {
        &self.relative_accuracy
    }

    /// Consumes the solution, returning `(values, vectors)`.
    pub fn into_parts(self) -> (Vec<f64>, Mat<f64>) {
        (self.values, self.vectors)
    }
}

/// The dense route's bound above which [`SymmetricDefiniteEigen::of_springs`] also solves
/// the inverted problem (numerical choice: below it the direct route's digits are already
/// more than a printed result shows).
pub const DENSE_INVERSION_THRESHOLD: f64 = 1e-12;

/// `‖A‖ / λ_min` above which the accurate route polishes its eigenvectors by one series-form
/// inverse-iteration step each (numerical choice: the scaled inverse iteration leaves strain
/// errors of about `‖A‖/λ · ε` across the stiffest spring, below 1e-8 under this ratio; above
/// it a rigid coupling's strain energy would be rounding noise).
pub const GRADED_CONDITION: f64 = 1e8;

/// Eigenvalues closer than this (relative) share an eigenspace for the polishing step, whose
/// vectors are then `M`-orthogonalised against each other (numerical choice: far below any
/// physical split, far above the accurate route's few `n ε`).
const POLISH_CLUSTER_RELATIVE_GAP: f64 = 1e-8;

/// `aᵀ M b` for `M = diag(inertias)`.
fn m_dot(inertias: &[f64], a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).zip(inertias).map(|((x, y), m)| x * y * m).sum()
}

/// One inverse-iteration step along the series-form tree, `y ← (K − λM)⁻¹ M y`, then
/// `M`-orthogonalised against the columns `others` of `vectors` and `M`-normalised. `false`
/// if nothing finite is left. `pivots` and `z` are scratch.
#[allow(clippy::too_many_arguments)]
fn inverse_step(
    series: &acyclic::SeriesTree,
    inertias: &[f64],
    lambda: f64,
    y: &mut [f64],
    vectors: &Mat<f64>,
    others: std::ops::Range<usize>,
    pivots: &mut [f64],
    z: &mut [f64],
) -> bool {
    y.iter_mut().zip(inertias).for_each(|(v, m)| *v *= m);
    series.solve(lambda, y, pivots, z);
    for q in others {
        let other = vectors.col_as_slice(q);
        let d = m_dot(inertias, other, y);
        y.iter_mut().zip(other).for_each(|(a, b)| *a -= d * b);
    }
    let norm = m_dot(inertias, y, y).sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return false;
    }
    y.iter_mut().for_each(|v| *v /= norm);
    true
}

/// One inverse-iteration step per eigenvector along the series-form tree,
/// `φ ← (K − λM)⁻¹ M φ`, then `M`-normalisation (and `M`-orthogonalisation within a cluster):
/// accurate strains across stiff springs and components on light bodies.
fn polish_vectors(series: &acyclic::SeriesTree, inertias: &[f64], values: &[f64], vectors: &mut Mat<f64>) {
    let n = values.len();
    let (mut pivots, mut z, mut y) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut cluster_start = 0;
    for j in 0..n {
        if j > 0 && (values[j] - values[j - 1]).abs() > POLISH_CLUSTER_RELATIVE_GAP * values[j].abs() {
            cluster_start = j;
        }
        if values[j] <= 0.0 {
            continue;
        }
        let old: Vec<f64> = vectors.col_as_slice(j).to_vec();
        y.copy_from_slice(&old);
        if !inverse_step(series, inertias, values[j], &mut y, vectors, cluster_start..j, &mut pivots, &mut z) {
            continue;
        }
        let sign = if m_dot(inertias, &old, &y) < 0.0 { -1.0 } else { 1.0 };
        for (phi, yv) in vectors.col_as_slice_mut(j).iter_mut().zip(&y) {
            *phi = sign * yv;
        }
    }
}

/// `φᵀKφ / φᵀMφ` per column, `K` as its springs (`Σ k (strain)²`: no cancellation), or the
/// given fallback where a column is zero; kept ascending (a quotient never leaves its
/// eigenvalue's interval by more than its own error, but two equal ones may swap by rounding).
fn rayleigh_quotients(
    inertias: &[f64],
    springs: &[SpringTerm],
    vectors: MatRef<'_, f64>,
    fallback: &[f64],
) -> Vec<f64> {
    let mut out: Vec<f64> = (0..vectors.ncols())
        .map(|c| {
            let phi = vectors.col(c);
            let m: f64 = inertias.iter().enumerate().map(|(i, j)| j * phi[i] * phi[i]).sum();
            let k: f64 = springs
                .iter()
                .map(|s| {
                    let strain = s.first.1 * phi[s.first.0] + s.second.map_or(0.0, |(j, b)| b * phi[j]);
                    s.stiffness * strain * strain
                })
                .sum();
            if m > 0.0 && (k / m).is_finite() { k / m } else { fallback[c] }
        })
        .collect();
    out.sort_by(f64::total_cmp);
    out
}

/// Above this many bodies the dense eigen route is not tried when the tree route fails
/// (`O(n³)`: ~10 s and 0.2 GB at 3000): an error says so instead.
pub const DENSE_EIGEN_BODIES: usize = 3000;

/// The whole spectrum of a large forest searches its values below `LOW_SEARCH_FACTOR · B / n`
/// by the counts while QL runs, `B` the spectrum's Gershgorin bound (`≥ λ_max`; numerical
/// choice: on the 1000-body chain and comb the counts do not confirm QL's values below about
/// `2.4e-3 λ_max / n`, their lowest 17–21, whose absolute errors are then a few hundredths of
/// `ε λ_max` against the counts' relative `RELATIVE_ACCURACY_FACTOR · n ε`; 0.01 searches
/// about four times that range, ~50 values, done before QL is. A value the counts do not confirm
/// above it is searched after QL, as before; one they confirm keeps QL's value, usually
/// closer than the search's, which stops once within the stated accuracy).
const LOW_SEARCH_FACTOR: f64 = 0.01;

/// At most `n / LOW_SEARCH_SHARE` values are searched beside QL (numerical choice: a graded
/// model — one near-rigid coupling makes `λ_max` huge — has most of its values below
/// [`LOW_SEARCH_FACTOR`]'s threshold, and searching them all from scratch would cost more
/// than QL; the chain's and the comb's ~50 are 5 % of them).
const LOW_SEARCH_SHARE: usize = 16;

/// Models with more bodies than this take the band route for the whole spectrum too
/// (numerical choice: measured crossover of the two routes on chains, ≈ 150–300 bodies).
pub const BAND_ROUTE_BODIES: usize = 200;

/// A band eigenvector `y` of `λ` is accepted when `‖K y − λ M y‖₁ ≤ BAND_RESIDUAL_FACTOR · n ε ·
/// (Σ_e k_e |g_e|ᵀ|g_eᵀ y| + λ Σ J |y|)`: a componentwise backward error of a few rounding
/// units per term (numerical choice), which a graded model passes as easily as a plain one.
pub const BAND_RESIDUAL_FACTOR: f64 = 16.0;

/// `√(x² + y²)` as [`f64::hypot`], but by the plain formula where neither square can overflow
/// or lose the larger part to underflow (the larger of `|x|`, `|y|` within [`HYPOT_RANGE`]:
/// within a couple of ulp of `hypot`), and `f64::hypot` outside. The library call is several
/// times dearer: it was 8 % of a 1000-body comb's modes (one per Givens rotation of the band
/// reduction) and 5 % of the damped modes of a 19-body car (moduli per mode and step).
pub fn hypot(x: f64, y: f64) -> f64 {
    let larger = x.abs().max(y.abs());
    if larger > HYPOT_RANGE.0 && larger < HYPOT_RANGE.1 { (x * x + y * y).sqrt() } else { x.hypot(y) }
}

/// See [`hypot`]: squares of these are normal numbers far from overflow.
pub const HYPOT_RANGE: (f64, f64) = (1e-150, 1e150);

/// `‖S K S‖∞` of the lower triangle of `k`.
fn scaled_norm(k: MatRef<'_, f64>, scale: &[f64]) -> f64 {
    let n = k.nrows();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let (r, c) = if i >= j { (i, j) } else { (j, i) };
                    (k[(r, c)] * scale[i] * scale[j]).abs()
                })
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

/// Relative bounds `factor · n ε ‖A‖ / λ` per eigenvalue (∞ at λ = 0).
fn norm_bounds(values: &[f64], factor: f64, norm: f64) -> Vec<f64> {
    let absolute = factor * values.len() as f64 * f64::EPSILON * norm;
    values.iter().map(|&l| if l > 0.0 { absolute / l } else { f64::INFINITY }).collect()
}

/// Dense route for a diagonal `M = S⁻²`: values, `S`-scaled vectors and `‖A‖∞`.
fn dense_diagonal(k: MatRef<'_, f64>, scale: &[f64]) -> Result<(Vec<f64>, Mat<f64>, f64)> {
    let n = k.nrows();
    let a = Mat::from_fn(n, n, |i, j| {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        k[(r, c)] * scale[i] * scale[j]
    });
    let (values, u) = symmetric_eigen(a.as_ref())?;
    let vectors = Mat::from_fn(n, n, |i, j| scale[i] * u[(i, j)]);
    Ok((values, vectors, scaled_norm(k, scale)))
}

/// The inverted problem `M φ = μ K φ` for a positive definite `K = L Lᵀ`: ascending `μ`,
/// `M`-normalised `φ`, and `‖L⁻¹ M L⁻ᵀ‖∞`; `None` when `K` is not positive definite.
fn dense_inverted(k: MatRef<'_, f64>, inertias: &[f64]) -> Option<(Vec<f64>, Mat<f64>, f64)> {
    let n = k.nrows();
    let llt = k.llt(Side::Lower).ok()?;
    let l = llt.L();
    // B = X Xᵀ with X = L⁻¹ M^{1/2}.
    let mut x = Mat::from_fn(n, n, |i, j| if i == j { inertias[i].sqrt() } else { 0.0 });
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), faer::Par::Seq);
    let b = &x * x.transpose();
    let (mu, mut phi) = symmetric_eigen(b.as_ref()).ok()?;
    // φ = L⁻ᵀ w, then M-normalised.
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(l.transpose(), phi.as_mut(), faer::Par::Seq);
    for c in 0..n {
        let norm = (0..n).map(|r| inertias[r] * phi[(r, c)] * phi[(r, c)]).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        for r in 0..n {
            phi[(r, c)] /= norm;
        }
    }
    let norm = (0..n).map(|i| (0..n).map(|j| b[(i, j)].abs()).sum::<f64>()).fold(0.0, f64::max);
    Some((mu, phi, norm))
}

/// Ascending eigenvalues and orthonormal eigenvectors of the symmetric matrix `a` (lower
/// triangle read): Householder tridiagonalisation, then the implicit QR iteration on the
/// tridiagonal with the vectors accumulated (LAPACK `dsteqr`).
///
/// faer 0.24's default switches to divide and conquer above 128 rows, and that returns
/// wrong eigenpairs on a near-degenerate cluster: on `samples::lumped_chain(1000, true)`
/// (seven eigenvalues within 1e-16 of each other, identical side branches) two of them come
/// out 3.5e-8 (relative) off, with residuals `‖A y − λ y‖` eight orders of magnitude above
/// rounding, where LAPACK's `dsyevd` and `dsyevr` (SciPy) are accurate. The QR path is forced
/// by a recursion threshold above any size, at about twice the cost on large matrices.
fn symmetric_eigen(a: MatRef<'_, f64>) -> Result<(Vec<f64>, Mat<f64>)> {
    use faer::linalg::evd::{self, SelfAdjointEvdParams};
    use faer::{Auto, Spec};
    let n = a.nrows();
    let params: Spec<SelfAdjointEvdParams, f64> =
        Spec::new(SelfAdjointEvdParams { recursion_threshold: usize::MAX, ..Auto::<f64>::auto() });
    let par = faer::Par::Seq;
    let scratch = evd::self_adjoint_evd_scratch::<f64>(n, evd::ComputeEigenvectors::Yes, par, params);
    let mut buffer = faer::dyn_stack::MemBuffer::new(scratch);
    let (mut s, mut u) = (faer::diag::Diag::<f64>::zeros(n), Mat::<f64>::zeros(n, n));
    evd::self_adjoint_evd(a, s.as_mut(), Some(u.as_mut()), par, faer::dyn_stack::MemStack::new(&mut buffer), params)
        .map_err(|_| Error::NoConvergence)?;
    Ok((s.column_vector().iter().copied().collect(), u))
}

/// Eigenvalues and right eigenvectors of a real, generally non-symmetric matrix.
///
/// Returns the eigenvalues (complex, in the order faer produces them: callers sort)
/// and the matching eigenvectors as the columns of a complex matrix.
pub fn general_eigen(a: MatRef<'_, f64>) -> Result<(Vec<c64>, Mat<c64>)> {
    let (values, vectors) = general_evd(a, true)?;
    Ok((values, vectors.unwrap_or_else(|| Mat::zeros(0, 0))))
}

/// The eigenvalues alone of a real, generally non-symmetric matrix, as [`general_eigen`]
/// gives them (the same QR iteration without the Schur vectors: a third of the cost on the
/// damped cluster problems).
pub fn general_eigenvalues(a: MatRef<'_, f64>) -> Result<Vec<c64>> {
    Ok(general_evd(a, false)?.0)
}

/// [`general_eigen`] with or without the vectors.
fn general_evd(a: MatRef<'_, f64>, with_vectors: bool) -> Result<(Vec<c64>, Option<Mat<c64>>)> {
    assert!(a.nrows() == a.ncols(), "matrix must be square");
    check_finite(a, "A")?;
    use faer::linalg::evd::{self, ComputeEigenvectors, EvdParams, SchurParams};
    use faer::{Auto, Spec};
    let n = a.nrows();
    // faer 0.24's blocked multishift QR with aggressive early deflation loops forever on the
    // first-order matrix of a long periodic chain (clusters of near-equal complex pairs; the
    // 400 × 400 one of `lumped_chain(200)` never returns). The unblocked double-shift QR
    // (LAPACK `dlahqr`, with its iteration limit) does not: it is forced by a blocking
    // threshold above any size, at the price of the blocked code's speed on large matrices.
    let params: Spec<EvdParams, f64> = Spec::new(EvdParams {
        schur: SchurParams { blocking_threshold: usize::MAX, ..Auto::<f64>::auto() },
        ..Auto::<f64>::auto()
    });
    let par = faer::Par::Seq;
    let right = if with_vectors { ComputeEigenvectors::Yes } else { ComputeEigenvectors::No };
    let scratch = evd::evd_scratch::<f64>(n, ComputeEigenvectors::No, right, par, params);
    let mut buffer = faer::dyn_stack::MemBuffer::new(scratch);
    let (mut re, mut im) = (faer::diag::Diag::<f64>::zeros(n), faer::diag::Diag::<f64>::zeros(n));
    let mut u = with_vectors.then(|| Mat::<f64>::zeros(n, n));
    evd::evd_real(
        a,
        re.as_mut(),
        im.as_mut(),
        None,
        u.as_mut().map(|u| u.as_mut()),
        par,
        faer::dyn_stack::MemStack::new(&mut buffer),
        params,
    )
    .map_err(|_| Error::NoConvergence)?;
    // Complex pairs come as (re, +im), (re, −im) with vectors u_j ± i u_{j+1}.
    let mut values = Vec::with_capacity(n);
    let mut vectors = u.as_ref().map(|_| Mat::<c64>::zeros(n, n));
    let mut j = 0;
    while j < n {
        if im[j] == 0.0 || j + 1 == n {
            values.push(c64::new(re[j], im[j]));
            if let (Some(u), Some(vectors)) = (&u, &mut vectors) {
                for i in 0..n {
                    vectors[(i, j)] = c64::new(u[(i, j)], 0.0);
                }
            }
            j += 1;
        } else {
            values.extend([c64::new(re[j], im[j]), c64::new(re[j], -im[j])]);
            if let (Some(u), Some(vectors)) = (&u, &mut vectors) {
                for i in 0..n {
                    vectors[(i, j)] = c64::new(u[(i, j)], u[(i, j + 1)]);
                    vectors[(i, j + 1)] = c64::new(u[(i, j)], -u[(i, j + 1)]);
                }
            }
            j += 2;
        }
    }
    Ok((values, vectors))
}

/// An orthonormal basis of the `k`-dimensional (near-)null space of the square complex `a`:
/// the right singular vectors of its `k` smallest singular values, columns in ascending order
/// of them. Where [`general_eigen`]'s eigenvectors of a repeated (semisimple) eigenvalue `μ`
/// come out nearly dependent, `null_space(A − μI, multiplicity)` spans its eigenspace.
///
/// # Panics
/// If `a` is not square or `k` exceeds its size.
#[track_caller]
pub fn null_space(a: MatRef<'_, c64>, k: usize) -> Result<Mat<c64>> {
    assert!(a.nrows() == a.ncols() && k <= a.nrows(), "square matrix and k <= n");
    for col in 0..a.ncols() {
        if let Some(row) = (0..a.nrows()).find(|&r| !(a[(r, col)].re.is_finite() && a[(r, col)].im.is_finite())) {
            return Err(Error::NonFinite { matrix: "A", row, col });
        }
    }
    let svd = a.svd().map_err(|_| Error::NoConvergence)?;
    let s = svd.S().column_vector();
    let mut order: Vec<usize> = (0..a.ncols()).collect();
    order.sort_by(|&i, &j| s[i].re.total_cmp(&s[j].re));
    let v = svd.V();
    Ok(Mat::from_fn(a.nrows(), k, |r, c| v[(r, order[c])]))
}

/// A partial-pivoting LU factorization of a square complex matrix, reusable for many
/// right-hand sides.
#[derive(Debug)]
pub struct ComplexLu {
    lu: faer::linalg::solvers::PartialPivLu<c64>,
}

impl ComplexLu {
    /// Factors `a`. Fails with [`Error::Singular`] when a pivot is zero or the
    /// reciprocal condition estimate from the pivots is below machine precision.
    pub fn new(a: MatRef<'_, c64>) -> Result<Self> {
        assert!(a.nrows() == a.ncols(), "matrix must be square");
        let lu = a.partial_piv_lu();
        let u = lu.U();
        let mut max = 0.0f64;
        let mut min = f64::INFINITY;
        for i in 0..u.nrows() {
            let d = u[(i, i)].norm();
            max = max.max(d);
            min = min.min(d);
        }
        if min.is_nan() || min <= max * f64::EPSILON {
            return Err(Error::Singular);
        }
        Ok(Self { lu })
    }

    /// Solves `A x = b` for every column of `rhs`, returning `x`.
    pub fn solve(&self, rhs: MatRef<'_, c64>) -> Mat<c64> {
        use faer::linalg::solvers::Solve;
        self.lu.solve(rhs)
    }
}

/// The least-squares solution of `A x ≈ b` for each column of `b` through the normal
/// equations, with `(AᵀA)⁻¹` — the unscaled covariance of the coefficients. For the small,
/// well-conditioned fits of order tracking and model updating (the caller keeps the columns
/// apart: normal equations square the condition number); `Singular` when `AᵀA` is not
/// positive definite to working precision.
pub fn least_squares(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<(Mat<f64>, Mat<f64>)> {
    use faer::linalg::solvers::{DenseSolveCore, Solve};
    let normal = a.transpose() * a;
    let rhs = a.transpose() * b;
    let llt = normal.llt(Side::Lower).map_err(|_| Error::Singular)?;
    Ok((llt.solve(&rhs), llt.inverse()))
}

/// The solution of `A x = b` for a symmetric positive definite `A` (Cholesky; only the lower
/// triangle is read): for normal equations the caller has accumulated itself, e.g. in
/// chunks of a long record. `Singular` when `A` is not positive definite to working
/// precision.
pub fn solve_positive_definite(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Mat<f64>> {
    use faer::linalg::solvers::Solve;
    Ok(a.llt(Side::Lower).map_err(|_| Error::Singular)?.solve(b))
}

#[cfg(test)]
mod tests {

    /// The kept work arrays (`scratch::WORK`, `scratch::VECTORS_WORK`) carry nothing from one
    /// solve to the next: filled with NaN in between, the forest route gives the same values
    /// and vectors to the bit. (The inverse iteration does not clear its array; on a chain
    /// numbered along itself there is no Householder copy either, so the counts are the first
    /// to take `WORK`.)
    #[test]
    fn kept_work_array_does_not_change_a_solve() {
        let inertias = [0.3, 0.02, 0.5, 0.01, 1.2, 0.04, 0.7];
        let spring = |stiffness: f64, i: usize, j: Option<usize>| SpringTerm {
            stiffness,
            first: (i, 1.0),
            second: j.map(|j| (j, -1.0)),
        };
        let springs = [
            spring(3e4, 0, Some(1)),
            spring(1e5, 1, Some(2)),
            spring(2e3, 2, Some(3)),
            spring(5e4, 3, Some(4)),
            spring(8e4, 4, Some(5)),
            spring(1e4, 5, Some(6)),
            spring(4e5, 6, None),
        ];
        let solve = || {
            let eig = SymmetricDefiniteEigen::of_springs(&inertias, &springs).unwrap();
            assert_eq!(eig.method(), EigenMethod::ForestAccurate);
            (
                eig.values().to_vec(),
                (0..7).flat_map(|c| eig.vectors().col(c).iter().copied().collect::<Vec<_>>()).collect::<Vec<_>>(),
            )
        };
        let first = solve();
        scratch::keep(&scratch::WORK, vec![f64::NAN; 4096]);
        scratch::keep(&scratch::VECTORS_WORK, vec![f64::NAN; 4096]);
        assert_eq!(solve(), first);
    }
    use super::*;

    /// [`hypot`] is `f64::hypot` to a couple of ulp inside its fast range (`√(x² + y²)` rounds
    /// three times, each half an ulp) and exactly `hypot` outside it (1e±200, subnormals, zero).
    #[test]
    fn hypot_is_the_library_hypot_to_rounding() {
        let parts = [0.0, 5e-324, 1e-200, 1e-151, 3e-8, 0.7, 1.0, 4.2e3, 1e149, 1e151, 1e200, f64::MAX];
        for &a in &parts {
            for &b in &parts {
                for (x, y) in [(a, b), (-a, b), (a, -b)] {
                    let (ours, reference) = (hypot(x, y), x.hypot(y));
                    let larger = x.abs().max(y.abs());
                    if larger > HYPOT_RANGE.0 && larger < HYPOT_RANGE.1 {
                        assert!((ours - reference).abs() <= 2.0 * f64::EPSILON * reference, "{x}, {y}");
                    } else {
                        assert_eq!(ours, reference, "{x}, {y}");
                    }
                }
            }
        }
    }

    /// A straight line through exact points comes back exactly, and the covariance is
    /// `(AᵀA)⁻¹`: for x = 0, 1, 2, 3 the slope's variance factor is 1/5.
    #[test]
    fn least_squares_recovers_a_line_and_its_covariance() {
        let a = Mat::from_fn(4, 2, |i, j| if j == 0 { 1.0 } else { i as f64 });
        let b = Mat::from_fn(4, 1, |i, _| 2.0 - 0.5 * i as f64);
        let (x, c) = least_squares(a.as_ref(), b.as_ref()).unwrap();
        assert!((x[(0, 0)] - 2.0).abs() < 1e-14 && (x[(1, 0)] + 0.5).abs() < 1e-14);
        assert!((c[(1, 1)] - 0.2).abs() < 1e-14, "{:?}", c[(1, 1)]);
        let dependent = Mat::from_fn(4, 2, |i, _| i as f64);
        assert!(least_squares(dependent.as_ref(), b.as_ref()).is_err());
    }

    /// The Cholesky route gives what the normal-equations route gives, and refuses a
    /// singular matrix.
    #[test]
    fn positive_definite_solve_agrees_with_least_squares() {
        let a = Mat::from_fn(5, 3, |i, j| ((i + 1) as f64).powi(j as i32));
        let b = Mat::from_fn(5, 1, |i, _| (i as f64).sin());
        let (x, _) = least_squares(a.as_ref(), b.as_ref()).unwrap();
        let y = solve_positive_definite((a.transpose() * &a).as_ref(), (a.transpose() * &b).as_ref()).unwrap();
        assert!((&x - &y).norm_max() <= 1e-12 * x.norm_max(), "{x:?} {y:?}");
        assert!(solve_positive_definite(Mat::<f64>::zeros(2, 2).as_ref(), Mat::<f64>::zeros(2, 1).as_ref()).is_err());
    }

    /// K φ = λ M φ residuals and M-orthonormality, scaled by ε·n·‖·‖ (faer's own test habit).
    fn check_solution(k: MatRef<'_, f64>, m: MatRef<'_, f64>, eig: &SymmetricDefiniteEigen) {
        let n = k.nrows();
        let phi = eig.vectors();
        let tol = 1e2 * f64::EPSILON * n as f64;
        let knorm = k.norm_max();
        let mnorm = m.norm_max();
        let kp = k * phi;
        let mp = m * phi;
        for j in 0..n {
            for i in 0..n {
                let r = kp[(i, j)] - eig.values()[j] * mp[(i, j)];
                assert!(r.abs() <= tol * (knorm + eig.values()[j].abs() * mnorm) * 10.0);
            }
        }
        let g = phi.transpose() * &mp;
        for j in 0..n {
            for i in 0..n {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((g[(i, j)] - want).abs() <= tol * 10.0, "PhiT M Phi != I");
            }
        }
        assert!(eig.values().windows(2).all(|w| w[0] <= w[1]));
    }

    fn sample_k() -> Mat<f64> {
        Mat::from_fn(3, 3, |i, j| [[3.0, -1.0, 0.0], [-1.0, 2.0, -1.0], [0.0, -1.0, 1.0]][i][j])
    }

    #[test]
    fn diagonal_and_cholesky_routes_agree() {
        let k = sample_k();
        let md = Mat::from_fn(3, 3, |i, j| if i == j { [2.0, 0.5, 1.5][i] } else { 0.0 });
        let mut mf = md.clone();
        mf[(1, 0)] = 0.1;
        mf[(0, 1)] = 0.1;
        let a = SymmetricDefiniteEigen::new(k.as_ref(), md.as_ref()).unwrap();
        check_solution(k.as_ref(), md.as_ref(), &a);
        let b = SymmetricDefiniteEigen::new(k.as_ref(), mf.as_ref()).unwrap();
        check_solution(k.as_ref(), mf.as_ref(), &b);
        // Same problem with the off-diagonal removed again must reproduce the diagonal route.
        let mut md2 = mf.clone();
        md2[(1, 0)] = 1e-300;
        md2[(0, 1)] = 1e-300;
        let c = SymmetricDefiniteEigen::new(k.as_ref(), md2.as_ref()).unwrap();
        for (x, y) in a.values().iter().zip(c.values()) {
            assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0));
        }
    }

    /// A loop (no forest: the dense route) spanning thirty decades: the direct route is
    /// accurate at the top, the inverted one at the bottom, neither in the middle — and the
    /// reported bound says so instead of printing a wrong digit silently.
    #[test]
    fn the_dense_route_reports_what_it_cannot_resolve() {
        let spring = |i, j| SpringTerm { stiffness: 1.0, first: (i, 1.0), second: Some((j, -1.0)) };
        let springs =
            [spring(0, 1), spring(1, 2), spring(2, 0), SpringTerm { stiffness: 1.0, first: (0, 1.0), second: None }];
        let eig = SymmetricDefiniteEigen::of_springs(&[1.0, 1e-15, 1e-30], &springs).unwrap();
        assert!(matches!(eig.method(), EigenMethod::Dense | EigenMethod::DenseInverted));
        let bounds = eig.relative_accuracy();
        // Bottom (≈ 1) from the inverted problem, top (≈ 2e30) from the direct one.
        assert!(bounds[0] < 1e-12 && bounds[2] < 1e-12, "{bounds:?}");
        // The middle eigenvalue (≈ 1e15) is 15 decades from both ends: n ε 1e15 ≈ 0.7.
        assert!(bounds[1] > 1e-3, "{bounds:?}");
        let values = eig.values();
        assert!((values[0] - 1.0).abs() < 1e-6 && values.iter().all(|v| v.is_finite()), "{values:?}");
    }

    #[test]
    fn rejects_massless_dof_and_nan() {
        let k = sample_k();
        let m = Mat::from_fn(3, 3, |i, j| if i == j { [1.0, 0.0, 1.0][i] } else { 0.0 });
        assert!(matches!(
            SymmetricDefiniteEigen::new(k.as_ref(), m.as_ref()),
            Err(Error::MassNotPositiveDefinite { index: 1, .. })
        ));
        let mut kn = sample_k();
        kn[(2, 1)] = f64::NAN;
        let m = Mat::<f64>::identity(3, 3);
        assert!(matches!(
            SymmetricDefiniteEigen::new(kn.as_ref(), m.as_ref()),
            Err(Error::NonFinite { matrix: "K", row: 2, col: 1 })
        ));
    }

    #[test]
    fn complex_lu_solves_and_detects_singularity() {
        let a = Mat::from_fn(2, 2, |i, j| {
            [[c64::new(2.0, 1.0), c64::new(-1.0, 0.0)], [c64::new(-1.0, 0.0), c64::new(1.0, 0.5)]][i][j]
        });
        let b = Mat::from_fn(2, 1, |i, _| [c64::new(1.0, 0.0), c64::new(0.0, 1.0)][i]);
        let lu = ComplexLu::new(a.as_ref()).unwrap();
        let x = lu.solve(b.as_ref());
        let r = &a * &x - &b;
        assert!(r.norm_max() < 1e-14);
        let s = Mat::from_fn(2, 2, |_, _| c64::new(1.0, 1.0));
        assert!(matches!(ComplexLu::new(s.as_ref()), Err(Error::Singular)));
    }

    #[test]
    fn general_eigen_of_a_rotation_generator() {
        // [[0, 1], [-4, 0]] has eigenvalues ±2i.
        let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-4.0, 0.0]][i][j]);
        let (vals, _) = general_eigen(a.as_ref()).unwrap();
        let mut ims: Vec<f64> = vals.iter().map(|v| v.im).collect();
        ims.sort_by(f64::total_cmp);
        assert!((ims[0] + 2.0).abs() < 1e-14 && (ims[1] - 2.0).abs() < 1e-14);
        assert!(vals.iter().all(|v| v.re.abs() < 1e-14));
    }

    /// The eigenvalues alone are the ones the full solve gives, in the same order, exactly
    /// (the same QR iteration on the Hessenberg form, without the Schur vectors), on a
    /// damped-oscillator-like matrix with complex pairs and a real pair.
    #[test]
    fn eigenvalues_alone_are_those_of_the_full_solve() {
        let n = 12;
        let a = Mat::from_fn(n, n, |i, j| {
            let r = crate::random::uniform(5, 0, (i * n + j) as u64) - 0.5;
            r + if j == (i + 1) % n { 3.0 } else { 0.0 } - if i == (j + 1) % n { 2.0 } else { 0.0 }
        });
        let (full, _) = general_eigen(a.as_ref()).unwrap();
        let alone = general_eigenvalues(a.as_ref()).unwrap();
        assert_eq!(alone, full);
        assert!(full.iter().any(|v| v.im != 0.0) && full.iter().any(|v| v.im == 0.0));
    }

    /// A 4 × 4 complex matrix `Q diag(0, 0, 1 + i, 3) Qᴴ` (a unitary `Q` from a Householder
    /// reflection): the null space found is orthonormal, annihilated to rounding, and the
    /// span of `Q`'s first two columns. Tolerance: a few ε times ‖A‖ = 3.
    #[test]
    fn null_space_of_a_rank_two_matrix() {
        let w = [c64::new(0.5, 0.1), c64::new(-0.3, 0.4), c64::new(0.2, -0.2), c64::new(0.6, 0.0)];
        let ww: f64 = w.iter().map(|z| z.norm_sqr()).sum();
        let q = Mat::from_fn(4, 4, |i, j| {
            let id = if i == j { c64::new(1.0, 0.0) } else { c64::new(0.0, 0.0) };
            id - w[i] * w[j].conj() * (2.0 / ww)
        });
        let d = [c64::new(0.0, 0.0), c64::new(0.0, 0.0), c64::new(1.0, 1.0), c64::new(3.0, 0.0)];
        let a = Mat::from_fn(4, 4, |i, j| {
            (0..4).fold(c64::new(0.0, 0.0), |acc, k| acc + q[(i, k)] * d[k] * q[(j, k)].conj())
        });
        let v = null_space(a.as_ref(), 2).unwrap();
        assert!((&a * &v).norm_max() < 1e-14);
        let gram = v.adjoint() * &v;
        assert!((&gram - Mat::<c64>::identity(2, 2)).norm_max() < 1e-14);
        // Inside span(q₀, q₁): nothing along q₂, q₃.
        let outside = q.subcols(2, 2).adjoint() * &v;
        assert!(outside.norm_max() < 1e-14);
    }
}
