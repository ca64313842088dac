//! A car: an engine on a driveline, with the ports that join them and the car data.

use crate::{Error, Result};
use driveline::{Assembly, Driveline, PortKind, VehicleData};
use engine::{Engine, Load, RoadLoad};
use std::collections::VecDeque;

/// Car data used when a driveline file has no `vehicle` section: a mid-size car, wheel
/// bodies being the wheels (referred ratio 1). All values assumed, as [`RoadLoad::mid_size_car`].
pub fn default_vehicle_data() -> VehicleData {
    let road = RoadLoad::mid_size_car();
    VehicleData {
        assumed: false,
        engine: String::new(),
        rolling_radius_m: road.rolling_radius_m,
        referred_ratio: 1.0,
        mass_kg: road.mass_kg,
        drag_coefficient: road.drag_coefficient,
        frontal_area_m2: road.frontal_area_m2,
        rolling_resistance: road.rolling_resistance,
        slip_stiffness_n: DEFAULT_SLIP_STIFFNESS_N,
        note: "wheelspeed default (assumed): mid-size car, wheel bodies are the wheels".into(),
    }
}

/// Longitudinal slip stiffness of a passenger-car tyre \[N per unit slip\] when the car data
/// gives none (assumed; typical 0.8e5–1.5e5 N).
pub const DEFAULT_SLIP_STIFFNESS_N: f64 = 1.0e5;

/// An engine on a driveline: the validated pair, the body each cylinder drives and the
/// wheels that are observed.
#[derive(Debug, Clone)]
pub struct Car {
    driveline: Driveline,
    engine: Engine,
    data: VehicleData,
    cylinder_bodies: Vec<usize>,
    wheels: Vec<(String, usize)>,
    crank_body: usize,
}

impl Car {
    /// Joins `engine` to `driveline`: every cylinder `i` must have an excitation port of kind
    /// [`PortKind::Cylinder`]`(i)` (a port without a kind named `cylinder_i` is one, see
    /// [`driveline::Port::kind`]), and the driveline needs at least one output (wheel).
    pub fn new(driveline: Driveline, engine: Engine) -> Result<Self> {
        let t = driveline.topology();
        let n = engine.cylinder_count();
        let mut cylinder_bodies = Vec::with_capacity(n);
        for c in 1..=n {
            let port = t.excitations.iter().find(|p| p.kind() == PortKind::Cylinder(c)).ok_or_else(|| {
                Error::MissingCylinderPort {
                    engine: engine.spec().name.clone(),
                    cylinders: n,
                    driveline: t.name.clone(),
                    missing: c,
                    ports: t.excitations.iter().map(|p| p.name.clone()).collect(),
                }
            })?;
            cylinder_bodies.push(driveline.body_index(&port.body).expect("validated port"));
        }
        let cylinder_ports = t.excitations.iter().filter(|p| matches!(p.kind(), PortKind::Cylinder(_))).count();
        if cylinder_ports != n {
            return Err(Error::CylinderCount {
                driveline: t.name.clone(),
                ports: cylinder_ports,
                engine: engine.spec().name.clone(),
                cylinders: n,
            });
        }
        if t.outputs.is_empty() {
            return Err(Error::NoOutputs { driveline: t.name.clone() });
        }
        let wheels =
            t.outputs.iter().map(|p| (p.name.clone(), driveline.body_index(&p.body).expect("validated"))).collect();
        let data = t.vehicle.clone().unwrap_or_else(default_vehicle_data);
        for (field, value) in [
            ("vehicle.rolling_radius_m", data.rolling_radius_m),
            ("vehicle.referred_ratio", data.referred_ratio),
            ("vehicle.mass_kg", data.mass_kg),
            ("vehicle.slip_stiffness_n", data.slip_stiffness_n),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::Parameter { field, value, expected: "a positive, finite number" });
            }
        }
        let crank_body = cylinder_bodies[engine.firing_order()[0] - 1];
        Ok(Self { driveline, engine, data, cylinder_bodies, wheels, crank_body })
    }

    /// The driveline.
    pub fn driveline(&self) -> &Driveline {
        &self.driveline
    }

    /// The engine at its current operating point.
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// The car data (from the driveline file or [`default_vehicle_data`]).
    pub fn data(&self) -> &VehicleData {
        &self.data
    }

    /// A copy with another engine (same cylinder count rules as [`Car::new`]).
    pub fn with_engine(&self, engine: Engine) -> Result<Self> {
        Self::new(self.driveline.clone(), engine)
    }

    /// A copy with another driveline.
    pub fn with_driveline(&self, driveline: Driveline) -> Result<Self> {
        Self::new(driveline, self.engine.clone())
    }

    /// Body index driven by cylinder `number` (from 1).
    pub fn cylinder_body(&self, number: usize) -> usize {
        self.cylinder_bodies[number - 1]
    }

    /// The observed wheels: output name and body index, in file order.
    pub fn wheels(&self) -> &[(String, usize)] {
        &self.wheels
    }

    /// Mean speed of every body relative to the crank in `gear` (ω_body/ω_crank, from the
    /// element ratios; bodies not driven through elements get `None`).
    pub fn speed_factors(&self, asm: &Assembly) -> Vec<Option<f64>> {
        let n = asm.len();
        let mut factor = vec![None; n];
        factor[self.crank_body] = Some(1.0);
        let mut queue = VecDeque::from([self.crank_body]);
        let relative: Vec<_> =
            asm.springs().iter().chain(asm.dampers()).filter_map(|s| s.second.map(|b| (s.first, b))).collect();
        while let Some(v) = queue.pop_front() {
            let fv = factor[v].expect("queued bodies have a factor");
            for &((i, a), (j, b)) in &relative {
                // No strain at mean rotation: a ω_i + b ω_j = 0.
                let (other, f) = if i == v {
                    (j, -a * fv / b)
                } else if j == v {
                    (i, -b * fv / a)
                } else {
                    continue;
                };
                if factor[other].is_none() {
                    factor[other] = Some(f);
                    queue.push_back(other);
                }
            }
        }
        factor
    }

    /// The wheel's mean speed relative to the crank in the model's coordinates, or an error
    /// naming the wheel that the engine does not drive.
    pub(crate) fn wheel_factors(&self, asm: &Assembly) -> Result<Vec<f64>> {
        let factors = self.speed_factors(asm);
        self.wheels
            .iter()
            .map(|(name, body)| factors[*body].ok_or_else(|| Error::WheelNotConnected { wheel: name.clone() }))
            .collect()
    }

    /// Overall ratio engine speed / real wheel speed in `gear` (first wheel).
    pub fn overall_ratio(&self, gear: Option<usize>) -> Result<f64> {
        let asm = self.driveline.assemble(gear)?;
        Ok(self.data.referred_ratio / self.wheel_factors(&asm)?[0])
    }

    /// The road load of this car (level road, constant speed).
    pub fn road_load(&self) -> RoadLoad {
        RoadLoad {
            mass_kg: self.data.mass_kg,
            drag_coefficient: self.data.drag_coefficient,
            frontal_area_m2: self.data.frontal_area_m2,
            rolling_resistance: self.data.rolling_resistance,
            rolling_radius_m: self.data.rolling_radius_m,
            ..RoadLoad::mid_size_car()
        }
    }

    /// The engine at `load` and `speed_rpm` in `gear` (a road load uses this car's road
    /// load through its overall ratio in that gear).
    pub fn engine_at(&self, load: &Load, gear: Option<usize>, speed_rpm: f64) -> Result<Engine> {
        check_rpm(speed_rpm)?;
        let load = match load {
            Load::Road { overall_ratio, .. } if overall_ratio.is_nan() => {
                Load::Road { road: self.road_load(), overall_ratio: self.overall_ratio(gear)? }
            }
            other => *other,
        };
        Ok(self.engine.at_load(&load, speed_rpm)?)
    }

    /// `Load::Road` with this car's road load; the overall ratio is filled in per gear by
    /// [`Car::engine_at`].
    pub fn road(&self) -> Load {
        Load::Road { road: self.road_load(), overall_ratio: f64::NAN }
    }
}

/// Checks an engine speed.
pub(crate) fn check_rpm(speed_rpm: f64) -> Result<()> {
    if speed_rpm.is_finite() && speed_rpm > 0.0 {
        Ok(())
    } else {
        Err(Error::Parameter { field: "speed_rpm", value: speed_rpm, expected: "a positive engine speed in rpm" })
    }
}
