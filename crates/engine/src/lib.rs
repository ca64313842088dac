//! # engine — Eriksson–Andersson cylinder pressure and multi-cylinder crank torque
//!
//! The excitation side of the wheelspeed model (MODEL.md §3–§4; thesis §3.3–§3.4). One
//! cylinder's pressure over the four-stroke cycle is pieced together from asymptotes:
//!
//! ```text
//! intake       θ < θ_IVC           p = p_im
//! compression  θ_IVC ≤ θ < θ_SOC   p_c = p_ivc (V_ivc/V)^k_c
//! combustion   θ_SOC ≤ θ < θ_EVO   p = (1 − x_b) p_c + x_b p_e,   p_e = p_3 (V_3/V)^k_e
//! exhaust      θ ≥ θ_EVO           p = p_em
//! ```
//!
//! with the Wiebe fraction `x_b` through 10 % and 85 % at the ends of the flame development
//! and rapid burn angles, `p_3 = p_2 (T_2 + ΔT_comb)/T_2` at `θ_c = mfb50 − 8°`, and the
//! residual gas temperature solved consistently with `T_ivc`. Angles are in the firing-TDC
//! convention, `θ ∈ [−360°, 360°)` (MODEL.md §1). The thesis's (3.18) omits θ_SOC in mfb50;
//! it is included here.
//!
//! An [`Engine`] is N such cylinders on one crank ([`crank::SliderCrank`]), firing evenly
//! in a firing order, each firing, misfiring or deactivated, with an optional charge scale
//! per cylinder. It gives the crank torque over a cycle ([`Engine::torque_cycle`]) and its
//! half-order harmonics per cylinder ([`Engine::torque_harmonics`]), the gas part and the
//! ω²-proportional inertia part kept apart. [`Load`] turns an intake pressure, a target mean
//! torque or a road load into an operating point.
//!
//! ```
//! use engine::{Engine, samples};
//! let e = Engine::new(samples::a4_2_0_tdi())?;
//! // Mean torque is the indicated work over the 4π of a cycle.
//! assert!((e.mean_torque_nm() - e.imep_pa() * e.displacement_m3() / (4.0 * std::f64::consts::PI)).abs() < 1e-9);
//! // A four-cylinder engine with identical cylinders excites whole multiples of 2nd order.
//! let h = e.torque_harmonics(&crank::CycleGrid::new(1440));
//! assert!(h.total(1, 0.0).norm() < 1e-9 * h.total(4, 0.0).norm()); // engine order 0.5
//! # Ok::<(), engine::Error>(())
//! ```

mod engine;
mod error;
mod load;
mod pressure;
pub mod samples;
mod spec;

pub use engine::{
    Engine, HarmonicsCache, MAX_CYLINDERS, TorqueCycle, TorqueHarmonics, spec_from_ron_str, spec_to_ron_string,
};
pub use error::Error;
pub use load::{
    DIESEL_LAMBDA_RANGE, Load, PETROL_INTAKE_PRESSURE_RANGE_PA, RoadLoad, STANDARD_GRAVITY,
    TORQUE_TARGET_RELATIVE_TOLERANCE,
};
pub use pressure::{
    CylinderInputs, CylinderPressure, DEACTIVATED_TRAPPED_PRESSURE_FACTOR, FUEL_CONVERSION_PEAK, Phase, Wiebe,
    fuel_conversion_efficiency,
};
pub use spec::{
    Combustion, CylinderState, EngineSpec, Fuel, Geometry, OperatingPoint, ResidualTemperature, STANDARD_ATMOSPHERE_PA,
    Thermo,
};

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
