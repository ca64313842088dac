//! Second-order IIR sections (biquads) at the sensor rate, from the bilinear transform with
//! pre-warping (R. Bristow-Johnson, *Cookbook formulae for audio EQ biquad filter
//! coefficients*, the "Audio EQ Cookbook"): low-pass, high-pass, band-pass and notch, and
//! Butterworth cascades of them. What a monitor runs in an ECU, and what a calibration table
//! hands it.

use crate::{Error, Result};
use std::f64::consts::PI;

/// One section `H(z) = (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`, run in transposed
/// direct form II.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Biquad {
    /// Numerator `b0, b1, b2`.
    pub b: [f64; 3],
    /// Denominator `a1, a2` (`a0` normalised to 1).
    pub a: [f64; 2],
}

/// The kinds of section the cookbook gives.
#[derive(Clone, Copy)]
enum Kind {
    LowPass,
    HighPass,
    BandPass,
    Notch,
}

impl Biquad {
    fn design(kind: Kind, frequency_hz: f64, q: f64, sample_rate_hz: f64) -> Result<Self> {
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(Error::Parameter { name: "sample rate [Hz]", value: sample_rate_hz, expected: "positive" });
        }
        if !(frequency_hz.is_finite() && frequency_hz > 0.0 && frequency_hz < 0.5 * sample_rate_hz) {
            return Err(Error::Parameter {
                name: "filter frequency [Hz]",
                value: frequency_hz,
                expected: "between 0 and the Nyquist frequency",
            });
        }
        if !(q.is_finite() && q > 0.0) {
            return Err(Error::Parameter { name: "filter Q", value: q, expected: "positive" });
        }
        let w0 = 2.0 * PI * frequency_hz / sample_rate_hz;
        let (cos, alpha) = (w0.cos(), w0.sin() / (2.0 * q));
        let b = match kind {
            Kind::LowPass => [(1.0 - cos) / 2.0, 1.0 - cos, (1.0 - cos) / 2.0],
            Kind::HighPass => [(1.0 + cos) / 2.0, -(1.0 + cos), (1.0 + cos) / 2.0],
            Kind::BandPass => [alpha, 0.0, -alpha],
            Kind::Notch => [1.0, -2.0 * cos, 1.0],
        };
        let a0 = 1.0 + alpha;
        Ok(Self { b: b.map(|v| v / a0), a: [-2.0 * cos / a0, (1.0 - alpha) / a0] })
    }

    /// Low-pass at `frequency_hz` with quality `q` (`1/√2`: Butterworth).
    pub fn low_pass(frequency_hz: f64, q: f64, sample_rate_hz: f64) -> Result<Self> {
        Self::design(Kind::LowPass, frequency_hz, q, sample_rate_hz)
    }

    /// High-pass at `frequency_hz` with quality `q`.
    pub fn high_pass(frequency_hz: f64, q: f64, sample_rate_hz: f64) -> Result<Self> {
        Self::design(Kind::HighPass, frequency_hz, q, sample_rate_hz)
    }

    /// Band-pass around `frequency_hz` (0 dB peak gain), bandwidth `frequency_hz / q`.
    pub fn band_pass(frequency_hz: f64, q: f64, sample_rate_hz: f64) -> Result<Self> {
        Self::design(Kind::BandPass, frequency_hz, q, sample_rate_hz)
    }

    /// Notch at `frequency_hz`, −3 dB bandwidth `frequency_hz / q`.
    pub fn notch(frequency_hz: f64, q: f64, sample_rate_hz: f64) -> Result<Self> {
        Self::design(Kind::Notch, frequency_hz, q, sample_rate_hz)
    }

    /// The complex response at `frequency_hz`.
    pub fn response(&self, frequency_hz: f64, sample_rate_hz: f64) -> rustfft::num_complex::Complex64 {
        let z1 = rustfft::num_complex::Complex64::from_polar(1.0, -2.0 * PI * frequency_hz / sample_rate_hz);
        let z2 = z1 * z1;
        (self.b[0] + self.b[1] * z1 + self.b[2] * z2) / (1.0 + self.a[0] * z1 + self.a[1] * z2)
    }
}

/// Sections in series, each with its state.
#[derive(Debug, Clone, PartialEq)]
pub struct Cascade {
    sections: Vec<Biquad>,
    state: Vec<[f64; 2]>,
}

/// Q of the two sections of a fourth-order Butterworth filter: `1 / (2 cos(π/8))` and
/// `1 / (2 cos(3π/8))` (the poles at ±22.5° and ±67.5° from the negative real axis).
pub const BUTTERWORTH_4_Q: [f64; 2] = [0.541_196_100_146_197, 1.306_562_964_876_376_6];

impl Cascade {
    /// `sections` in series, at rest.
    pub fn new(sections: Vec<Biquad>) -> Self {
        let state = vec![[0.0; 2]; sections.len()];
        Self { sections, state }
    }

    /// A fourth-order Butterworth high-pass at `low_hz` and low-pass at `high_hz` in
    /// series: a band-pass flat inside `low_hz … high_hz`, 24 dB per octave outside.
    pub fn butterworth_band(low_hz: f64, high_hz: f64, sample_rate_hz: f64) -> Result<Self> {
        if low_hz.is_nan() || high_hz.is_nan() || low_hz >= high_hz {
            return Err(Error::Parameter { name: "band [Hz]", value: low_hz, expected: "below the band's upper edge" });
        }
        let mut sections = Vec::with_capacity(4);
        for q in BUTTERWORTH_4_Q {
            sections.push(Biquad::high_pass(low_hz, q, sample_rate_hz)?);
        }
        for q in BUTTERWORTH_4_Q {
            sections.push(Biquad::low_pass(high_hz, q, sample_rate_hz)?);
        }
        Ok(Self::new(sections))
    }

    /// The sections.
    pub fn sections(&self) -> &[Biquad] {
        &self.sections
    }

    /// Replaces section `index`'s coefficients, keeping its state (a filter scheduled on an
    /// operating point: the notch that follows an engine order).
    ///
    /// # Panics
    /// If `index` is not a section.
    pub fn set_section(&mut self, index: usize, section: Biquad) {
        self.sections[index] = section;
    }

    /// One sample through every section.
    pub fn step(&mut self, x: f64) -> f64 {
        let mut v = x;
        for (s, z) in self.sections.iter().zip(&mut self.state) {
            let y = s.b[0] * v + z[0];
            z[0] = s.b[1] * v - s.a[0] * y + z[1];
            z[1] = s.b[2] * v - s.a[1] * y;
            v = y;
        }
        v
    }

    /// `x` through the cascade, from its current state.
    pub fn filter(&mut self, x: &[f64]) -> Vec<f64> {
        x.iter().map(|&v| self.step(v)).collect()
    }

    /// The complex response at `frequency_hz`.
    pub fn response(&self, frequency_hz: f64, sample_rate_hz: f64) -> rustfft::num_complex::Complex64 {
        self.sections.iter().map(|s| s.response(frequency_hz, sample_rate_hz)).product()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cookbook's defining properties: a notch is 0 at its frequency and 1 at DC and
    /// Nyquist; a band-pass peaks at 1 on its centre; a Butterworth low-pass is −3 dB at its
    /// corner; the fourth-order band is the bilinear Butterworth's closed form; a sinusoid
    /// through the running filter comes out with the response's gain.
    #[test]
    fn sections_have_their_defining_responses() {
        let fs = 200.0;
        let n = Biquad::notch(46.0, 5.0, fs).unwrap();
        assert!(n.response(46.0, fs).norm() < 1e-12);
        assert!((n.response(0.0, fs).norm() - 1.0).abs() < 1e-12 && (n.response(100.0, fs).norm() - 1.0).abs() < 1e-12);
        let b = Biquad::band_pass(46.0, 3.0, fs).unwrap();
        assert!((b.response(46.0, fs).norm() - 1.0).abs() < 1e-12);
        let l = Biquad::low_pass(30.0, std::f64::consts::FRAC_1_SQRT_2, fs).unwrap();
        assert!((l.response(30.0, fs).norm() - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        // The bilinear fourth-order Butterworth band in closed form: with the warped
        // frequency `t(f) = tan(π f / f_s)`, `|H|² = 1/(1 + (t(f_lo)/t(f))⁸) · 1/(1 + (t(f)/t(f_hi))⁸)`.
        let band = Cascade::butterworth_band(30.0, 70.0, fs).unwrap();
        let t = |f: f64| (PI * f / fs).tan();
        for f in [5.0, 15.0, 30.0, 45.0, 70.0, 90.0] {
            let exact = (1.0 / (1.0 + (t(30.0) / t(f)).powi(8)) / (1.0 + (t(f) / t(70.0)).powi(8))).sqrt();
            assert!((band.response(f, fs).norm() - exact).abs() < 1e-12, "{f} Hz");
        }
        let mut running = band.clone();
        let x: Vec<f64> = (0..4000).map(|i| (2.0 * PI * 20.0 * i as f64 / fs).sin()).collect();
        let y = running.filter(&x);
        let peak = y[2000..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((peak - band.response(20.0, fs).norm()).abs() < 1e-3, "{peak}");
        assert!(Biquad::notch(120.0, 5.0, fs).is_err() && Biquad::notch(46.0, 0.0, fs).is_err());
        assert!(Cascade::butterworth_band(70.0, 30.0, fs).is_err());
    }
}
