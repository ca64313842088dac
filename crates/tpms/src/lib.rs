//! # tpms — the indirect tyre-pressure monitor's side
//!
//! An indirect TPMS watches each tyre's torsional resonance in the 200 Hz wheel-speed signal:
//! a tyre that loses pressure loses sidewall stiffness and its resonance falls (Persson,
//! Gustafsson & Drevö 2002, *Indirect tire pressure monitoring using sensor fusion*, SAE
//! 2002-01-1250). This crate is the monitor's reference algorithm, independent of the model
//! that produces the signal:
//!
//! * [`estimate_resonance`]: band-limit the signal around the tyre band (a fourth-order
//!   Butterworth band-pass at the sensor rate) and fit a second-order autoregressive model
//!   per window by least squares, the windows' normal equations accumulated with a
//!   forgetting factor; the resonance comes from the pole's angle, the damping from its
//!   radius, each estimate with a standard error and a quality (the share of the band's
//!   variance the AR(2) predicts).
//! * [`expected_resonance`]: what the estimator converges to on a signal of a given
//!   spectrum (the Yule–Walker limit of the band-limited AR(2)) — its bias made computable;
//!   [`predict_readings`] applies it to the model's spectrum at the sensor, for the drive's
//!   car and as the calibration ([`ReadingPrediction::corrected`]) a monitor that trusts the
//!   model uses to undo the bias.
//! * [`RoadExcitation`]: an ISO 8608 road class ([`RoadClass`]) turned into a longitudinal
//!   torque at each tyre's contact at the vehicle's speed, seeded and reproducible per
//!   wheel; the transfer is documented in its module.
//! * [`simulate_drive`]: a drive of a car with the tyre model, at a steady operating point
//!   or over a [`DriveProfile`] — engine orders, the driveline sources and the road through
//!   the model, the tone-ring sensor, the estimator on every wheel, notches, masking or the
//!   model-based cancellation ([`Suppression`]), and the detection of a pressure loss against
//!   the other wheels ([`WheelOutcome`]: bias, scatter, time to detect, usable share);
//!   windows in which the tone ring passes too few teeth to carry the band
//!   ([`min_tooth_rate_hz`]) are blind and give no estimate.
//! * [`calibration`]: per gear × speed × order the frequency, alias, sensor gain, the
//!   amplitude and phase at each wheel and the notch — as JSON data or a C99 header
//!   ([`Calibration::to_c_header`]) an ECU can load.
//!
//! ```
//! // An AR(2) process with its poles at a 45 Hz, ζ = 0.05 resonance, sampled at 200 Hz.
//! let fs = 200.0;
//! let (r, theta) = tpms::pole(45.0, 0.05, fs);
//! let (a1, a2) = (2.0 * r * theta.cos(), -r * r);
//! let mut y = vec![0.0; 2];
//! let mut s = 1u64;
//! for _ in 0..20_000 {
//!     s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
//!     let e = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
//!     let k = y.len();
//!     y.push(a1 * y[k - 1] + a2 * y[k - 2] + e);
//! }
//! let estimates = tpms::estimate_resonance(&y, fs, &tpms::EstimatorOptions::default())?;
//! let last = estimates.last().unwrap();
//! assert!((last.frequency_hz.unwrap() - 45.0).abs() < 0.5);
//! # Ok::<(), tpms::Error>(())
//! ```

mod calibration;
mod road;
mod sim;

pub use calibration::{Calibration, calibration};

pub use road::{DEFAULT_CONTACT_LENGTH_M, REFERENCE_SPATIAL_FREQUENCY, RoadClass, RoadExcitation, normal, uniform};
pub use sim::{
    DETECTION_MIN_WINDOWS, DETECTION_SHARE_OF_LOSS_DROP, Drive, DriveProfile, MIN_QUALITY, NONUNIFORMITY_STREAM,
    NOTCH_LIST_RESOLUTION_HZ, NOTCH_MIN_RELATIVE_AMPLITUDE, NOTCH_Q, PROFILE_RPM_STEP, RESPONSE_GRID_HZ,
    ReadingPrediction, SYNTHESIS_RATE_HZ, SimError, Sources, Suppression, TOOTH_PITCH_STREAM, TYRE_BAND, WheelOutcome,
    min_tooth_rate_hz, predict_readings, simulate_drive, tyre_band_hz,
};

use spectral::Cascade;
use std::f64::consts::PI;

/// What can go wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An option or the signal cannot be used.
    #[error("resonance estimator: {0}")]
    Options(String),
    /// The band-pass filter cannot be designed.
    #[error("resonance estimator band: {0}")]
    Band(#[from] spectral::Error),
}

/// The band-pass's transient is skipped before the first window \[s\] (numerical choice: the
/// fourth-order Butterworth band's impulse response decays below 1e-3 within ≈ 10 periods of
/// its lower edge, 0.33 s at 30 Hz).
pub const SETTLING_S: f64 = 0.5;

/// How to estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorOptions {
    /// The tyre band \[Hz\]: the band-pass's lower and upper edge. Assumed: 20-90 Hz holds
    /// the 40-50 Hz band of Persson et al. (2002) with room for a 20 % loss. The band-pass
    /// colours the AR(2)'s residual, and least squares is then biased: on a 45 Hz, ζ = 0.05
    /// AR(2) process the estimate sits 0.38 Hz high and ζ reads 0.035 (measured, `tests/
    /// estimator.rs`); the bias is the same at 43 Hz to 0.01 Hz, so a drop reads true. A
    /// narrower band raises it and makes it depend on the frequency (30-70 Hz: +0.37 at
    /// 45 Hz, +0.49 at 43 Hz; a 2 Hz drop reads 1.88).
    pub band_hz: [f64; 2],
    /// Window length \[s\]: one estimate per window. Assumed: 2 s, 400 samples at 200 Hz.
    pub window_s: f64,
    /// Forgetting factor per window, `0 < λ ≤ 1`: the normal equations of earlier windows
    /// are weighted by `λ^age`, a memory of about `1/(1 − λ)` windows. Assumed: 0.9 (≈ 20 s).
    pub forgetting: f64,
}

impl Default for EstimatorOptions {
    fn default() -> Self {
        Self { band_hz: [20.0, 90.0], window_s: 2.0, forgetting: 0.9 }
    }
}

/// One window's estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// End of the window \[s from the first sample\].
    pub time_s: f64,
    /// The resonance's undamped natural frequency `|s|/2π` \[Hz\]; `None` when the AR(2)
    /// has real poles (no resonance in the band).
    pub frequency_hz: Option<f64>,
    /// Its standard error \[Hz\], from the least-squares covariance.
    pub frequency_std_hz: Option<f64>,
    /// The damping ratio `−Re s / |s|`.
    pub damping_ratio: Option<f64>,
    /// The share of the band-limited signal's variance the AR(2) predicts, 0 … 1.
    pub quality: f64,
    /// Samples behind the estimate, weighted by the forgetting factor.
    pub effective_samples: f64,
}

/// The pole `(radius, angle)` of a continuous mode of `frequency_hz` (undamped) and damping
/// ratio `zeta` sampled at `sample_rate_hz`: `z = e^{sT}`.
pub fn pole(frequency_hz: f64, zeta: f64, sample_rate_hz: f64) -> (f64, f64) {
    let w = 2.0 * PI * frequency_hz;
    let t = 1.0 / sample_rate_hz;
    ((-zeta * w * t).exp(), w * (1.0 - zeta * zeta).sqrt() * t)
}

/// The natural frequency \[Hz\] and damping ratio of the AR(2) `y_k = a1 y_{k−1} + a2 y_{k−2}
/// + e_k`, `None` for real poles.
fn resonance(a1: f64, a2: f64, sample_rate_hz: f64) -> Option<(f64, f64)> {
    if a1 * a1 + 4.0 * a2 >= 0.0 || a2 >= 0.0 {
        return None;
    }
    let r = (-a2).sqrt();
    let theta = (a1 / (2.0 * r)).clamp(-1.0, 1.0).acos();
    // s T = ln z = ln r + iθ.
    let (sigma, omega) = (r.ln(), theta);
    let magnitude = (sigma * sigma + omega * omega).sqrt();
    Some((magnitude * sample_rate_hz / (2.0 * PI), -sigma / magnitude))
}

/// Step of the central differences that carry the AR coefficients' covariance to the
/// frequency (numerical choice: `∂f/∂a` is smooth; 1e-7 balances truncation and rounding).
const COEFFICIENT_STEP: f64 = 1e-7;

/// Estimates the tyre resonance in `signal` (one wheel's speed, sampled at
/// `sample_rate_hz`), one [`Estimate`] per window after [`SETTLING_S`].
pub fn estimate_resonance(
    signal: &[f64],
    sample_rate_hz: f64,
    options: &EstimatorOptions,
) -> Result<Vec<Estimate>, Error> {
    let bad = |m: &str| Err(Error::Options(m.to_owned()));
    if !(options.forgetting > 0.0 && options.forgetting <= 1.0) {
        return bad("the forgetting factor must lie in (0, 1]");
    }
    let window = (options.window_s * sample_rate_hz).round();
    if !(window.is_finite() && window >= 8.0) {
        return bad("the window must hold at least 8 samples");
    }
    if let Some(v) = signal.iter().find(|v| !v.is_finite()) {
        return Err(Error::Options(format!("the signal holds {v}: give finite samples")));
    }
    let window = window as usize;
    let settle = (SETTLING_S * sample_rate_hz).ceil() as usize;
    if signal.len() < settle + window {
        return Err(Error::Options(format!(
            "{} samples: the estimator needs {} ({SETTLING_S} s to settle and one window)",
            signal.len(),
            settle + window
        )));
    }
    let mut band = Cascade::butterworth_band(options.band_hz[0], options.band_hz[1], sample_rate_hz)?;
    let mean = signal.iter().sum::<f64>() / signal.len() as f64;
    let y: Vec<f64> = signal.iter().map(|v| band.step(v - mean)).collect();
    // Accumulated normal equations of y_k ≈ a1 y_{k−1} + a2 y_{k−2}: R, r, Σy², weight.
    let (mut rr, mut rv, mut yy, mut weight) = ([[0.0; 2]; 2], [0.0; 2], 0.0, 0.0);
    let mut out = Vec::new();
    let mut start = settle.max(2);
    while start + window <= y.len() {
        let (mut wr, mut wv, mut wy) = ([[0.0; 2]; 2], [0.0; 2], 0.0);
        for k in start..start + window {
            let phi = [y[k - 1], y[k - 2]];
            for i in 0..2 {
                for j in 0..2 {
                    wr[i][j] += phi[i] * phi[j];
                }
                wv[i] += phi[i] * y[k];
            }
            wy += y[k] * y[k];
        }
        let l = options.forgetting;
        for i in 0..2 {
            for j in 0..2 {
                rr[i][j] = l * rr[i][j] + wr[i][j];
            }
            rv[i] = l * rv[i] + wv[i];
        }
        yy = l * yy + wy;
        weight = l * weight + window as f64;
        start += window;
        let det = rr[0][0] * rr[1][1] - rr[0][1] * rr[1][0];
        let time_s = start as f64 / sample_rate_hz;
        if !(det > 0.0 && yy > 0.0) {
            out.push(Estimate {
                time_s,
                frequency_hz: None,
                frequency_std_hz: None,
                damping_ratio: None,
                quality: 0.0,
                effective_samples: weight,
            });
            continue;
        }
        let inv = [[rr[1][1] / det, -rr[0][1] / det], [-rr[1][0] / det, rr[0][0] / det]];
        let a = [inv[0][0] * rv[0] + inv[0][1] * rv[1], inv[1][0] * rv[0] + inv[1][1] * rv[1]];
        let residual = (yy - a[0] * rv[0] - a[1] * rv[1]).max(0.0);
        let sigma2 = residual / (weight - 2.0).max(1.0);
        let quality = (1.0 - residual / yy).clamp(0.0, 1.0);
        let found = resonance(a[0], a[1], sample_rate_hz);
        let std = found.map(|_| {
            let f = |a1: f64, a2: f64| resonance(a1, a2, sample_rate_hz).map_or(f64::NAN, |r| r.0);
            let h = COEFFICIENT_STEP;
            let g = [
                (f(a[0] + h, a[1]) - f(a[0] - h, a[1])) / (2.0 * h),
                (f(a[0], a[1] + h) - f(a[0], a[1] - h)) / (2.0 * h),
            ];
            let var =
                sigma2 * (g[0] * (inv[0][0] * g[0] + inv[0][1] * g[1]) + g[1] * (inv[1][0] * g[0] + inv[1][1] * g[1]));
            var.max(0.0).sqrt()
        });
        out.push(Estimate {
            time_s,
            frequency_hz: found.map(|r| r.0),
            frequency_std_hz: std.filter(|s| s.is_finite()),
            damping_ratio: found.map(|r| r.1),
            quality,
            effective_samples: weight,
        });
    }
    Ok(out)
}

/// Points of the trapezoidal rule over `0 … f_s/2` in [`expected_resonance`] (numerical
/// choice: 0.005 Hz at 200 Hz, a thousandth of a ζ = 0.05 resonance's half-power width at
/// 45 Hz; halving the step moves the A4's limits by under 1e-6 Hz).
pub const EXPECTATION_POINTS: usize = 20_000;

/// What [`estimate_resonance`] converges to on a long stationary record whose one-sided PSD
/// is `psd` (any scale; a function of frequency on `0 … f_s/2` \[Hz\]): the least-squares
/// AR(2) of the band-limited signal tends to the solution of the Yule–Walker equations
/// `[r₀ r₁; r₁ r₀] a = [r₁; r₂]` of its autocovariances `r_k = ∫ S(f) |B(f)|² cos(2πfk/f_s)
/// df`, `B` the band-pass (the forgetting factor weights windows, not lags, and leaves the
/// limit alone). Gives `(frequency, damping ratio)` as an [`Estimate`] would, `None` where
/// the limit has real poles.
///
/// This is the estimator's bias made computable: the same band-pass and AR(2), on the
/// spectrum instead of on a record, so that a model that predicts the signal's spectrum
/// predicts what the monitor will read.
pub fn expected_resonance(
    psd: impl Fn(f64) -> f64,
    sample_rate_hz: f64,
    band_hz: [f64; 2],
) -> Result<Option<(f64, f64)>, Error> {
    let band = Cascade::butterworth_band(band_hz[0], band_hz[1], sample_rate_hz)?;
    let step = 0.5 * sample_rate_hz / EXPECTATION_POINTS as f64;
    let mut r = [0.0; 3];
    for p in 0..=EXPECTATION_POINTS {
        let f = p as f64 * step;
        let weight = if p == 0 || p == EXPECTATION_POINTS { 0.5 } else { 1.0 };
        let s = psd(f) * band.response(f, sample_rate_hz).norm_sqr() * weight;
        if !s.is_finite() || s < 0.0 {
            return Err(Error::Options(format!("the spectrum is {s} at {f} Hz: give finite, non-negative values")));
        }
        for (k, rk) in r.iter_mut().enumerate() {
            *rk += s * (2.0 * PI * f * k as f64 / sample_rate_hz).cos();
        }
    }
    let det = r[0] * r[0] - r[1] * r[1];
    if det <= 0.0 {
        return Err(Error::Options("the spectrum has no power in the band".into()));
    }
    let a1 = (r[0] * r[1] - r[1] * r[2]) / det;
    let a2 = (r[0] * r[2] - r[1] * r[1]) / det;
    Ok(resonance(a1, a2, sample_rate_hz))
}
