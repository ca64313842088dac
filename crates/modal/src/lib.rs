//! # modal — natural frequencies, mode shapes and where each mode lives
//!
//! For an assembled driveline ([`driveline::Assembly`]) this crate solves the undamped
//! eigenproblem
//!
//! ```text
//! K φ = ω² M φ,        Φᵀ M Φ = I,   Φᵀ K Φ = diag(ω²)
//! ```
//!
//! directly as a symmetric-definite problem (MODEL.md §5.5; the thesis's `K⁻¹M` route is
//! neither needed nor symmetric), and the damped modes from the first-order form
//! `ẋ = [[0, I], [−M⁻¹K, −M⁻¹C]] x`. Each mode reports its share of kinetic energy per
//! body (`J_b φ_b²`) and of strain energy per spring (`k_e (strain_e)² / ω²`): the two
//! lists that name a peak's cause.
//!
//! [`sensitivity`] gives exact eigenvalue derivatives `dλ/dp = φᵀ(∂K − λ ∂M)φ` for every
//! inertia and stiffness and the thesis's one-at-a-time finite change (Fig. 6.8), with each
//! perturbed mode tracked to its unperturbed twin by the modal assurance criterion (MAC).
//!
//! ```
//! use driveline::{Driveline, samples};
//! let asm = Driveline::new(samples::rabeih_2wd())?.assemble(None)?;
//! let modes = modal::Modes::new(&asm)?;
//! // Thesis Table 4.3: the first natural frequency of the 2WD car is 4.03 Hz.
//! assert_eq!(format!("{:.2}", modes.frequency_hz(0)), "4.03");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! A driveline without ground has a rigid-body mode: it is returned at exactly 0 Hz with
//! no strain energy and no damping ratio, never as NaN.

mod condense;
mod damped;
mod sensitivity;
mod tyres;

pub use sensitivity::{
    RANK_RESOLUTION_PERCENT, Sensitivity, SensitivityEntry, frequency_log_derivatives, sensitivity, sensitivity_in_set,
};
pub use tyres::{PRESSURE_STEP_BAR, REPORTED_LOSS_FRACTION, TyreMode, tyre_modes};

use driveline::Assembly;
use linalg::{Mat, MatRef, SymmetricDefiniteEigen, c64};
use std::f64::consts::PI;
use std::sync::Arc;

/// Errors of the modal analysis.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The linear-algebra core failed (no convergence, non-finite input).
    #[error(transparent)]
    Linalg(#[from] linalg::Error),
    /// Building the (perturbed) driveline failed.
    #[error(transparent)]
    Driveline(#[from] driveline::Error),
    /// A mode number outside `1..=n` was asked for.
    #[error("mode {mode} does not exist: this driveline has modes 1 to {count}")]
    NoSuchMode {
        /// The mode asked for, counted from 1.
        mode: usize,
        /// Number of modes.
        count: usize,
    },
}

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Relative gap below which two eigenvalues are treated as one repeated eigenvalue
/// (numerical choice: far above rounding, ~1e-16, and far below any physical split).
pub const REPEATED_EIGENVALUE_RELATIVE_GAP: f64 = 1e-9;

/// Entries of a mode shape this close (relative) to its largest magnitude count as tied for
/// the sign convention, which then takes the first (numerical choice: far above the
/// rounding of a symmetric mode's equal ends, far below any physical difference).
const SIGN_TIE_RELATIVE: f64 = 1e-12;

/// The damped counterpart of an undamped mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DampedMode {
    /// Damped natural frequency `Im(s)/2π` \[Hz\] (0 for an overdamped or rigid-body mode).
    pub frequency_hz: f64,
    /// Damping ratio `ζ = −Re(s)/|s|`; `None` for a rigid-body mode, where it is undefined.
    pub damping_ratio: Option<f64>,
    /// The first-order eigenvalue `s` [1/s] (upper half-plane member of the pair).
    pub eigenvalue: c64,
}

/// One mode as a value: what [`Modes::mode`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Its index (0-based, ascending frequency).
    pub index: usize,
    /// Undamped natural frequency \[Hz\].
    pub frequency_hz: f64,
    /// Bound on the relative error of the frequency ([`Modes::relative_accuracy`]).
    pub relative_accuracy: f64,
    /// The damped counterpart.
    pub damped: DampedMode,
    /// The `M`-normalised shape, one entry per body.
    pub shape: Vec<f64>,
    /// The body holding most kinetic energy and its share.
    pub dominant_body: (String, f64),
    /// The spring holding most strain energy and its share (`None` for a rigid-body mode).
    pub dominant_spring: Option<(String, f64)>,
}

/// Which modes to compute: every one, or a part of the spectrum for models of thousands of
/// bodies (a discretised shaft), where the search pattern and the report need only the
/// modes below a few hundred hertz. On a tree a selection costs `O(n)` per mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModeSelection {
    /// Every mode.
    All,
    /// The lowest `k` modes.
    Lowest(usize),
    /// Every mode below this natural frequency \[Hz\].
    BelowHz(f64),
}

impl ModeSelection {
    fn eigen(self) -> linalg::Selection {
        match self {
            ModeSelection::All => linalg::Selection::All,
            ModeSelection::Lowest(k) => linalg::Selection::Lowest(k),
            ModeSelection::BelowHz(f) => linalg::Selection::Below((2.0 * PI * f).powi(2)),
        }
    }
}

/// Above this many bodies a failed tree refinement of the damped modes is not followed by the
/// dense first-order route (`2n × 2n`, `O(n³)`: ~1 s at 400 bodies, a minute at 1000); the damped
/// modes are then reported as not computed ([`DampedRoute::None`]).
pub const DENSE_DAMPED_BODIES: usize = 400;

/// How the damped modes of a [`Modes`] were found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum DampedRoute {
    /// Not computed ([`Modes::undamped`], or no route could: a massless junction off the
    /// tree, or a model above [`DENSE_DAMPED_BODIES`] whose tree refinement failed).
    None,
    /// Each undamped mode refined on `(s²M + sC + K)x = 0` along the tree, checked.
    TreeRefined,
    /// The dense `2n × 2n` first-order form.
    FirstOrder,
    /// [`DampedRoute::TreeRefined`] for every mode that passed its checks; the others (tight
    /// clusters of a model above [`DENSE_DAMPED_BODIES`]) have no damping ratio.
    TreeRefinedPartly,
}

/// Undamped and damped modes of an assembled driveline.
///
/// Invariants: modes are sorted by undamped natural frequency, ascending; shapes are
/// `M`-normalised; within a repeated eigenvalue the basis is rotated so that each vector is
/// as localised along the degree-of-freedom order as possible (deterministic), and the
/// largest entry of every shape is positive.
#[derive(Debug, Clone)]
pub struct Modes {
    eigenvalues: Vec<f64>,
    relative_accuracy: Vec<f64>,
    shapes: Mat<f64>,
    damped: Vec<DampedMode>,
    damped_route: DampedRoute,
    /// Per body `J`, and the springs: the energy shares follow from them and the shapes on
    /// demand (two more `n × n` matrices would cost a large model more than its modes).
    inertias: Arc<[f64]>,
    springs: Arc<[linalg::SpringTerm]>,
    body_names: Arc<[String]>,
    spring_names: Arc<[String]>,
}

impl Modes {
    /// Undamped and damped modal analysis of `asm`.
    pub fn new(asm: &Assembly) -> Result<Self> {
        Self::selected(asm, ModeSelection::All)
    }

    /// As [`Modes::new`], for a [`ModeSelection`] of the modes (ascending from the lowest).
    pub fn selected(asm: &Assembly, selection: ModeSelection) -> Result<Self> {
        let undamped = undamped(asm, selection)?;
        let (eigenvalues, shapes) = (&undamped.values, undamped.shapes.as_ref());
        // The tree refinement of the undamped modes, checked; else the dense first-order form.
        let refined = damped::refine(asm, eigenvalues, shapes, undamped.forest.as_ref());
        // The first-order form needs M⁻¹ (no massless junction) and is O(n³) (not for models
        // of thousands of bodies): where it cannot run, a mode without a refined damped
        // counterpart is reported undamped, without a damping ratio.
        let dense_possible = !asm.inertias().contains(&0.0) && asm.len() <= DENSE_DAMPED_BODIES;
        let (damped, route) = match refined {
            Some(d) if d.iter().all(Option::is_some) => {
                let mut all = Vec::with_capacity(d.len());
                all.extend(d.into_iter().flatten());
                (all, DampedRoute::TreeRefined)
            }
            Some(d) if !dense_possible => {
                let copies = undamped_copies(eigenvalues);
                (d.into_iter().zip(copies).map(|(r, u)| r.unwrap_or(u)).collect(), DampedRoute::TreeRefinedPartly)
            }
            None if !dense_possible => (undamped_copies(eigenvalues), DampedRoute::None),
            _ => (damped_modes(asm, eigenvalues, shapes)?, DampedRoute::FirstOrder),
        };
        let mut modes = Self::with_damped(asm, undamped, damped);
        modes.damped_route = route;
        Ok(modes)
    }

    /// As [`Modes::new`], with the damped modes from the dense first-order form only
    /// (`2n × 2n` general eigen solve), whatever the structure: for cross-checks and
    /// benchmarks. [`Modes::new`] refines the undamped modes on the quadratic problem along
    /// the tree instead, checked, and falls back to this route.
    pub fn new_first_order(asm: &Assembly) -> Result<Self> {
        let undamped = undamped(asm, ModeSelection::All)?;
        if asm.inertias().contains(&0.0) {
            // No M⁻¹ for the first-order form: reported undamped.
            let copies = undamped_copies(&undamped.values);
            return Ok(Self::with_damped(asm, undamped, copies));
        }
        let damped = damped_modes(asm, &undamped.values, undamped.shapes.as_ref())?;
        let mut modes = Self::with_damped(asm, undamped, damped);
        modes.damped_route = DampedRoute::FirstOrder;
        Ok(modes)
    }

    /// Undamped analysis only (damped modes are reported as `None`-damped copies of the
    /// undamped ones); cheaper, for sweeps and sensitivity studies.
    pub fn undamped(asm: &Assembly) -> Result<Self> {
        Self::undamped_selected(asm, ModeSelection::All)
    }

    /// As [`Modes::undamped`], for a [`ModeSelection`] of the modes.
    pub fn undamped_selected(asm: &Assembly, selection: ModeSelection) -> Result<Self> {
        let undamped = undamped(asm, selection)?;
        let damped = undamped_copies(&undamped.values);
        Ok(Self::with_damped(asm, undamped, damped))
    }

    fn with_damped(
        asm: &Assembly,
        Undamped { values: eigenvalues, shapes, accuracy: relative_accuracy, springs, .. }: Undamped,
        damped: Vec<DampedMode>,
    ) -> Self {
        Self {
            eigenvalues,
            relative_accuracy,
            shapes,
            damped,
            damped_route: DampedRoute::None,
            inertias: asm.inertias().into(),
            springs: springs.into(),
            body_names: asm.shared_body_names(),
            spring_names: asm.shared_spring_names(),
        }
    }

    /// Number of modes: one per body with inertia (massless junctions are condensed out).
    pub fn len(&self) -> usize {
        self.eigenvalues.len()
    }

    /// Always false for a valid driveline.
    pub fn is_empty(&self) -> bool {
        self.eigenvalues.is_empty()
    }

    /// `λ = ω²` of mode `i` (0-based) [rad²/s²].
    pub fn eigenvalue(&self, i: usize) -> f64 {
        self.eigenvalues[i]
    }

    /// A bound on the relative error of mode `i`'s natural frequency (half that of its
    /// eigenvalue): a few `n ε` on the accurate forest route whatever the scaling, the
    /// a-priori bound of the dense route otherwise (`linalg::SymmetricDefiniteEigen::
    /// relative_accuracy`). 0 for an exact rigid-body mode.
    pub fn relative_accuracy(&self, i: usize) -> f64 {
        if self.eigenvalues[i] == 0.0 { 0.0 } else { 0.5 * self.relative_accuracy[i] }
    }

    /// Undamped natural angular frequency of mode `i` [rad/s].
    pub fn omega(&self, i: usize) -> f64 {
        self.eigenvalues[i].sqrt()
    }

    /// Undamped natural frequency of mode `i` \[Hz\].
    pub fn frequency_hz(&self, i: usize) -> f64 {
        self.omega(i) / (2.0 * PI)
    }

    /// All undamped natural frequencies \[Hz\], ascending.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.frequency_hz(i)).collect()
    }

    /// `M`-normalised mode shapes, one column per mode.
    pub fn shapes(&self) -> MatRef<'_, f64> {
        self.shapes.as_ref()
    }

    /// Which route produced the damped modes.
    pub fn damped_route(&self) -> DampedRoute {
        self.damped_route
    }

    /// The damped counterpart of mode `i`.
    pub fn damped(&self, i: usize) -> DampedMode {
        self.damped[i]
    }

    /// Mode `i` (0-based) as one value: frequency, accuracy, damped mode, shape and where it
    /// lives.
    pub fn mode(&self, i: usize) -> Mode {
        let (body, share) = self.dominant_body(i);
        Mode {
            index: i,
            frequency_hz: self.frequency_hz(i),
            relative_accuracy: self.relative_accuracy(i),
            damped: self.damped[i],
            shape: self.shapes.col(i).iter().copied().collect(),
            dominant_body: (body.to_owned(), share),
            dominant_spring: self.dominant_spring(i).map(|(s, x)| (s.to_owned(), x)),
        }
    }

    /// Body names, in the order of [`Modes::kinetic_energy_shares`].
    pub fn body_names(&self) -> &[String] {
        &self.body_names
    }

    /// Spring names, in the order of [`Modes::strain_energy_shares`].
    pub fn spring_names(&self) -> &[String] {
        &self.spring_names
    }

    /// Share of mode `i`'s kinetic energy held by each body (sums to 1).
    pub fn kinetic_energy_shares(&self, i: usize) -> Vec<f64> {
        self.kinetic(i).collect()
    }

    /// Share of mode `i`'s strain energy held by each spring (sums to 1; all 0 for a
    /// rigid-body mode, which strains nothing).
    pub fn strain_energy_shares(&self, i: usize) -> Vec<f64> {
        self.strain(i).collect()
    }

    /// The body holding most of mode `i`'s kinetic energy, with its share (of bodies with equal
    /// shares to [`DOMINANT_TIE_RELATIVE`], the first listed).
    pub fn dominant_body(&self, i: usize) -> (&str, f64) {
        dominant(&self.body_names, self.kinetic(i))
    }

    /// The spring holding most of mode `i`'s strain energy, with its share (`None` for a
    /// rigid-body mode; of springs with equal shares to [`DOMINANT_TIE_RELATIVE`], the first
    /// listed).
    pub fn dominant_spring(&self, i: usize) -> Option<(&str, f64)> {
        (self.eigenvalues[i] > 0.0).then(|| dominant(&self.spring_names, self.strain(i)))
    }

    /// Kinetic energy shares of mode `i`, `J_b φ_b²` (`φ` is `M`-normalised).
    fn kinetic(&self, i: usize) -> impl Iterator<Item = f64> + '_ {
        self.shapes.col_as_slice(i).iter().zip(self.inertias.iter()).map(|(phi, j)| j * phi * phi)
    }

    /// Strain energy shares of mode `i`, `k_e (strain_e)² / λ` (0 for a rigid-body mode).
    fn strain(&self, i: usize) -> impl Iterator<Item = f64> + '_ {
        let (phi, lambda) = (self.shapes.col_as_slice(i), self.eigenvalues[i]);
        self.springs.iter().map(move |s| {
            if lambda == 0.0 {
                return 0.0;
            }
            s.stiffness * s.strain(phi).powi(2) / lambda
        })
    }
}

/// [`undamped`]'s rotation of a cluster for two modes (two identical wheels, the common
/// case): the 2 × 2 Gram matrix `B = Φcᵀ (M W) Φc` from three dot products and its Jacobi
/// rotation in closed form (Rutishauser's stable formulas: `t = tan φ` the smaller root of
/// `t² + 2θt − 1 = 0`), eigenvectors in ascending order of their eigenvalues, the signs
/// fixed. `false`, the columns untouched, where `B` is not finite (the general route reports
/// it). The general route — two matrix products and a dense eigensolve — cost the 19-body
/// 4WD car's one pair 1.5 µs of its 18.8 (`undamped_19`).
fn rotate_pair(mut columns: linalg::MatMut<'_, f64>, weight: &[f64]) -> bool {
    let (b11, b12, b22) = {
        let view = columns.as_ref();
        let (a, b) = (view.col(0), view.col(1));
        weight.iter().enumerate().fold((0.0, 0.0, 0.0), |(p, q, r), (i, w)| {
            let (x, y) = (a[i], b[i]);
            (p + w * x * x, q + w * x * y, r + w * y * y)
        })
    };
    if !(b11.is_finite() && b12.is_finite() && b22.is_finite()) {
        return false;
    }
    // The rotation (c, s) with (c, −s) and (s, c) the eigenvectors of b11 − t b12, b22 + t b12.
    let (c, s, low, high) = if b12 == 0.0 {
        (1.0, 0.0, b11, b22)
    } else {
        let theta = (b22 - b11) / (2.0 * b12);
        // Beyond `HYPOT_RANGE` θ² would be near overflow, and t = 1/(2θ) to working precision.
        let t = if theta.abs() > linalg::HYPOT_RANGE.1 {
            0.5 / theta
        } else {
            theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt())
        };
        let c = 1.0 / (t * t + 1.0).sqrt();
        (c, t * c, b11 - t * b12, b22 + t * b12)
    };
    let (first, second) = if low <= high { ((c, -s), (s, c)) } else { ((s, c), (c, -s)) };
    for r in 0..columns.nrows() {
        let (x, y) = (columns[(r, 0)], columns[(r, 1)]);
        columns[(r, 0)] = first.0 * x + first.1 * y;
        columns[(r, 1)] = second.0 * x + second.1 * y;
    }
    for mut column in columns.col_iter_mut() {
        fix_sign(column.as_mut().try_as_col_major_mut().expect("faer's columns are contiguous").as_slice_mut());
    }
    true
}

/// Damped modes reported as their undamped counterparts, with no damping ratio.
fn undamped_copies(eigenvalues: &[f64]) -> Vec<DampedMode> {
    eigenvalues
        .iter()
        .map(|&l| DampedMode {
            frequency_hz: l.sqrt() / (2.0 * PI),
            damping_ratio: None,
            eigenvalue: c64::new(0.0, l.sqrt()),
        })
        .collect()
}

/// Energy shares within this relative distance of the largest count as equal for
/// [`Modes::dominant_body`] and [`Modes::dominant_spring`], and the first listed of them is
/// reported (numerical choice: symmetric parts — two identical wheels — hold equal shares in
/// exact arithmetic that differ by rounding, ~1e-15 relative, which would otherwise pick
/// either by the last bits of the solve; far below any difference the printed whole
/// percentages show).
pub const DOMINANT_TIE_RELATIVE: f64 = 1e-9;

fn dominant(names: &[String], shares: impl Iterator<Item = f64>) -> (&str, f64) {
    let shares: Vec<f64> = shares.collect();
    let largest = shares.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let idx = shares.iter().position(|&s| s >= largest - DOMINANT_TIE_RELATIVE * largest.abs()).unwrap_or(0);
    (names[idx].as_str(), shares.get(idx).copied().unwrap_or(f64::NEG_INFINITY))
}

/// What [`undamped`] returns.
struct Undamped {
    /// Ascending eigenvalues (a rigid-body mode's exactly 0).
    values: Vec<f64>,
    /// `M`-normalised shapes, a column per value.
    shapes: Mat<f64>,
    /// Each value's relative accuracy bound.
    accuracy: Vec<f64>,
    /// The springs it solved from (kept by [`Modes`] for the energy shares).
    springs: Vec<linalg::SpringTerm>,
    /// The forest it solved along, if any (for the damped refinement).
    forest: Option<linalg::tree::Forest>,
}

/// Solves `K φ = λ M φ` from the springs (high relative accuracy on a forest), sets the
/// rigid-body eigenvalues to 0, localises repeated ones and fixes signs.
fn undamped(asm: &Assembly, selection: ModeSelection) -> Result<Undamped> {
    let springs: Vec<linalg::SpringTerm> = asm.springs().iter().map(driveline::Spring::term).collect();
    let mut forest = None;
    let (accuracy, mut values, mut vectors) = if asm.inertias().contains(&0.0) {
        // Massless junctions: the modes of the condensed driveline, shapes expanded to
        // every body by static equilibrium (one mode per body with inertia).
        let condensed = condense::Condensed::new(asm.inertias(), &springs);
        let eig = condensed.solve(asm.inertias(), selection.eigen())?;
        let accuracy = eig.relative_accuracy().to_vec();
        let (values, reduced) = eig.into_parts();
        (accuracy, values, condensed.expand(reduced.as_ref()))
    } else {
        let mut eig = SymmetricDefiniteEigen::of_springs_selected(asm.inertias(), &springs, selection.eigen())?;
        let accuracy = eig.relative_accuracy().to_vec();
        forest = eig.take_forest();
        let (values, vectors) = eig.into_parts();
        (accuracy, values, vectors)
    };
    // Every route returns at least the selection (the dense ones return everything).
    let keep = match selection {
        ModeSelection::All => values.len(),
        ModeSelection::Lowest(k) => k.min(values.len()),
        ModeSelection::BelowHz(f) => values.iter().take_while(|&&l| l < (2.0 * PI * f).powi(2)).count(),
    };
    if keep < values.len() {
        values.truncate(keep);
        vectors = vectors.subcols(0, keep).to_owned();
    }
    let accuracy = accuracy[..keep.min(accuracy.len())].to_vec();
    let m = asm.inertias();
    let n = values.len();
    let rows = vectors.nrows();
    // A valid driveline is connected through springs with ground as one node: without a
    // ground spring it has exactly one rigid-body mode, with one none (structural, not a
    // threshold on λ, which would swallow the low modes of a badly scaled model).
    let rigid = usize::from(!asm.is_grounded()).min(n);
    values[..rigid].iter_mut().for_each(|v| *v = 0.0);
    // Clusters of repeated eigenvalues: rotate the basis to diagonalise Φcᵀ M W Φc with
    // W = diag(1, 2, …, n), which separates vectors living in different parts of the chain.
    let position_weight: Vec<f64> = m.iter().enumerate().map(|(r, m)| m * (r + 1) as f64).collect();
    let mut clusters = Vec::new();
    let mut start = 0;
    while start < n {
        let mut end = start + 1;
        let scale = values[start].abs().max(f64::MIN_POSITIVE);
        while end < n && (values[end] - values[start]).abs() <= REPEATED_EIGENVALUE_RELATIVE_GAP * scale {
            end += 1;
        }
        if end - start > 1 {
            clusters.push(start..end);
        }
        start = end;
    }
    // Each cluster its own columns.
    let mut parts = Vec::with_capacity(clusters.len());
    let mut rest = vectors.subcols_mut(0, n);
    let mut offset = 0;
    for range in &clusters {
        let (_, right) = rest.split_at_col_mut(range.start - offset);
        let (columns, right) = right.split_at_col_mut(range.len());
        parts.push(columns);
        rest = right;
        offset = range.end;
    }
    let rotate = |mut columns: linalg::MatMut<'_, f64>| -> Result<()> {
        // Two products of faer's: this runs on every cluster of a large model's spectrum
        // (up to 29 modes of 1000 on the 1000-body chain).
        let size = columns.ncols();
        if size == 2 && rotate_pair(columns.as_mut(), &position_weight) {
            return Ok(());
        }
        let cluster = columns.as_ref();
        // `M W Φc` column by column (a `from_fn` indexing entry by entry cost twice as much).
        let mut weighted = Mat::zeros(rows, size);
        for c in 0..size {
            let column = weighted.col_as_slice_mut(c);
            column.iter_mut().zip(cluster.col(c).iter()).zip(&position_weight).for_each(|((w, x), m)| *w = m * x);
        }
        let b = cluster.transpose() * &weighted;
        // A dense Gram matrix: no forest to look for (that search cost the 1000-body comb's
        // 120 clusters ~0.3 ms).
        let eig = SymmetricDefiniteEigen::dense(b.as_ref(), Mat::<f64>::identity(size, size).as_ref())?;
        let block = cluster * eig.vectors();
        columns.copy_from(&block);
        // The signs while the columns are in cache.
        for mut column in columns.col_iter_mut() {
            fix_sign(column.as_mut().try_as_col_major_mut().expect("faer's columns are contiguous").as_slice_mut());
        }
        Ok(())
    };
    // The clusters are independent: a large model's on every core (each the same on any
    // thread).
    let entries: usize = clusters.iter().map(|c| c.len() * rows).sum();
    if entries >= PARALLEL_MIN_CLUSTER_ENTRIES {
        use rayon::prelude::*;
        parts.into_par_iter().try_for_each(rotate)?;
    } else {
        parts.into_iter().try_for_each(rotate)?;
    }
    let mut rotated = vec![false; n];
    for range in clusters {
        rotated[range.clone()].fill(true);
        // A cluster within the values' own accuracy is one repeated eigenvalue (identical
        // wheels): one value for all. A wider one keeps its accurate values (the rotated
        // vectors span the same invariant subspace to the cluster's width).
        let (low, high) = (values[range.start], values[range.end - 1]);
        let bound = accuracy[range.clone()].iter().copied().fold(0.0, f64::max);
        if high - low <= bound * high.abs() {
            let mean = values[range.clone()].iter().sum::<f64>() / range.len() as f64;
            values[range].iter_mut().for_each(|v| *v = mean);
        }
    }
    // Every other shape's sign (a cluster's were fixed as it was rotated).
    for c in (0..n).filter(|&c| !rotated[c]) {
        fix_sign(vectors.col_as_slice_mut(c));
    }
    Ok(Undamped { values, shapes: vectors, accuracy, springs, forest })
}

/// Makes the largest entry of `column` positive; among entries within [`SIGN_TIE_RELATIVE`]
/// of the largest magnitude (a symmetric mode's two ends), the first. (The maximum first,
/// then the first entry that reaches it: two passes that vectorise, where one branchy pass
/// cost the 1000-body chain 5%.)
fn fix_sign(column: &mut [f64]) {
    let largest = column.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let threshold = largest / (1.0 + SIGN_TIE_RELATIVE);
    if column.iter().find(|x| x.abs() >= threshold).is_some_and(|&x| x < 0.0) {
        column.iter_mut().for_each(|x| *x = -*x);
    }
}

/// Cluster vector entries (modes in clusters × bodies) from which the clusters of repeated
/// eigenvalues are rotated in parallel (numerical choice: a 1000-body chain has ~400 such
/// modes, 4e5 entries; the 19-body drivelines' few pairs stay on one thread).
const PARALLEL_MIN_CLUSTER_ENTRIES: usize = 50_000;

/// Modal assurance criterion between two real shapes: `(aᵀb)² / ((aᵀa)(bᵀb))` ∈ [0, 1].
pub fn mac(a: &[f64], b: &[f64]) -> f64 {
    let ab: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let aa: f64 = a.iter().map(|x| x * x).sum();
    let bb: f64 = b.iter().map(|x| x * x).sum();
    if aa == 0.0 || bb == 0.0 { 0.0 } else { ab * ab / (aa * bb) }
}

/// Damped modes from the first-order form, each assigned to the undamped mode whose shape
/// it resembles most, greedily in ascending frequency. The resemblance is the share of the
/// damped vector's displacement part (in the `M` inner product) that lies in the span of the
/// undamped mode's *cluster* — itself, or every mode within
/// [`REPEATED_EIGENVALUE_RELATIVE_GAP`] of it: the shapes of a repeated eigenvalue are any
/// basis of their subspace, so a single shape may resemble its own damped twin less than a
/// far mode's vector (measured on the A4 with tyres: the second of two 8.79 Hz wheel modes
/// took a 45 Hz tyre mode).
fn damped_modes(asm: &Assembly, eigenvalues: &[f64], shapes: MatRef<'_, f64>) -> Result<Vec<DampedMode>> {
    let n = asm.len();
    let m = asm.inertias();
    let k = asm.stiffness();
    let c = asm.damping();
    let a = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => 0.0,
        (true, false) => f64::from(u8::from(j - n == i)),
        (false, true) => -k[(i - n, j)] / m[i - n],
        (false, false) => -c[(i - n, j - n)] / m[i - n],
    });
    let (values, vectors) = linalg::general_eigen(a.as_ref())?;
    let scale = eigenvalues.last().copied().unwrap_or(0.0).sqrt().max(1.0);
    // Candidates: one member of each complex pair (Im > 0) and every real eigenvalue.
    let candidates: Vec<usize> = (0..values.len()).filter(|&i| values[i].im >= -1e-12 * scale).collect();
    let mut used = vec![false; values.len()];
    let mut out = Vec::with_capacity(n);
    for mode in 0..eigenvalues.len() {
        if eigenvalues[mode] == 0.0 {
            out.push(DampedMode { frequency_hz: 0.0, damping_ratio: None, eigenvalue: c64::new(0.0, 0.0) });
            continue;
        }
        let close = |j: usize| {
            (eigenvalues[j] - eigenvalues[mode]).abs() <= REPEATED_EIGENVALUE_RELATIVE_GAP * eigenvalues[mode]
        };
        let cluster: Vec<usize> = (0..eigenvalues.len()).filter(|&j| close(j)).collect();
        let score = |i: usize| {
            let psi: Vec<c64> = (0..n).map(|r| vectors[(r, i)]).collect();
            let norm: f64 = (0..n).map(|r| m[r] * psi[r].norm_sqr()).sum();
            let inside: f64 =
                cluster.iter().map(|&c| (0..n).map(|r| psi[r] * (m[r] * shapes[(r, c)])).sum::<c64>().norm_sqr()).sum();
            if norm > 0.0 { inside / norm } else { 0.0 }
        };
        let best = candidates
            .iter()
            .copied()
            .filter(|&i| !used[i] && values[i].norm() > 1e-9 * scale)
            .map(|i| (i, score(i)))
            .fold(None, |acc: Option<(usize, f64)>, x| match acc {
                Some(a) if a.1 >= x.1 => Some(a),
                _ => Some(x),
            });
        let Some((i, _)) = best else {
            out.push(DampedMode { frequency_hz: 0.0, damping_ratio: None, eigenvalue: c64::new(0.0, 0.0) });
            continue;
        };
        used[i] = true;
        let s = values[i];
        if s.im.abs() > 1e-12 * scale {
            out.push(DampedMode {
                frequency_hz: s.im / (2.0 * PI),
                damping_ratio: Some(-s.re / s.norm()),
                eigenvalue: s,
            });
        } else {
            // Overdamped: pair with the best remaining real eigenvalue, s1·s2 = ωn², s1 + s2 = −2ζωn.
            let partner = candidates
                .iter()
                .copied()
                .filter(|&j| !used[j] && values[j].im.abs() <= 1e-12 * scale && values[j].norm() > 1e-9 * scale)
                .map(|j| (j, score(j)))
                .fold(None, |acc: Option<(usize, f64)>, x| match acc {
                    Some(a) if a.1 >= x.1 => Some(a),
                    _ => Some(x),
                });
            let zeta = partner.map(|(j, _)| {
                used[j] = true;
                let (s1, s2) = (s.re, values[j].re);
                -(s1 + s2) / (2.0 * (s1 * s2).sqrt())
            });
            out.push(DampedMode { frequency_hz: 0.0, damping_ratio: zeta, eigenvalue: s });
        }
    }
    Ok(out)
}
