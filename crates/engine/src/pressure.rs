//! The Eriksson–Andersson analytic cylinder pressure of one cylinder (MODEL.md §3).

use crate::spec::{CylinderState, ResidualTemperature};
use crate::{Error, Result};
use crank::SliderCrank;
use std::f64::consts::PI;

/// Peak of the fuel conversion efficiency η_f(λ) = `FUEL_CONVERSION_PEAK · min(1, 1.2 λ − 0.2)`
/// (Eriksson–Andersson, SAE 2002-01-0371; MODEL.md §3.5).
pub const FUEL_CONVERSION_PEAK: f64 = 0.95;

/// Pressure at which a deactivated cylinder's charge is trapped, as a multiple of its intake
/// pressure at BDC (assumed: valves close on a full charge and there is no blow-by).
pub const DEACTIVATED_TRAPPED_PRESSURE_FACTOR: f64 = 1.0;

/// Mass fraction burned at the end of the flame development angle (definition of Δθ_d).
const WIEBE_FRACTION_AT_DEVELOPMENT: f64 = 0.10;
/// Mass fraction burned at the end of the rapid burn angle (definition of Δθ_b).
const WIEBE_FRACTION_AT_RAPID_BURN: f64 = 0.85;

/// Fuel conversion efficiency `η_f(λ) = 0.95 · min(1, 1.2 λ − 0.2)` (MODEL.md §3.5).
pub fn fuel_conversion_efficiency(lambda: f64) -> f64 {
    FUEL_CONVERSION_PEAK * (1.2 * lambda - 0.2).min(1.0)
}

/// The Wiebe mass-fraction-burned curve of (3.14–3.16), parameterised so that it passes
/// exactly through 10 % at `θ_SOC + Δθ_d` and 85 % at `θ_SOC + Δθ_d + Δθ_b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wiebe {
    start: f64,
    duration: f64,
    exponent: f64,
    efficiency: f64,
}

impl Wiebe {
    /// From the start of combustion and the flame development and rapid burn angles (any
    /// consistent angle unit). The angles must be positive (checked by the caller).
    pub fn new(start: f64, flame_development: f64, rapid_burn: f64) -> Self {
        let dd = flame_development;
        let db = rapid_burn;
        let lo = (1.0 - WIEBE_FRACTION_AT_DEVELOPMENT).ln();
        let hi = (1.0 - WIEBE_FRACTION_AT_RAPID_BURN).ln();
        // m + 1 from (3.15); a from (3.16) with the total duration Δθ = 2Δθ_d + Δθ_b.
        let exponent = (lo / hi).ln() / (dd.ln() - (dd + db).ln());
        let duration = 2.0 * dd + db;
        let efficiency = -lo * (duration / dd).powf(exponent);
        Self { start, duration, exponent, efficiency }
    }

    /// Mass fraction burned at angle `theta`: 0 before the start, then
    /// `1 − exp(−a ((θ − θ_SOC)/Δθ)^(m+1))` (it keeps rising past `θ_SOC + Δθ`, where it is
    /// only ≈ 0.98).
    pub fn fraction(&self, theta: f64) -> f64 {
        if theta <= self.start {
            return 0.0;
        }
        let s = (theta - self.start) / self.duration;
        1.0 - (-self.efficiency * s.powf(self.exponent)).exp()
    }

    /// The exponent `m + 1`.
    pub fn exponent(&self) -> f64 {
        self.exponent
    }

    /// The nominal total duration `Δθ = 2Δθ_d + Δθ_b`.
    pub fn duration(&self) -> f64 {
        self.duration
    }
}

/// The phases of the cycle (MODEL.md §3), for labelling plots and tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Intake stroke, `p = p_im`.
    Intake,
    /// Polytropic compression from IVC to SOC.
    Compression,
    /// Combustion: the Wiebe blend from SOC to `SOC + Δθ`.
    Combustion,
    /// Expansion: the blend (now ≈ the expansion polytrope) from `SOC + Δθ` to EVO.
    Expansion,
    /// Exhaust, `p = p_em`.
    Exhaust,
    /// A deactivated cylinder: the trapped charge all cycle.
    Trapped,
}

impl Phase {
    /// Lower-case name, as printed.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Intake => "intake",
            Phase::Compression => "compression",
            Phase::Combustion => "combustion",
            Phase::Expansion => "expansion",
            Phase::Exhaust => "exhaust",
            Phase::Trapped => "trapped",
        }
    }
}

/// Inputs of [`CylinderPressure::new`], in SI units and radians (firing-TDC convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderInputs {
    /// Firing, misfire or deactivated.
    pub state: CylinderState,
    /// Pressure at IVC (= the cylinder's intake pressure) \[Pa\].
    pub intake_pressure_pa: f64,
    /// Exhaust pressure \[Pa\].
    pub exhaust_pressure_pa: f64,
    /// λ.
    pub lambda: f64,
    /// θ_IVC, θ_SOC, θ_EVO \[rad\].
    pub ivc: f64,
    /// Start of combustion \[rad\].
    pub soc: f64,
    /// Exhaust valve opening \[rad\].
    pub evo: f64,
    /// Flame development angle \[rad\].
    pub flame_development: f64,
    /// Rapid burn angle \[rad\].
    pub rapid_burn: f64,
    /// MFB50 of optimal phasing \[rad\].
    pub mfb50_optimum: f64,
    /// k_c.
    pub compression_exponent: f64,
    /// k_e.
    pub expansion_exponent: f64,
    /// c_v \[J/(kg K)\].
    pub cv_j_per_kg_k: f64,
    /// T_im \[K\].
    pub intake_temperature_k: f64,
    /// (A/F)_s.
    pub stoichiometric_afr: f64,
    /// q_HV \[J/kg\].
    pub heating_value_j_per_kg: f64,
    /// x_r.
    pub residual_gas_fraction: f64,
    /// How T_r is found.
    pub residual_temperature: ResidualTemperature,
}

/// The pressure model of one cylinder at one operating point, with its derived
/// temperatures. Build it with [`CylinderPressure::new`] (or get it from
/// [`crate::Engine::cylinder`]), then evaluate [`CylinderPressure::pressure`] at any angle.
#[derive(Debug, Clone, PartialEq)]
pub struct CylinderPressure {
    geometry: SliderCrank,
    inputs: CylinderInputs,
    wiebe: Wiebe,
    v_ivc: f64,
    v3: f64,
    p3: f64,
    theta_c: f64,
    t_ivc: f64,
    t_residual: f64,
    dt_comb: f64,
    trapped_pa: f64,
    v_max: f64,
}

impl CylinderPressure {
    /// Builds the model: the combustion position θ_c, the temperature rise ΔT_comb, the
    /// consistent `T_ivc` and `T_r`, and the expansion asymptote's anchor `p_3`.
    ///
    /// The inputs are assumed to be checked by [`crate::Engine::new`] (finite, positive,
    /// ordered); the one physical condition that remains, a consistent residual temperature
    /// (`1 − x_r r_c r_e > 0`), is reported as [`Error::ResidualTemperature`].
    pub fn new(geometry: SliderCrank, inputs: CylinderInputs) -> Result<Self> {
        let i = inputs;
        let mfb50 = i.soc + i.flame_development + 0.5 * i.rapid_burn;
        let theta_c = mfb50 - i.mfb50_optimum;
        let v_ivc = geometry.volume(i.ivc);
        let v3 = geometry.volume(theta_c);
        let v_evo = geometry.volume(i.evo);
        let v_max = geometry.clearance_volume_m3() + geometry.displacement_m3();
        let wiebe = Wiebe::new(i.soc, i.flame_development, i.rapid_burn);
        let burns = i.state == CylinderState::Firing;
        let dt_comb = if burns {
            (1.0 - i.residual_gas_fraction) * i.heating_value_j_per_kg * fuel_conversion_efficiency(i.lambda)
                / ((i.lambda * i.stoichiometric_afr + 1.0) * i.cv_j_per_kg_k)
        } else {
            0.0
        };
        // T_2 = r_c T_ivc, T_r = r_e (T_2 + ΔT): with T_ivc = (1 − x_r) T_im + x_r T_r this is
        // linear in T_ivc (MODEL.md §3.3) and solved in closed form.
        let r_c = (v_ivc / v3).powf(i.compression_exponent - 1.0);
        let r_e = (v3 / v_evo).powf(i.expansion_exponent - 1.0);
        let x_r = i.residual_gas_fraction;
        let (t_ivc, t_residual) = if i.state == CylinderState::Deactivated {
            // No gas exchange: the trapped charge stays at intake temperature at BDC.
            (i.intake_temperature_k, i.intake_temperature_k)
        } else {
            match i.residual_temperature {
                ResidualTemperature::Fixed(t_r) => ((1.0 - x_r) * i.intake_temperature_k + x_r * t_r, t_r),
                ResidualTemperature::Consistent => {
                    let denominator = 1.0 - x_r * r_c * r_e;
                    if denominator.is_nan() || denominator <= 0.0 {
                        return Err(Error::ResidualTemperature { residual_gas_fraction: x_r, gain: r_c * r_e });
                    }
                    let t_ivc = ((1.0 - x_r) * i.intake_temperature_k + x_r * dt_comb * r_e) / denominator;
                    (t_ivc, r_e * (r_c * t_ivc + dt_comb))
                }
            }
        };
        let t2 = r_c * t_ivc;
        let p2 = i.intake_pressure_pa * (v_ivc / v3).powf(i.compression_exponent);
        let p3 = p2 * (t2 + dt_comb) / t2;
        let trapped_pa = DEACTIVATED_TRAPPED_PRESSURE_FACTOR * i.intake_pressure_pa;
        Ok(Self { geometry, inputs, wiebe, v_ivc, v3, p3, theta_c, t_ivc, t_residual, dt_comb, trapped_pa, v_max })
    }

    /// The cylinder's slider crank.
    pub fn geometry(&self) -> &SliderCrank {
        &self.geometry
    }

    /// The inputs it was built from.
    pub fn inputs(&self) -> &CylinderInputs {
        &self.inputs
    }

    /// The Wiebe curve.
    pub fn wiebe(&self) -> &Wiebe {
        &self.wiebe
    }

    /// The phase at local angle `theta` \[rad\] (wrapped into the cycle).
    pub fn phase(&self, theta: f64) -> Phase {
        let t = crank::wrap_cycle(theta);
        let i = &self.inputs;
        if i.state == CylinderState::Deactivated {
            Phase::Trapped
        } else if t < i.ivc {
            Phase::Intake
        } else if t < i.soc {
            Phase::Compression
        } else if t < i.soc + self.wiebe.duration() {
            Phase::Combustion
        } else if t < i.evo {
            Phase::Expansion
        } else {
            Phase::Exhaust
        }
    }

    /// The phases in cycle order with their start and end angles \[rad\]; together they cover
    /// `[−2π, 2π)`. Each is a smooth piece of the pressure trace.
    pub fn phases(&self) -> Vec<(Phase, f64, f64)> {
        let i = &self.inputs;
        if i.state == CylinderState::Deactivated {
            return vec![(Phase::Trapped, -2.0 * PI, 2.0 * PI)];
        }
        let burn_end = (i.soc + self.wiebe.duration()).min(i.evo);
        vec![
            (Phase::Intake, -2.0 * PI, i.ivc),
            (Phase::Compression, i.ivc, i.soc),
            (Phase::Combustion, i.soc, burn_end),
            (Phase::Expansion, burn_end, i.evo),
            (Phase::Exhaust, i.evo, 2.0 * PI),
        ]
    }

    /// Cylinder pressure \[Pa\] at local angle `theta` \[rad\] (wrapped into the cycle).
    pub fn pressure(&self, theta: f64) -> f64 {
        let t = crank::wrap_cycle(theta);
        let i = &self.inputs;
        let v = self.geometry.volume(t);
        if i.state == CylinderState::Deactivated {
            return self.trapped_pa * (self.v_max / v).powf(i.compression_exponent);
        }
        if t < i.ivc {
            i.intake_pressure_pa
        } else if t < i.evo {
            let p_c = i.intake_pressure_pa * (self.v_ivc / v).powf(i.compression_exponent);
            if t < i.soc {
                return p_c;
            }
            let p_e = self.p3 * (self.v3 / v).powf(i.expansion_exponent);
            let x_b = self.wiebe.fraction(t);
            (1.0 - x_b) * p_c + x_b * p_e
        } else {
            i.exhaust_pressure_pa
        }
    }

    /// Combustion position θ_c = mfb50 − MFB50_opt \[rad\], where V_2 = V_3 = V(θ_c).
    pub fn combustion_position(&self) -> f64 {
        self.theta_c
    }

    /// Temperature at IVC \[K\].
    pub fn ivc_temperature_k(&self) -> f64 {
        self.t_ivc
    }

    /// Residual gas temperature T_r \[K\].
    pub fn residual_temperature_k(&self) -> f64 {
        self.t_residual
    }

    /// Combustion temperature rise ΔT_comb \[K\] (0 unless firing).
    pub fn combustion_temperature_rise_k(&self) -> f64 {
        self.dt_comb
    }

    /// Indicated work per cycle `∮ p dV` \[J\] (net: the pumping loop included), integrated
    /// phase by phase with Gauss–Legendre quadrature, each phase being smooth.
    pub fn indicated_work_j(&self) -> f64 {
        self.phases()
            .iter()
            .map(|&(_, a, b)| {
                // Quadrature nodes are interior, so each phase is evaluated on its own smooth branch.
                integrate(|t| self.pressure(t) * self.geometry.volume_derivative(t), a, b)
            })
            .sum()
    }

    /// Peak pressure \[Pa\] and its angle \[rad\], searched over `\[−π, π\]` (compression and
    /// combustion) on a 0.05° grid and refined by golden section.
    pub fn peak(&self) -> (f64, f64) {
        let step = (0.05f64).to_radians();
        let n = (2.0 * PI / step).round() as usize;
        let (mut best_t, mut best_p) = (0.0, f64::NEG_INFINITY);
        for k in 0..=n {
            let t = -PI + k as f64 * step;
            let p = self.pressure(t);
            if p > best_p {
                (best_t, best_p) = (t, p);
            }
        }
        let (mut lo, mut hi) = (best_t - step, best_t + step);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..60 {
            let a = hi - g * (hi - lo);
            let b = lo + g * (hi - lo);
            if self.pressure(a) >= self.pressure(b) {
                hi = b;
            } else {
                lo = a;
            }
        }
        let t = 0.5 * (lo + hi);
        let p = self.pressure(t);
        if p >= best_p { (p, t) } else { (best_p, best_t) }
    }
}

/// Composite Gauss–Legendre quadrature of a smooth `f` over `\[a, b\]`: 64 panels of 8 nodes.
pub(crate) fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    const PANELS: usize = 64;
    if b <= a {
        return 0.0;
    }
    let (nodes, weights) = gauss_legendre_8();
    let h = (b - a) / PANELS as f64;
    let mut sum = 0.0;
    for k in 0..PANELS {
        let mid = a + (k as f64 + 0.5) * h;
        for (x, w) in nodes.iter().zip(weights) {
            sum += w * f(mid + 0.5 * h * x);
        }
    }
    0.5 * h * sum
}

/// The 8-point Gauss–Legendre rule on `\[−1, 1\]`, computed once by Newton's method on `P₈`.
fn gauss_legendre_8() -> &'static ([f64; 8], [f64; 8]) {
    static RULE: std::sync::OnceLock<([f64; 8], [f64; 8])> = std::sync::OnceLock::new();
    RULE.get_or_init(|| {
        const N: usize = 8;
        let mut nodes = [0.0; N];
        let mut weights = [0.0; N];
        for i in 0..N {
            let mut x = (PI * (i as f64 + 0.75) / (N as f64 + 0.5)).cos();
            let mut derivative = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=N {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    (p0, p1) = (p1, p2);
                }
                derivative = N as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / derivative;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            nodes[i] = x;
            weights[i] = 2.0 / ((1.0 - x * x) * derivative * derivative);
        }
        (nodes, weights)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_rule_is_exact_for_degree_15() {
        // An 8-point rule integrates polynomials up to degree 2·8 − 1 exactly (rounding only).
        let exact = (2f64.powi(16) - 1.0) / 16.0; // ∫₁² x¹⁵ dx
        assert!((integrate(|x| x.powi(15), 1.0, 2.0) - exact).abs() < 1e-12 * exact);
        let (_, w) = gauss_legendre_8();
        assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-14);
    }

    #[test]
    fn efficiency_is_capped_and_linear_rich() {
        assert_eq!(fuel_conversion_efficiency(1.0), 0.95);
        assert_eq!(fuel_conversion_efficiency(2.0), 0.95);
        assert!((fuel_conversion_efficiency(0.9) - 0.95 * 0.88).abs() < 1e-15);
    }
}
