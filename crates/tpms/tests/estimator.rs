//! Hidden truth for the AR(2) resonance estimator: processes with known poles.

use tpms::{EstimatorOptions, estimate_resonance, pole};

/// Deterministic pseudo-random numbers, uniform in [−½, ½) (test data only).
struct Noise(u64);
impl Noise {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

const FS: f64 = 200.0;

/// An AR(2) process whose poles are a mode of `f(t)` Hz and damping `zeta`, `seconds` long.
fn process(f: impl Fn(f64) -> f64, zeta: f64, seconds: f64, seed: u64) -> Vec<f64> {
    let mut noise = Noise(seed);
    let n = (seconds * FS) as usize;
    let mut y = vec![0.0, 0.0];
    for k in 2..n {
        let (r, theta) = pole(f(k as f64 / FS), zeta, FS);
        let (a1, a2) = (2.0 * r * theta.cos(), -r * r);
        y.push(a1 * y[k - 1] + a2 * y[k - 2] + noise.next());
    }
    y
}

fn stationary(f0: f64, seconds: f64, seed: u64) -> tpms::Estimate {
    let y = process(|_| f0, 0.05, seconds, seed);
    let options = EstimatorOptions { forgetting: 1.0, ..Default::default() };
    estimate_resonance(&y, FS, &options).unwrap().pop().unwrap()
}

/// The band-pass biases the absolute value (measured +0.38 Hz at 45 Hz: the documented
/// property of `EstimatorOptions::band_hz`; asserted below 1 Hz) but not a change: a 2 Hz
/// drop (a 20 % loss on the `-tyres` presets) reads 2 Hz within three standard errors of the
/// difference (measured 0.003 Hz off, σ ≈ 0.065 Hz).
#[test]
fn the_band_biases_the_value_but_a_drop_reads_true() {
    let (high, low) = (stationary(45.0, 120.0, 1), stationary(43.0, 120.0, 1));
    let (fh, fl) = (high.frequency_hz.unwrap(), low.frequency_hz.unwrap());
    assert!((fh - 45.0).abs() < 1.0 && (fl - 43.0).abs() < 1.0, "{fh} {fl}");
    let sigma = high.frequency_std_hz.unwrap().hypot(low.frequency_std_hz.unwrap());
    assert!(((fh - fl) - 2.0).abs() <= 3.0 * sigma, "drop {} ± {sigma}", fh - fl);
    assert!(high.quality > 0.5 && high.damping_ratio.unwrap() > 0.0);
}

/// The reported standard error is the estimate's scatter: over 20 independent 60 s runs the
/// final estimates' standard deviation lies within 0.6 … 1.6 of the mean reported error
/// (20 samples put the standard deviation's own relative error near 16 %).
#[test]
fn the_reported_error_is_the_scatter() {
    let runs: Vec<tpms::Estimate> = (0..20).map(|seed| stationary(45.0, 60.0, 100 + seed)).collect();
    let f: Vec<f64> = runs.iter().map(|e| e.frequency_hz.unwrap()).collect();
    let mean = f.iter().sum::<f64>() / f.len() as f64;
    let sd = (f.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (f.len() - 1) as f64).sqrt();
    let reported = runs.iter().map(|e| e.frequency_std_hz.unwrap()).sum::<f64>() / runs.len() as f64;
    assert!((0.6..1.6).contains(&(sd / reported)), "scatter {sd} against reported {reported}");
}

/// With forgetting the estimate follows a loss: the resonance steps 45 → 43 Hz at 60 s;
/// 60 s later (30 windows, λ^30 ≈ 4 % of the old data's weight left) the estimate is within
/// 0.3 Hz of the stationary 43 Hz estimate, and before the step within 0.3 Hz of the 45 Hz
/// one (an estimate's standard error is ≈ 0.1 Hz at λ = 0.9).
#[test]
fn forgetting_follows_a_step() {
    let y = process(|t| if t < 60.0 { 45.0 } else { 43.0 }, 0.05, 120.0, 7);
    let est = estimate_resonance(&y, FS, &EstimatorOptions::default()).unwrap();
    let at = |t: f64| est.iter().rfind(|e| e.time_s <= t).unwrap().frequency_hz.unwrap();
    let (before, after) =
        (stationary(45.0, 120.0, 1).frequency_hz.unwrap(), stationary(43.0, 120.0, 1).frequency_hz.unwrap());
    assert!((at(59.9) - before).abs() < 0.3, "{} vs {before}", at(59.9));
    assert!((at(120.0) - after).abs() < 0.3, "{} vs {after}", at(120.0));
}

/// White noise has no resonance in the band the AR(2) could lock onto with quality: its
/// quality stays low.
#[test]
fn white_noise_has_low_quality() {
    let mut noise = Noise(3);
    let y: Vec<f64> = (0..12_000).map(|_| noise.next()).collect();
    let est = estimate_resonance(&y, FS, &EstimatorOptions::default()).unwrap();
    let q = est.last().unwrap().quality;
    let resonant = stationary(45.0, 60.0, 3).quality;
    assert!(q < 0.8 * resonant, "white {q} vs resonant {resonant}");
}

#[test]
fn unusable_inputs_are_refused() {
    let y = process(|_| 45.0, 0.05, 10.0, 1);
    let err = |o: EstimatorOptions, y: &[f64]| estimate_resonance(y, FS, &o).unwrap_err().to_string();
    assert!(err(EstimatorOptions { forgetting: 0.0, ..Default::default() }, &y).contains("forgetting"));
    assert!(err(EstimatorOptions { window_s: 0.01, ..Default::default() }, &y).contains("8 samples"));
    assert!(err(EstimatorOptions { band_hz: [60.0, 40.0], ..Default::default() }, &y).contains("band"));
    assert!(err(EstimatorOptions { band_hz: [20.0, 120.0], ..Default::default() }, &y).contains("Nyquist"));
    assert!(err(EstimatorOptions::default(), &y[..300]).contains("300 samples"));
    let mut nan = y.clone();
    nan[500] = f64::NAN;
    assert!(err(EstimatorOptions::default(), &nan).contains("NaN"));
}

/// The estimator's limit computed from the spectrum (`expected_resonance`) is what it reads
/// on a record: on the 45 Hz, ζ = 0.05 AR(2) process (PSD `1/|1 − a₁e^{−iω} − a₂e^{−2iω}|²`)
/// the default band's documented +0.38 Hz bias is predicted, and the mean of 20 independent
/// 60 s estimates lies within three standard errors of the mean (σ/√20, σ their scatter) of
/// the prediction — at 45 and at 43 Hz, and in a narrow band (30 … 70 Hz, a larger bias).
#[test]
fn the_estimators_limit_is_predicted_by_the_spectrum() {
    for (f0, band) in [(45.0, [20.0, 90.0]), (43.0, [20.0, 90.0]), (45.0, [30.0, 70.0])] {
        let (r, theta) = pole(f0, 0.05, FS);
        let (a1, a2) = (2.0 * r * theta.cos(), -r * r);
        let psd = |f: f64| {
            let w = 2.0 * std::f64::consts::PI * f / FS;
            let re = 1.0 - a1 * w.cos() - a2 * (2.0 * w).cos();
            let im = a1 * w.sin() + a2 * (2.0 * w).sin();
            1.0 / (re * re + im * im)
        };
        let (expected, zeta) = tpms::expected_resonance(psd, FS, band).unwrap().unwrap();
        let options = EstimatorOptions { forgetting: 1.0, band_hz: band, ..Default::default() };
        let f: Vec<f64> = (0..20)
            .map(|seed| {
                let y = process(|_| f0, 0.05, 60.0, 200 + seed);
                estimate_resonance(&y, FS, &options).unwrap().pop().unwrap().frequency_hz.unwrap()
            })
            .collect();
        let mean = f.iter().sum::<f64>() / f.len() as f64;
        let sd = (f.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (f.len() - 1) as f64).sqrt();
        let standard_error = sd / (f.len() as f64).sqrt();
        assert!(
            (mean - expected).abs() <= 3.0 * standard_error,
            "{f0} Hz in {band:?}: read {mean} ± {standard_error}, predicted {expected}"
        );
        assert!(expected - f0 > 0.2 && zeta > 0.0 && zeta < 0.05, "{f0}: {expected}, ζ {zeta}");
        eprintln!("{f0} Hz {band:?}: predicted {expected:.4} (ζ {zeta:.4}), read {mean:.4} ± {standard_error:.4}");
    }
    // A spectrum that cannot be one is refused, not turned into a number.
    for bad in [-1.0, 0.0, f64::NAN] {
        assert!(tpms::expected_resonance(|_| bad, FS, [20.0, 90.0]).is_err(), "{bad}");
    }
}
