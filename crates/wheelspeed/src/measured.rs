//! Recorded runs against the model: the order analysis of a log as the sensor saw it, and
//! the model's prediction of the same run through the same sensor.

use crate::{Car, Result, SteadyOptions};
use engine::Load;
use logs::{Log, OrderTrack, Resonance, ResonanceOptions, TrackOptions};
use spectral::ToneRing;

/// Cells where the sensor's averaging gain at the order's frequency is below this are not
/// corrected to the wheel (assumed: the gain falls to zero at the sample rate, and a
/// correction by more than ×3 amplifies the noise and the pitch-error pattern into
/// spurious peaks — seen at 173 Hz in the hidden-truth run with a floor of 0.1).
pub const MIN_SENSOR_GAIN: f64 = 0.3;

/// The order analysis of a recorded run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunAnalysis {
    /// Per wheel and order, the amplitudes as the sensor reported them.
    pub tracks: Vec<OrderTrack>,
    /// The same divided by the sensor's averaging gain at each order's frequency: the
    /// amplitudes at the wheel (`None` where the gain is below [`MIN_SENSOR_GAIN`]).
    pub wheel_tracks: Vec<OrderTrack>,
    /// The resonances found in the wheel tracks.
    pub resonances: Vec<Resonance>,
}

/// Tracks the orders of `log` (least-squares order filter, [`logs::track_orders`]), corrects
/// them for the sensor `ring`'s averaging, and finds the resonances in them.
pub fn analyse_run(
    log: &Log,
    ring: &ToneRing,
    track: &TrackOptions,
    resonance: &ResonanceOptions,
) -> std::result::Result<RunAnalysis, logs::TrackError> {
    let tracks = logs::track_orders(log, track)?;
    let wheel_tracks: Vec<OrderTrack> = tracks
        .iter()
        .map(|t| {
            let gains: Vec<f64> = t.speeds_rpm.iter().map(|r| ring.averaging_gain(t.order * r / 60.0)).collect();
            let correct = |v: &[Option<f64>]| -> Vec<Option<f64>> {
                v.iter().zip(&gains).map(|(a, &g)| a.filter(|_| g >= MIN_SENSOR_GAIN).map(|a| a / g)).collect()
            };
            OrderTrack {
                amplitudes_rad_s: correct(&t.amplitudes_rad_s),
                amplitude_std_rad_s: correct(&t.amplitude_std_rad_s),
                ..t.clone()
            }
        })
        .collect();
    let resonances = logs::find_resonances(&wheel_tracks, resonance);
    Ok(RunAnalysis { tracks, wheel_tracks, resonances })
}

/// The model's amplitude of one order at one wheel over the run, as the sensor reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictedTrack {
    /// The wheel.
    pub wheel: String,
    /// The engine order.
    pub order: f64,
    /// Engine speeds \[rpm\].
    pub speeds_rpm: Vec<f64>,
    /// Steady-state amplitude × the sensor's averaging gain \[rad/s\].
    pub amplitudes_rad_s: Vec<f64>,
}

impl Car {
    /// The model's prediction of a run in `gear` at `load` through the sensor `ring`: per
    /// wheel and order, the steady-state amplitude at each of `speeds_rpm` times the ring's
    /// averaging gain — quasi-static, as the order tracks of a slow run-up are.
    pub fn predict_tracks(
        &self,
        gear: Option<usize>,
        speeds_rpm: &[f64],
        load: &Load,
        orders: &[f64],
        ring: &ToneRing,
    ) -> Result<Vec<PredictedTrack>> {
        let max_order = orders.iter().copied().fold(0.5, f64::max);
        let states = self.sweep(&[gear], speeds_rpm, load, SteadyOptions { max_order, ..SteadyOptions::default() })?;
        let mut out = Vec::new();
        for (wheel, _) in self.wheels() {
            for &order in orders {
                let amplitudes = states
                    .iter()
                    .map(|s| {
                        let f = s.frequency_hz(order).unwrap_or(0.0);
                        s.amplitude(wheel, order).unwrap_or(0.0) * ring.averaging_gain(f)
                    })
                    .collect();
                out.push(PredictedTrack {
                    wheel: wheel.clone(),
                    order,
                    speeds_rpm: speeds_rpm.to_vec(),
                    amplitudes_rad_s: amplitudes,
                });
            }
        }
        Ok(out)
    }
}

/// Integration step of [`Car::predict_log`] \[s\] (numerical choice: `ω dt ≤ 0.05` up to
/// 80 Hz, a Newmark period error below 2e-4, ten times finer than the 200 Hz sensor needs).
pub const PREDICTION_STEP_S: f64 = 1e-4;

impl Car {
    /// A run as the sensor `ring` reports it: the time integration over `profile` for
    /// `duration_s` in `gear` at `load` (from the steady state at the profile's first speed,
    /// steps of [`PREDICTION_STEP_S`]), each wheel's reports one column of a [`Log`] whose
    /// engine speed is the profile's and whose gear column holds `gear`.
    pub fn record(
        &self,
        gear: Option<usize>,
        profile: &crate::SpeedProfile,
        duration_s: f64,
        load: &Load,
        ring: &ToneRing,
    ) -> Result<Log> {
        let options = crate::SimulationOptions {
            step_s: PREDICTION_STEP_S,
            duration_s,
            start: crate::Start::SteadyState,
            ..Default::default()
        };
        let sim = self.simulate(gear, profile, load, &options, &mut |_| {})?;
        let measured = sim.sensor(ring)?;
        let times: Vec<f64> = measured[0].1.iter().map(|s| s.time_s).collect();
        Ok(Log {
            source: "model run".into(),
            engine_rpm: times.iter().map(|&t| profile.rpm_at(t)).collect(),
            gears: gear.map(|g| vec![g as u32; times.len()]),
            wheels: measured.into_iter().map(|(n, s)| (n, s.iter().map(|x| x.speed_rad_s).collect())).collect(),
            times_s: times,
        })
    }

    /// The model's version of the recorded run `log`: [`Car::record`] over the log's
    /// engine-speed profile in `gear` at `load`, seen by the sensor `ring` — the same sensor
    /// model as the car's, so that the model is compared with the run like with like (a
    /// run-up's transients and the analysis window's smearing of a resonance are in both).
    pub fn predict_log(&self, gear: Option<usize>, log: &Log, load: &Load, ring: &ToneRing) -> Result<Log> {
        let t0 = log.times_s[0];
        let times: Vec<f64> = log.times_s.iter().map(|t| t - t0).collect();
        let duration = times[times.len() - 1];
        let profile = crate::SpeedProfile::recorded(times, log.engine_rpm.clone())?;
        let mut run = self.record(gear, &profile, duration, load, ring)?;
        run.times_s.iter_mut().for_each(|t| *t += t0);
        run.source = format!("model prediction of {}", log.source);
        Ok(run)
    }
}
