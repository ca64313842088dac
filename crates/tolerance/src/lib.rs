//! Tolerance studies: the same car with tolerances on its stiffnesses and inertias, over
//! thousands of variants, on one machine or many.
//!
//! A [`ToleranceSpec`] (RON) says which parameters vary and how — a factor on the nominal
//! value, uniform ± %, normal with σ, or a truncated normal — and which vary together
//! (groups share one draw). Variant `i` of a run with seed `s` is drawn from counter-based
//! deviates keyed by `(s, i)` ([`linalg::random`]), so it is the same variant whichever
//! shard, thread or machine evaluates it.
//!
//! Per variant the study computes each gear's elastic natural frequencies, the search
//! pattern over the speeds (which speeds are free of disturbances in the tyre band) and every
//! engine order's wheel-speed amplitude per wheel. A run of [`ShardId`] `I/K` evaluates its
//! contiguous block of samples and returns a [`Shard`]: the per-variant frequencies, free
//! flags and factors (exact), and one quantile sketch per gear × speed × wheel × order cell
//! ([`LogSketch`], integer bin counts). [`merge`] combines shards into the [`Summary`]:
//!
//! * percentiles (5, 50, 95 %) of every natural frequency per gear — **exact** (nearest rank
//!   over every variant's value);
//! * the share of variants free at each speed and gear, and the robust free bands (free in
//!   ≥ 95 %) — **exact** (counts);
//! * which parameters drive each frequency's spread: Spearman's rank correlation of each
//!   factor with the frequency — **exact** (from every variant's values);
//! * percentiles of each order's amplitude per wheel over speed — **within
//!   [`sketch::RELATIVE_ACCURACY`]** (0.5 %) of the exact nearest-rank value, from the
//!   sketches; their merge adds integer counts, so it is exact and order-free.
//!
//! Any sharding therefore merges to a bit-identical summary — on one build of the tool on
//! one kind of CPU: faer picks its SIMD kernels at run time, so machines with other vector
//! units may differ in the last bits of a frequency (the merge still accepts their shards).
//!
//! ```
//! use tolerance::{ShardId, StudyOptions, ToleranceSpec};
//! let car = wheelspeed::Car::new(
//!     driveline::Driveline::new(driveline::samples::a4_tdi_quattro())?,
//!     engine::Engine::new(engine::samples::a4_2_0_tdi())?,
//! )?;
//! let spec = ToleranceSpec::from_ron_str(
//!     "(parameters: [(select: Name(\"k8\"), distribution: Uniform(percent: 10.0))])",
//! )?;
//! let options = StudyOptions {
//!     gears: vec![Some(4)],
//!     speeds_rpm: vec![1500.0, 2500.0],
//!     load: engine::Load::Preset,
//!     search: Default::default(),
//! };
//! let shard = tolerance::run(&car, &spec, 8, 1, ShardId::WHOLE, &options, &|_| {})?;
//! let summary = tolerance::merge(&[shard])?;
//! let mode = &summary.per_gear[0].modes[5];
//! assert!(mode.percentiles_hz[0] <= mode.percentiles_hz[2]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod sketch;
mod spec;
mod study;

pub use sketch::LogSketch;
pub use spec::{
    Distribution, Group, MAX_NORMAL_SIGMA_PERCENT, MIN_TRUNCATION_SIGMAS, Resolved, Select, Tolerance, ToleranceSpec,
};
pub use study::{
    DRIVERS_PER_MODE, Driver, GearSummary, Header, ModeSpread, QUANTILES, ROBUST_FREE_SHARE, RobustBand, SampleResult,
    Shard, ShardId, StudyOptions, Summary, WheelAmplitudes, merge, nearest_rank, run,
};

/// What can go wrong in a study.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The specification's RON does not parse.
    #[error("line {line}, column {column}: {message}")]
    Ron {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser expected or found.
        message: String,
    },
    /// The specification does not fit the vehicle, or the study's options are invalid.
    #[error("{0}")]
    Spec(String),
    /// The model refused a variant.
    #[error("{0}")]
    Model(String),
    /// Shards that do not make one study.
    #[error("{0}")]
    Merge(String),
}

/// A study's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;
