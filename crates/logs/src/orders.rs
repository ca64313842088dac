//! Least-squares order tracking against the crank angle.

use crate::Log;
use linalg::Mat;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Two orders whose aliased frequencies in a window are closer than this many bandwidths
/// (`1/T`) cannot be told apart by a window of length `T`: both are left out of that window,
/// and so is an order whose alias is that close to 0 Hz (the window's mean and trend) or to
/// the Nyquist frequency (where its sine vanishes at the samples). Numerical choice: one
/// bandwidth is the width of the window's spectral main lobe.
pub const SEPARATION_BANDWIDTHS: f64 = 1.0;

/// How to track.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackOptions {
    /// The engine orders to track (multiples of the crank speed: 2 is the firing order of a
    /// four-cylinder four-stroke).
    pub orders: Vec<f64>,
    /// Window length \[s\]: the bandwidth of every track is `1/window_s`.
    pub window_s: f64,
    /// Step between window starts \[s\].
    pub hop_s: f64,
}

impl Default for TrackOptions {
    /// Half orders 0.5 … 4, 1 s windows every 0.5 s (assumed: at a 1000 rpm/s run-up the
    /// engine speed moves ±250 rpm within a window, less than a resonance's width above
    /// 2000 rpm; shorter windows widen the bandwidth).
    fn default() -> Self {
        Self { orders: (1..=8).map(|h| h as f64 / 2.0).collect(), window_s: 1.0, hop_s: 0.5 }
    }
}

/// What can go wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrackError {
    /// The options cannot be used on this log.
    #[error("order tracking: {0}")]
    Options(&'static str),
}

/// One order at one wheel over the run.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderTrack {
    /// The wheel.
    pub wheel: String,
    /// The engine order.
    pub order: f64,
    /// The mean engine speed of each window \[rpm\].
    pub speeds_rpm: Vec<f64>,
    /// The order's amplitude in each window \[rad/s\]; `None` where the window cannot
    /// separate it (see [`SEPARATION_BANDWIDTHS`]).
    pub amplitudes_rad_s: Vec<Option<f64>>,
    /// The standard error of each amplitude \[rad/s\], from the fit's residual.
    pub amplitude_std_rad_s: Vec<Option<f64>>,
    /// How the track was computed.
    pub method: &'static str,
    /// The track's bandwidth \[Hz\]: `1/window`.
    pub bandwidth_hz: f64,
    /// How many windows each sample is in (`window / hop`, at least 1): successive points
    /// are correlated, and a fit to the track counts its points as `1/overlap` as many
    /// independent ones.
    pub overlap: f64,
}

use spectral::alias_frequency_hz as alias;

/// The window and hop of `options` in samples of `log`, checked.
fn window_samples(log: &Log, options: &TrackOptions) -> Result<(usize, usize), TrackError> {
    let fs = log.sample_rate_hz();
    let len = (options.window_s * fs).round() as usize;
    let hop = (options.hop_s * fs).round() as usize;
    if !(options.window_s.is_finite() && options.hop_s.is_finite()) || len < 8 || hop == 0 {
        return Err(TrackError::Options("the window must hold at least 8 samples and the hop at least one"));
    }
    if len > log.times_s.len() {
        return Err(TrackError::Options("the log is shorter than one window"));
    }
    if options.orders.is_empty() || options.orders.iter().any(|o| !(o.is_finite() && *o > 0.0)) {
        return Err(TrackError::Options("give positive engine orders"));
    }
    Ok((len, hop))
}

/// The crank angle \[rad\] at every sample, from the logged engine speed (trapezoidal rule).
fn crank_angle(log: &Log) -> Vec<f64> {
    let w = |i: usize| 2.0 * PI * log.engine_rpm[i] / 60.0;
    let mut phi = Vec::with_capacity(log.times_s.len());
    phi.push(0.0);
    for i in 1..log.times_s.len() {
        let dt = log.times_s[i] - log.times_s[i - 1];
        phi.push(phi[i - 1] + 0.5 * (w(i) + w(i - 1)) * dt);
    }
    phi
}

/// Per window: its mean speed, and per order and wheel `(amplitude, std)`.
type Window = (f64, Vec<Vec<Option<(f64, f64)>>>);

/// Tracks every order of `options` at every wheel of `log` with the least-squares order
/// filter: in each window the wheel speed is fitted by a constant, a linear trend and, per
/// order `o`, `a cos(o φ) + b sin(o φ)` with `φ` the crank angle; the amplitude is
/// `√(a² + b²)`. The phase model is exact whatever the sampling, so orders far above the
/// Nyquist frequency are tracked through their aliases — as long as no two of them alias
/// to the same frequency within the window's bandwidth.
pub fn track_orders(log: &Log, options: &TrackOptions) -> Result<Vec<OrderTrack>, TrackError> {
    let fs = log.sample_rate_hz();
    let (len, hop) = window_samples(log, options)?;
    let phi = crank_angle(log);
    let bandwidth = 1.0 / options.window_s;
    let gap = SEPARATION_BANDWIDTHS * bandwidth;
    let starts: Vec<usize> = (0..=(log.times_s.len() - len) / hop).map(|k| k * hop).collect();
    let window = |start: usize| -> Window {
        let range = start..start + len;
        let rpm = log.engine_rpm[range.clone()].iter().sum::<f64>() / len as f64;
        let seen: Vec<f64> = options.orders.iter().map(|o| alias(o * rpm / 60.0, fs)).collect();
        let separable: Vec<bool> = (0..seen.len())
            .map(|k| {
                seen[k] >= gap
                    && fs / 2.0 - seen[k] >= gap
                    && (0..seen.len()).all(|j| j == k || (seen[j] - seen[k]).abs() >= gap)
            })
            .collect();
        let kept: Vec<usize> = (0..seen.len()).filter(|&k| separable[k]).collect();
        // Orders refused because they share an alias still carry signal there: one sine
        // pair per shared alias models it (unreported), or it would leak into the trend and
        // from there into the kept orders.
        let mut nuisance: Vec<usize> = Vec::new();
        for k in (0..seen.len()).filter(|&k| !separable[k]) {
            let inside = seen[k] >= gap && fs / 2.0 - seen[k] >= gap;
            if inside && nuisance.iter().all(|&j| (seen[j] - seen[k]).abs() >= gap) {
                nuisance.push(k);
            }
        }
        let columns: Vec<usize> = kept.iter().chain(&nuisance).copied().collect();
        let p = 2 + 2 * columns.len();
        let tc = log.times_s[start + len / 2];
        let a = Mat::from_fn(len, p, |r, c| {
            let i = start + r;
            match c {
                0 => 1.0,
                1 => log.times_s[i] - tc,
                _ => {
                    let o = options.orders[columns[(c - 2) / 2]];
                    if c % 2 == 0 { (o * phi[i]).cos() } else { (o * phi[i]).sin() }
                }
            }
        });
        let b = Mat::from_fn(len, log.wheels.len(), |r, w| log.wheels[w].1[start + r]);
        let mut out = vec![vec![None; log.wheels.len()]; options.orders.len()];
        let Ok((x, inverse)) = linalg::least_squares(a.as_ref(), b.as_ref()) else { return (rpm, out) };
        let residual = &b - &a * &x;
        for w in 0..log.wheels.len() {
            let rss: f64 = (0..len).map(|r| residual[(r, w)].powi(2)).sum();
            let variance = rss / (len - p).max(1) as f64;
            for (slot, &k) in kept.iter().enumerate() {
                let (ic, is) = (2 + 2 * slot, 3 + 2 * slot);
                let (c, s) = (x[(ic, w)], x[(is, w)]);
                let amplitude = c.hypot(s);
                // Delta method: var(√(c² + s²)) ≈ gᵀ Σ g with g = (c, s)/A.
                let var = if amplitude > 0.0 {
                    variance * (c * c * inverse[(ic, ic)] + s * s * inverse[(is, is)] + 2.0 * c * s * inverse[(ic, is)])
                        / (amplitude * amplitude)
                } else {
                    variance * inverse[(ic, ic)]
                };
                out[k][w] = Some((amplitude, var.max(0.0).sqrt()));
            }
        }
        (rpm, out)
    };
    // Windows are independent: in parallel, in order (deterministic).
    let windows: Vec<Window> = starts.par_iter().map(|&s| window(s)).collect();
    let mut tracks = Vec::with_capacity(log.wheels.len() * options.orders.len());
    for (w, (wheel, _)) in log.wheels.iter().enumerate() {
        for (k, &order) in options.orders.iter().enumerate() {
            let cells: Vec<Option<(f64, f64)>> = windows.iter().map(|(_, o)| o[k][w]).collect();
            tracks.push(OrderTrack {
                wheel: wheel.clone(),
                order,
                speeds_rpm: windows.iter().map(|(r, _)| *r).collect(),
                amplitudes_rad_s: cells.iter().map(|c| c.map(|v| v.0)).collect(),
                amplitude_std_rad_s: cells.iter().map(|c| c.map(|v| v.1)).collect(),
                method: "least-squares order filter on the crank angle",
                bandwidth_hz: bandwidth,
                overlap: (len as f64 / hop as f64).max(1.0),
            });
        }
    }
    Ok(tracks)
}

/// Computed order tracking keeps an order only while its frequency stays below this fraction
/// of the sample rate in the window (numerical choice: the cubic interpolation onto the
/// crank-angle grid — Catmull–Rom, response `(9 cos(ω/2) − cos(3ω/2))/8` at a half-sample
/// offset — attenuates an order by at most 1.7 % at 0.15 of the sample rate, 5 % at 0.2;
/// towards the Nyquist frequency it loses the order altogether — the least-squares filter
/// has no such limit).
pub const COT_MAX_FREQUENCY_FRACTION: f64 = 0.15;

/// Computed order tracking: per window, the wheel speed resampled to a uniform crank-angle
/// grid (cubic Hermite interpolation in time at the instants the crank reaches each grid
/// angle) over a whole number of crank revolutions, its straight line removed, and each
/// order's amplitude from the discrete Fourier sum at that order. The field's classic method; valid only where the
/// sampling does not alias the order (below [`COT_MAX_FREQUENCY_FRACTION`] of the sample
/// rate): elsewhere the cell is `None`. A cross-check of [`track_orders`] where both apply.
pub fn track_orders_resampled(log: &Log, options: &TrackOptions) -> Result<Vec<OrderTrack>, TrackError> {
    let fs = log.sample_rate_hz();
    let (len, hop) = window_samples(log, options)?;
    let phi = crank_angle(log);
    let starts: Vec<usize> = (0..=(log.times_s.len() - len) / hop).map(|k| k * hop).collect();
    // Per window: mean rpm and per order and wheel the amplitude.
    let windows: Vec<(f64, Vec<Vec<Option<f64>>>)> = starts
        .par_iter()
        .map(|&start| {
            let end = start + len - 1;
            let rpm = log.engine_rpm[start..=end].iter().sum::<f64>() / len as f64;
            let rpm_max = log.engine_rpm[start..=end].iter().copied().fold(0.0, f64::max);
            let mut out = vec![vec![None; log.wheels.len()]; options.orders.len()];
            let revolutions = ((phi[end] - phi[start]) / (2.0 * PI)).floor() as usize;
            // Grid: as many angles per revolution as the window has samples per revolution.
            let per_rev = (fs * 60.0 / rpm_max.max(1.0)).floor() as usize;
            if revolutions == 0 || per_rev < 2 {
                return (rpm, out);
            }
            let n = revolutions * per_rev;
            let step = 2.0 * PI / per_rev as f64;
            // The instants the crank reaches each grid angle, and the speed there.
            let mut i = start;
            let grid: Vec<Vec<f64>> = (0..log.wheels.len()).map(|_| Vec::with_capacity(n)).collect();
            let mut grid = grid;
            for k in 0..n {
                let target = phi[start] + k as f64 * step;
                while i + 1 < end && phi[i + 1] < target {
                    i += 1;
                }
                let (t0, t1) = (log.times_s[i], log.times_s[i + 1]);
                let s = ((target - phi[i]) / (phi[i + 1] - phi[i])).clamp(0.0, 1.0);
                let h = t1 - t0;
                for (w, (_, x)) in log.wheels.iter().enumerate() {
                    // Catmull–Rom (cubic Hermite with centred slopes) between samples i, i+1.
                    let slope = |j: usize| {
                        let (a, b) = (j.saturating_sub(1).max(start), (j + 1).min(end));
                        (x[b] - x[a]) / (log.times_s[b] - log.times_s[a]) * h
                    };
                    let (p0, p1, m0, m1) = (x[i], x[i + 1], slope(i), slope(i + 1));
                    let (s2, s3) = (s * s, s * s * s);
                    let v = (2.0 * s3 - 3.0 * s2 + 1.0) * p0
                        + (s3 - 2.0 * s2 + s) * m0
                        + (-2.0 * s3 + 3.0 * s2) * p1
                        + (s3 - s2) * m1;
                    grid[w].push(v);
                }
            }
            for (k, &o) in options.orders.iter().enumerate() {
                if o * rpm_max / 60.0 > COT_MAX_FREQUENCY_FRACTION * fs {
                    continue;
                }
                for (w, g) in grid.iter().enumerate() {
                    // Remove the window's straight line first: a run-up's rising mean speed
                    // would leak into the low orders of the Fourier sum.
                    let jm = (n - 1) as f64 / 2.0;
                    let mean = g.iter().sum::<f64>() / n as f64;
                    let sxx: f64 = (0..n).map(|j| (j as f64 - jm).powi(2)).sum();
                    let slope = g.iter().enumerate().map(|(j, &v)| (j as f64 - jm) * (v - mean)).sum::<f64>() / sxx;
                    let (c, s) = g.iter().enumerate().fold((0.0, 0.0), |(c, s), (j, &v)| {
                        let (sn, cs) = (o * j as f64 * step).sin_cos();
                        let d = v - mean - slope * (j as f64 - jm);
                        (c + d * cs, s + d * sn)
                    });
                    out[k][w] = Some(2.0 / n as f64 * c.hypot(s));
                }
            }
            (rpm, out)
        })
        .collect();
    let mut tracks = Vec::new();
    for (w, (wheel, _)) in log.wheels.iter().enumerate() {
        for (k, &order) in options.orders.iter().enumerate() {
            tracks.push(OrderTrack {
                wheel: wheel.clone(),
                order,
                speeds_rpm: windows.iter().map(|(r, _)| *r).collect(),
                amplitudes_rad_s: windows.iter().map(|(_, o)| o[k][w]).collect(),
                amplitude_std_rad_s: vec![None; windows.len()],
                method: "computed order tracking (resampled to the crank angle)",
                bandwidth_hz: 1.0 / options.window_s,
                overlap: (len as f64 / hop as f64).max(1.0),
            });
        }
    }
    Ok(tracks)
}
