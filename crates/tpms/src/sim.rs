//! A drive simulated and monitored — at a steady operating point or over a [`DriveProfile`]
//! of engine speed and gear: the sensor signal of each wheel (engine orders and the
//! driveline sources' lines from the model's steady state, the road's random excitation
//! through the model's frequency response, all through the tone-ring sensor) and the
//! monitor's output on it.
//!
//! The model is linear, so the sources superpose. The engine orders and the driveline
//! lines are the steady state's (`wheelspeed::SteadyState`,
//! `wheelspeed::SteadyStateSolver::source_lines`) at the current engine speed and gear, their
//! phases on the integrated crank angle. The road torques at the four contacts are
//! independent records ([`RoadExcitation::torque_along`], at the vehicle's changing speed) at
//! [`SYNTHESIS_RATE_HZ`]; each wheel's response is `X_i(f) = Σ_j H_ij(f) T_j(f)` by FFT over
//! the whole record (a circular record: the wrap-around keeps a steady drive stationary),
//! with the frequency response `H_ij` (rim speed per contact torque) of each gear the drive
//! uses solved on a grid of [`RESPONSE_GRID_HZ`] and interpolated linearly between. Mean
//! speed plus every part, integrated to the wheel angle (the lines exactly, the rest by the
//! trapezoidal rule), go through [`spectral::ToneRing`] as on the car.

use crate::{Estimate, EstimatorOptions, RoadExcitation, estimate_resonance};
use engine::Load;
use integrate::HarmonicSolver;
use linalg::c64;
use rustfft::FftPlanner;
use spectral::{Biquad, ToneRing};
use std::f64::consts::PI;
use wheelspeed::{Car, SourceKind, SteadyOptions, SteadyStateSolver};

/// Rate at which the wheel speeds are synthesised before the sensor \[Hz\] (numerical choice:
/// ten times the sensor rate, so that the sensor's interpolation between samples is exact to
/// well below the road response's content, which the contact patch cuts above ≈ v/a).
pub const SYNTHESIS_RATE_HZ: f64 = 2000.0;

/// Grid of the frequency response before interpolation \[Hz\] (numerical choice: a twentieth
/// of the narrowest half-power width on the `-tyres` presets, ≈ 2ζf = 1.2 Hz for the 74 Hz
/// mode: linear interpolation's error is then below 1e-3 of the peak).
pub const RESPONSE_GRID_HZ: f64 = 0.05;

/// A wheel's estimate counts as usable when its quality is at least this (assumed: the
/// AR(2) predicts half the band's variance; white noise in the band reaches ≈ 0.3).
pub const MIN_QUALITY: f64 = 0.5;

/// A wheel is flagged when its estimate falls below the mean of the other wheels' by this
/// share of the model's drop for a 20 % loss (`modal::TyreMode::loss_drop_hz`) (assumed: half
/// the drop, between the healthy spread and a loss).
pub const DETECTION_SHARE_OF_LOSS_DROP: f64 = 0.5;

/// Windows the estimator must have accumulated before a wheel can be flagged (assumed: 5
/// windows, 10 s with the default estimator: the first windows' estimates scatter by
/// several times the later ones').
pub const DETECTION_MIN_WINDOWS: usize = 5;

/// The estimator's band on a car, as fractions of the placard tyre resonance (assumed:
/// 0.84 … 1.2 holds a 30 % loss's drop below and the same margin above; a wider band lets
/// the rim response's background below the resonance pull the AR(2) down — measured on the
/// A4 with tyres, road only: −5.0 Hz with 20 … 90 Hz, −2.0 with 30 … 70, −1.0 with this band).
pub const TYRE_BAND: [f64; 2] = [0.84, 1.2];

/// The lowest tooth-passing rate \[teeth/s\] at which a tone ring resolves the estimator's
/// `band_hz`: twice its upper edge (the edges sample the wheel's angle once per tooth, and
/// content above half that rate aliases — Nyquist). On a 48-tooth ring and a 38 … 54 Hz band,
/// 109 teeth/s, a wheel at 14.2 rad/s (≈ 16 km/h on a 0.31 m tyre); below it the monitor
/// marks its windows blind ([`WheelOutcome::window_blind`]).
pub fn min_tooth_rate_hz(band_hz: [f64; 2]) -> f64 {
    2.0 * band_hz[1]
}

/// [`TYRE_BAND`] around the placard tyre resonance of `car` in `gear` \[Hz\].
pub fn tyre_band_hz(car: &Car, gear: Option<usize>) -> Result<[f64; 2], SimError> {
    let line = car_line_placard(car)?.unwrap_or_else(|| car.driveline().clone());
    let modes = modal::tyre_modes(&line, gear)?;
    let f0 = modes.iter().map(|m| m.frequency_hz).fold(0.0, f64::max);
    if f0 == 0.0 {
        return Err(SimError::Settings(
            "the vehicle has no tyre model: pick a `-tyres` preset or add `tyres: TyreModel(…)` to its RON".into(),
        ));
    }
    Ok([TYRE_BAND[0] * f0, TYRE_BAND[1] * f0])
}

/// The notch filters' quality for `Suppression::Notch` (assumed: Q = 10, a 4.5 Hz wide notch
/// at 45 Hz — wide enough for the order's drift within a window, narrow against the band).
pub const NOTCH_Q: f64 = 10.0;

/// An order is notched only where its predicted amplitude is at least this share of the
/// road response's RMS in the band (assumed: weaker orders bias the estimate less than the
/// notch's own distortion would).
pub const NOTCH_MIN_RELATIVE_AMPLITUDE: f64 = 0.1;

/// Which disturbance sources run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sources {
    /// The engine's orders (the steady state at the operating point).
    pub engine: bool,
    /// The random road.
    pub road: bool,
    /// The driveline sources of the vehicle's `sources` section (Cardan joints, gear meshes,
    /// tyre non-uniformity, tone-ring pitch errors).
    pub driveline: Vec<SourceKind>,
}

impl Default for Sources {
    /// Engine and road, no driveline source.
    fn default() -> Self {
        Self { engine: true, road: true, driveline: Vec::new() }
    }
}

/// The random streams of a drive beside the road's (which uses one per wheel from 0): each
/// tyre's non-uniformity phases, and each wheel's tone-ring pitch errors.
pub const NONUNIFORMITY_STREAM: u64 = 1_000;
/// See [`NONUNIFORMITY_STREAM`].
pub const TOOTH_PITCH_STREAM: u64 = 2_000;

/// How the monitor suppresses engine disturbances before its estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Suppression {
    /// Nothing.
    None,
    /// A notch at each strong engine order's aliased frequency inside the band.
    Notch,
    /// Skip the windows where a strong engine order lies inside the band (the search
    /// pattern's verdict), estimating only where the band is free.
    Mask,
    /// Model-based cancellation: the calibrated model (the car at its placard pressures: the
    /// monitor does not know a loss) predicts every engine order's amplitude and phase at the
    /// drive's rpm, gear and load; the prediction, tracked on the crank angle, is subtracted
    /// from each report as the sensor would have reported it (its angle across the report's
    /// own edge window, [`ToneRing::report_with_windows`]).
    Model,
}

/// One simulated drive.
#[derive(Debug, Clone)]
pub struct Drive {
    /// Gear.
    pub gear: Option<usize>,
    /// Engine speed \[rpm\].
    pub rpm: f64,
    /// Engine load.
    pub load: Load,
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// Pressure losses: wheel output name and the fraction lost (0.2 for 20 %).
    pub losses: Vec<(String, f64)>,
    /// The road class.
    pub road: crate::RoadClass,
    /// Seed of the road.
    pub seed: u64,
    /// Which sources.
    pub sources: Sources,
    /// Suppression.
    pub suppression: Suppression,
    /// The estimator.
    pub estimator: EstimatorOptions,
    /// The sensor.
    pub ring: ToneRing,
    /// A drive over changing engine speed and gear; `None`: the steady drive at `rpm` in
    /// `gear` (which a profile replaces: with one set, those two are not used).
    pub profile: Option<DriveProfile>,
}

/// A drive's operating points over time: the engine speed linear between samples, the gear
/// held from each sample to the next, both held after the last. The simulation treats it as
/// quasi-static: each order's amplitude and phase is the steady state's at the current
/// engine speed in the current gear (on a grid of [`PROFILE_RPM_STEP`], interpolated), its
/// phase follows the integrated crank angle, and at a gear change the road's response
/// switches to the new gear's (no clutch or shift transient).
#[derive(Debug, Clone, PartialEq)]
pub struct DriveProfile {
    times_s: Vec<f64>,
    rpm: Vec<f64>,
    /// Index of each sample's gear in `gears`.
    gear_index: Vec<usize>,
    /// The distinct gears, in order of appearance.
    gears: Vec<Option<usize>>,
}

impl DriveProfile {
    /// A profile from samples: times increasing from 0 or later \[s\], engine speeds \[rpm\]
    /// (positive) and gears, one each per sample; an error names the first bad sample.
    pub fn new(times_s: Vec<f64>, rpm: Vec<f64>, gears: Vec<Option<usize>>) -> Result<Self, SimError> {
        let bad = |m: String| SimError::Settings(format!("drive profile: {m}"));
        if times_s.is_empty() || times_s.len() != rpm.len() || times_s.len() != gears.len() {
            return Err(bad(format!(
                "give one time, engine speed and gear per sample (got {}, {} and {})",
                times_s.len(),
                rpm.len(),
                gears.len()
            )));
        }
        for (k, (&t, &r)) in times_s.iter().zip(&rpm).enumerate() {
            if !(t.is_finite() && t >= 0.0) || (k > 0 && t <= times_s[k - 1]) {
                return Err(bad(format!("sample {}: time {t} s must be finite, ≥ 0 and after the one before", k + 1)));
            }
            if !(r.is_finite() && r > 0.0) {
                return Err(bad(format!("sample {}: engine speed {r} rpm must be positive", k + 1)));
            }
        }
        let mut distinct: Vec<Option<usize>> = Vec::new();
        let gear_index = gears
            .iter()
            .map(|g| match distinct.iter().position(|d| d == g) {
                Some(i) => i,
                None => {
                    distinct.push(*g);
                    distinct.len() - 1
                }
            })
            .collect();
        Ok(Self { times_s, rpm, gear_index, gears: distinct })
    }

    /// The steady drive: `rpm` in `gear` throughout.
    pub fn constant(rpm: f64, gear: Option<usize>) -> Result<Self, SimError> {
        Self::new(vec![0.0], vec![rpm], vec![gear])
    }

    /// The distinct gears, in order of appearance.
    pub fn gears(&self) -> &[Option<usize>] {
        &self.gears
    }

    /// The engine speed \[rpm\] and the index (into [`Self::gears`]) of the gear at `t` \[s\].
    pub fn at(&self, t: f64) -> (f64, usize) {
        let k = self.times_s.partition_point(|&s| s <= t);
        if k == 0 {
            return (self.rpm[0], self.gear_index[0]);
        }
        let k = k - 1;
        let gear = self.gear_index[k];
        if k + 1 == self.times_s.len() {
            return (self.rpm[k], gear);
        }
        let u = (t - self.times_s[k]) / (self.times_s[k + 1] - self.times_s[k]);
        (self.rpm[k] + u * (self.rpm[k + 1] - self.rpm[k]), gear)
    }
}

/// What one wheel's monitor did.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelOutcome {
    /// Wheel output name.
    pub wheel: String,
    /// The tyre's pressure in the drive \[bar\].
    pub pressure_bar: f64,
    /// The model's tyre resonance at that pressure (`modal::tyre_modes`) \[Hz\]; over a
    /// profile with several gears, the mean over the usable windows of their gear's.
    pub true_resonance_hz: f64,
    /// Mean usable estimate minus the true resonance \[Hz\].
    pub bias_hz: Option<f64>,
    /// Standard deviation of the usable estimates \[Hz\].
    pub std_hz: Option<f64>,
    /// When the monitor first flagged this wheel \[s\], if it did.
    pub detected_at_s: Option<f64>,
    /// Share of windows with a usable estimate.
    pub usable_share: f64,
    /// Every window's estimate.
    pub estimates: Vec<Estimate>,
    /// The notches applied \[Hz\] (with `Suppression::Notch`), distinct to
    /// [`NOTCH_LIST_RESOLUTION_HZ`], ascending.
    pub notches_hz: Vec<f64>,
    /// Every window skipped (with `Suppression::Mask`, where an engine order disturbs the
    /// band): no estimate counts, nothing is detected.
    pub masked: bool,
    /// Per estimate, whether masking skipped its window (a disturbing line inside the band
    /// at any of its reports).
    pub window_masked: Vec<bool>,
    /// Per estimate, whether the tone ring was too slow to see the band during its window:
    /// the ring samples the wheel's angle once per tooth, so the speed it reports holds no
    /// information above half the tooth-passing rate, and a window in which that rate fell
    /// below twice the band's upper edge (see [`min_tooth_rate_hz`]) gives no usable
    /// estimate — whatever the AR(2) reads there is the edges' aliasing, not the tyre.
    pub window_blind: Vec<bool>,
    /// The signal the estimator saw \[rad/s\]: the sensor's reports at its rate from
    /// `t = 1/f_s`, after the notches or the model's cancellation.
    pub signal_rad_s: Vec<f64>,
}

/// Errors of the simulation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The car's model failed.
    #[error(transparent)]
    Model(#[from] wheelspeed::Error),
    /// The driveline failed (a tyre pressure, a gear).
    #[error(transparent)]
    Driveline(#[from] driveline::Error),
    /// The modal analysis failed.
    #[error(transparent)]
    Modal(#[from] modal::Error),
    /// The frequency response failed.
    #[error(transparent)]
    Response(#[from] integrate::Error),
    /// The sensor model failed.
    #[error(transparent)]
    Sensor(#[from] spectral::Error),
    /// The estimator refused.
    #[error(transparent)]
    Estimator(#[from] crate::Error),
    /// Settings that cannot be simulated.
    #[error("tpms simulation: {0}")]
    Settings(String),
}

/// Simulates `drive` on `car` (which needs a tyre model) and runs the monitor on every
/// wheel.
pub fn simulate_drive(car: &Car, drive: &Drive) -> Result<Vec<WheelOutcome>, SimError> {
    let settings = |m: String| SimError::Settings(m);
    if car.driveline().tyres().is_none() {
        return Err(settings(
            "the vehicle has no tyre model: pick a `-tyres` preset or add `tyres: TyreModel(…)`".into(),
        ));
    }
    if !(drive.duration_s.is_finite() && drive.duration_s > 0.0) {
        return Err(settings(format!("duration {} s must be positive", drive.duration_s)));
    }
    let shortest = crate::SETTLING_S + drive.estimator.window_s + 1.0 / drive.ring.sample_rate_hz();
    if drive.duration_s < shortest {
        return Err(settings(format!(
            "duration {} s is shorter than the estimator's {} s settling and one {} s window: give at least {shortest} s",
            drive.duration_s,
            crate::SETTLING_S,
            drive.estimator.window_s
        )));
    }
    let profile = match &drive.profile {
        Some(p) => p.clone(),
        None => DriveProfile::constant(drive.rpm, drive.gear)?,
    };
    let car = with_losses(car, &drive.losses)?;
    let line = car.driveline().clone();
    let placard_car = car_line_placard(&car)?.map(|l| car.with_driveline(l)).transpose()?;
    let placard_car = placard_car.as_ref().unwrap_or(&car);
    let fs = SYNTHESIS_RATE_HZ;
    let n = (drive.duration_s * fs).round() as usize;
    let wheels: Vec<(String, usize)> = car.wheels().to_vec();
    let data = car.data().clone();
    let i2 = data.referred_ratio * data.referred_ratio;
    // The operating point of every synthesis sample, and each gear's model.
    let ops: Vec<(f64, usize)> = (0..n).map(|k| profile.at(k as f64 / fs)).collect();
    let kinds: Vec<SourceKind> =
        drive.sources.driveline.iter().copied().filter(|&k| k != SourceKind::ToothPitch).collect();
    if !kinds.is_empty() && line.topology().sources.is_none() {
        return Err(settings(format!(
            "the vehicle has no `sources` section for the driveline sources ({}): pick a `-tyres` preset or add \
             `sources: DisturbanceSources(…)` to its RON",
            kinds.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ")
        )));
    }
    let gears = profile
        .gears()
        .iter()
        .enumerate()
        .map(|(g, &gear)| {
            let used: Vec<f64> = ops.iter().filter(|o| o.1 == g).map(|o| o.0).collect();
            GearModel::new(&car, placard_car, gear, &used, drive, &kinds)
        })
        .collect::<Result<Vec<_>, _>>()?;
    // Mean speed of each wheel, the crank angle.
    let crank: Vec<f64> = ops.iter().map(|&(rpm, _)| 2.0 * PI * rpm / 60.0).collect();
    let mut theta = vec![0.0; n];
    for k in 1..n {
        theta[k] = theta[k - 1] + 0.5 * (crank[k] + crank[k - 1]) / fs;
    }
    let mean_speed = |i: usize, k: usize| crank[k] * gears[ops[k].1].solver_factors[i] / data.referred_ratio;
    // The synthesis resolves at most one tooth edge per sample on average (a wheel at 250
    // km/h passes ≈ 1700 teeth per second of a 48-tooth ring).
    let teeth = drive.ring.teeth() as f64;
    if let Some(k) = (0..n).find(|&k| mean_speed(0, k).abs() * teeth / (2.0 * PI) > fs) {
        return Err(settings(format!(
            "at {:.0} rpm in gear {} the tone ring passes {:.0} teeth per second, more than the simulation's \
             {fs} Hz resolves: lower the engine speed",
            ops[k].0,
            profile.gears()[ops[k].1].map_or("—".to_owned(), |g| g.to_string()),
            mean_speed(0, k).abs() * teeth / (2.0 * PI)
        )));
    }
    // The road part: torque records at the contacts, their spectra, and per gear the responses.
    let mut road_speed = vec![vec![0.0; n]; wheels.len()];
    let mut band_rms = vec![0.0; wheels.len()];
    if drive.sources.road && n > 0 {
        let vehicle_speed: Vec<f64> = (0..n).map(|k| mean_speed(0, k) * data.rolling_radius_m).collect();
        let road = road_at(&car, drive.road, vehicle_speed.iter().copied().fold(f64::INFINITY, f64::min))?;
        let mut planner = FftPlanner::<f64>::new();
        let (forward, inverse) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
        let contacts = contacts_of(&car);
        let spectra: Vec<Vec<c64>> = (0..wheels.len())
            .map(|j| {
                let mut x: Vec<c64> = road
                    .torque_along(fs, &vehicle_speed, drive.seed, j as u64)
                    .into_iter()
                    .map(|v| c64::new(v, 0.0))
                    .collect();
                forward.process(&mut x);
                x
            })
            .collect();
        for (g, model) in gears.iter().enumerate() {
            if !ops.iter().any(|o| o.1 == g) {
                continue;
            }
            let h = model.road_response(&contacts, i2)?;
            for (i, speed) in road_speed.iter_mut().enumerate() {
                let mut y = vec![c64::new(0.0, 0.0); n];
                for (k, yk) in y.iter_mut().enumerate() {
                    // Bin k is +f for k ≤ n/2, −f above (conjugate symmetry of a real record).
                    let (f, conj) = if k <= n / 2 {
                        (k as f64 * fs / n as f64, false)
                    } else {
                        ((n - k) as f64 * fs / n as f64, true)
                    };
                    for (j, spectrum) in spectra.iter().enumerate() {
                        let hij = interpolate(&h[i][j], f);
                        *yk += if conj { hij.conj() } else { hij } * spectrum[k];
                    }
                }
                inverse.process(&mut y);
                // Each sample takes the response of its own gear (quasi-static gear changes).
                for (k, v) in y.iter().enumerate() {
                    if ops[k].1 == g {
                        speed[k] = v.re / n as f64;
                    }
                }
            }
        }
        // The road response's RMS in the estimator's band, for the notch decision.
        for i in 0..wheels.len() {
            let mut band =
                spectral::Cascade::butterworth_band(drive.estimator.band_hz[0], drive.estimator.band_hz[1], fs)?;
            let y = band.filter(&road_speed[i]);
            band_rms[i] = (y.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        }
    }
    let rings: Vec<ToneRing> = (0..wheels.len())
        .map(|i| {
            if !drive.sources.driveline.contains(&SourceKind::ToothPitch) {
                return Ok(drive.ring.clone());
            }
            let sigma =
                line.topology().sources.as_ref().and_then(|s| s.tooth_pitch_error_rms_rad).ok_or_else(|| {
                    settings(
                        "tooth_pitch: the vehicle's `sources` section gives no `tooth_pitch_error_rms_rad`".to_owned(),
                    )
                })?;
            let errors = (0..drive.ring.teeth())
                .map(|j| sigma * crate::normal(drive.seed, TOOTH_PITCH_STREAM + i as u64, j as u64))
                .collect();
            Ok(drive.ring.clone().with_pitch_errors(errors)?)
        })
        .collect::<Result<_, SimError>>()?;
    let times: Vec<f64> = (0..n).map(|k| k as f64 / fs).collect();
    let sensor_fs = drive.ring.sample_rate_hz();
    let band = drive.estimator.band_hz;
    let mut out = Vec::with_capacity(wheels.len());
    for (i, (name, _)) in wheels.iter().enumerate() {
        // The deterministic lines of every sample: (order of the crank, complex speed).
        // The lines at each sample, recomputed only where the operating point changes.
        let mut last: Option<(f64, usize)> = None;
        let tones = |k: usize, out: &mut Vec<(f64, c64)>| {
            let changed = last != Some(ops[k]);
            if changed {
                *out = gears[ops[k].1].tones(ops[k].0, i, drive.sources.engine);
                last = Some(ops[k]);
            }
            changed
        };
        let (speed, angle) = synthesize(|k| mean_speed(i, k), &theta, tones, &road_speed[i], fs);
        let ring = &rings[i];
        let edges = ring.edges(&times, &angle, &speed)?;
        let reports = ring.report_with_windows(&edges, times[0], times[n - 1]);
        let mut signal: Vec<f64> = reports.iter().map(|(r, _)| r.speed_rad_s).collect();
        // The operating point at a time (held at the ends).
        let op_at = |t: f64| ops[((t * fs).round() as usize).min(n - 1)];
        let theta_at = |t: f64| {
            let x = (t * fs).clamp(0.0, (n - 1) as f64);
            let k = (x.floor() as usize).min(n.saturating_sub(2));
            let u = x - k as f64;
            // The crank angle is quadratic within a step of linearly changing speed.
            theta[k] + (crank[k] * u + 0.5 * (crank[k + 1] - crank[k]) * u * u) / fs
        };
        if drive.suppression == Suppression::Model && drive.sources.engine {
            // The calibrated model's engine orders (placard pressures), their angle across
            // each report's own edge window, tracked on the crank angle.
            let predicted_angle = |t: f64| -> f64 {
                let (rpm, g) = op_at(t);
                let w = 2.0 * PI * rpm / 60.0;
                gears[g]
                    .predicted(rpm, i)
                    .map(|(o, v)| (v / c64::new(0.0, o * w) * c64::from_polar(1.0, o * theta_at(t))).re)
                    .sum()
            };
            for (s, (_, (ta, tb))) in signal.iter_mut().zip(&reports) {
                *s -= (predicted_angle(*tb) - predicted_angle(*ta)) / (tb - ta);
            }
        }
        // Per report, the lines that disturb the band: inside it at the sensor, and strong
        // against the road's response there (what the search pattern flags).
        let disturbing_at = |t: f64| -> Vec<f64> {
            let (rpm, g) = op_at(t);
            let w = 2.0 * PI * rpm / 60.0;
            let mut found: Vec<f64> = Vec::new();
            for (o, v) in gears[g].tones(rpm, i, drive.sources.engine) {
                let f_wheel = o * w / (2.0 * PI);
                let f = spectral::alias_frequency_hz(f_wheel, sensor_fs);
                let inside = f > band[0] && f < band[1];
                let strong = v.norm() * ring.averaging_gain(f_wheel)
                    >= NOTCH_MIN_RELATIVE_AMPLITUDE * band_rms[i].max(f64::MIN_POSITIVE);
                if inside && strong && !found.iter().any(|g| (g - f).abs() < 0.1) {
                    found.push(f);
                }
            }
            found
        };
        let disturbed: Vec<Vec<f64>> = reports.iter().map(|(r, _)| disturbing_at(r.time_s)).collect();
        let mut notches_hz: Vec<f64> = Vec::new();
        if drive.suppression == Suppression::Notch {
            // Notches scheduled on engine speed and gear: one section per disturbing line, its
            // coefficients following the line's alias report by report (a section without a
            // line is the identity, whose state drains in two samples).
            let slots = disturbed.iter().map(Vec::len).max().unwrap_or(0);
            let identity = Biquad { b: [1.0, 0.0, 0.0], a: [0.0, 0.0] };
            let mut bank = spectral::Cascade::new(vec![identity; slots]);
            for (s, lines) in signal.iter_mut().zip(&disturbed) {
                for slot in 0..slots {
                    let section = match lines.get(slot) {
                        Some(&f) => Biquad::notch(f, NOTCH_Q, sensor_fs)?,
                        None => identity,
                    };
                    bank.set_section(slot, section);
                }
                for &f in lines {
                    if !notches_hz.iter().any(|g| (g - f).abs() < NOTCH_LIST_RESOLUTION_HZ) {
                        notches_hz.push(f);
                    }
                }
                *s = bank.step(*s);
            }
        }
        notches_hz.sort_by(f64::total_cmp);
        let estimates = estimate_resonance(&signal, sensor_fs, &drive.estimator)?;
        // Each window's reports, `from..to`: they lie in (t − window, t]; reports are 1/f_s
        // apart, so half an interval decides each boundary whatever the times' rounding.
        let window_reports: Vec<(usize, usize)> = estimates
            .iter()
            .map(|e| {
                let half = 0.5 / sensor_fs;
                let from = reports.partition_point(|(r, _)| r.time_s <= e.time_s - drive.estimator.window_s + half);
                let to = reports.partition_point(|(r, _)| r.time_s <= e.time_s + half);
                (from, to)
            })
            .collect();
        // Masking skips a window where a disturbing line was in the band at any report of it.
        let disturbed_before = prefix_counts(disturbed.iter().map(|d| !d.is_empty()));
        let window_masked: Vec<bool> = window_reports
            .iter()
            .map(|&(from, to)| drive.suppression == Suppression::Mask && disturbed_before[to] > disturbed_before[from])
            .collect();
        // A window is blind where the ring's tooth rate fell below the band's Nyquist rate at
        // any of its reports (the same window boundaries as masking's).
        let blind_at = |t: f64| {
            let k = ((t * fs).round() as usize).min(n - 1);
            mean_speed(i, k).abs() * teeth / (2.0 * PI) < min_tooth_rate_hz(band)
        };
        let blind_before = prefix_counts(reports.iter().map(|(r, _)| blind_at(r.time_s)));
        let window_blind: Vec<bool> =
            window_reports.iter().map(|&(from, to)| blind_before[to] > blind_before[from]).collect();
        let truth_at = |t: f64| gears[op_at(t).1].truth(name);
        let truth = truth_at(0.0).ok_or_else(|| settings(format!("no tyre mode at {name}")))?;
        let usable: Vec<(f64, f64)> = estimates
            .iter()
            .zip(window_masked.iter().zip(&window_blind))
            .filter(|(e, (m, b))| !**m && !**b && e.quality >= MIN_QUALITY)
            .filter_map(|(e, _)| Some((e.frequency_hz?, truth_at(e.time_s)?.frequency_hz)))
            .collect();
        let (bias, std) = if usable.is_empty() {
            (None, None)
        } else {
            let m = usable.iter().map(|u| u.0).sum::<f64>() / usable.len() as f64;
            let b = usable.iter().map(|u| u.0 - u.1).sum::<f64>() / usable.len() as f64;
            let var = usable.iter().map(|u| (u.0 - m).powi(2)).sum::<f64>() / (usable.len().max(2) - 1) as f64;
            (Some(b), Some(var.sqrt()))
        };
        let true_resonance_hz = if usable.is_empty() {
            truth.frequency_hz
        } else {
            usable.iter().map(|u| u.1).sum::<f64>() / usable.len() as f64
        };
        out.push(WheelOutcome {
            wheel: name.clone(),
            pressure_bar: truth.pressure_bar,
            true_resonance_hz,
            bias_hz: bias,
            std_hz: std,
            detected_at_s: None,
            usable_share: usable.len() as f64 / estimates.len().max(1) as f64,
            masked: !window_masked.is_empty() && window_masked.iter().all(|&m| m),
            window_masked,
            window_blind,
            estimates,
            notches_hz,
            signal_rad_s: signal,
        });
    }
    // Detection: each wheel against the mean of the others, window by window, the threshold
    // that of the window's gear.
    let windows = out.iter().map(|w| w.estimates.len()).min().unwrap_or(0);
    for k in DETECTION_MIN_WINDOWS.saturating_sub(1)..windows {
        let value = |w: &WheelOutcome| {
            let e = &w.estimates[k];
            e.frequency_hz.filter(|_| !w.window_masked[k] && !w.window_blind[k] && e.quality >= MIN_QUALITY)
        };
        let values: Vec<Option<f64>> = out.iter().map(value).collect();
        for i in 0..out.len() {
            let Some(own) = values[i] else { continue };
            let others: Vec<f64> = values.iter().enumerate().filter(|(j, _)| *j != i).filter_map(|(_, v)| *v).collect();
            if others.is_empty() || out[i].detected_at_s.is_some() {
                continue;
            }
            let t = out[i].estimates[k].time_s;
            let g = ops[((t * fs).round() as usize).min(n - 1)].1;
            let threshold = gears[g]
                .placard(&out[i].wheel)
                .map_or(f64::INFINITY, |m| DETECTION_SHARE_OF_LOSS_DROP * m.loss_drop_hz);
            let reference = others.iter().sum::<f64>() / others.len() as f64;
            if own < reference - threshold {
                out[i].detected_at_s = Some(t);
            }
        }
    }
    Ok(out)
}

/// What the model predicts the estimator reads at one wheel on the road alone, at a steady
/// operating point ([`predict_readings`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ReadingPrediction {
    /// Wheel output name.
    pub wheel: String,
    /// The estimator's limit on the drive's car (its pressures, losses included) \[Hz\]:
    /// [`crate::expected_resonance`] on the spectrum the model gives the sensor's signal.
    /// The AR(2) in its band reads the band's weighted centroid, not the mode: this is that
    /// reading, computed.
    pub expected_hz: f64,
    /// The calibrated model's (placard pressures: the monitor does not know a loss) limit
    /// and tyre mode \[Hz\]: `(reading, resonance)`.
    pub placard: (f64, f64),
    /// The same with this wheel's tyre [`modal::REPORTED_LOSS_FRACTION`] low \[Hz\].
    pub lowered: (f64, f64),
}

impl ReadingPrediction {
    /// The resonance \[Hz\] behind an estimate, by the calibrated model's line through its
    /// `(reading, resonance)` pairs at the placard and the lowered pressure — the model-based
    /// correction of the estimator's bias. The reading's slope against the resonance is not
    /// 1 (the band stays where it is while the resonance moves in it): a constant offset
    /// would leave a 20 % loss's estimate 0.4 Hz high on the A4 in 4th at 2000 rpm (measured).
    pub fn corrected(&self, estimate_hz: f64) -> f64 {
        let ((r0, f0), (r1, f1)) = (self.placard, self.lowered);
        f0 + (estimate_hz - r0) * (f0 - f1) / (r0 - r1)
    }
}

/// What the estimator reads at each wheel on the road-only signal of `drive` (a steady
/// operating point), as the model predicts it: for the drive's car, and the calibration a
/// monitor that trusts the model applies ([`ReadingPrediction::corrected`]).
///
/// The signal's spectrum is the rim's `S_T(f) Σ_j |H_ij(f)|²` (`S_T` the torque the
/// synthesis makes at each contact, [`RoadExcitation::synthesised_psd`], the contacts
/// independent) through the sensor: its one-interval average ([`ToneRing::averaging_gain`])
/// and its sampling, which folds the response up to half [`SYNTHESIS_RATE_HZ`] onto `0 …
/// f_s/2`. That is the sensor only where every report spans at least one tooth interval: a
/// ring slower than its report rate holds reports, whose images the prediction does not
/// model, and is refused. Left out, so part of what a simulated drive tests: the edges'
/// quantisation of the averaging window.
pub fn predict_readings(car: &Car, drive: &Drive) -> Result<Vec<ReadingPrediction>, SimError> {
    let settings = |m: String| SimError::Settings(m);
    if drive.profile.is_some() {
        return Err(settings("the readings are predicted at a steady operating point, not over a profile".into()));
    }
    if !(drive.rpm.is_finite() && drive.rpm > 0.0) {
        return Err(settings(format!("engine speed {} rpm must be positive", drive.rpm)));
    }
    let car = with_losses(car, &drive.losses)?;
    let Some(placard_line) = car_line_placard(&car)? else {
        return Err(settings("the vehicle has no tyre model: pick a `-tyres` preset".into()));
    };
    let placard_car = car.with_driveline(placard_line.clone())?;
    let solver = SteadyStateSolver::new(&car, drive.gear, SteadyOptions::default())?;
    let data = car.data();
    let wheels: Vec<(String, usize)> = car.wheels().to_vec();
    let wheel_speed = 2.0 * PI * drive.rpm / 60.0 * solver.wheel_factors()[0] / data.referred_ratio;
    let tooth_rate = wheel_speed.abs() * drive.ring.teeth() as f64 / (2.0 * PI);
    if tooth_rate < drive.ring.sample_rate_hz() {
        return Err(settings(format!(
            "at {} rpm in gear {} the ring passes {tooth_rate:.0} teeth per second, fewer than its {} reports: \
             the prediction models a sensor whose every report spans a tooth interval",
            drive.rpm,
            drive.gear.map_or("—".to_owned(), |g| g.to_string()),
            drive.ring.sample_rate_hz()
        )));
    }
    let road = road_at(&car, drive.road, wheel_speed.abs() * data.rolling_radius_m)?;
    let contacts = contacts_of(&car);
    let bodies: Vec<usize> = wheels.iter().map(|w| w.1).collect();
    let i2 = data.referred_ratio * data.referred_ratio;
    let band = drive.estimator.band_hz;
    // The readings of every wheel on `c`, and the tyre modes.
    let readings = |c: &Car| -> Result<(Vec<Option<f64>>, Vec<modal::TyreMode>), SimError> {
        let s = SteadyStateSolver::new(c, drive.gear, SteadyOptions::default())?;
        let h = road_response(s.system(), &bodies, &contacts, i2)?;
        Ok((expected_readings(&h, &road, &drive.ring, band)?, modal::tyre_modes(c.driveline(), drive.gear)?))
    };
    let (placard, placard_modes) = readings(&placard_car)?;
    // Without losses the drive's car is the calibrated one.
    let expected = if drive.losses.is_empty() { placard.clone() } else { readings(&car)?.0 };
    let tyres = placard_line.tyres().expect("a placard line has tyres");
    let missing = |what: &str, wheel: &str| settings(format!("no {what} at `{wheel}` to predict the reading from"));
    wheels
        .iter()
        .enumerate()
        .map(|(i, (name, _))| {
            let p = tyres.pressure_bar(name) * (1.0 - modal::REPORTED_LOSS_FRACTION);
            let lowered_car = car.with_driveline(placard_line.with_tyre_pressure(name, p)?)?;
            let (lowered, lowered_modes) = readings(&lowered_car)?;
            let mode = |modes: &[modal::TyreMode]| {
                modes
                    .iter()
                    .find(|m| &m.wheel == name)
                    .map(|m| m.frequency_hz)
                    .ok_or_else(|| missing("tyre mode", name))
            };
            let reading = |r: &[Option<f64>]| r[i].ok_or_else(|| missing("resonance in the band", name));
            let prediction = ReadingPrediction {
                wheel: name.clone(),
                expected_hz: reading(&expected)?,
                placard: (reading(&placard)?, mode(&placard_modes)?),
                lowered: (reading(&lowered)?, mode(&lowered_modes)?),
            };
            // The correction divides by the reading's drop: it must have one.
            if prediction.lowered.0 >= prediction.placard.0 {
                return Err(settings(format!(
                    "at `{name}` the estimator's predicted reading does not fall with the tyre's pressure ({:.3} → \
                     {:.3} Hz for a {:.0} % loss): no correction",
                    prediction.placard.0,
                    prediction.lowered.0,
                    100.0 * modal::REPORTED_LOSS_FRACTION
                )));
            }
            Ok(prediction)
        })
        .collect()
}

/// `counts[j]`: how many of the first `j` flags are set (`counts.len()` = flags + 1), so that
/// `counts[to] > counts[from]` says whether any of `from..to` is.
fn prefix_counts(flags: impl Iterator<Item = bool>) -> Vec<usize> {
    let mut counts = vec![0];
    for f in flags {
        counts.push(counts.last().copied().unwrap_or(0) + usize::from(f));
    }
    counts
}

/// [`WheelOutcome::notches_hz`] lists the notch frequencies a drive used to this resolution
/// \[Hz\] (a scheduled notch that follows an order over a profile sweeps a range; at a steady
/// operating point each notch is one value).
pub const NOTCH_LIST_RESOLUTION_HZ: f64 = 1.0;

/// Engine speed step of the steady states a drive interpolates between \[rpm\] (numerical
/// choice: the orders' amplitudes change by well under 1 % between grid points away from a
/// resonance; on a resonance crossing the linear interpolation is what a profile of this
/// resolution can give).
pub const PROFILE_RPM_STEP: f64 = 25.0;

/// One gear's part of a drive: its solver, the steady states (engine orders and driveline
/// lines) on an rpm grid over the speeds the drive runs in this gear, the calibrated
/// model's (placard pressures) for the model-based cancellation, and the tyre modes.
struct GearModel<'a> {
    solver: SteadyStateSolver<'a>,
    solver_factors: Vec<f64>,
    grid: Vec<f64>,
    /// Per grid point, per wheel, the lines `(order, speed)`: engine orders first.
    engine: Vec<Vec<Vec<(f64, c64)>>>,
    driveline: Vec<Vec<Vec<(f64, c64)>>>,
    predicted: Vec<Vec<Vec<(f64, c64)>>>,
    truth: Vec<modal::TyreMode>,
    placard: Vec<modal::TyreMode>,
    /// The wheels' bodies.
    bodies: Vec<usize>,
}

impl<'a> GearModel<'a> {
    fn new(
        car: &'a Car,
        placard: &Car,
        gear: Option<usize>,
        speeds: &[f64],
        drive: &Drive,
        kinds: &[SourceKind],
    ) -> Result<Self, SimError> {
        let solver = SteadyStateSolver::new(car, gear, SteadyOptions::default())?;
        let solver_factors = solver.wheel_factors().to_vec();
        let (lo, hi) = speeds.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &r| (a.min(r), b.max(r)));
        let grid: Vec<f64> = if speeds.is_empty() {
            Vec::new()
        } else if hi <= lo {
            vec![lo]
        } else {
            let steps = ((hi - lo) / PROFILE_RPM_STEP).ceil() as usize;
            (0..=steps).map(|s| lo + (hi - lo) * s as f64 / steps as f64).collect()
        };
        let wheels = car.wheels().len();
        let orders_of = |c: &Car, rpm: f64| -> Result<Vec<Vec<(f64, c64)>>, SimError> {
            let ss = c.steady_state(gear, rpm, &drive.load, SteadyOptions::default())?;
            Ok(ss.wheels.iter().map(|w| ss.orders.iter().copied().zip(w.speed.iter().copied()).collect()).collect())
        };
        let crank_order = |rpm: f64| 2.0 * PI * rpm / 60.0;
        let mut engine = Vec::new();
        let mut driveline = Vec::new();
        let mut predicted = Vec::new();
        for &rpm in &grid {
            engine.push(orders_of(car, rpm)?);
            predicted.push(if drive.suppression == Suppression::Model { orders_of(placard, rpm)? } else { Vec::new() });
            let mut lines = vec![Vec::new(); wheels];
            for l in solver.source_lines(rpm, kinds)? {
                // Each tyre's non-uniformity at its own seeded phase.
                let phase = match l.exciting_wheel {
                    Some(w) => {
                        let order = (l.frequency_hz * 2.0 * PI
                            / (crank_order(rpm) * solver_factors[w] / car.data().referred_ratio))
                            .round() as u64;
                        c64::from_polar(
                            1.0,
                            2.0 * PI * crate::uniform(drive.seed, NONUNIFORMITY_STREAM + w as u64, order),
                        )
                    }
                    None => c64::new(1.0, 0.0),
                };
                for (i, v) in l.speed.iter().enumerate() {
                    lines[i].push((l.engine_order, v * phase));
                }
            }
            driveline.push(lines);
        }
        let line_of =
            |c: &Car| -> Result<Vec<modal::TyreMode>, SimError> { Ok(modal::tyre_modes(c.driveline(), gear)?) };
        Ok(Self {
            solver,
            solver_factors,
            grid,
            engine,
            driveline,
            predicted,
            truth: line_of(car)?,
            placard: line_of(placard)?,
            bodies: car.wheels().iter().map(|w| w.1).collect(),
        })
    }

    /// The lines at `rpm` of wheel `i` (engine orders if `engine`, and the driveline's),
    /// interpolated linearly between the grid's steady states.
    fn tones(&self, rpm: f64, i: usize, engine: bool) -> Vec<(f64, c64)> {
        let mut out = Vec::new();
        if engine {
            out.extend(self.lerp(&self.engine, rpm, i));
        }
        out.extend(self.lerp(&self.driveline, rpm, i));
        out
    }

    /// The calibrated model's engine orders at `rpm` for wheel `i`.
    fn predicted(&self, rpm: f64, i: usize) -> impl Iterator<Item = (f64, c64)> + '_ {
        self.lerp(&self.predicted, rpm, i).into_iter()
    }

    fn lerp(&self, table: &[Vec<Vec<(f64, c64)>>], rpm: f64, i: usize) -> Vec<(f64, c64)> {
        if table.is_empty() || table[0].is_empty() {
            return Vec::new();
        }
        let g = self.grid.partition_point(|&r| r <= rpm).saturating_sub(1).min(self.grid.len().saturating_sub(2));
        if self.grid.len() == 1 {
            return table[0][i].clone();
        }
        let t = ((rpm - self.grid[g]) / (self.grid[g + 1] - self.grid[g])).clamp(0.0, 1.0);
        table[g][i].iter().zip(&table[g + 1][i]).map(|(&(o, a), &(_, b))| (o, a * (1.0 - t) + b * t)).collect()
    }

    fn truth(&self, wheel: &str) -> Option<&modal::TyreMode> {
        self.truth.iter().find(|t| t.wheel == wheel)
    }

    fn placard(&self, wheel: &str) -> Option<&modal::TyreMode> {
        self.placard.iter().find(|t| t.wheel == wheel)
    }

    /// [`road_response`] of this gear's model.
    fn road_response(&self, contacts: &[usize], i2: f64) -> Result<Vec<Vec<Vec<c64>>>, SimError> {
        road_response(self.solver.system(), &self.bodies, contacts, i2)
    }
}

/// `H[i][j]` on the grid of [`RESPONSE_GRID_HZ`] up to half [`SYNTHESIS_RATE_HZ`]: the speed of
/// wheel body `bodies[i]` (real wheel) per torque at contact body `contacts[j]` (real wheel),
/// `i2` the referred ratio squared.
fn road_response(
    system: &integrate::LinearSystem,
    bodies: &[usize],
    contacts: &[usize],
    i2: f64,
) -> Result<Vec<Vec<Vec<c64>>>, SimError> {
    let mut harmonic = HarmonicSolver::new(system);
    let grid_len = (0.5 * SYNTHESIS_RATE_HZ / RESPONSE_GRID_HZ).ceil() as usize + 2;
    let mut h = vec![vec![vec![c64::new(0.0, 0.0); grid_len]; contacts.len()]; bodies.len()];
    for g in 1..grid_len {
        let omega = 2.0 * PI * g as f64 * RESPONSE_GRID_HZ;
        for (j, &contact) in contacts.iter().enumerate() {
            let mut rhs = vec![c64::new(0.0, 0.0); system.len()];
            rhs[contact] = c64::new(1.0, 0.0);
            harmonic.solve(omega, &mut rhs)?;
            for (i, &body) in bodies.iter().enumerate() {
                h[i][j][g] = rhs[body] * c64::new(0.0, omega) / i2;
            }
        }
    }
    Ok(h)
}

/// What the estimator will read at each wheel on the road-only signal of a steady drive
/// ([`crate::expected_resonance`]): the rim's PSD `S_T(f) Σ_j |H_ij(f)|²` (`S_T` the torque
/// the synthesis makes at each contact, the contacts independent), through the sensor — its
/// one-interval average ([`ToneRing::averaging_gain`]) and its sampling, which folds the
/// response up to half [`SYNTHESIS_RATE_HZ`] onto `0 … f_s/2`. Left out, so part of what the
/// comparison with a simulated drive tests: the edges' quantisation of the averaging window.
fn expected_readings(
    h: &[Vec<Vec<c64>>],
    road: &RoadExcitation,
    ring: &ToneRing,
    band_hz: [f64; 2],
) -> Result<Vec<Option<f64>>, SimError> {
    let fs = ring.sample_rate_hz();
    let top = 0.5 * SYNTHESIS_RATE_HZ;
    h.iter()
        .map(|row| {
            // The rim's PSD after the sensor's average on the response's grid, interpolated.
            let on_grid: Vec<f64> = (0..row[0].len())
                .map(|g| {
                    let f = g as f64 * RESPONSE_GRID_HZ;
                    let response: f64 = row.iter().map(|hij| hij[g].norm_sqr()).sum();
                    road.synthesised_psd(f, SYNTHESIS_RATE_HZ) * response * ring.averaging_gain(f).powi(2)
                })
                .collect();
            let rim = |f: f64| interpolate(&on_grid, f);
            let folded = |f: f64| -> f64 {
                let mut total = rim(f);
                for m in 1.. {
                    let (below, above) = (m as f64 * fs - f, m as f64 * fs + f);
                    if below > top {
                        break;
                    }
                    total += rim(below);
                    if above <= top {
                        total += rim(above);
                    }
                }
                total
            };
            Ok(crate::expected_resonance(folded, fs, band_hz)?.map(|r| r.0))
        })
        .collect()
}

/// `h` (on the grid of [`RESPONSE_GRID_HZ`]) at `f`, linearly.
fn interpolate<T: Copy + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>>(h: &[T], f: f64) -> T {
    let x = f / RESPONSE_GRID_HZ;
    let g = (x.floor() as usize).min(h.len() - 2);
    let t = x - g as f64;
    h[g] * (1.0 - t) + h[g + 1] * t
}

/// Wheel speed and angle at `fs` from the mean speed per sample, the crank angle, the tones
/// `(order of the crank, complex speed)` per sample and the road's speed. A tone's angle
/// advances over each step by `Re(V̄ (e^{ioθ₁} − e^{ioθ₀}) / (i o ω̄))`, `ω̄` the step's mean
/// crank speed and `V̄` its mean amplitude — the exact integral for a constant amplitude and
/// speed; the mean speed and the road by the trapezoidal rule. The phasors of half orders
/// are powers of `e^{iθ/2}` (one sine and cosine per sample), others computed directly.
fn synthesize(
    mean: impl Fn(usize) -> f64,
    theta: &[f64],
    mut tones: impl FnMut(usize, &mut Vec<(f64, c64)>) -> bool,
    road: &[f64],
    fs: f64,
) -> (Vec<f64>, Vec<f64>) {
    let n = road.len();
    let (mut speed, mut angle) = (Vec::with_capacity(n), Vec::with_capacity(n));
    // `now` keeps the last sample's lines until `tones` changes them (and with them `power`,
    // each line's power of `e^{iθ/2}` if it is a half order); `current` and `previous` hold
    // `(order, speed, phasor)` of this sample and the one before.
    let mut now: Vec<(f64, c64)> = Vec::new();
    let mut power: Vec<Option<usize>> = Vec::new();
    let mut current: Vec<(f64, c64, c64)> = Vec::new();
    let mut previous: Vec<(f64, c64, c64)> = Vec::new();
    let mut powers: Vec<c64> = Vec::new();
    let mut a = 0.0;
    for k in 0..n {
        if tones(k, &mut now) {
            power = now
                .iter()
                .map(|&(o, _)| {
                    let h = 2.0 * o;
                    (h.fract() == 0.0 && (0.0..=MAX_POWER_HALF_ORDER).contains(&h)).then_some(h as usize)
                })
                .collect();
        }
        let highest = power.iter().flatten().copied().max().unwrap_or(0);
        let half = c64::from_polar(1.0, 0.5 * theta[k]);
        powers.clear();
        powers.push(c64::new(1.0, 0.0));
        for _ in 0..highest {
            let last = *powers.last().expect("starts with 1");
            powers.push(last * half);
        }
        current.clear();
        current.extend(
            now.iter()
                .zip(&power)
                .map(|(&(o, v), p)| (o, v, p.map_or_else(|| c64::from_polar(1.0, o * theta[k]), |h| powers[h]))),
        );
        let v: f64 = current.iter().map(|(_, v, z)| (v * z).re).sum();
        if k > 0 {
            a += 0.5 * (mean(k) + mean(k - 1) + road[k] + road[k - 1]) / fs;
            let inverse_w = 1.0 / ((theta[k] - theta[k - 1]) * fs);
            for ((o, v1, z1), (_, v0, z0)) in current.iter().zip(&previous) {
                // Re(q / (i o ω̄)) = Im q / (o ω̄).
                a += (0.5 * (v0 + v1) * (z1 - z0)).im * inverse_w / o;
            }
        }
        speed.push(mean(k) + v + road[k]);
        angle.push(a);
        std::mem::swap(&mut current, &mut previous);
    }
    (speed, angle)
}

/// Half orders up to this are phasors by powers in [`synthesize`] (numerical choice: the
/// power's rounding grows by ~ε per factor, 1e-14 here; order 24 is twice the default
/// highest order).
const MAX_POWER_HALF_ORDER: f64 = 48.0;

/// How the road reaches each of `car`'s tyres at vehicle speed `speed_m_s`: the static load
/// shared equally, the contact patch of [`crate::DEFAULT_CONTACT_LENGTH_M`].
fn road_at(car: &Car, class: crate::RoadClass, speed_m_s: f64) -> Result<RoadExcitation, SimError> {
    let data = car.data();
    let road = RoadExcitation {
        class,
        speed_m_s,
        wheel_load_n: data.mass_kg * engine::STANDARD_GRAVITY / car.wheels().len() as f64,
        rolling_radius_m: data.rolling_radius_m,
        contact_length_m: crate::DEFAULT_CONTACT_LENGTH_M,
    };
    road.check().map_err(SimError::Settings)?;
    Ok(road)
}

/// The body each wheel's road torque acts on: its tyre's belt, or the wheel body itself.
fn contacts_of(car: &Car) -> Vec<usize> {
    let line = car.driveline();
    car.wheels()
        .iter()
        .map(|(_, body)| line.contact_body(&line.topology().bodies[*body].name).unwrap_or(*body))
        .collect()
}

/// `car` with its tyres at the pressures after `losses` (wheel, share lost).
fn with_losses(car: &Car, losses: &[(String, f64)]) -> Result<Car, SimError> {
    let mut line = car.driveline().clone();
    for (wheel, loss) in losses {
        if !(0.0..1.0).contains(loss) {
            return Err(SimError::Settings(format!(
                "pressure loss {loss} at `{wheel}` must lie in 0 … 1 (0.2 for 20 %)"
            )));
        }
        let Some(tyres) = line.tyres() else {
            return Err(SimError::Settings("a pressure loss needs a vehicle with a tyre model".into()));
        };
        let p = tyres.pressure_bar(wheel);
        line = line.with_tyre_pressure(wheel, p * (1.0 - loss))?;
    }
    Ok(car.with_driveline(line)?)
}

/// The car's driveline with every tyre at its placard pressure, if any tyre is not.
fn car_line_placard(car: &Car) -> Result<Option<driveline::Driveline>, SimError> {
    let line = car.driveline();
    let Some(t) = line.tyres() else { return Ok(None) };
    let mut out = line.clone();
    for wheel in t.pressures_bar.keys() {
        out = out.with_tyre_pressure(wheel, t.placard_pressure_bar)?;
    }
    Ok(Some(out))
}
