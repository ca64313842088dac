//! Resonances in order tracks: the peaks, each fitted by a single-degree-of-freedom
//! magnitude for its natural frequency and damping, with standard errors.

use crate::OrderTrack;
use linalg::Mat;

/// What counts as a resonance and how much of it is fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResonanceOptions {
    /// A peak must stand this many times above the track's median (assumed: a resonance of
    /// a lightly damped driveline mode lifts an order by 10 … 100; 3 keeps noise peaks out).
    pub prominence: f64,
    /// The fit uses the contiguous points around the peak down to this fraction of it
    /// (assumed: below ~30 % of the peak the neighbouring modes and the excitation's own
    /// trend with speed dominate the single-mode model).
    pub fit_level: f64,
    /// Fewest points a fit needs (three parameters and at least two degrees of freedom).
    pub min_points: usize,
}

impl Default for ResonanceOptions {
    fn default() -> Self {
        Self { prominence: 3.0, fit_level: 0.3, min_points: 5 }
    }
}

/// A resonance found in a track.
#[derive(Debug, Clone, PartialEq)]
pub struct Resonance {
    /// The wheel.
    pub wheel: String,
    /// The order that excites it.
    pub order: f64,
    /// Engine speed at the peak \[rpm\].
    pub speed_rpm: f64,
    /// Natural frequency \[Hz\] (the order's frequency at the wheel, not its alias).
    pub frequency_hz: f64,
    /// Its standard error \[Hz\].
    pub frequency_std_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Its standard error.
    pub damping_std: f64,
    /// The amplitude at the peak \[rad/s\].
    pub peak_amplitude_rad_s: f64,
}

/// Iterations of the Gauss–Newton fit (numerical choice: it converges in a handful from the
/// half-power start).
const FIT_ITERATIONS: usize = 40;

/// The fit starts from the half-power width's damping, kept within these bounds, or from
/// [`START_DAMPING_RATIO`] where the peak does not fall to half power on both sides
/// (assumed: driveline modes are damped between 0.5 % and 50 %; the fit moves on from there).
const START_DAMPING_BOUNDS: (f64, f64) = (0.005, 0.5);

/// See [`START_DAMPING_BOUNDS`] (assumed: a typical driveline mode; the bundled presets' modes
/// are damped 0.2 … 13 %, `wheelspeed modes`).
const START_DAMPING_RATIO: f64 = 0.05;

/// The smallest relative error a point of the fit is given (numerical choice: keeps the
/// weights finite for a noise-free track; far below any measured error).
const MIN_RELATIVE_ERROR: f64 = 1e-6;

/// Relative step of the numerical Jacobian (numerical choice: ~ε^⅓ for central differences).
const JACOBIAN_STEP: f64 = 1e-5;

/// `ln |H(f)|` of a single-degree-of-freedom system with `θ = (ln A₀, f_n, ζ)`.
fn model(theta: &[f64; 3], f: f64) -> f64 {
    let r = f / theta[1];
    theta[0] - 0.5 * ((1.0 - r * r).powi(2) + (2.0 * theta[2] * r).powi(2)).ln()
}

/// Weighted Gauss–Newton with step halving; `(θ, covariance)` or `None` if it fails.
fn fit(points: &[(f64, f64, f64)], start: [f64; 3]) -> Option<([f64; 3], Mat<f64>)> {
    let cost = |t: &[f64; 3]| points.iter().map(|&(f, y, s)| ((model(t, f) - y) / s).powi(2)).sum::<f64>();
    let jacobian = |t: &[f64; 3]| {
        Mat::from_fn(points.len(), 3, |i, j| {
            let h = JACOBIAN_STEP * t[j].abs().max(1e-3);
            let (mut up, mut down) = (*t, *t);
            up[j] += h;
            down[j] -= h;
            (model(&up, points[i].0) - model(&down, points[i].0)) / (2.0 * h) / points[i].2
        })
    };
    let mut theta = start;
    let mut c = cost(&theta);
    for _ in 0..FIT_ITERATIONS {
        let j = jacobian(&theta);
        let r = Mat::from_fn(points.len(), 1, |i, _| (points[i].1 - model(&theta, points[i].0)) / points[i].2);
        let (step, _) = linalg::least_squares(j.as_ref(), r.as_ref()).ok()?;
        let mut scale = 1.0;
        let mut improved = false;
        while scale > 1e-6 {
            let trial =
                [theta[0] + scale * step[(0, 0)], theta[1] + scale * step[(1, 0)], theta[2] + scale * step[(2, 0)]];
            if trial[1] > 0.0 && trial[2] > 0.0 && cost(&trial) < c {
                let done = (cost(&trial) - c).abs() <= 1e-12 * c.max(1e-300);
                theta = trial;
                c = cost(&theta);
                improved = !done;
                break;
            }
            scale *= 0.5;
        }
        if !improved {
            break;
        }
    }
    let j = jacobian(&theta);
    let dof = points.len().saturating_sub(3).max(1) as f64;
    let (_, inverse) = linalg::least_squares(j.as_ref(), Mat::<f64>::zeros(points.len(), 1).as_ref()).ok()?;
    // Scale by the reduced χ² when the scatter exceeds the stated errors, never below them.
    let scale = (c / dof).max(1.0);
    Some((theta, Mat::from_fn(3, 3, |a, b| inverse[(a, b)] * scale)))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { 0.0 } else { v[v.len() / 2] }
}

/// The resonances of every track: peaks standing [`ResonanceOptions::prominence`] above the
/// track's median, each fitted by `|H(f)| = A₀ / √((1 − r²)² + (2ζr)²)`, `r = f/f_n`, `f`
/// the order's frequency, weighted by the amplitudes' standard errors.
pub fn find_resonances(tracks: &[OrderTrack], options: &ResonanceOptions) -> Vec<Resonance> {
    let mut out = Vec::new();
    for t in tracks {
        // (rpm, amplitude, std) with the window index, for the gaps left by unresolved windows.
        let indexed: Vec<(usize, (f64, f64, f64))> = t
            .speeds_rpm
            .iter()
            .zip(&t.amplitudes_rad_s)
            .zip(&t.amplitude_std_rad_s)
            .enumerate()
            .filter_map(|(k, ((&rpm, a), s))| Some((k, (rpm, (*a)?, (*s)?))))
            .filter(|p| p.1.1 > 0.0)
            .collect();
        let points: Vec<(f64, f64, f64)> = indexed.iter().map(|p| p.1).collect();
        let window_of = |i: usize| indexed[i].0;
        let mut covered = 0;
        if points.len() < options.min_points {
            continue;
        }
        let level = median(points.iter().map(|p| p.1).collect());
        for i in 1..points.len() - 1 {
            let a = points[i].1;
            let neighbours = points[i.saturating_sub(2)..(i + 3).min(points.len())].iter();
            if a < options.prominence * level || neighbours.clone().any(|p| p.1 > a) {
                continue;
            }
            // Contiguous points down to fit_level of the peak.
            let (mut lo, mut hi) = (i, i);
            while lo > 0 && points[lo - 1].1 >= options.fit_level * a {
                lo -= 1;
            }
            while hi + 1 < points.len() && points[hi + 1].1 >= options.fit_level * a {
                hi += 1;
            }
            let region = &points[lo..=hi];
            // One resonance per region (its highest point); a region that runs into windows
            // the tracker could not resolve (an alias at 0 Hz or at the Nyquist frequency)
            // has an edge made by the gap, not by the mode.
            let contiguous = window_of(hi) - window_of(lo) == hi - lo;
            let runs_into_gap = (lo == 0 && window_of(0) > 0)
                || (hi + 1 == points.len() && window_of(hi) + 1 < t.speeds_rpm.len())
                || (lo > 0 && window_of(lo) - window_of(lo - 1) > 1)
                || (hi + 1 < points.len() && window_of(hi + 1) - window_of(hi) > 1);
            if region.len() < options.min_points
                || i < covered
                || region.iter().any(|p| p.1 > a)
                || !contiguous
                || runs_into_gap
            {
                continue;
            }
            covered = hi + 1;
            let f_of = |rpm: f64| t.order * rpm / 60.0;
            let f_peak = f_of(points[i].0);
            // Start: the half-power width where both sides cross a/√2.
            let half = a / std::f64::consts::SQRT_2;
            let (k0, kn) = (i - lo, region.len());
            let below = (0..k0).rev().find(|&k| region[k].1 < half).map(|k| f_of(region[k].0));
            let above = (k0 + 1..kn).find(|&k| region[k].1 < half).map(|k| f_of(region[k].0));
            let zeta0 = match (below, above) {
                (Some(f1), Some(f2)) => {
                    ((f2 - f1) / (2.0 * f_peak)).clamp(START_DAMPING_BOUNDS.0, START_DAMPING_BOUNDS.1)
                }
                _ => START_DAMPING_RATIO,
            };
            let data: Vec<(f64, f64, f64)> = region
                .iter()
                .map(|&(rpm, amp, std)| (f_of(rpm), amp.ln(), (std / amp).max(MIN_RELATIVE_ERROR)))
                .collect();
            let start = [(a * 2.0 * zeta0).ln(), f_peak, zeta0];
            let Some((theta, cov)) = fit(&data, start) else { continue };
            // Overlapping windows share samples: the points are not independent.
            let inflate = t.overlap.max(1.0).sqrt();
            let (fn_hz, zeta) = (theta[1], theta[2]);
            let (f_lo, f_hi) = (data[0].0, data[data.len() - 1].0);
            // A natural frequency outside the fitted points is an extrapolation, not a find.
            if !(fn_hz > f_lo && fn_hz < f_hi && zeta < 1.0) {
                continue;
            }
            out.push(Resonance {
                wheel: t.wheel.clone(),
                order: t.order,
                speed_rpm: points[i].0,
                frequency_hz: fn_hz,
                frequency_std_hz: inflate * cov[(1, 1)].max(0.0).sqrt(),
                damping_ratio: zeta,
                damping_std: inflate * cov[(2, 2)].max(0.0).sqrt(),
                peak_amplitude_rad_s: a,
            });
        }
    }
    out
}
