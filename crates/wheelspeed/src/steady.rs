//! Steady state at constant engine speed, order by order (MODEL.md §6).

use crate::car::{Car, check_rpm};
use crate::{Error, Result};
use engine::{Load, TorqueHarmonics};
use integrate::{HarmonicSolver, LinearSystem};
use linalg::c64;
use rayon::prelude::*;

/// Highest engine order computed by default (issue 4: "default up to order 12").
pub const DEFAULT_MAX_ORDER: f64 = 12.0;

/// Samples per cycle of the torque harmonics: 0.5°, so 720 half orders are available.
pub const HARMONIC_GRID_SAMPLES: usize = 1440;

/// Options of a steady-state computation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyOptions {
    /// Highest engine order (multiples of crank speed; half orders included).
    pub max_order: f64,
    /// Add the linearised tyre slip damping `c = C_x r₀² / v` at each wheel (MODEL.md §5.4).
    pub tyre_slip_damping: bool,
    /// Keep every body's angle per order in [`SteadyState::angles`] (default); `false`
    /// leaves it empty and keeps only what the wheels need (a search pattern per variant of a
    /// tolerance study: 24 vectors fewer per point).
    pub body_angles: bool,
}

impl Default for SteadyOptions {
    fn default() -> Self {
        Self { max_order: DEFAULT_MAX_ORDER, tyre_slip_damping: false, body_angles: true }
    }
}

/// One wheel's steady state.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct WheelState {
    /// Output name (`rear_left`, …).
    pub name: String,
    /// Body index.
    pub body: usize,
    /// Mean wheel speed \[rad/s\] (real wheel).
    pub mean_speed_rad_s: f64,
    /// Complex wheel-speed amplitude per listed order \[rad/s\] (real wheel): the speed
    /// deviation is `Re(Σ Vₙ e^{iωₙt})` with t = 0 at the first firing cylinder's TDC.
    pub speed: Vec<c64>,
    /// Static twist of the wheel body under the mean torque \[rad\] (model coordinates),
    /// `None` for a driveline without ground.
    pub static_angle_rad: Option<f64>,
    /// Mean torque this wheel puts on the road through its ground elements \[N m\] (real wheel).
    pub mean_torque_nm: Option<f64>,
}

impl WheelState {
    /// Amplitudes `|Vₙ|` \[rad/s\] per listed order.
    pub fn amplitudes(&self) -> Vec<f64> {
        self.speed.iter().map(|v| v.norm()).collect()
    }
}

/// The steady state of a car at one engine speed in one gear.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SteadyState {
    /// Engine speed \[rpm\].
    pub speed_rpm: f64,
    /// Gear.
    pub gear: Option<usize>,
    /// Mean engine torque \[N m\].
    pub mean_torque_nm: f64,
    /// Listed engine orders (0.5, 1, 1.5, …).
    pub orders: Vec<f64>,
    /// Their frequencies \[Hz\].
    pub frequencies_hz: Vec<f64>,
    /// Complex angle amplitude of every body per order \[rad\] (model coordinates):
    /// `angles[order][body]` (empty unless [`SteadyOptions::body_angles`]).
    pub angles: Vec<Vec<c64>>,
    /// The wheels.
    pub wheels: Vec<WheelState>,
    /// Static twist of every body \[rad\] (`None` without ground).
    pub static_angles: Option<Vec<f64>>,
    /// The engine's operating point the load resolved to (intake pressure, λ) — set by
    /// [`Car::steady_state`] and [`Car::sweep`]; `None` from [`SteadyStateSolver::solve`],
    /// which is given the torque harmonics, not the load.
    pub operating_point: Option<engine::OperatingPoint>,
}

impl SteadyState {
    /// The wheel named `name`.
    pub fn wheel(&self, name: &str) -> Option<&WheelState> {
        self.wheels.iter().find(|w| w.name == name)
    }

    /// The index of engine order `order` in [`SteadyState::orders`] (orders are multiples of
    /// ½, so the comparison is exact).
    pub fn order_index(&self, order: f64) -> Option<usize> {
        self.orders.iter().position(|&o| o == order)
    }

    /// The amplitude \[rad/s\] of wheel `wheel`'s speed at engine order `order`.
    pub fn amplitude(&self, wheel: &str, order: f64) -> Option<f64> {
        Some(self.wheel(wheel)?.speed[self.order_index(order)?].norm())
    }

    /// The frequency \[Hz\] of engine order `order` at this speed.
    pub fn frequency_hz(&self, order: f64) -> Option<f64> {
        Some(self.frequencies_hz[self.order_index(order)?])
    }
}

/// The precomputed part of a steady state for one car in one gear: the system matrices, its
/// structure, the wheel speed factors. Reuse it across engine speeds.
#[derive(Debug, Clone)]
pub struct SteadyStateSolver<'a> {
    car: &'a Car,
    gear: Option<usize>,
    system: LinearSystem,
    wheel_factors: Vec<f64>,
    ground_springs: Vec<Vec<(f64, f64)>>,
    grounded: bool,
    options: SteadyOptions,
    /// Every body's mean speed relative to the crank (for the driveline sources).
    body_factors: Vec<Option<f64>>,
    springs: Vec<driveline::Spring>,
    dampers: Vec<driveline::Spring>,
}

impl<'a> SteadyStateSolver<'a> {
    /// Assembles the driveline in `gear`.
    pub fn new(car: &'a Car, gear: Option<usize>, options: SteadyOptions) -> Result<Self> {
        if !(options.max_order.is_finite() && options.max_order >= 0.5) {
            return Err(Error::Parameter {
                field: "max_order",
                value: options.max_order,
                expected: "an engine order ≥ 0.5",
            });
        }
        let asm = car.driveline().assemble(gear)?;
        let system = LinearSystem::new(asm.mass(), asm.damping(), asm.stiffness())?;
        let wheel_factors = car.wheel_factors(&asm)?;
        let ground_springs = car
            .wheels()
            .iter()
            .map(|&(_, body)| {
                asm.springs()
                    .iter()
                    .filter(|s| s.second.is_none() && s.first.0 == body)
                    .map(|s| (s.coefficient, s.first.1))
                    .collect()
            })
            .collect();
        Ok(Self {
            car,
            gear,
            system,
            wheel_factors,
            ground_springs,
            grounded: asm.is_grounded(),
            options,
            body_factors: car.speed_factors(&asm),
            springs: asm.springs().to_vec(),
            dampers: asm.dampers().to_vec(),
        })
    }

    /// The linear system in this gear.
    pub fn system(&self) -> &LinearSystem {
        &self.system
    }

    /// Mean speed of each wheel relative to the crank in this gear (model coordinates),
    /// in the order of [`Car::wheels`].
    pub fn wheel_factors(&self) -> &[f64] {
        &self.wheel_factors
    }

    /// Number of half orders listed.
    pub fn half_orders(&self) -> usize {
        (2.0 * self.options.max_order).floor() as usize
    }

    /// The car.
    pub(crate) fn car(&self) -> &Car {
        self.car
    }

    /// Every body's mean speed relative to the crank (`None`: not driven).
    pub(crate) fn body_factors(&self) -> &[Option<f64>] {
        &self.body_factors
    }

    /// The assembly's springs.
    pub(crate) fn springs(&self) -> &[driveline::Spring] {
        &self.springs
    }

    /// The assembly's dampers.
    pub(crate) fn dampers(&self) -> &[driveline::Spring] {
        &self.dampers
    }

    /// The linear system at `speed_rpm`: with the tyre slip damping where enabled.
    pub fn system_at(&self, speed_rpm: f64) -> std::borrow::Cow<'_, LinearSystem> {
        let slip = self.slip_damping(speed_rpm);
        if slip.is_empty() {
            std::borrow::Cow::Borrowed(&self.system)
        } else {
            std::borrow::Cow::Owned(self.system.with_added_damping(&slip))
        }
    }

    /// A harmonic solver for [`SteadyStateSolver::system_at`] without copying the matrices
    /// (it runs once per operating point of a sweep).
    pub(crate) fn harmonic_solver_at(&self, speed_rpm: f64) -> HarmonicSolver<'_> {
        HarmonicSolver::with_added_damping(&self.system, &self.slip_damping(speed_rpm))
    }

    /// Tyre slip damping per body at `speed_rpm`, model coordinates; empty unless enabled.
    fn slip_damping(&self, speed_rpm: f64) -> Vec<f64> {
        if !self.options.tyre_slip_damping {
            return Vec::new();
        }
        let d = self.car.data();
        let omega = units::rpm_to_rad_per_s(speed_rpm);
        let mut extra = vec![0.0; self.system.len()];
        let line = self.car.driveline();
        for (&(_, body), &f) in self.car.wheels().iter().zip(&self.wheel_factors) {
            let wheel_speed = omega * f / d.referred_ratio;
            let v = wheel_speed * d.rolling_radius_m;
            // The road acts on the tread: the tyre belt with a tyre model, else the wheel.
            let contact = line.contact_body(&line.topology().bodies[body].name).unwrap_or(body);
            // c = C_x r₀²/v on the real wheel; referred to the model: ÷ (referred ratio)².
            extra[contact] += d.slip_stiffness_n * d.rolling_radius_m.powi(2) / v / d.referred_ratio.powi(2);
        }
        extra
    }

    /// The steady state at `speed_rpm` with the engine's torque `harmonics` (from
    /// [`engine::Engine::torque_harmonics`] or a [`engine::HarmonicsCache`]).
    pub fn solve(&self, speed_rpm: f64, harmonics: &TorqueHarmonics) -> Result<SteadyState> {
        check_rpm(speed_rpm)?;
        let omega = units::rpm_to_rad_per_s(speed_rpm);
        let mut solver = self.harmonic_solver_at(speed_rpm);
        let n = self.system.len();
        let cylinders = harmonics.cylinder_count();
        let half_orders = self.half_orders().min(harmonics.max_half_order());
        // Every half order and, with ground, the mean torque's static twist (ω = 0) in one
        // interleaved solve.
        let statics = usize::from(self.grounded);
        let mut omegas = Vec::with_capacity(statics + half_orders);
        let mut x = vec![c64::new(0.0, 0.0); (statics + half_orders) * n];
        if self.grounded {
            omegas.push(0.0);
            let mut f = vec![0.0; n];
            for c in 1..=cylinders {
                f[self.car.cylinder_body(c)] += harmonics.cylinder(c, 0, omega).re;
            }
            for (xi, fi) in x.iter_mut().zip(f) {
                *xi = c64::new(fi, 0.0);
            }
        }
        for h in 1..=half_orders {
            omegas.push(h as f64 * omega / 2.0);
            let rhs = &mut x[(statics + h - 1) * n..(statics + h) * n];
            for c in 1..=cylinders {
                rhs[self.car.cylinder_body(c)] += harmonics.cylinder(c, h, omega);
            }
        }
        solver.solve_many(&omegas, &mut x)?;
        let (statics, harmonic) = x.split_at(statics * n);
        // Mean torque → static twist (needs ground).
        let static_angles = self.grounded.then(|| statics.iter().map(|z| z.re).collect::<Vec<f64>>());
        let referred = self.car.data().referred_ratio;
        let wheels = self
            .car
            .wheels()
            .iter()
            .zip(&self.wheel_factors)
            .zip(&self.ground_springs)
            .map(|((&(ref name, body), &factor), springs)| {
                let speed = harmonic
                    .chunks(n)
                    .enumerate()
                    .map(|(k, angles)| angles[body] * c64::new(0.0, (k + 1) as f64 * omega / 2.0) / referred)
                    .collect();
                let static_angle_rad = static_angles.as_ref().map(|x| x[body]);
                let mean_torque_nm =
                    static_angle_rad.map(|x| springs.iter().map(|&(k, a)| k * a * a * x).sum::<f64>() * referred);
                WheelState {
                    name: name.clone(),
                    body,
                    mean_speed_rad_s: omega * factor / referred,
                    speed,
                    static_angle_rad,
                    mean_torque_nm,
                }
            })
            .collect();
        let angles =
            if self.options.body_angles { harmonic.chunks(n).map(<[c64]>::to_vec).collect() } else { Vec::new() };
        let orders: Vec<f64> = (1..=half_orders).map(|h| h as f64 / 2.0).collect();
        let frequencies_hz = orders.iter().map(|o| crank::engine_order_frequency_hz(speed_rpm, 2.0 * o)).collect();
        Ok(SteadyState {
            speed_rpm,
            gear: self.gear,
            mean_torque_nm: harmonics.mean_torque_nm(),
            orders,
            frequencies_hz,
            angles,
            wheels,
            static_angles,
            operating_point: None,
        })
    }
}

impl Car {
    /// The steady state at `speed_rpm` in `gear` with the engine at `load`.
    pub fn steady_state(
        &self,
        gear: Option<usize>,
        speed_rpm: f64,
        load: &Load,
        options: SteadyOptions,
    ) -> Result<SteadyState> {
        let engine = self.engine_at(load, gear, speed_rpm)?;
        let harmonics = engine.torque_harmonics(&crank::CycleGrid::new(HARMONIC_GRID_SAMPLES));
        let mut ss = SteadyStateSolver::new(self, gear, options)?.solve(speed_rpm, &harmonics)?;
        ss.operating_point = Some(engine.spec().operating_point);
        Ok(ss)
    }

    /// Steady states over every (gear, speed) pair, in parallel with rayon (faer runs
    /// sequentially inside), returned in input order — gear-major — whatever the thread
    /// count. A load that depends on neither speed nor gear (all but a road load) is resolved
    /// once; a road load once per operating point.
    pub fn sweep(
        &self,
        gears: &[Option<usize>],
        speeds_rpm: &[f64],
        load: &Load,
        options: SteadyOptions,
    ) -> Result<Vec<SteadyState>> {
        for &rpm in speeds_rpm {
            check_rpm(rpm)?;
        }
        let grid = crank::CycleGrid::new(HARMONIC_GRID_SAMPLES);
        let speed_dependent = matches!(load, Load::Road { .. });
        let fixed = if speed_dependent {
            None
        } else {
            let e =
                self.engine_at(load, gears.first().copied().flatten(), speeds_rpm.first().copied().unwrap_or(1000.0))?;
            Some((e.torque_harmonics(&grid), e.spec().operating_point))
        };
        let solvers = gears.iter().map(|&g| SteadyStateSolver::new(self, g, options)).collect::<Result<Vec<_>>>()?;
        let jobs: Vec<(usize, f64)> = (0..gears.len()).flat_map(|g| speeds_rpm.iter().map(move |&r| (g, r))).collect();
        jobs.par_iter()
            .map(|&(g, rpm)| {
                let (mut ss, op) = match &fixed {
                    Some((h, op)) => (solvers[g].solve(rpm, h)?, *op),
                    None => {
                        let e = self.engine_at(load, gears[g], rpm)?;
                        (solvers[g].solve(rpm, &e.torque_harmonics(&grid))?, e.spec().operating_point)
                    }
                };
                ss.operating_point = Some(op);
                Ok(ss)
            })
            .collect()
    }
}
