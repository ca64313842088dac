//! Sensitivity of one natural frequency to every inertia and stiffness.
//!
//! Exact: for an `M`-normalised, non-repeated mode, `dλ/dp = φᵀ(∂K/∂p − λ ∂M/∂p)φ`, so
//! `dλ/dk_e = (strain_e(φ))²` for a spring and `dλ/dJ_b = −λ φ_b²` for a body; then
//! `df/dp = dλ/dp / (8π² f)`. For a repeated eigenvalue the value is the derivative along
//! the (localised) basis vector that [`crate::Modes`] reports.
//!
//! Finite: the thesis's one-at-a-time study (Fig. 6.8: each `J` and `k` −20 %), with the
//! perturbed mode found by MAC against the unperturbed shape, so a mode that swaps places
//! in the frequency order is still compared with its own twin.
//!
//! Parameter sets: [`sensitivity`] varies every inertia and stiffness on its own (the
//! `elements` set); [`sensitivity_in_set`] varies the independent parameters of a named set
//! of the driveline (the thesis's J1…J14, k1…k15 and x), each change carried to the values
//! derived from it. Its exact derivative is the chain rule over what the parameter moves:
//! with `v_c = v_c⁰·(p/p⁰)^{e_c}`, `df/dp = Σ_c e_c (v_c/p) df/dv_c`, so the elasticity is
//! `Σ_c e_c · elasticity_c`.

use crate::{Error, Modes, Result, mac};
use driveline::{Driveline, ELEMENT_SET, Parameter, ParameterKind};
use std::f64::consts::PI;

/// Frequency changes closer than this \[%\] rank as ties, ordered by parameter name
/// (numerical choice: far above the ~1e-12 % rounding of a changed frequency, far below any
/// printed digit), so the ranking does not depend on which eigensolver ran.
pub const RANK_RESOLUTION_PERCENT: f64 = 1e-10;

/// One parameter's effect on the studied mode.
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityEntry {
    /// Parameter name (`k6`, `J12`, …).
    pub parameter: String,
    /// Inertia or stiffness.
    pub kind: ParameterKind,
    /// Unperturbed value in SI units.
    pub value: f64,
    /// Natural frequency of the tracked mode after the finite change \[Hz\].
    pub frequency_hz: f64,
    /// Relative frequency change of the finite change [%].
    pub change_percent: f64,
    /// Exact derivative `df/dp` [Hz per SI unit of the parameter].
    pub derivative_hz_per_unit: f64,
    /// Normalised exact sensitivity (elasticity) `(p/f) df/dp`: the % change of `f` per 1 %
    /// change of `p`, to first order.
    pub elasticity: f64,
    /// MAC between the tracked perturbed shape and the unperturbed one (1 = same shape).
    pub mac: f64,
    /// The components whose values the change moved (the parameter itself for the
    /// `elements` set; `J12` and `J17` for the thesis's `J12`).
    pub moves: Vec<String>,
}

/// Sensitivity of one mode to every parameter, ranked by `|change_percent|` (largest first,
/// ties by name).
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    /// The mode studied, counted from 1 in ascending frequency.
    pub mode: usize,
    /// Its unperturbed natural frequency \[Hz\].
    pub base_frequency_hz: f64,
    /// The relative finite change applied to each parameter (−0.2 for −20 %).
    pub change: f64,
    /// The parameter set varied (`elements`, `thesis`, …).
    pub parameter_set: String,
    /// One entry per inertia and stiffness.
    pub entries: Vec<SensitivityEntry>,
}

/// Sensitivity of mode `mode` (counted from 1) of `line` in `gear` to a relative change
/// `change` (e.g. −0.2) of each inertia and stiffness, one at a time (the `elements` set).
///
/// # Panics
/// If `change` is not finite or not greater than −1 (a programmer error: callers validate
/// user input).
pub fn sensitivity(line: &Driveline, gear: Option<usize>, mode: usize, change: f64) -> Result<Sensitivity> {
    sensitivity_in_set(line, gear, mode, change, ELEMENT_SET)
}

/// As [`sensitivity`], over the independent parameters of the parameter set `set` of
/// `line` (see [`Driveline::parameter_set`]): each is changed by `change` with the values
/// derived from it following.
///
/// # Panics
/// As [`sensitivity`].
pub fn sensitivity_in_set(
    line: &Driveline,
    gear: Option<usize>,
    mode: usize,
    change: f64,
    set: &str,
) -> Result<Sensitivity> {
    assert!(change.is_finite() && change > -1.0, "the relative change must be finite and > -100 %");
    let parameters = line.parameter_set(set)?;
    let mut s = sensitivity_of(line, gear, mode, change, &parameters)?;
    s.parameter_set = set.to_owned();
    Ok(s)
}

/// The study over an explicit list of parameters (any set's).
fn sensitivity_of(
    line: &Driveline,
    gear: Option<usize>,
    mode: usize,
    change: f64,
    parameters: &[Parameter],
) -> Result<Sensitivity> {
    let asm = line.assemble(gear)?;
    let base = Modes::undamped(&asm)?;
    if mode == 0 || mode > base.len() {
        return Err(Error::NoSuchMode { mode, count: base.len() });
    }
    let i = mode - 1;
    let lambda = base.eigenvalue(i);
    let f0 = base.frequency_hz(i);
    let phi: Vec<f64> = base.shapes().col(i).iter().copied().collect();

    let values = component_values(line);
    let mut entries = Vec::new();
    for p in parameters {
        let dlambda = dlambda_dln(&asm, &phi, lambda, p, &values) / p.value;
        let derivative = if f0 > 0.0 { dlambda / (8.0 * PI * PI * f0) } else { 0.0 };
        let perturbed = line.with_scaled(p, 1.0 + change)?;
        let modes = Modes::undamped(&perturbed.assemble(gear)?)?;
        let (j, best_mac) = (0..modes.len())
            .map(|j| {
                let psi: Vec<f64> = modes.shapes().col(j).iter().copied().collect();
                (j, mac(&phi, &psi))
            })
            .fold((0, f64::NEG_INFINITY), |best, x| if x.1 > best.1 { x } else { best });
        let f = modes.frequency_hz(j);
        entries.push(SensitivityEntry {
            parameter: p.name.clone(),
            kind: p.kind,
            value: p.value,
            frequency_hz: f,
            change_percent: if f0 > 0.0 { 100.0 * (f - f0) / f0 } else { 0.0 },
            derivative_hz_per_unit: derivative,
            elasticity: if f0 > 0.0 { derivative * p.value / f0 } else { 0.0 },
            mac: best_mac,
            moves: p.components().map(|(c, _)| c.to_owned()).collect(),
        });
    }
    // Rank on the change rounded to RANK_RESOLUTION_PERCENT, so that symmetric twins (left
    // and right half shafts) tie exactly and fall back to name order whatever the rounding.
    let key = |e: &SensitivityEntry| (e.change_percent.abs() / RANK_RESOLUTION_PERCENT).round();
    entries.sort_by(|a, b| key(b).total_cmp(&key(a)).then_with(|| a.parameter.cmp(&b.parameter)));
    Ok(Sensitivity { mode, base_frequency_hz: f0, change, parameter_set: ELEMENT_SET.to_owned(), entries })
}

/// The value of every inertia and stiffness by name.
fn component_values(line: &Driveline) -> std::collections::HashMap<String, f64> {
    line.parameters().into_iter().map(|p| (p.name, p.value)).collect()
}

/// `dλ/d ln p` of the `M`-normalised mode `(λ, φ)` of `asm` for parameter `p`: with
/// `v_c = v_c⁰ (p/p⁰)^e`, `dλ/d ln p = Σ_c e · v_c · dλ/dv_c`, `dλ/dk = strain(φ)²`,
/// `dλ/dJ_b = −λ φ_b²`.
fn dlambda_dln(
    asm: &driveline::Assembly,
    phi: &[f64],
    lambda: f64,
    p: &Parameter,
    values: &std::collections::HashMap<String, f64>,
) -> f64 {
    let dlambda_dv = |name: &str| -> f64 {
        if let Some(b) = asm.body_index(name) {
            -lambda * phi[b] * phi[b]
        } else {
            let s = asm.springs().iter().find(|s| s.name == name).expect("a parameter names a body or a spring");
            s.strain(phi).powi(2)
        }
    };
    p.components().map(|(c, e)| f64::from(e) * values[c] * dlambda_dv(c)).sum()
}

/// The natural frequencies \[Hz\] of `modes` (counted from 1, ascending, as [`Modes`]) of
/// `line` in `gear` and their exact logarithmic derivatives `∂f/∂ln p` \[Hz\] for each of
/// `parameters` (any set's, see [`Driveline::parameter_set`]): `result.1[i][j]` for mode
/// `modes[i]` and parameter `j`. Exact for simple modes (`∂f/∂ln p = (∂λ/∂ln p)/(8π² f)`);
/// the Jacobian of model updating.
pub fn frequency_log_derivatives(
    line: &Driveline,
    gear: Option<usize>,
    modes: &[usize],
    parameters: &[Parameter],
) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let asm = line.assemble(gear)?;
    let base = Modes::undamped(&asm)?;
    let values = component_values(line);
    let mut frequencies = Vec::with_capacity(modes.len());
    let mut derivatives = Vec::with_capacity(modes.len());
    for &mode in modes {
        if mode == 0 || mode > base.len() {
            return Err(Error::NoSuchMode { mode, count: base.len() });
        }
        let (lambda, f) = (base.eigenvalue(mode - 1), base.frequency_hz(mode - 1));
        let phi: Vec<f64> = base.shapes().col(mode - 1).iter().copied().collect();
        frequencies.push(f);
        derivatives.push(
            parameters
                .iter()
                .map(|p| if f > 0.0 { dlambda_dln(&asm, &phi, lambda, p, &values) / (8.0 * PI * PI * f) } else { 0.0 })
                .collect(),
        );
    }
    Ok((frequencies, derivatives))
}
