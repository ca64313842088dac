//! A drive at a steady operating point simulated and monitored: the sensor signal of each
//! wheel (engine orders from the model's steady state, the road's random excitation through
//! the model's frequency response, both through the tone-ring sensor) and the monitor's
//! output on it.
//!
//! The model is linear, so the two sources superpose. The engine orders are the steady
//! state's (`wheelspeed::SteadyState`). The road torques at the four contacts are
//! independent records ([`RoadExcitation::torque`]) at [`SYNTHESIS_RATE_HZ`]; each wheel's
//! response is `X_i(f) = Σ_j H_ij(f) T_j(f)` by FFT over the whole record (a circular
//! record: the wrap-around keeps the process stationary), with the frequency response
//! `H_ij` (rim speed per contact torque) solved on a grid of [`RESPONSE_GRID_HZ`] and
//! interpolated linearly between. Mean speed plus both parts, integrated to the wheel
//! angle, go through [`spectral::ToneRing`] as on the car.

use crate::{Estimate, EstimatorOptions, RoadExcitation, estimate_resonance};
use engine::Load;
use integrate::HarmonicSolver;
use linalg::c64;
use rustfft::FftPlanner;
use spectral::{Biquad, ToneRing};
use std::f64::consts::PI;
use wheelspeed::{Car, SourceKind, SourceLine, SteadyOptions, SteadyStateSolver};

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
}

/// What one wheel's monitor did.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelOutcome {
    /// Wheel output name.
    pub wheel: String,
    /// The tyre's pressure in the drive \[bar\].
    pub pressure_bar: f64,
    /// The model's tyre resonance at that pressure (`modal::tyre_modes`) \[Hz\].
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
    /// The notches applied \[Hz\] (with `Suppression::Notch`).
    pub notches_hz: Vec<f64>,
    /// Every window skipped (with `Suppression::Mask`, where an engine order disturbs the
    /// band): no estimate counts, nothing is detected.
    pub masked: bool,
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
    // The car with its tyres at the drive's pressures.
    let mut line = car.driveline().clone();
    for (wheel, loss) in &drive.losses {
        if !(0.0..1.0).contains(loss) {
            return Err(settings(format!("pressure loss {loss} at `{wheel}` must lie in 0 … 1 (0.2 for 20 %)")));
        }
        let p = line.tyres().expect("checked").pressure_bar(wheel);
        line = line.with_tyre_pressure(wheel, p * (1.0 - loss))?;
    }
    let car = car.with_driveline(line.clone())?;
    let placard_modes = modal::tyre_modes(car_line_placard(&car)?.as_ref().unwrap_or(&line), drive.gear)?;
    let truth = modal::tyre_modes(&line, drive.gear)?;
    let fs = SYNTHESIS_RATE_HZ;
    let n = (drive.duration_s * fs).round() as usize;
    let solver = SteadyStateSolver::new(&car, drive.gear, SteadyOptions::default())?;
    let ss = car.steady_state(drive.gear, drive.rpm, &drive.load, SteadyOptions::default())?;
    let wheels: Vec<(String, usize)> = car.wheels().to_vec();
    let data = car.data().clone();
    let i2 = data.referred_ratio * data.referred_ratio;
    let speed_m_s = ss.wheels[0].mean_speed_rad_s * data.rolling_radius_m;
    // The road part: torque records at the contacts, their spectra, and the responses.
    let mut road_speed = vec![vec![0.0; n]; wheels.len()];
    let mut band_rms = vec![0.0; wheels.len()];
    if drive.sources.road {
        let road = RoadExcitation {
            class: drive.road,
            speed_m_s,
            wheel_load_n: data.mass_kg * engine::STANDARD_GRAVITY / wheels.len() as f64,
            rolling_radius_m: data.rolling_radius_m,
            contact_length_m: crate::DEFAULT_CONTACT_LENGTH_M,
        };
        road.check().map_err(settings)?;
        let mut planner = FftPlanner::<f64>::new();
        let (forward, inverse) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
        let contacts: Vec<usize> = wheels
            .iter()
            .map(|(_, body)| line.contact_body(&line.topology().bodies[*body].name).unwrap_or(*body))
            .collect();
        let spectra: Vec<Vec<c64>> = (0..wheels.len())
            .map(|j| {
                let mut x: Vec<c64> =
                    road.torque(fs, n, drive.seed, j as u64).into_iter().map(|v| c64::new(v, 0.0)).collect();
                forward.process(&mut x);
                x
            })
            .collect();
        // H[i][j] on the grid: rim speed (real wheel) per contact torque (real wheel).
        let mut harmonic = HarmonicSolver::new(solver.system());
        let grid_len = (0.5 * fs / RESPONSE_GRID_HZ).ceil() as usize + 2;
        let mut h = vec![vec![vec![c64::new(0.0, 0.0); grid_len]; wheels.len()]; wheels.len()];
        for g in 1..grid_len {
            let omega = 2.0 * PI * g as f64 * RESPONSE_GRID_HZ;
            for (j, &contact) in contacts.iter().enumerate() {
                let mut rhs = vec![c64::new(0.0, 0.0); solver.system().len()];
                rhs[contact] = c64::new(1.0, 0.0);
                harmonic.solve(omega, &mut rhs)?;
                for (i, &(_, body)) in wheels.iter().enumerate() {
                    h[i][j][g] = rhs[body] * c64::new(0.0, omega) / i2;
                }
            }
        }
        let at = |i: usize, j: usize, f: f64| {
            let x = f / RESPONSE_GRID_HZ;
            let g = (x.floor() as usize).min(grid_len - 2);
            let t = x - g as f64;
            h[i][j][g] * (1.0 - t) + h[i][j][g + 1] * t
        };
        for i in 0..wheels.len() {
            let mut y = vec![c64::new(0.0, 0.0); n];
            for (k, yk) in y.iter_mut().enumerate() {
                // Bin k is +f for k ≤ n/2, −f above (conjugate symmetry of a real record).
                let (f, conj) =
                    if k <= n / 2 { (k as f64 * fs / n as f64, false) } else { ((n - k) as f64 * fs / n as f64, true) };
                for (j, spectrum) in spectra.iter().enumerate() {
                    let hij = at(i, j, f);
                    *yk += if conj { hij.conj() } else { hij } * spectrum[k];
                }
            }
            inverse.process(&mut y);
            road_speed[i] = y.iter().map(|v| v.re / n as f64).collect();
        }
        // The road response's RMS in the estimator's band, for the notch decision.
        for i in 0..wheels.len() {
            let mut band =
                spectral::Cascade::butterworth_band(drive.estimator.band_hz[0], drive.estimator.band_hz[1], fs)?;
            let y = band.filter(&road_speed[i]);
            band_rms[i] = (y.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        }
    }
    let crank = 2.0 * PI * drive.rpm / 60.0;
    // The driveline sources' lines (pitch errors are the sensor's, below), each tyre's
    // non-uniformity at its own seeded phase.
    let kinds: Vec<SourceKind> =
        drive.sources.driveline.iter().copied().filter(|&k| k != SourceKind::ToothPitch).collect();
    let driveline_lines: Vec<SourceLine> = solver
        .source_lines(drive.rpm, &kinds)?
        .into_iter()
        .map(|mut line| {
            if let Some(w) = line.exciting_wheel {
                let order = (line.frequency_hz * 2.0 * PI / (crank * solver.wheel_factors()[w] / data.referred_ratio))
                    .round() as u64;
                let phase =
                    c64::from_polar(1.0, 2.0 * PI * crate::uniform(drive.seed, NONUNIFORMITY_STREAM + w as u64, order));
                line.speed.iter_mut().for_each(|v| *v *= phase);
            }
            line
        })
        .collect();
    if !kinds.is_empty() && line.topology().sources.is_none() {
        return Err(settings(format!(
            "the vehicle has no `sources` section for the driveline sources ({}): pick a `-tyres` preset or add \
             `sources: DisturbanceSources(…)` to its RON",
            kinds.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ")
        )));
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
    // The calibrated model's prediction of the engine orders (placard pressures).
    let predicted = if drive.suppression == Suppression::Model && drive.sources.engine {
        let placard = car_line_placard(&car)?.map(|l| car.with_driveline(l)).transpose()?;
        Some(placard.as_ref().unwrap_or(&car).steady_state(
            drive.gear,
            drive.rpm,
            &drive.load,
            SteadyOptions::default(),
        )?)
    } else {
        None
    };
    let times: Vec<f64> = (0..n).map(|k| k as f64 / fs).collect();
    let sensor_fs = drive.ring.sample_rate_hz();
    let mut out = Vec::with_capacity(wheels.len());
    for (i, (name, _)) in wheels.iter().enumerate() {
        let state = &ss.wheels[i];
        let mean = state.mean_speed_rad_s;
        // Every deterministic line as (ω, complex speed amplitude).
        let mut tones: Vec<(f64, c64)> = Vec::new();
        if drive.sources.engine {
            tones.extend(ss.orders.iter().zip(&state.speed).map(|(o, v)| (o * crank, *v)));
        }
        tones.extend(driveline_lines.iter().map(|l| (2.0 * PI * l.frequency_hz, l.speed[i])));
        // Speed, and angle: the tones integrated exactly, the road by the trapezoidal rule.
        let (speed, angle) = synthesize(mean, &tones, &road_speed[i], fs);
        let ring = &rings[i];
        let edges = ring.edges(&times, &angle, &speed)?;
        let reports = ring.report_with_windows(&edges, times[0], times[n - 1]);
        let mut signal: Vec<f64> = reports.iter().map(|(r, _)| r.speed_rad_s).collect();
        if let Some(model) = &predicted {
            // The predicted engine part of the angle, and of each report across its window.
            let v = &model.wheels[i].speed;
            let theta = |t: f64| -> f64 {
                model
                    .orders
                    .iter()
                    .zip(v)
                    .map(|(o, v)| (*v / c64::new(0.0, o * crank) * c64::from_polar(1.0, o * crank * t)).re)
                    .sum()
            };
            for (s, (_, (ta, tb))) in signal.iter_mut().zip(&reports) {
                *s -= (theta(*tb) - theta(*ta)) / (tb - ta);
            }
        }
        // The lines that disturb the band: inside it at the sensor, and strong against the
        // road's response there (what the search pattern flags).
        let mut disturbing: Vec<f64> = Vec::new();
        for (w, v) in &tones {
            let f = spectral::alias_frequency_hz(w / (2.0 * PI), sensor_fs);
            let inside = f > drive.estimator.band_hz[0] && f < drive.estimator.band_hz[1];
            let strong = v.norm() * ring.averaging_gain(w / (2.0 * PI))
                >= NOTCH_MIN_RELATIVE_AMPLITUDE * band_rms[i].max(f64::MIN_POSITIVE);
            if inside && strong && !disturbing.iter().any(|g| (g - f).abs() < 0.1) {
                disturbing.push(f);
            }
        }
        let mut notches_hz = Vec::new();
        if drive.suppression == Suppression::Notch {
            for &f in &disturbing {
                let mut notch = spectral::Cascade::new(vec![Biquad::notch(f, NOTCH_Q, sensor_fs)?]);
                signal = notch.filter(&signal);
                notches_hz.push(f);
            }
        }
        // Masking: at a steady operating point a disturbance in the band is there in every
        // window, so every window is skipped.
        let masked = drive.suppression == Suppression::Mask && !disturbing.is_empty();
        let estimates = estimate_resonance(&signal, sensor_fs, &drive.estimator)?;
        let t = truth.iter().find(|t| &t.wheel == name).ok_or_else(|| settings(format!("no tyre mode at {name}")))?;
        let usable: Vec<f64> =
            estimates.iter().filter(|e| !masked && e.quality >= MIN_QUALITY).filter_map(|e| e.frequency_hz).collect();
        let (bias, std) = if usable.is_empty() {
            (None, None)
        } else {
            let m = usable.iter().sum::<f64>() / usable.len() as f64;
            let var = usable.iter().map(|f| (f - m).powi(2)).sum::<f64>() / (usable.len().max(2) - 1) as f64;
            (Some(m - t.frequency_hz), Some(var.sqrt()))
        };
        out.push(WheelOutcome {
            wheel: name.clone(),
            pressure_bar: t.pressure_bar,
            true_resonance_hz: t.frequency_hz,
            bias_hz: bias,
            std_hz: std,
            detected_at_s: None,
            usable_share: usable.len() as f64 / estimates.len().max(1) as f64,
            estimates,
            notches_hz,
            masked,
            signal_rad_s: signal,
        });
    }
    // Detection: each wheel against the mean of the others, window by window.
    let threshold: Vec<f64> = out
        .iter()
        .map(|w| {
            placard_modes
                .iter()
                .find(|t| t.wheel == w.wheel)
                .map_or(f64::INFINITY, |t| DETECTION_SHARE_OF_LOSS_DROP * t.loss_drop_hz)
        })
        .collect();
    let windows = out.iter().map(|w| w.estimates.len()).min().unwrap_or(0);
    for k in DETECTION_MIN_WINDOWS.saturating_sub(1)..windows {
        let value = |w: &WheelOutcome| {
            let e = &w.estimates[k];
            e.frequency_hz.filter(|_| !w.masked && e.quality >= MIN_QUALITY)
        };
        let values: Vec<Option<f64>> = out.iter().map(value).collect();
        for i in 0..out.len() {
            let Some(own) = values[i] else { continue };
            let others: Vec<f64> = values.iter().enumerate().filter(|(j, _)| *j != i).filter_map(|(_, v)| *v).collect();
            if others.is_empty() || out[i].detected_at_s.is_some() {
                continue;
            }
            let reference = others.iter().sum::<f64>() / others.len() as f64;
            if own < reference - threshold[i] {
                out[i].detected_at_s = Some(out[i].estimates[k].time_s);
            }
        }
    }
    Ok(out)
}

/// Exact phasors are recomputed every this many samples of [`synthesize`]'s recursion
/// (numerical choice: the rotation's rounding grows by ~ε per step, 1e-13 after this many).
const PHASOR_REFRESH: usize = 1024;

/// Wheel speed and angle at `fs` from the mean speed, the tones `(ω, complex speed
/// amplitude)` and the road's speed: the tones' angle integrated exactly (`Re(V/(iω) e^{iωt})`
/// from 0), the road's by the trapezoidal rule. The phasors `e^{iωt}` advance by one rotation
/// per sample, refreshed exactly every [`PHASOR_REFRESH`] samples.
fn synthesize(mean: f64, tones: &[(f64, c64)], road: &[f64], fs: f64) -> (Vec<f64>, Vec<f64>) {
    let n = road.len();
    let step: Vec<c64> = tones.iter().map(|(w, _)| c64::from_polar(1.0, w / fs)).collect();
    let integral: Vec<c64> = tones.iter().map(|(w, v)| v / c64::new(0.0, *w)).collect();
    let start: f64 = integral.iter().map(|a| a.re).sum();
    let mut phasor = vec![c64::new(1.0, 0.0); tones.len()];
    let (mut speed, mut angle) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut road_angle = 0.0;
    for k in 0..n {
        let t = k as f64 / fs;
        if k % PHASOR_REFRESH == 0 {
            phasor.iter_mut().zip(tones).for_each(|(z, (w, _))| *z = c64::from_polar(1.0, w * t));
        }
        if k > 0 {
            road_angle += 0.5 * (road[k] + road[k - 1]) / fs;
        }
        let (mut v, mut a) = (0.0, 0.0);
        for ((z, (_, amplitude)), integral) in phasor.iter().zip(tones).zip(&integral) {
            v += (amplitude * z).re;
            a += (integral * z).re;
        }
        speed.push(mean + v + road[k]);
        angle.push(mean * t + a - start + road_angle);
        phasor.iter_mut().zip(&step).for_each(|(z, r)| *z *= r);
    }
    (speed, angle)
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
