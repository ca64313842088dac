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
    /// The driveline has no excitation port for one of the engine's cylinders.
    #[error(
        "engine `{engine}` has {cylinders} cylinders but driveline `{driveline}` has no excitation port for \
         cylinder {missing} (its ports: {}); use a driveline with {cylinders} crank throws \
         (driveline::samples::rabeih)",
        ports.join(", ")
    )]
    MissingCylinderPort {
        /// The engine.
        engine: String,
        /// Its cylinder count.
        cylinders: usize,
        /// The driveline.
        driveline: String,
        /// The first cylinder without a port.
        missing: usize,
        /// The driveline's excitation ports.
        ports: Vec<String>,
    },
    /// The driveline has more cylinder ports than the engine has cylinders.
    #[error("driveline `{driveline}` has {ports} cylinder ports but engine `{engine}` has {cylinders} cylinders")]
    CylinderCount {
        /// The driveline.
        driveline: String,
        /// Its cylinder ports.
        ports: usize,
        /// The engine.
        engine: String,
        /// Its cylinders.
        cylinders: usize,
    },
    /// The driveline observes no wheel.
    #[error("driveline `{driveline}` has no outputs: name the wheel bodies in `outputs` (rear_left, …)")]
    NoOutputs {
        /// The driveline.
        driveline: String,
    },
    /// A wheel is not joined to the crank through elements, so its speed factor is undefined.
    #[error("wheel `{wheel}` is not connected to the crank through elements")]
    WheelNotConnected {
        /// The wheel port.
        wheel: String,
    },
    /// A driveline source (the vehicle's `sources` section) cannot act on its element.
    #[error("sources: element `{element}` {reason}")]
    Source {
        /// The element the source names.
        element: String,
        /// What is wrong and the fix.
        reason: &'static str,
    },
    /// A recorded speed profile is not usable.
    #[error("recorded speed profile: {reason}")]
    Profile {
        /// What is wrong and the fix.
        reason: &'static str,
    },
    /// A static or steady-state start needs a grounded driveline.
    #[error("a static or steady-state start needs a driveline with ground (tyres); start from rest instead")]
    NoGround,
    /// The time integration diverged.
    #[error("the simulation produced a non-finite state at {time_s} s: reduce the step or check the model")]
    Diverged {
        /// The simulated time when it was found \[s\].
        time_s: f64,
    },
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
