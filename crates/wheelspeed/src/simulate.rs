//! Time simulation over any engine-speed profile (MODEL.md §6).

use crate::car::{Car, check_rpm};
use crate::steady::{HARMONIC_GRID_SAMPLES, SteadyOptions, SteadyStateSolver};
use crate::{Error, Result};
use engine::{CylinderState, Engine, Load};
use integrate::{Newmark, State};
use spectral::{SensorSample, ToneRing};
use std::f64::consts::PI;

/// Engine speed over time.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedProfile {
    kind: ProfileKind,
}

#[derive(Debug, Clone, PartialEq)]
enum ProfileKind {
    Constant(f64),
    Ramp { from: f64, to: f64, duration: f64 },
    Recorded { times: Vec<f64>, rpm: Vec<f64>, angle: Vec<f64> },
}

impl SpeedProfile {
    /// Constant speed \[rpm\].
    pub fn constant(speed_rpm: f64) -> Result<Self> {
        check_rpm(speed_rpm)?;
        Ok(Self { kind: ProfileKind::Constant(speed_rpm) })
    }

    /// A linear run-up (or run-down) from `from_rpm` to `to_rpm` over `duration_s`, then
    /// constant (the thesis's Test3).
    pub fn ramp(from_rpm: f64, to_rpm: f64, duration_s: f64) -> Result<Self> {
        check_rpm(from_rpm)?;
        check_rpm(to_rpm)?;
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(Error::Parameter {
                field: "ramp duration_s",
                value: duration_s,
                expected: "a positive duration",
            });
        }
        Ok(Self { kind: ProfileKind::Ramp { from: from_rpm, to: to_rpm, duration: duration_s } })
    }

    /// A recorded profile: speeds \[rpm\] at increasing times \[s\] from 0, linear in
    /// between, constant after the last.
    pub fn recorded(times_s: Vec<f64>, speed_rpm: Vec<f64>) -> Result<Self> {
        if times_s.len() != speed_rpm.len() || times_s.len() < 2 {
            return Err(Error::Profile { reason: "give at least two (time, rpm) pairs, as many times as speeds" });
        }
        if times_s[0] != 0.0 || times_s.windows(2).any(|w| w[1] <= w[0]) || times_s.iter().any(|t| !t.is_finite()) {
            return Err(Error::Profile { reason: "times must be finite, start at 0 and increase" });
        }
        for &r in &speed_rpm {
            check_rpm(r)?;
        }
        let mut angle = vec![0.0];
        for k in 1..times_s.len() {
            let w = units::rpm_to_rad_per_s(0.5 * (speed_rpm[k] + speed_rpm[k - 1]));
            angle.push(angle[k - 1] + w * (times_s[k] - times_s[k - 1]));
        }
        Ok(Self { kind: ProfileKind::Recorded { times: times_s, rpm: speed_rpm, angle } })
    }

    /// Engine speed at time `t` \[rpm\].
    pub fn rpm_at(&self, t: f64) -> f64 {
        match &self.kind {
            ProfileKind::Constant(r) => *r,
            ProfileKind::Ramp { from, to, duration } => from + (to - from) * (t / duration).clamp(0.0, 1.0),
            ProfileKind::Recorded { times, rpm, .. } => {
                let k = times.partition_point(|&x| x <= t);
                if k == 0 {
                    rpm[0]
                } else if k == times.len() {
                    rpm[k - 1]
                } else {
                    let s = (t - times[k - 1]) / (times[k] - times[k - 1]);
                    rpm[k - 1] + s * (rpm[k] - rpm[k - 1])
                }
            }
        }
    }

    /// Crank angle of the first firing cylinder at time `t` \[rad\], 0 at t = 0.
    pub fn angle_at(&self, t: f64) -> f64 {
        let w = units::rpm_to_rad_per_s;
        match &self.kind {
            ProfileKind::Constant(r) => w(*r) * t,
            ProfileKind::Ramp { from, to, duration } => {
                let tr = t.min(*duration);
                let rate = (w(*to) - w(*from)) / duration;
                w(*from) * tr + 0.5 * rate * tr * tr + w(*to) * (t - tr)
            }
            ProfileKind::Recorded { times, rpm, angle } => {
                let k = times.partition_point(|&x| x <= t).max(1);
                let k = k.min(times.len());
                let (t0, r0, a0) = (times[k - 1], rpm[k - 1], angle[k - 1]);
                let dt = t - t0;
                if k == times.len() {
                    a0 + w(r0) * dt
                } else {
                    let slope = (w(rpm[k]) - w(r0)) / (times[k] - t0);
                    a0 + w(r0) * dt + 0.5 * slope * dt * dt
                }
            }
        }
    }

    /// Speed at the start \[rpm\].
    pub fn start_rpm(&self) -> f64 {
        self.rpm_at(0.0)
    }
}

/// Where the simulation starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// At rest, no twist: the mean torque winds the driveline up (slow transient).
    Rest,
    /// At the static twist of the mean torque, no vibration.
    Static,
    /// On the steady-state orbit at the profile's initial speed (all 720 half orders).
    SteadyState,
}

/// Options of a simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationOptions {
    /// Integration step \[s\] (default 10 µs: ωh = 0.04 at 600 Hz, order 12 at 3000 rpm).
    pub step_s: f64,
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// Where to start.
    pub start: Start,
    /// Rate of the recorded wheel angles and speeds \[Hz\] (rounded to a whole number of steps).
    pub output_rate_hz: f64,
    /// Samples per cycle of the cylinder torque tables that the time loop interpolates
    /// linearly (default 7200, i.e. 0.1°: interpolation error ≈ 1e-5 of the peak torque).
    pub table_samples: usize,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        Self { step_s: 1e-5, duration_s: 1.0, start: Start::SteadyState, output_rate_hz: 10_000.0, table_samples: 7200 }
    }
}

/// One wheel's recorded motion (real wheel).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct WheelSeries {
    /// Output name.
    pub name: String,
    /// Wheel angle \[rad\] (mean rotation included).
    pub angle_rad: Vec<f64>,
    /// Wheel speed \[rad/s\] (mean included).
    pub speed_rad_s: Vec<f64>,
}

/// The result of [`Car::simulate`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Simulation {
    /// Recorded times \[s\].
    pub times_s: Vec<f64>,
    /// Engine speed at those times \[rpm\].
    pub engine_rpm: Vec<f64>,
    /// Every wheel.
    pub wheels: Vec<WheelSeries>,
    /// Integration steps taken.
    pub steps: usize,
    /// Factorizations of the effective matrix (1).
    pub factorizations: usize,
    /// The step used \[s\].
    pub step_s: f64,
}

impl Simulation {
    /// What the wheel-speed sensor `ring` reports for every wheel.
    pub fn sensor(&self, ring: &ToneRing) -> Result<Vec<(String, Vec<SensorSample>)>> {
        self.wheels
            .iter()
            .map(|w| Ok((w.name.clone(), ring.measure(&self.times_s, &w.angle_rad, &w.speed_rad_s)?)))
            .collect()
    }
}

/// Cylinder torque tables over one cycle of local angle, linearly interpolated.
struct TorqueTables {
    samples: f64,
    has_inertia: bool,
    shifts: Vec<Option<usize>>,
    gas: Vec<Vec<f64>>,
    inertia: Vec<f64>,
    table_of: Vec<usize>,
    offsets: Vec<f64>,
    bodies: Vec<usize>,
}

impl TorqueTables {
    fn new(car: &Car, engine: &Engine, samples: usize) -> Self {
        let step = 4.0 * PI / samples as f64;
        let p_cc = engine.spec().crankcase_pressure_pa;
        let m_rec = engine.spec().reciprocating_mass_kg;
        let g = engine.geometry();
        let mut keys: Vec<(CylinderState, u64)> = Vec::new();
        let mut gas: Vec<Vec<f64>> = Vec::new();
        let mut table_of = Vec::new();
        for c in 1..=engine.cylinder_count() {
            let key = (engine.states()[c - 1], engine.charge_scale()[c - 1].to_bits());
            let idx = match keys.iter().position(|k| *k == key) {
                Some(i) => i,
                None => {
                    let cyl = engine.cylinder(c);
                    gas.push(
                        (0..=samples)
                            .map(|i| {
                                let t = -2.0 * PI + i as f64 * step;
                                g.gas_torque(t, cyl.pressure(t), p_cc)
                            })
                            .collect(),
                    );
                    keys.push(key);
                    keys.len() - 1
                }
            };
            table_of.push(idx);
        }
        // The last entry repeats the first for the wrap (the cycle is periodic).
        for t in &mut gas {
            let first = t[0];
            *t.last_mut().expect("samples ≥ 1") = first;
        }
        let mut inertia: Vec<f64> =
            (0..=samples).map(|i| g.inertia_torque_per_omega2(-2.0 * PI + i as f64 * step, m_rec)).collect();
        inertia[samples] = inertia[0];
        let offsets: Vec<f64> = (1..=engine.cylinder_count()).map(|c| engine.firing_offset(c)).collect();
        let bodies = (1..=engine.cylinder_count()).map(|c| car.cylinder_body(c)).collect();
        let shifts = offsets
            .iter()
            .map(|&o: &f64| {
                let k = o / (4.0 * PI) * samples as f64;
                ((k - k.round()).abs() < 1e-9).then(|| k.round() as usize % samples)
            })
            .collect();
        Self { samples: samples as f64, has_inertia: m_rec > 0.0, shifts, gas, inertia, table_of, offsets, bodies }
    }

    fn add_forces(&self, crank_angle: f64, omega: f64, force: &mut [f64]) {
        let w2 = omega * omega;
        let samples = self.inertia.len() - 1;
        // Position of cylinder 1 (offset 0) in its table; the others are whole table steps
        // later when `shifts` holds them (even firing on a table of a multiple of N samples).
        let cycles = (crank_angle + 2.0 * PI) * (0.25 / PI);
        let u0 = (cycles - cycles.floor()) * self.samples;
        let i0 = (u0 as usize).min(samples - 1);
        let s0 = u0 - i0 as f64;
        for (c, &offset) in self.offsets.iter().enumerate() {
            let (i, s) = match self.shifts[c] {
                // A conditional subtraction, not `%`: this runs four times per time step.
                Some(shift) => {
                    let j = i0 + samples - shift;
                    (if j >= samples { j - samples } else { j }, s0)
                }
                None => {
                    // Local angle from −360°: (φ − δ + 2π) mod 4π, as a fraction of the cycle.
                    let cycles = (crank_angle - offset + 2.0 * PI) / (4.0 * PI);
                    let u = (cycles - cycles.floor()) * self.samples;
                    let i = (u.floor() as usize).min(samples - 1);
                    (i, u - i as f64)
                }
            };
            let g = &self.gas[self.table_of[c]];
            let mut torque = g[i] + s * (g[i + 1] - g[i]);
            if self.has_inertia {
                torque += w2 * (self.inertia[i] + s * (self.inertia[i + 1] - self.inertia[i]));
            }
            force[self.bodies[c]] += torque;
        }
    }
}

impl Car {
    /// Simulates the car in `gear` following `profile` with the engine at `load` (resolved at
    /// the profile's initial speed; the load is held along the profile). `progress` is called
    /// with the fraction done, about a hundred times.
    pub fn simulate(
        &self,
        gear: Option<usize>,
        profile: &SpeedProfile,
        load: &Load,
        options: &SimulationOptions,
        progress: &mut dyn FnMut(f64),
    ) -> Result<Simulation> {
        let h = options.step_s;
        if !(h.is_finite() && h > 0.0 && h <= 1e-3) {
            return Err(Error::Parameter { field: "step_s", value: h, expected: "a step between 0 and 1 ms" });
        }
        if !(options.duration_s.is_finite() && options.duration_s > 0.0) {
            return Err(Error::Parameter {
                field: "duration_s",
                value: options.duration_s,
                expected: "a positive duration",
            });
        }
        if !(options.output_rate_hz.is_finite() && options.output_rate_hz > 0.0) {
            return Err(Error::Parameter {
                field: "output_rate_hz",
                value: options.output_rate_hz,
                expected: "a positive rate",
            });
        }
        if options.table_samples < 720 {
            return Err(Error::Parameter {
                field: "table_samples",
                value: options.table_samples as f64,
                expected: "at least 720 samples per cycle",
            });
        }
        let rpm0 = profile.start_rpm();
        let engine = self.engine_at(load, gear, rpm0)?;
        // All 720 half orders of the harmonic grid, for a start on the steady-state orbit.
        let all_orders = (HARMONIC_GRID_SAMPLES / 2) as f64 / 2.0;
        let solver =
            SteadyStateSolver::new(self, gear, SteadyOptions { max_order: all_orders, ..SteadyOptions::default() })?;
        let system = solver.system();
        let n = system.len();
        // The solver has already assembled this gear: reuse its wheel speed factors.
        let factors = solver.wheel_factors().to_vec();
        let referred = self.data().referred_ratio;
        let tables = TorqueTables::new(self, &engine, options.table_samples);

        let state = match options.start {
            Start::Rest => State::rest(n),
            Start::Static | Start::SteadyState => {
                let harmonics = engine.torque_harmonics(&crank::CycleGrid::new(HARMONIC_GRID_SAMPLES));
                let ss = solver.solve(rpm0, &harmonics)?;
                let mut position = ss.static_angles.clone().ok_or(Error::NoGround)?;
                let mut velocity = vec![0.0; n];
                if options.start == Start::SteadyState {
                    let omega = units::rpm_to_rad_per_s(rpm0);
                    for (k, x) in ss.angles.iter().enumerate() {
                        let w = (k + 1) as f64 * omega / 2.0;
                        for b in 0..n {
                            position[b] += x[b].re;
                            velocity[b] += (x[b] * linalg::c64::new(0.0, w)).re;
                        }
                    }
                }
                State { position, velocity }
            }
        };
        let mut force = vec![0.0; n];
        let forces_at = |t: f64, force: &mut [f64]| {
            // Only the cylinder bodies carry a force: clear just those.
            for &b in &tables.bodies {
                force[b] = 0.0;
            }
            tables.add_forces(profile.angle_at(t), units::rpm_to_rad_per_s(profile.rpm_at(t)), force);
        };
        forces_at(0.0, &mut force);
        let mut nm = Newmark::new(system, h, state, &force)?;
        let total_steps = (options.duration_s / h).round() as usize;
        let every = ((1.0 / options.output_rate_hz) / h).round().max(1.0) as usize;
        let records = total_steps / every + 1;
        let mut times_s = Vec::with_capacity(records);
        let mut engine_rpm = Vec::with_capacity(records);
        let mut wheels: Vec<WheelSeries> = self
            .wheels()
            .iter()
            .map(|(name, _)| WheelSeries {
                name: name.clone(),
                angle_rad: Vec::with_capacity(records),
                speed_rad_s: Vec::with_capacity(records),
            })
            .collect();
        let mut record = |nm: &Newmark, t: f64, times_s: &mut Vec<f64>, engine_rpm: &mut Vec<f64>| {
            times_s.push(t);
            let rpm = profile.rpm_at(t);
            engine_rpm.push(rpm);
            let (phi, omega) = (profile.angle_at(t), units::rpm_to_rad_per_s(rpm));
            for ((w, &(_, body)), &f) in wheels.iter_mut().zip(self.wheels()).zip(&factors) {
                w.angle_rad.push((phi * f + nm.position()[body]) / referred);
                w.speed_rad_s.push((omega * f + nm.velocity()[body]) / referred);
            }
        };
        record(&nm, 0.0, &mut times_s, &mut engine_rpm);
        let report_every = (total_steps / 100).max(1);
        for s in 1..=total_steps {
            let t = s as f64 * h;
            forces_at(t, &mut force);
            nm.step(&force);
            if s % every == 0 {
                record(&nm, t, &mut times_s, &mut engine_rpm);
            }
            if s % report_every == 0 {
                progress(s as f64 / total_steps as f64);
            }
        }
        if nm.position().iter().chain(nm.velocity()).any(|v| !v.is_finite()) {
            return Err(Error::Diverged { time_s: times_s.last().copied().unwrap_or(0.0) });
        }
        Ok(Simulation {
            times_s,
            engine_rpm,
            wheels,
            steps: nm.steps(),
            factorizations: nm.factorizations(),
            step_s: h,
        })
    }
}
