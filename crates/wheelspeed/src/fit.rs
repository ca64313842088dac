//! Model updating: scale factors on chosen parameters so that the model's natural
//! frequencies meet the resonances found in a recorded run.
//!
//! The unknowns are `u_j = ln s_j`, the logarithms of the scale factors (so every value
//! stays positive), bounded to [`SCALE_BOUNDS`]. The residuals are `(f_i(u) − f̂_i)/σ_i`
//! for each measured resonance `f̂_i ± σ_i` and the model mode it was matched to, and the
//! Jacobian is exact: `∂f_i/∂u_j = ∂f_i/∂ln p_j` from the eigenvalue derivative
//! ([`modal::frequency_log_derivatives`]). Levenberg–Marquardt takes the steps; the
//! standard errors come from `(JᵀJ)⁻¹` at the solution (scaled by the reduced χ² when the
//! scatter exceeds the stated errors), the correlations from the same matrix, and the
//! singular values of `J` say whether the run separates the parameters at all.

use crate::{Car, Error, Result};
use driveline::{Driveline, Parameter};
use engine::Load;
use linalg::Mat;
use logs::OrderTrack;
use spectral::ToneRing;

/// The scale factors a fit may reach (assumed: a preset within a factor 5 of the car; a fit
/// that runs to a bound is reported, not trusted).
pub const SCALE_BOUNDS: (f64, f64) = (0.2, 5.0);

/// A measured resonance is matched to the model mode nearest in frequency, if within this
/// relative distance (assumed: the thesis's model put its 46 Hz mode 7 % from the rig's
/// 43 Hz; beyond 20 % the match is a guess).
pub const MATCH_RELATIVE: f64 = 0.2;

/// A parameter whose scale is uncertain by more than this (relative standard error) is not
/// identified by the run (assumed: ±50 % is no information about a preset's value).
pub const MAX_RELATIVE_STD: f64 = 0.5;

/// The run does not separate the parameters when the smallest singular value of the
/// Jacobian is below this fraction of the largest (numerical choice: the covariance then
/// spans six decades and the fitted combination is not the individual parameters).
pub const MIN_SINGULAR_RATIO: f64 = 1e-3;

/// Levenberg–Marquardt iterations (numerical choice: the problem is a few parameters and
/// smooth; it converges in a handful).
const MAX_ITERATIONS: usize = 60;

/// One measured resonance.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredResonance {
    /// Natural frequency \[Hz\].
    pub frequency_hz: f64,
    /// Its standard error \[Hz\].
    pub std_hz: f64,
}

/// A target of the fit: a measured resonance and the model mode it was matched to.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct FitTarget {
    /// The model mode (from 1, ascending) it was matched to.
    pub mode: usize,
    /// The measured frequency \[Hz\].
    pub measured_hz: f64,
    /// Its standard error \[Hz\].
    pub std_hz: f64,
    /// The model's frequency before the fit \[Hz\].
    pub before_hz: f64,
    /// The model's frequency after the fit \[Hz\].
    pub after_hz: f64,
}

/// A fitted parameter.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct FittedParameter {
    /// Its name.
    pub name: String,
    /// Its value in the preset (SI units).
    pub initial: f64,
    /// The fitted value; `None` when the run does not identify it.
    pub value: Option<f64>,
    /// `value / initial`.
    pub scale: Option<f64>,
    /// The standard error of the value.
    pub std: Option<f64>,
    /// Whether the fit ran to a bound of [`SCALE_BOUNDS`].
    pub at_bound: bool,
}

/// The outcome of a fit.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The parameters.
    pub parameters: Vec<FittedParameter>,
    /// The resonance targets (empty for a fit to the order tracks).
    pub targets: Vec<FitTarget>,
    /// The number of measured values fitted (resonances, or track points).
    pub observations: usize,
    /// `√(Σ rᵢ²)` of the normalised residuals before the fit.
    pub residual_before: f64,
    /// The same after.
    pub residual_after: f64,
    /// Whether the run identifies every parameter.
    pub identifiable: bool,
    /// Why not, when it does not.
    pub reason: Option<String>,
    /// Singular values of the normalised Jacobian at the solution, descending.
    pub singular_values: Vec<f64>,
    /// Correlation matrix of the parameters (empty when not identifiable).
    pub correlation: Vec<Vec<f64>>,
    /// The driveline with the fitted scales applied (the preset's own where not identified).
    pub driveline: Driveline,
}

/// The parameters `names` of the set `set` of `line`, in that order.
fn lookup(line: &Driveline, set: &str, names: &[String]) -> Result<Vec<Parameter>> {
    if names.is_empty() {
        return Err(Error::Parameter { field: "parameters", value: 0.0, expected: "at least one parameter to fit" });
    }
    let all = line.parameter_set(set)?;
    names
        .iter()
        .map(|n| {
            all.iter().find(|p| &p.name == n).cloned().ok_or_else(|| {
                Error::Driveline(driveline::Error::UnknownParameter {
                    name: n.clone(),
                    known: all.iter().map(|p| p.name.clone()).collect(),
                })
            })
        })
        .collect()
}

/// `line` with every `parameters[j]` scaled by `exp(u[j])`.
fn scaled(line: &Driveline, parameters: &[Parameter], u: &[f64]) -> Result<Driveline> {
    let mut out = line.clone();
    for (p, &x) in parameters.iter().zip(u) {
        out = out.with_scaled(p, x.exp())?;
    }
    Ok(out)
}

/// The model's frequencies of `modes` and `J = ∂f/∂u` at `u`.
fn evaluate(
    line: &Driveline,
    gear: Option<usize>,
    set: &str,
    parameters: &[Parameter],
    modes: &[usize],
    u: &[f64],
) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let line_u = scaled(line, parameters, u)?;
    let current: Vec<Parameter> = {
        let all = line_u.parameter_set(set)?;
        parameters.iter().map(|p| all.iter().find(|q| q.name == p.name).cloned().expect("same set")).collect()
    };
    Ok(modal::frequency_log_derivatives(&line_u, gear, modes, &current)?)
}

/// Fits the parameters `names` of the set `set` of `line` (scale factors within
/// [`SCALE_BOUNDS`]) so that its natural frequencies in `gear` meet `measured`. Each
/// measured resonance is matched to the nearest elastic mode (within [`MATCH_RELATIVE`]);
/// resonances matched to one mode (seen at several wheels or orders) become one target, the
/// inverse-variance mean with the smallest of their errors (they are one mode seen through
/// one run, not independent measurements).
pub fn fit_resonances(
    line: &Driveline,
    gear: Option<usize>,
    set: &str,
    names: &[String],
    measured: &[MeasuredResonance],
) -> Result<Fit> {
    let parameters = lookup(line, set, names)?;
    // Match to the elastic modes at the preset's values.
    let modes = modal::Modes::undamped(&line.assemble(gear)?)?;
    let elastic: Vec<usize> = (0..modes.len()).filter(|&i| modes.dominant_spring(i).is_some()).collect();
    let mut groups: Vec<(usize, Vec<&MeasuredResonance>)> = Vec::new();
    for m in measured {
        let Some(&i) = elastic.iter().min_by(|&&a, &&b| {
            (modes.frequency_hz(a) - m.frequency_hz).abs().total_cmp(&(modes.frequency_hz(b) - m.frequency_hz).abs())
        }) else {
            continue;
        };
        if (modes.frequency_hz(i) - m.frequency_hz).abs() > MATCH_RELATIVE * m.frequency_hz {
            continue;
        }
        match groups.iter_mut().find(|g| g.0 == i + 1) {
            Some(g) => g.1.push(m),
            None => groups.push((i + 1, vec![m])),
        }
    }
    groups.sort_by_key(|g| g.0);
    let targets: Vec<(usize, f64, f64)> = groups
        .iter()
        .map(|(mode, list)| {
            let w: f64 = list.iter().map(|m| m.std_hz.powi(-2)).sum();
            let mean = list.iter().map(|m| m.frequency_hz * m.std_hz.powi(-2)).sum::<f64>() / w;
            let std = list.iter().map(|m| m.std_hz).fold(f64::INFINITY, f64::min);
            (*mode, mean, std)
        })
        .collect();
    let mode_list: Vec<usize> = targets.iter().map(|t| t.0).collect();
    let m = targets.len();
    let eval = |u: &[f64]| -> Result<(Vec<f64>, Mat<f64>)> {
        let (f, d) = evaluate(line, gear, set, &parameters, &mode_list, u)?;
        let r = targets.iter().zip(&f).map(|(t, fi)| (fi - t.1) / t.2).collect();
        Ok((r, Mat::from_fn(m, parameters.len(), |i, j| d[i][j] / targets[i].2)))
    };
    let frequencies = |u: &[f64]| -> Result<Vec<f64>> {
        if m == 0 { Ok(Vec::new()) } else { Ok(evaluate(line, gear, set, &parameters, &mode_list, u)?.0) }
    };
    let (before, solution) = (frequencies(&vec![0.0; parameters.len()])?, solve(parameters.len(), m, &eval)?);
    let after = frequencies(&solution.u)?;
    let targets = targets
        .iter()
        .enumerate()
        .map(|(i, t)| FitTarget { mode: t.0, measured_hz: t.1, std_hz: t.2, before_hz: before[i], after_hz: after[i] })
        .collect();
    finish(line, &parameters, names, solution, targets, "resonances")
}

/// The normalised residuals and their Jacobian at `u`.
type Residuals<'a> = dyn Fn(&[f64]) -> Result<(Vec<f64>, Mat<f64>)> + 'a;

/// Where Levenberg–Marquardt ended: the unknowns, and the normalised residuals and
/// Jacobian there and at the start.
struct Solution {
    u: Vec<f64>,
    residuals: Vec<f64>,
    jacobian: Mat<f64>,
    residual_before: f64,
}

fn norm(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Levenberg–Marquardt on `eval(u) = (r, ∂r/∂u)` from `u = 0`, each `u_j` clamped to the
/// logarithms of [`SCALE_BOUNDS`]; `m` residuals (none: nothing to fit, `u` stays 0).
fn solve(n: usize, m: usize, eval: &Residuals<'_>) -> Result<Solution> {
    let mut u = vec![0.0; n];
    if m == 0 {
        return Ok(Solution { u, residuals: Vec::new(), jacobian: Mat::zeros(0, n), residual_before: 0.0 });
    }
    let (lo, hi) = (SCALE_BOUNDS.0.ln(), SCALE_BOUNDS.1.ln());
    let (mut r, mut jac) = eval(&u)?;
    let residual_before = norm(&r);
    let mut mu = 1e-3;
    for _ in 0..MAX_ITERATIONS {
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * Mat::from_fn(m, 1, |i, _| r[i]);
        let mut accepted = false;
        while mu < 1e12 {
            let a = Mat::from_fn(n, n, |i, j| jtj[(i, j)] + if i == j { mu * jtj[(i, i)].max(1e-12) } else { 0.0 });
            let Ok((step, _)) = linalg::least_squares(a.as_ref(), jtr.as_ref()) else {
                mu *= 10.0;
                continue;
            };
            let trial: Vec<f64> = (0..n).map(|j| (u[j] - step[(j, 0)]).clamp(lo, hi)).collect();
            let (r2, j2) = eval(&trial)?;
            if norm(&r2) < norm(&r) {
                let moved = trial.iter().zip(&u).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                (u, r, jac) = (trial, r2, j2);
                mu = (mu / 10.0).max(1e-12);
                accepted = moved > 1e-12;
                break;
            }
            mu *= 10.0;
        }
        if !accepted {
            break;
        }
    }
    Ok(Solution { u, residuals: r, jacobian: jac, residual_before })
}

/// Standard errors, correlations and identifiability at the solution, and the result.
fn finish(
    line: &Driveline,
    parameters: &[Parameter],
    names: &[String],
    solution: Solution,
    targets: Vec<FitTarget>,
    what: &str,
) -> Result<Fit> {
    let (n, m) = (parameters.len(), solution.residuals.len());
    let (lo, hi) = (SCALE_BOUNDS.0.ln(), SCALE_BOUNDS.1.ln());
    let (u, jac) = (&solution.u, &solution.jacobian);
    let residual_after = norm(&solution.residuals);
    let singular_values: Vec<f64> = if m > 0 {
        let svd = jac.thin_svd().map_err(|_| Error::Modal(modal::Error::Linalg(linalg::Error::NoConvergence)))?;
        (0..n.min(m)).map(|k| svd.S()[k]).collect()
    } else {
        Vec::new()
    };
    // The covariance of u, scaled by the reduced χ² when the scatter exceeds the errors.
    let dof = m.saturating_sub(n);
    let chi2 = if dof > 0 { (residual_after * residual_after / dof as f64).max(1.0) } else { 1.0 };
    let covariance = if m >= n {
        linalg::least_squares(jac.as_ref(), Mat::<f64>::zeros(m, 1).as_ref()).ok().map(|(_, c)| c)
    } else {
        None
    };
    let std_u: Vec<Option<f64>> =
        (0..n).map(|j| covariance.as_ref().map(|c| (c[(j, j)] * chi2).max(0.0).sqrt())).collect();
    let ratio = match (singular_values.first(), singular_values.last()) {
        (Some(&a), Some(&b)) if a > 0.0 => b / a,
        _ => 0.0,
    };
    let reason = if m == 0 {
        Some(format!("no {what} of the run match the model"))
    } else if m < n {
        Some(format!("{m} {what} for {n} parameters: the run cannot separate them; fit fewer parameters"))
    } else if singular_values.len() < n || ratio < MIN_SINGULAR_RATIO {
        Some(format!(
            "the {what} move together with {} (Jacobian singular values {:.2e} … {:.2e}): the run cannot separate them",
            names.join(" and "),
            singular_values.first().copied().unwrap_or(0.0),
            singular_values.last().copied().unwrap_or(0.0)
        ))
    } else {
        (0..n).find(|&j| std_u[j].is_none_or(|s| s > MAX_RELATIVE_STD)).map(|j| {
            format!(
                "{} is not seen by the {what} of this run (relative standard error {}): it cannot be fitted from them",
                names[j],
                std_u[j].map_or("unbounded".to_owned(), |s| format!("{:.0} %", 100.0 * s))
            )
        })
    };
    let identifiable = reason.is_none();
    let correlation = match (&covariance, identifiable) {
        (Some(c), true) => {
            (0..n).map(|a| (0..n).map(|b| c[(a, b)] / (c[(a, a)] * c[(b, b)]).sqrt()).collect()).collect()
        }
        _ => Vec::new(),
    };
    let fitted_u: Vec<f64> = if identifiable { u.clone() } else { vec![0.0; n] };
    let driveline = scaled(line, parameters, &fitted_u)?;
    Ok(Fit {
        parameters: parameters
            .iter()
            .enumerate()
            .map(|(j, p)| {
                let s = u[j].exp();
                FittedParameter {
                    name: p.name.clone(),
                    initial: p.value,
                    value: identifiable.then_some(p.value * s),
                    scale: identifiable.then_some(s),
                    std: identifiable.then(|| std_u[j].map(|e| p.value * s * e)).flatten(),
                    at_bound: u[j] <= lo + 1e-9 || u[j] >= hi - 1e-9,
                }
            })
            .collect(),
        targets,
        observations: m,
        residual_before: solution.residual_before,
        residual_after,
        identifiable,
        reason,
        singular_values,
        correlation,
        driveline,
    })
}

/// Track points whose amplitude is below this many of its standard errors are left out of a
/// fit to the order tracks (assumed: below 3σ the logarithm of the amplitude is biased by
/// the noise floor).
pub const MIN_TRACK_SNR: f64 = 3.0;

/// The smallest relative error a track point is given (assumed: the quasi-static model of a
/// run-up and the sensor model agree with a slow sweep to about 2 %; without a floor the few
/// points at the top of a resonance would decide the fit alone).
pub const MIN_TRACK_RELATIVE_STD: f64 = 0.02;

/// Step of the forward-difference Jacobian in `ln s` (numerical choice: ~√ε of the sweep's
/// relative accuracy 1e-9 … 1e-12, well above it).
const TRACK_JACOBIAN_STEP: f64 = 1e-5;

/// Fits the parameters `names` of the set `set` of the car's driveline (scale factors within
/// [`SCALE_BOUNDS`]) to the order tracks of the recorded run `log` as the sensor reported
/// them: the model's version of the run ([`Car::predict_log`]: the time integration over
/// the same engine speeds in `gear` at `load`, through the same sensor `ring`) goes through
/// the same order tracker `track`, and
/// the residuals are `ln(model) − ln(measured)` at every track point with `amplitude ≥
/// MIN_TRACK_SNR σ`, weighted by the relative error (floored at
/// [`MIN_TRACK_RELATIVE_STD`]). The Jacobian is by forward differences.
#[allow(clippy::too_many_arguments)]
pub fn fit_orders(
    car: &Car,
    gear: Option<usize>,
    load: &Load,
    set: &str,
    names: &[String],
    log: &logs::Log,
    track: &logs::TrackOptions,
    ring: &ToneRing,
) -> Result<Fit> {
    let line = car.driveline();
    let parameters = lookup(line, set, names)?;
    let tracker = |l: &logs::Log| -> Result<Vec<OrderTrack>> {
        logs::track_orders(l, track).map_err(|_| Error::Parameter {
            field: "track options",
            value: track.window_s,
            expected: "a window the log holds",
        })
    };
    let tracks = tracker(log)?;
    // (track, window, ln measured, σ of the log)
    let points: Vec<(usize, usize, f64, f64)> = tracks
        .iter()
        .enumerate()
        .flat_map(|(k, t)| {
            t.amplitudes_rad_s.iter().zip(&t.amplitude_std_rad_s).enumerate().filter_map(move |(i, (a, s))| {
                let (a, s) = ((*a)?, (*s)?);
                (a > 0.0 && a >= MIN_TRACK_SNR * s).then(|| (k, i, a.ln(), (s / a).max(MIN_TRACK_RELATIVE_STD)))
            })
        })
        .collect();
    let m = points.len();
    let n = parameters.len();
    let residuals = |u: &[f64]| -> Result<Vec<f64>> {
        let model = car.with_driveline(scaled(line, &parameters, u)?)?;
        let predicted = tracker(&model.predict_log(gear, log, load, ring)?)?;
        points
            .iter()
            .map(|&(k, i, y, sigma)| {
                let t = &tracks[k];
                let p = predicted
                    .iter()
                    .find(|p| p.wheel == t.wheel && p.order == t.order)
                    .ok_or_else(|| Error::WheelNotConnected { wheel: t.wheel.clone() })?;
                let a =
                    p.amplitudes_rad_s.get(i).copied().flatten().unwrap_or(f64::MIN_POSITIVE).max(f64::MIN_POSITIVE);
                Ok((a.ln() - y) / sigma)
            })
            .collect()
    };
    let eval = |u: &[f64]| -> Result<(Vec<f64>, Mat<f64>)> {
        let r = residuals(u)?;
        let mut jac = Mat::zeros(m, n);
        for j in 0..n {
            let mut up = u.to_vec();
            up[j] += TRACK_JACOBIAN_STEP;
            let r2 = residuals(&up)?;
            for i in 0..m {
                jac[(i, j)] = (r2[i] - r[i]) / TRACK_JACOBIAN_STEP;
            }
        }
        Ok((r, jac))
    };
    let solution = solve(n, m, &eval)?;
    // Overlapping windows share samples: the points count as `1/overlap` independent ones.
    let overlap = tracks.iter().map(|t| t.overlap).fold(1.0, f64::max);
    let mut fit = finish(line, &parameters, names, solution, Vec::new(), "order-track points")?;
    for p in &mut fit.parameters {
        p.std = p.std.map(|s| s * overlap.sqrt());
    }
    if fit.identifiable
        && let Some(p) =
            fit.parameters.iter().find(|p| p.std.zip(p.value).is_some_and(|(s, v)| s > MAX_RELATIVE_STD * v))
    {
        fit.reason = Some(format!(
            "{} is not seen by the order tracks of this run (relative standard error above {:.0} %)",
            p.name,
            100.0 * MAX_RELATIVE_STD
        ));
        fit.identifiable = false;
    }
    Ok(fit)
}
