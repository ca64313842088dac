//! Load: from an intake pressure, a target mean torque or a road load to an operating point.

use crate::spec::{Fuel, OperatingPoint};
use crate::{Engine, Error, Result};

/// Range of intake pressure \[Pa\] searched when a petrol engine must meet a torque target:
/// 0.2 bar (closed throttle) to 3 bar (a strongly boosted engine). Assumed.
pub const PETROL_INTAKE_PRESSURE_RANGE_PA: (f64, f64) = (0.2e5, 3.0e5);

/// Range of λ searched when a diesel must meet a torque target: 1.0 (the smoke limit lies
/// above it) to 10 (near idle). Assumed; the intake pressure stays at its preset value.
pub const DIESEL_LAMBDA_RANGE: (f64, f64) = (1.0, 10.0);

/// Relative tolerance on the mean torque of a solved operating point (far below the model's
/// accuracy; the root is bracketed, so this is what the iteration achieves).
pub const TORQUE_TARGET_RELATIVE_TOLERANCE: f64 = 1e-10;

/// How the load of an operating point is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Load {
    /// The engine's own preset operating point.
    Preset,
    /// The intake manifold pressure \[Pa\] (λ from the preset).
    IntakePressure(f64),
    /// λ (intake pressure from the preset).
    Lambda(f64),
    /// A target cycle-mean engine torque \[N m\], met by the intake pressure (petrol) or λ
    /// (diesel); the thesis's Test4 holds 50 N m.
    MeanTorque(f64),
    /// The torque that holds a steady road speed: the road load of `road` at the vehicle
    /// speed that the engine speed gives through `overall_ratio` (gear × final drive).
    Road {
        /// The vehicle.
        road: RoadLoad,
        /// Engine speed / wheel speed.
        overall_ratio: f64,
    },
}

/// The road-load equation (thesis (4.7), with `g` in the rolling term that the print misses;
/// MODEL.md §5.4): `F_t = m v̇ + ½ ρ c_w A v² + m g c_r cos α + m g sin α`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadLoad {
    /// Vehicle mass m \[kg\].
    pub mass_kg: f64,
    /// Aerodynamic drag coefficient c_w.
    pub drag_coefficient: f64,
    /// Frontal area A \[m²\].
    pub frontal_area_m2: f64,
    /// Air density ρ \[kg/m³\].
    pub air_density_kg_m3: f64,
    /// Rolling resistance coefficient c_r.
    pub rolling_resistance: f64,
    /// Tyre rolling radius r₀ \[m\].
    pub rolling_radius_m: f64,
    /// Road grade α \[rad\].
    pub grade_rad: f64,
    /// Acceleration v̇ \[m/s²\].
    pub acceleration_m_per_s2: f64,
}

/// Standard gravity \[m/s²\].
pub const STANDARD_GRAVITY: f64 = 9.80665;

impl RoadLoad {
    /// A mid-size estate car like the thesis's Audi A4 Avant on a level road at constant
    /// speed. All values assumed (typical published figures for the class): 1600 kg,
    /// c_w 0.30, A 2.2 m², ρ 1.2 kg/m³, c_r 0.012, r₀ 0.32 m.
    pub fn mid_size_car() -> Self {
        Self {
            mass_kg: 1600.0,
            drag_coefficient: 0.30,
            frontal_area_m2: 2.2,
            air_density_kg_m3: 1.2,
            rolling_resistance: 0.012,
            rolling_radius_m: 0.32,
            grade_rad: 0.0,
            acceleration_m_per_s2: 0.0,
        }
    }

    /// Vehicle speed \[m/s\] at engine speed `speed_rpm` through `overall_ratio`, no slip.
    pub fn vehicle_speed_m_per_s(&self, speed_rpm: f64, overall_ratio: f64) -> f64 {
        units::rpm_to_rad_per_s(speed_rpm) / overall_ratio * self.rolling_radius_m
    }

    /// Tractive force \[N\] at vehicle speed `v` \[m/s\].
    pub fn tractive_force_n(&self, v: f64) -> f64 {
        let m = self.mass_kg;
        m * self.acceleration_m_per_s2
            + 0.5 * self.air_density_kg_m3 * self.drag_coefficient * self.frontal_area_m2 * v * v
            + m * STANDARD_GRAVITY * self.rolling_resistance * self.grade_rad.cos()
            + m * STANDARD_GRAVITY * self.grade_rad.sin()
    }

    /// Mean engine torque \[N m\] that holds the operating point: `F_t r₀ / i` (lossless
    /// driveline).
    pub fn engine_torque_nm(&self, speed_rpm: f64, overall_ratio: f64) -> f64 {
        let v = self.vehicle_speed_m_per_s(speed_rpm, overall_ratio);
        self.tractive_force_n(v) * self.rolling_radius_m / overall_ratio
    }

    fn validate(&self, overall_ratio: f64) -> Result<()> {
        let fields = [
            ("road.mass_kg", self.mass_kg),
            ("road.frontal_area_m2", self.frontal_area_m2),
            ("road.air_density_kg_m3", self.air_density_kg_m3),
            ("road.rolling_radius_m", self.rolling_radius_m),
            ("overall_ratio", overall_ratio),
        ];
        for (field, value) in fields {
            if !value.is_finite() {
                return Err(Error::NonFinite { field: field.into(), value });
            }
            if value <= 0.0 {
                return Err(Error::NotPositive { field: field.into(), value });
            }
        }
        for (field, value) in [
            ("road.drag_coefficient", self.drag_coefficient),
            ("road.rolling_resistance", self.rolling_resistance),
            ("road.grade_rad", self.grade_rad),
            ("road.acceleration_m_per_s2", self.acceleration_m_per_s2),
        ] {
            if !value.is_finite() {
                return Err(Error::NonFinite { field: field.into(), value });
            }
        }
        Ok(())
    }
}

impl Engine {
    /// This engine at `load` and engine speed `speed_rpm` (which only the road load uses).
    pub fn at_load(&self, load: &Load, speed_rpm: f64) -> Result<Engine> {
        let op = self.spec().operating_point;
        match *load {
            Load::Preset => Ok(self.clone()),
            Load::IntakePressure(p) => self.with_operating_point(OperatingPoint { intake_pressure_pa: p, ..op }),
            Load::Lambda(lambda) => self.with_operating_point(OperatingPoint { lambda, ..op }),
            Load::MeanTorque(target) => self.solve_mean_torque(target),
            Load::Road { road, overall_ratio } => {
                road.validate(overall_ratio)?;
                if !(speed_rpm.is_finite() && speed_rpm > 0.0) {
                    return Err(Error::NotPositive { field: "speed_rpm".into(), value: speed_rpm });
                }
                self.solve_mean_torque(road.engine_torque_nm(speed_rpm, overall_ratio))
            }
        }
    }

    /// The operating point whose cycle-mean torque is `target_nm`: the intake pressure of a
    /// petrol engine within [`PETROL_INTAKE_PRESSURE_RANGE_PA`], or λ of a diesel within
    /// [`DIESEL_LAMBDA_RANGE`] (torque falls with λ). The mean torque is monotone in either
    /// variable, so the bracketed Illinois iteration converges; a target outside the range is
    /// an [`Error::Unreachable`] that gives the reachable span.
    pub fn solve_mean_torque(&self, target_nm: f64) -> Result<Engine> {
        if !target_nm.is_finite() {
            return Err(Error::NonFinite { field: "target mean torque".into(), value: target_nm });
        }
        let op = self.spec().operating_point;
        let fuel = self.spec().fuel;
        let (variable, (low, high)) = match fuel {
            Fuel::Petrol => ("intake pressure [Pa]", PETROL_INTAKE_PRESSURE_RANGE_PA),
            Fuel::Diesel => ("λ", DIESEL_LAMBDA_RANGE),
        };
        let make = |x: f64| match fuel {
            Fuel::Petrol => OperatingPoint { intake_pressure_pa: x, ..op },
            Fuel::Diesel => OperatingPoint { lambda: x, ..op },
        };
        let torque_at = |x: f64| -> Result<f64> { Ok(self.with_operating_point(make(x))?.mean_torque_nm()) };
        let (t_low, t_high) = (torque_at(low)?, torque_at(high)?);
        let (min_nm, max_nm) = (t_low.min(t_high), t_low.max(t_high));
        if target_nm < min_nm || target_nm > max_nm {
            return Err(Error::Unreachable { target_nm, variable, low, high, min_nm, max_nm });
        }
        // Illinois variant of regula falsi on f(x) = torque(x) − target.
        let (mut a, mut fa, mut b, mut fb) = (low, t_low - target_nm, high, t_high - target_nm);
        let mut side = 0i8;
        let tol = TORQUE_TARGET_RELATIVE_TOLERANCE * target_nm.abs().max(1.0);
        let mut x = a;
        for _ in 0..200 {
            x = (a * fb - b * fa) / (fb - fa);
            let fx = torque_at(x)? - target_nm;
            if fx.abs() <= tol {
                break;
            }
            if fx.signum() == fb.signum() {
                (b, fb) = (x, fx);
                if side == -1 {
                    fa /= 2.0;
                }
                side = -1;
            } else {
                (a, fa) = (x, fx);
                if side == 1 {
                    fb /= 2.0;
                }
                side = 1;
            }
        }
        self.with_operating_point(make(x))
    }
}
