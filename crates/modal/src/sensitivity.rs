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

use crate::{Error, Modes, Result, mac};
use driveline::{Driveline, ParameterKind};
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
    /// One entry per inertia and stiffness.
    pub entries: Vec<SensitivityEntry>,
}

/// Sensitivity of mode `mode` (counted from 1) of `line` in `gear` to a relative change
/// `change` (e.g. −0.2) of each inertia and stiffness, one at a time.
///
/// # Panics
/// If `change` is not finite or not greater than −1 (a programmer error: callers validate
/// user input).
pub fn sensitivity(line: &Driveline, gear: Option<usize>, mode: usize, change: f64) -> Result<Sensitivity> {
    assert!(change.is_finite() && change > -1.0, "the relative change must be finite and > -100 %");
    let asm = line.assemble(gear)?;
    let base = Modes::undamped(&asm)?;
    if mode == 0 || mode > base.len() {
        return Err(Error::NoSuchMode { mode, count: base.len() });
    }
    let i = mode - 1;
    let lambda = base.eigenvalue(i);
    let f0 = base.frequency_hz(i);
    let phi: Vec<f64> = base.shapes().col(i).iter().copied().collect();

    let mut entries = Vec::new();
    for p in line.parameters() {
        let dlambda = match p.kind {
            ParameterKind::Inertia => {
                let b = asm.body_index(&p.name).expect("parameter names a body");
                -lambda * phi[b] * phi[b]
            }
            ParameterKind::Stiffness => {
                let s = asm.springs().iter().find(|s| s.name == p.name).expect("parameter names a spring");
                s.strain(&phi).powi(2)
            }
        };
        let derivative = if f0 > 0.0 { dlambda / (8.0 * PI * PI * f0) } else { 0.0 };
        let perturbed = line.with_scaled_parameter(&p.name, 1.0 + change)?;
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
        });
    }
    // Rank on the change rounded to RANK_RESOLUTION_PERCENT, so that symmetric twins (left
    // and right half shafts) tie exactly and fall back to name order whatever the rounding.
    let key = |e: &SensitivityEntry| (e.change_percent.abs() / RANK_RESOLUTION_PERCENT).round();
    entries.sort_by(|a, b| key(b).total_cmp(&key(a)).then_with(|| a.parameter.cmp(&b.parameter)));
    Ok(Sensitivity { mode, base_frequency_hz: f0, change, entries })
}
