//! Errors of whole-vehicle computations.

/// What went wrong, naming the component and the fix.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// From the driveline.
    #[error(transparent)]
    Driveline(#[from] driveline::Error),
    /// From the engine.
    #[error(transparent)]
    Engine(#[from] engine::Error),
    /// From the modal analysis.
    #[error(transparent)]
    Modal(#[from] modal::Error),
    /// From the response solvers.
    #[error(transparent)]
    Integrate(#[from] integrate::Error),
    /// From the sensor or spectral tools.
    #[error(transparent)]
    Spectral(#[from] spectral::Error),
    /// Engine and driveline do not fit together.
    #[error("{0}")]
    Mismatch(String),
    /// A speed, duration, step or order range is not usable.
    #[error("{field} = {value}: {expected}")]
    Parameter {
        /// The option.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
}

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
