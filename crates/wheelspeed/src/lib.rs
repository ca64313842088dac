//! # wheelspeed — from a car to its wheel-speed disturbances in one call
//!
//! The facade over the workspace: a [`Car`] is an [`engine::Engine`] on a
//! [`driveline::Driveline`] (each cylinder drives the body of its `cylinder_i` port, the
//! wheels are the driveline's outputs), with the car data of the driveline file (default
//! engine, rolling radius, road load, tyre slip stiffness, the ratio an equivalent system
//! has folded into its wheel side). It answers:
//!
//! * [`Car::steady_state`] — the wheel-speed amplitude per engine order at a constant speed:
//!   torque harmonics per cylinder, one `(K − ω²M + iωC) X = F` solve per half order
//!   (exact for the linear model; `O(n)` per order on a tree), static twist and mean wheel
//!   torques. [`SteadyStateSolver`] keeps the per-gear work for speed sweeps;
//!   [`Car::sweep`] runs (gear × speed) in parallel, deterministically.
//! * [`Car::simulate`] — Newmark time integration over any [`SpeedProfile`] (constant,
//!   linear run-up, recorded), the cylinder torques evaluated at the instantaneous crank
//!   angle; [`Simulation::sensor`] turns the wheel motion into what a tone-ring sensor
//!   reports at ~200 Hz, aliasing included.
//! * [`Car::campbell`] — natural frequencies per gear against engine-order lines.
//! * [`Car::search_pattern`] — what an indirect tyre-pressure monitor must expect: every
//!   disturbance above a threshold per speed and gear, at the wheel and after the sensor,
//!   with the mode it sits near and what that mode is made of, and the free speed bands.
//!
//! Wheel speeds are the real wheels' (the model's wheel bodies divided by the referred
//! ratio); angles and torques inside the model are in its own coordinates.
//!
//! ```
//! use wheelspeed::{Car, SteadyOptions};
//! let line = driveline::Driveline::new(driveline::samples::a4_tdi_quattro())?;
//! let engine = engine::Engine::new(engine::samples::a4_2_0_tdi())?;
//! let car = Car::new(line, engine)?;
//! let ss = car.steady_state(Some(4), 1750.0, &engine::Load::MeanTorque(50.0), SteadyOptions::default())?;
//! // The firing order of a four-cylinder engine (order 2, 58.3 Hz at 1750 rpm) shows on the wheel.
//! assert!((ss.frequency_hz(2.0).unwrap() - 58.333).abs() < 1e-3);
//! assert!(ss.amplitude("rear_left", 2.0).unwrap() > 0.0);
//! # Ok::<(), wheelspeed::Error>(())
//! ```

mod campbell;
mod car;
mod error;
mod fit;
mod measured;
mod search;
mod simulate;
mod sources;
mod steady;

pub use campbell::{Campbell, Crossing, GearModes, campbell};
pub use car::{Car, DEFAULT_SLIP_STIFFNESS_N, default_vehicle_data};
pub use error::{Error, Result};
pub use fit::{
    Fit, FitTarget, FittedParameter, MATCH_RELATIVE, MAX_RELATIVE_STD, MIN_SINGULAR_RATIO, MIN_TRACK_RELATIVE_STD,
    MIN_TRACK_SNR, MeasuredResonance, SCALE_BOUNDS, fit_orders, fit_resonances,
};
pub use measured::{MIN_SENSOR_GAIN, PREDICTION_STEP_S, PredictedTrack, RunAnalysis, analyse_run};
pub use search::{
    DEFAULT_THRESHOLD_RAD_S, DEFAULT_TYRE_BAND_HZ, Disturbance, ENGINE_SOURCE, FreeBand, HeatMap, ModeMakeup,
    RESONANCE_RELATIVE_DISTANCE, SearchOptions, SearchPattern, mode_makeup,
};
pub use simulate::{Simulation, SimulationOptions, SpeedProfile, Start, WheelSeries};
pub use sources::{SourceKind, SourceLine, tooth_pitch_amplitude};
pub use steady::{DEFAULT_MAX_ORDER, HARMONIC_GRID_SAMPLES, SteadyOptions, SteadyState, SteadyStateSolver, WheelState};
