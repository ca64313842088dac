//! Random road excitation: an ISO 8608 road class turned into a longitudinal torque at each
//! tyre's contact, seeded and reproducible.
//!
//! ISO 8608 gives the road's displacement PSD against spatial frequency `n` \[cycles/m\] as
//! `G_d(n) = G_d(n₀) (n/n₀)^−2`, `n₀ = 0.1 cycles/m`, with `G_d(n₀)` the class's geometric
//! mean (A: 16·10⁻⁶ m³, each class four times the one before). With the exponent 2 the
//! road's **slope** `dz/dx` is white: `G_s = (2π n₀)² G_d(n₀)` per cycle/m, and at speed
//! `v` white in time with one-sided PSD `G_s / v` per Hz.
//!
//! **The transfer chosen** (assumed, documented here and in the README): a slope tilts the
//! effective road plane under the tyre, and the wheel load `F_z` then has a longitudinal
//! component `F_z · dz/dx` at the contact, a torque `r₀ F_z dz/dx` about the axle — the
//! first-order slope term of the effective-road-plane description of a tyre rolling over
//! unevenness (Zegelaar 1998, *The dynamic response of tyres to brake torque variations and
//! road unevennesses*, TU Delft; Pacejka 2012, *Tire and Vehicle Dynamics*, ch. 10). The
//! tyre envelopes wavelengths shorter than its contact patch: the slope is averaged over the
//! contact length `a` (a moving average of `a/v` in time, gain `|sinc(π f a / v)|`).
//! Effective rolling-radius variation and vertical-load variation are left out.
//!
//! Each wheel's road is independent: its normal deviates come from a counter-based generator
//! keyed by `(seed, wheel, sample)`, so a record is reproducible and any part of it can be
//! generated alone.

use std::f64::consts::PI;

/// ISO 8608's reference spatial frequency `n₀` \[cycles/m\].
pub const REFERENCE_SPATIAL_FREQUENCY: f64 = 0.1;

/// ISO 8608 road classes, A (very good) to H (very poor).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoadClass {
    /// `G_d(n₀)` = 16·10⁻⁶ m³.
    A,
    /// 64·10⁻⁶ m³.
    B,
    /// 256·10⁻⁶ m³.
    C,
    /// 1024·10⁻⁶ m³.
    D,
    /// 4096·10⁻⁶ m³.
    E,
    /// 16 384·10⁻⁶ m³.
    F,
    /// 65 536·10⁻⁶ m³.
    G,
    /// 262 144·10⁻⁶ m³.
    H,
}

impl RoadClass {
    /// Every class, A first.
    pub const ALL: [RoadClass; 8] = [Self::A, Self::B, Self::C, Self::D, Self::E, Self::F, Self::G, Self::H];

    /// The class's geometric-mean displacement PSD at `n₀`, `G_d(n₀)` \[m³\] (ISO 8608: 16·10⁻⁶
    /// m³ for A, ×4 per class).
    pub fn displacement_psd_m3(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }

    /// The class from its letter (`A` … `H`, either case).
    pub fn from_letter(letter: &str) -> Option<Self> {
        let upper = letter.trim().to_ascii_uppercase();
        Self::ALL.into_iter().find(|c| format!("{c:?}") == upper)
    }

    /// The one-sided PSD of the road's slope `dz/dx` \[1/(cycle/m)\]: `(2π n₀)² G_d(n₀)`.
    pub fn slope_psd(self) -> f64 {
        (2.0 * PI * REFERENCE_SPATIAL_FREQUENCY).powi(2) * self.displacement_psd_m3()
    }
}

/// How the road reaches one tyre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadExcitation {
    /// The road class.
    pub class: RoadClass,
    /// Vehicle speed `v` \[m/s\].
    pub speed_m_s: f64,
    /// Static wheel load `F_z` \[N\].
    pub wheel_load_n: f64,
    /// Rolling radius `r₀` \[m\].
    pub rolling_radius_m: f64,
    /// Contact-patch length `a` \[m\] over which the tyre averages the slope (assumed for a
    /// passenger-car tyre: [`DEFAULT_CONTACT_LENGTH_M`]).
    pub contact_length_m: f64,
}

/// Contact-patch length of a passenger-car tyre \[m\] (assumed: 0.15 m, the order of a
/// 205/55 R16 at its rated load).
pub const DEFAULT_CONTACT_LENGTH_M: f64 = 0.15;

pub use linalg::random::{normal, uniform};

impl RoadExcitation {
    /// The one-sided PSD of the torque at the contact before the contact patch's averaging
    /// \[(N m)²/Hz\]: `(r₀ F_z)² G_s / v`.
    pub fn torque_psd(&self) -> f64 {
        (self.rolling_radius_m * self.wheel_load_n).powi(2) * self.class.slope_psd() / self.speed_m_s
    }

    /// The contact patch's gain at `frequency_hz`: `|sinc(π f a / v)|` (the moving average's
    /// continuous-time response).
    pub fn contact_gain(&self, frequency_hz: f64) -> f64 {
        let x = PI * frequency_hz * self.contact_length_m / self.speed_m_s;
        if x == 0.0 { 1.0 } else { (x.sin() / x).abs() }
    }

    /// The one-sided PSD of the torque [`Self::torque`] synthesises at `sample_rate_hz`, at
    /// `frequency_hz` \[(N m)²/Hz\]: [`Self::torque_psd`] times the squared gain of its
    /// moving average over the contact patch — `W` samples, `|sin(πfW/f_s) / (W sin(πf/f_s))|`
    /// (the sampled counterpart of [`Self::contact_gain`], with `W` rounded as the synthesis
    /// rounds it).
    pub fn synthesised_psd(&self, frequency_hz: f64, sample_rate_hz: f64) -> f64 {
        let w = self.patch_samples(self.speed_m_s, sample_rate_hz) as f64;
        let x = PI * frequency_hz / sample_rate_hz;
        let gain = if x.sin() == 0.0 { 1.0 } else { (w * x).sin() / (w * x.sin()) };
        self.torque_psd() * gain * gain
    }

    /// The contact patch's length in samples at speed `v` (at least one).
    fn patch_samples(&self, v: f64, sample_rate_hz: f64) -> usize {
        ((self.contact_length_m * sample_rate_hz / v).round() as usize).max(1)
    }

    /// `samples` of the torque at the contact \[N m\] at `sample_rate_hz`, for wheel `stream`
    /// of the run `seed`: white slope samples of variance `G_s/v · f_s/2`, averaged over the
    /// contact patch (`round(a f_s / v)` samples, at least one), times `r₀ F_z`.
    ///
    /// # Panics
    /// If speed, load, radius, contact length or the rate is not positive and finite (a
    /// caller's check, see [`RoadExcitation::check`]).
    pub fn torque(&self, sample_rate_hz: f64, samples: usize, seed: u64, stream: u64) -> Vec<f64> {
        self.torque_along(sample_rate_hz, &vec![self.speed_m_s; samples], seed, stream)
    }

    /// As [`Self::torque`] at a speed that changes sample by sample (`speeds_m_s`, each
    /// positive; `self.speed_m_s` is not used): each sample's slope variance and contact-patch
    /// width are those of its own speed (quasi-stationary), from the same deviates, so that a
    /// constant speed gives [`Self::torque`]'s record.
    ///
    /// # Panics
    /// As [`Self::torque`], or if a speed is not positive and finite.
    pub fn torque_along(&self, sample_rate_hz: f64, speeds_m_s: &[f64], seed: u64, stream: u64) -> Vec<f64> {
        self.check().expect("checked road excitation");
        assert!(speeds_m_s.iter().all(|v| v.is_finite() && *v > 0.0), "positive speeds");
        let samples = speeds_m_s.len();
        let widest = speeds_m_s.iter().map(|&v| self.patch_samples(v, sample_rate_hz)).max().unwrap_or(1);
        // Running sums of the deviates: the patch average of any width in O(1).
        let mut prefix = Vec::with_capacity(samples + widest + 1);
        prefix.push(0.0);
        for k in 0..samples + widest {
            let last = *prefix.last().expect("starts with 0");
            prefix.push(last + normal(seed, stream, k as u64));
        }
        speeds_m_s
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let sd = (self.class.slope_psd() / v * sample_rate_hz / 2.0).sqrt();
                let width = self.patch_samples(v, sample_rate_hz);
                self.rolling_radius_m * self.wheel_load_n * sd / width as f64 * (prefix[k + width] - prefix[k])
            })
            .collect()
    }

    /// An error message if a value cannot be used.
    pub fn check(&self) -> Result<(), String> {
        for (name, v) in [
            ("speed [m/s]", self.speed_m_s),
            ("wheel load [N]", self.wheel_load_n),
            ("rolling radius [m]", self.rolling_radius_m),
            ("contact length [m]", self.contact_length_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("road excitation: {name} = {v} must be positive"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_and_letters() {
        assert_eq!(RoadClass::A.displacement_psd_m3(), 16e-6);
        assert_eq!(RoadClass::D.displacement_psd_m3(), 1024e-6);
        assert_eq!(RoadClass::H.displacement_psd_m3(), 262_144e-6);
        assert_eq!(RoadClass::from_letter("b"), Some(RoadClass::B));
        assert_eq!(RoadClass::from_letter("Z"), None);
    }

    /// The generator's deviates have mean 0 and variance 1 (to 4 standard errors over 10⁵),
    /// and differ between streams and seeds.
    #[test]
    fn normal_deviates_are_standard_and_keyed() {
        let n = 100_000;
        let x: Vec<f64> = (0..n).map(|i| normal(7, 0, i)).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 4.0 / (n as f64).sqrt() && (var - 1.0).abs() < 4.0 * (2.0 / n as f64).sqrt());
        assert_ne!(normal(7, 0, 5), normal(7, 1, 5));
        assert_ne!(normal(7, 0, 5), normal(8, 0, 5));
        assert_eq!(normal(7, 3, 5), normal(7, 3, 5));
    }
}
