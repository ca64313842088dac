//! # crank — slider-crank kinematics, crank torque, firing phasing and engine orders
//!
//! The piston of a cylinder with crank radius `R`, con-rod length `l` and piston area `A_p`
//! travels, from TDC, `x(θ) = R(1 − cos θ) + l − √(l² − R² sin² θ)` (MODEL.md §2; the
//! thesis's (B.5) has a typo under the root). Its volume is `V(θ) = V_cl + A_p x(θ)` and
//! the torque lever is `dx/dθ = R sin(θ + β)/cos β` with `sin β = (R/l) sin θ` (the
//! thesis's (3.24) lost its parentheses). The gas torque of a pressure `p` against the
//! crankcase pressure `p_cc` is
//!
//! ```text
//! T_g(θ) = (p(θ) − p_cc) · A_p · dx/dθ,
//! ```
//!
//! and the reciprocating-inertia torque of an oscillating mass `m_rec` at constant speed `ω`
//! is `T_in = −m_rec ω² x''(θ) x'(θ)` — proportional to ω², so its harmonics are computed
//! once per unit ω² and scaled.
//!
//! Angles are in radians inside; `θ = 0` is the cylinder's firing TDC and one four-stroke
//! cycle is `θ ∈ [−2π, 2π)` (MODEL.md §1). [`CycleGrid`] samples a cycle and
//! [`CycleGrid::harmonics`] decomposes a periodic signal into half orders of crank speed:
//! `T(φ) = F₀ + Σₙ Re(Fₙ e^{i n φ/2})`, so half order `n` has frequency `n·Ω/2`.
//!
//! ```
//! use crank::SliderCrank;
//! // Audi A4 2.0 TDI (thesis Table 5.7): 81 mm bore, 95.5 mm stroke, ε = 16.5, l = 144 mm (assumed).
//! let g = SliderCrank::from_bore_stroke(0.081, 0.0955, 0.144, 16.5)?;
//! assert!((g.displacement_m3() * 4.0 - 1968e-6).abs() < 1e-6); // 1968 cm³ for four cylinders
//! assert!((g.volume(0.0) - g.clearance_volume_m3()).abs() < 1e-15);
//! # Ok::<(), crank::Error>(())
//! ```

use rustfft::FftPlanner;
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;

pub use rustfft::num_complex::Complex64 as C64;

/// Errors of the crank geometry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A length, area or volume is not positive (or not finite).
    #[error("{field} = {value}: it must be a positive, finite number")]
    NotPositive {
        /// The field.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// The con-rod is not longer than the crank radius: the mechanism cannot turn.
    #[error("con-rod length {rod_m} m must exceed the crank radius {radius_m} m")]
    RodTooShort {
        /// Con-rod length.
        rod_m: f64,
        /// Crank radius.
        radius_m: f64,
    },
    /// The compression ratio is not above 1.
    #[error("compression ratio {value} must be greater than 1")]
    CompressionRatio {
        /// The value found.
        value: f64,
    },
}

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

fn positive(field: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 { Ok(value) } else { Err(Error::NotPositive { field, value }) }
}

/// The slider-crank geometry of one cylinder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliderCrank {
    crank_radius_m: f64,
    rod_length_m: f64,
    piston_area_m2: f64,
    clearance_volume_m3: f64,
}

impl SliderCrank {
    /// From crank radius, con-rod length, piston area and clearance volume (the form of the
    /// thesis's Table 5.4).
    pub fn new(crank_radius_m: f64, rod_length_m: f64, piston_area_m2: f64, clearance_volume_m3: f64) -> Result<Self> {
        positive("crank_radius_m", crank_radius_m)?;
        positive("rod_length_m", rod_length_m)?;
        positive("piston_area_m2", piston_area_m2)?;
        positive("clearance_volume_m3", clearance_volume_m3)?;
        if rod_length_m <= crank_radius_m {
            return Err(Error::RodTooShort { rod_m: rod_length_m, radius_m: crank_radius_m });
        }
        Ok(Self { crank_radius_m, rod_length_m, piston_area_m2, clearance_volume_m3 })
    }

    /// From bore, stroke, con-rod length and compression ratio `ε = V_max/V_min` (the form
    /// of the thesis's Tables 5.7, 6.1, 6.2).
    pub fn from_bore_stroke(bore_m: f64, stroke_m: f64, rod_length_m: f64, compression_ratio: f64) -> Result<Self> {
        positive("bore_m", bore_m)?;
        positive("stroke_m", stroke_m)?;
        if !(compression_ratio.is_finite() && compression_ratio > 1.0) {
            return Err(Error::CompressionRatio { value: compression_ratio });
        }
        let area = PI * bore_m * bore_m / 4.0;
        let vd = area * stroke_m;
        Self::new(stroke_m / 2.0, rod_length_m, area, vd / (compression_ratio - 1.0))
    }

    /// Crank radius `R` (half the stroke) \[m\].
    pub fn crank_radius_m(&self) -> f64 {
        self.crank_radius_m
    }

    /// Con-rod length `l` \[m\].
    pub fn rod_length_m(&self) -> f64 {
        self.rod_length_m
    }

    /// Piston area `A_p` \[m²\].
    pub fn piston_area_m2(&self) -> f64 {
        self.piston_area_m2
    }

    /// Clearance volume `V_cl` \[m³\].
    pub fn clearance_volume_m3(&self) -> f64 {
        self.clearance_volume_m3
    }

    /// Displaced volume of one cylinder `V_d = 2 R A_p` \[m³\].
    pub fn displacement_m3(&self) -> f64 {
        2.0 * self.crank_radius_m * self.piston_area_m2
    }

    /// Compression ratio `ε = (V_cl + V_d)/V_cl`.
    pub fn compression_ratio(&self) -> f64 {
        (self.clearance_volume_m3 + self.displacement_m3()) / self.clearance_volume_m3
    }

    /// A copy with another compression ratio, the stroke and bore kept (the clearance volume
    /// changes), as in the thesis's Figs. 6.11–6.12.
    pub fn with_compression_ratio(&self, compression_ratio: f64) -> Result<Self> {
        if !(compression_ratio.is_finite() && compression_ratio > 1.0) {
            return Err(Error::CompressionRatio { value: compression_ratio });
        }
        Self::new(
            self.crank_radius_m,
            self.rod_length_m,
            self.piston_area_m2,
            self.displacement_m3() / (compression_ratio - 1.0),
        )
    }

    fn root(&self, theta: f64) -> f64 {
        let (l, r) = (self.rod_length_m, self.crank_radius_m);
        (l * l - r * r * theta.sin().powi(2)).sqrt()
    }

    /// Piston travel from TDC `x(θ)` \[m\].
    pub fn piston_travel(&self, theta: f64) -> f64 {
        let (l, r) = (self.rod_length_m, self.crank_radius_m);
        r * (1.0 - theta.cos()) + l - self.root(theta)
    }

    /// `dx/dθ = R sin θ + R² sin θ cos θ / √(l² − R² sin² θ) = R sin(θ + β)/cos β` \[m/rad\]:
    /// the torque lever of the piston force.
    pub fn torque_lever(&self, theta: f64) -> f64 {
        let r = self.crank_radius_m;
        let (s, c) = theta.sin_cos();
        r * s + r * r * s * c / self.root(theta)
    }

    /// `d²x/dθ²` \[m/rad²\].
    pub fn travel_second_derivative(&self, theta: f64) -> f64 {
        let r = self.crank_radius_m;
        let (s, c) = theta.sin_cos();
        let q = self.root(theta);
        r * c + r * r * (2.0 * theta).cos() / q + r.powi(4) * s * s * c * c / q.powi(3)
    }

    /// Con-rod angle `β` with `sin β = (R/l) sin θ` \[rad\].
    pub fn rod_angle(&self, theta: f64) -> f64 {
        (self.crank_radius_m / self.rod_length_m * theta.sin()).asin()
    }

    /// Cylinder volume `V(θ) = V_cl + A_p x(θ)` \[m³\].
    pub fn volume(&self, theta: f64) -> f64 {
        self.clearance_volume_m3 + self.piston_area_m2 * self.piston_travel(theta)
    }

    /// `dV/dθ` \[m³/rad\].
    pub fn volume_derivative(&self, theta: f64) -> f64 {
        self.piston_area_m2 * self.torque_lever(theta)
    }

    /// Gas torque `(p − p_cc) A_p dx/dθ` \[N m\] of cylinder pressure `p` against crankcase
    /// pressure `p_cc` \[Pa\].
    pub fn gas_torque(&self, theta: f64, pressure_pa: f64, crankcase_pressure_pa: f64) -> f64 {
        (pressure_pa - crankcase_pressure_pa) * self.volume_derivative(theta)
    }

    /// Reciprocating-inertia torque per unit ω² \[N m s²/rad²\] of an oscillating mass
    /// `m_rec` \[kg\] at constant crank speed: `−m_rec x''(θ) x'(θ)`.
    pub fn inertia_torque_per_omega2(&self, theta: f64, reciprocating_mass_kg: f64) -> f64 {
        -reciprocating_mass_kg * self.travel_second_derivative(theta) * self.torque_lever(theta)
    }
}

/// Wraps an angle into one four-stroke cycle, `[−2π, 2π)`.
pub fn wrap_cycle(theta: f64) -> f64 {
    (theta + 2.0 * PI).rem_euclid(4.0 * PI) - 2.0 * PI
}

/// Crank-angle offset of the cylinder at position `k` (0-based) of the firing order of an
/// even-firing engine with `n` cylinders: it fires `k · 4π/n` after the first \[rad\].
pub fn firing_offset(k: usize, n: usize) -> f64 {
    assert!(n > 0 && k < n, "position in the firing order out of range");
    k as f64 * 4.0 * PI / n as f64
}

/// Default firing orders (cylinders numbered from 1 along the crankshaft). 1-3-4-2 for four
/// cylinders (MODEL.md §4); the others are common production orders (assumed); counts
/// without a common order fire odd then even throws.
pub fn default_firing_order(cylinders: usize) -> Vec<usize> {
    match cylinders {
        1 => vec![1],
        2 => vec![1, 2],
        3 => vec![1, 3, 2],
        4 => vec![1, 3, 4, 2],
        5 => vec![1, 2, 4, 5, 3],
        6 => vec![1, 5, 3, 6, 2, 4],
        8 => vec![1, 5, 4, 8, 6, 3, 7, 2],
        10 => vec![1, 6, 5, 10, 2, 7, 3, 8, 4, 9],
        12 => vec![1, 7, 5, 11, 3, 9, 6, 12, 2, 8, 4, 10],
        n => (1..=n).step_by(2).chain((2..=n).step_by(2)).collect(),
    }
}

/// Engine-order frequency `rpm · n / 120` \[Hz\] of half order `n` (thesis (2.1): with `n` the
/// number of active, evenly spaced cylinders it is the firing frequency).
pub fn engine_order_frequency_hz(speed_rpm: f64, half_order: f64) -> f64 {
    speed_rpm * half_order / 120.0
}

/// A uniform sampling of one four-stroke cycle of the first cylinder's crank angle,
/// `φᵢ = −2π + i·4π/N`, with an FFT plan for its harmonics.
pub struct CycleGrid {
    angles: Vec<f64>,
    fft: std::sync::Arc<dyn rustfft::Fft<f64>>,
}

impl std::fmt::Debug for CycleGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CycleGrid").field("samples", &self.angles.len()).finish()
    }
}

impl Clone for CycleGrid {
    fn clone(&self) -> Self {
        Self { angles: self.angles.clone(), fft: self.fft.clone() }
    }
}

impl CycleGrid {
    /// `samples` points per 720° (e.g. 1440 for 0.5°).
    ///
    /// # Panics
    /// If `samples < 2`.
    pub fn new(samples: usize) -> Self {
        assert!(samples >= 2, "a cycle needs at least two samples");
        let step = 4.0 * PI / samples as f64;
        let angles = (0..samples).map(|i| -2.0 * PI + i as f64 * step).collect();
        let fft = FftPlanner::new().plan_fft_forward(samples);
        Self { angles, fft }
    }

    /// The sample angles \[rad\].
    pub fn angles(&self) -> &[f64] {
        &self.angles
    }

    /// Number of samples per cycle.
    pub fn len(&self) -> usize {
        self.angles.len()
    }

    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.angles.is_empty()
    }

    /// Half-order harmonics `F₀ … F_{N/2}` of a signal sampled on this grid, such that
    /// `T(φ) = F₀ + Σ_{n≥1} Re(Fₙ e^{i n φ/2})` (φ measured from the first cylinder's firing
    /// TDC); `|Fₙ|` is the amplitude of half order `n` (engine order `n/2`). The Nyquist bin
    /// `n = N/2` is halved as usual.
    ///
    /// # Panics
    /// If `signal.len() != self.len()`.
    pub fn harmonics(&self, signal: &[f64]) -> Vec<C64> {
        let n = self.len();
        assert_eq!(signal.len(), n, "signal must be sampled on this grid");
        let mut buf: Vec<Complex64> = signal.iter().map(|&x| Complex64::new(x, 0.0)).collect();
        self.fft.process(&mut buf);
        let phi0 = self.angles[0];
        (0..=n / 2)
            .map(|k| {
                let scale = if k == 0 || (n % 2 == 0 && k == n / 2) { 1.0 } else { 2.0 } / n as f64;
                // Shift the reference from φ₀ to φ = 0: multiply by e^{−i k φ₀/2}.
                buf[k] * Complex64::from_polar(scale, -(k as f64) * phi0 / 2.0)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn a4() -> SliderCrank {
        SliderCrank::from_bore_stroke(0.081, 0.0955, 0.144, 16.5).unwrap()
    }

    #[test]
    fn lever_is_the_derivative_of_travel_and_matches_the_rod_angle_form() {
        let g = a4();
        let h = 1e-6;
        for i in 0..72 {
            let t = -2.0 * PI + i as f64 * 0.1745;
            let fd = (g.piston_travel(t + h) - g.piston_travel(t - h)) / (2.0 * h);
            // Central difference: error ~ h² x''' ≈ 1e-12·R; rounding ~ ε·R/h ≈ 1e-11.
            assert!((fd - g.torque_lever(t)).abs() < 1e-9);
            let beta = g.rod_angle(t);
            assert!((g.torque_lever(t) - g.crank_radius_m() * (t + beta).sin() / beta.cos()).abs() < 1e-14);
            let fd2 = (g.torque_lever(t + h) - g.torque_lever(t - h)) / (2.0 * h);
            assert!((fd2 - g.travel_second_derivative(t)).abs() < 1e-8);
        }
    }

    #[test]
    fn volumes_and_ratio() {
        let g = a4();
        assert!((g.compression_ratio() - 16.5).abs() < 1e-12);
        assert!((g.volume(PI) - g.clearance_volume_m3() - g.displacement_m3()).abs() < 1e-15);
        let g2 = g.with_compression_ratio(18.15).unwrap();
        assert!((g2.compression_ratio() - 18.15).abs() < 1e-12);
        assert!(matches!(SliderCrank::new(0.05, 0.04, 1e-3, 1e-5), Err(Error::RodTooShort { .. })));
        assert!(matches!(SliderCrank::from_bore_stroke(0.08, 0.09, 0.14, 1.0), Err(Error::CompressionRatio { .. })));
        assert!(matches!(SliderCrank::new(f64::NAN, 0.14, 1e-3, 1e-5), Err(Error::NotPositive { .. })));
    }

    #[test]
    fn harmonics_of_a_known_signal_match_a_naive_dft() {
        let grid = CycleGrid::new(1440);
        // T(φ) = 3 + 2 cos(2φ − 0.4) + 0.5 cos(φ/2 + 1): half orders 4 and 1.
        let sig: Vec<f64> =
            grid.angles().iter().map(|&p| 3.0 + 2.0 * (2.0 * p - 0.4).cos() + 0.5 * (0.5 * p + 1.0).cos()).collect();
        let h = grid.harmonics(&sig);
        assert!((h[0].re - 3.0).abs() < 1e-12);
        assert!((h[4] - Complex64::from_polar(2.0, -0.4)).norm() < 1e-12);
        assert!((h[1] - Complex64::from_polar(0.5, 1.0)).norm() < 1e-12);
        // Naive DFT control for the FFT path, on an arbitrary signal.
        let sig: Vec<f64> = grid.angles().iter().map(|&p| (p * p).sin() + p.cos().powi(3)).collect();
        let h = grid.harmonics(&sig);
        for k in [0usize, 1, 3, 17, 200] {
            let naive: Complex64 = grid
                .angles()
                .iter()
                .zip(&sig)
                .map(|(&p, &x)| Complex64::from_polar(x, -(k as f64) * p / 2.0))
                .sum::<Complex64>()
                * (if k == 0 { 1.0 } else { 2.0 } / 1440.0);
            assert!((naive - h[k]).norm() < 1e-10, "bin {k}");
        }
    }

    #[test]
    fn example_2_1_firing_frequencies() {
        // Thesis Example 2.1: 8 cylinders at 1200 rpm → 80 Hz; 4 of 8 active → 40 Hz.
        assert_eq!(engine_order_frequency_hz(1200.0, 8.0), 80.0);
        assert_eq!(engine_order_frequency_hz(1200.0, 4.0), 40.0);
    }

    #[test]
    fn firing_orders_are_permutations() {
        for n in 1..=16 {
            let mut o = default_firing_order(n);
            assert_eq!(o[0], 1);
            o.sort();
            assert_eq!(o, (1..=n).collect::<Vec<_>>());
        }
        assert!((wrap_cycle(2.0 * PI) + 2.0 * PI).abs() < 1e-15);
        assert!((firing_offset(2, 4) - 2.0 * PI).abs() < 1e-15);
    }
}
