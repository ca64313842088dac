//! Welch against `scipy.signal.welch` and against invariants (a sinusoid's amplitude, a white
//! noise's level, Parseval), the FFT path against a naive DFT, and the tone-ring sensor's
//! averaging gain and aliasing (MODEL.md §6).

use spectral::{
    Detrend, Scaling, ToneRing, WelchOptions, Window, alias_frequency_hz, amplitude_spectrum, detrend, find_peaks,
    welch,
};
use std::f64::consts::PI;

/// The 64-bit LCG of Knuth's MMIX, uniform in [−0.5, 0.5): seeded, reproducible noise.
fn lcg_noise(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect()
}

fn reference_signal() -> Vec<f64> {
    let noise = lcg_noise(1000, 12345);
    (0..1000)
        .map(|i| {
            let t = i as f64;
            (2.0 * PI * 0.1 * t).sin() + 0.5 * (2.0 * PI * 0.23 * t + 0.3).cos() + 0.01 * t + 0.2 * noise[i]
        })
        .collect()
}

#[test]
fn welch_matches_scipy() {
    let x = reference_signal();
    // scipy 1.17.1: welch(x, fs=10.0, nperseg=64) (hann, noverlap 32, constant, density).
    let opts = WelchOptions { sample_rate_hz: 10.0, segment_len: 64, overlap: 32, ..WelchOptions::default() };
    let p = welch(&x, &opts).unwrap();
    let scipy = [
        (0, 0.005605608804169006),
        (1, 0.05154355316138797),
        (6, 1.730373319248824),
        (10, 0.000854265497165847),
        (15, 0.4827185439769984),
        (23, 0.000698135516266155),
        (32, 0.00034414048180871293),
    ];
    for (k, v) in scipy {
        // Same algorithm, different FFT: agreement to rounding (printed 16 digits).
        assert!((p.values[k] - v).abs() < 1e-12 * v.max(1e-3), "bin {k}: {} vs {v}", p.values[k]);
    }
    assert_eq!(p.frequencies_hz[6], 0.9375);
    // welch(x, fs=10.0, nperseg=100, noverlap=25, window='hamming', detrend='linear', scaling='spectrum')
    let opts = WelchOptions {
        sample_rate_hz: 10.0,
        segment_len: 100,
        overlap: 25,
        window: Window::Hamming,
        detrend: Detrend::Linear,
        scaling: Scaling::Spectrum,
    };
    let p = welch(&x, &opts).unwrap();
    for (k, v) in [
        (0, 1.8092419101257427e-05),
        (3, 8.866412023811362e-05),
        (10, 0.49901017183107393),
        (23, 0.12508366917505645),
        (50, 5.016070029531606e-05),
    ] {
        assert!((p.values[k] - v).abs() < 1e-10 * v.max(1e-3), "bin {k}: {} vs {v}", p.values[k]);
    }
    assert!(p.options.describe().contains("hamming") && p.options.describe().contains("overlap 25"));
}

#[test]
fn a_sinusoid_reads_its_amplitude_and_white_noise_its_level() {
    let fs = 200.0;
    let n = 4096;
    // 3 rad/s at a bin centre (fs/256 · 40 = 31.25 Hz): spectrum scaling gives A²/2.
    let x: Vec<f64> = (0..n).map(|i| 3.0 * (2.0 * PI * 31.25 * i as f64 / fs).sin()).collect();
    let opts = WelchOptions {
        sample_rate_hz: fs,
        segment_len: 256,
        overlap: 128,
        scaling: Scaling::Spectrum,
        ..Default::default()
    };
    let p = welch(&x, &opts).unwrap();
    assert!((p.values[40] - 4.5).abs() < 1e-9, "{}", p.values[40]);
    // Uniform noise of variance 1/12 has the one-sided density 2σ²/fs; the mean over bins
    // of a 31-segment average scatters by ≈ 1/√(31·127) ≈ 1 %; 5 % is a 5σ bound.
    let noise = lcg_noise(n, 7);
    let p = welch(&noise, &WelchOptions { sample_rate_hz: fs, ..opts }.with_density()).unwrap();
    let level: f64 = p.values[1..128].iter().sum::<f64>() / 127.0;
    let expected = 2.0 / 12.0 / fs;
    assert!((level / expected - 1.0).abs() < 0.05, "{level} vs {expected}");
}

trait WithDensity {
    fn with_density(self) -> Self;
}
impl WithDensity for WelchOptions {
    fn with_density(self) -> Self {
        WelchOptions { scaling: Scaling::Density, ..self }
    }
}

#[test]
fn parseval_holds() {
    let x = lcg_noise(512, 99);
    let fs = 50.0;
    // One rectangular, undetrended segment: Σ PSD Δf = mean(x²) exactly (to rounding).
    let opts = WelchOptions {
        sample_rate_hz: fs,
        segment_len: 512,
        overlap: 0,
        window: Window::Rectangular,
        detrend: Detrend::None,
        scaling: Scaling::Density,
    };
    let p = welch(&x, &opts).unwrap();
    let power: f64 = p.values.iter().sum::<f64>() * fs / 512.0;
    let mean_square = x.iter().map(|v| v * v).sum::<f64>() / 512.0;
    assert!((power - mean_square).abs() < 1e-13, "{power} vs {mean_square}");
}

#[test]
fn amplitude_spectrum_matches_a_naive_dft() {
    let x = reference_signal()[..300].to_vec();
    let s = amplitude_spectrum(&x, 10.0, Window::Hann).unwrap();
    let y = detrend(&x, Detrend::Constant);
    let w = Window::Hann.coefficients(300);
    let gain: f64 = w.iter().sum();
    for k in [1usize, 7, 30, 149] {
        let (mut re, mut im) = (0.0, 0.0);
        for (i, (&v, &wi)) in y.iter().zip(&w).enumerate() {
            let phase = -2.0 * PI * (k * i) as f64 / 300.0;
            re += v * wi * phase.cos();
            im += v * wi * phase.sin();
        }
        let naive = 2.0 * (re * re + im * im).sqrt() / gain;
        assert!((naive - s.amplitude[k]).abs() < 1e-12, "bin {k}");
    }
    // Linear detrend removes a line exactly.
    let line: Vec<f64> = (0..10).map(|i| 3.0 - 0.5 * i as f64).collect();
    assert!(detrend(&line, Detrend::Linear).iter().all(|v| v.abs() < 1e-14));
}

/// A wheel turning at `mean` rad/s with a speed ripple `amp · cos(2π f t)`, sampled finely.
fn wheel(mean: f64, amp: f64, f: f64, seconds: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let dt = 1e-4;
    let n = (seconds / dt) as usize;
    let w = 2.0 * PI * f;
    let t: Vec<f64> = (0..=n).map(|i| i as f64 * dt).collect();
    let angle = t.iter().map(|&t| mean * t + amp / w * (w * t).sin()).collect();
    let speed = t.iter().map(|&t| mean + amp * (w * t).cos()).collect();
    (t, angle, speed)
}

/// Least-squares amplitude of a sinusoid of known frequency in reported samples.
fn fitted_amplitude(samples: &[spectral::SensorSample], f: f64) -> f64 {
    let (mut c, mut s) = (0.0, 0.0);
    let mean = samples.iter().map(|x| x.speed_rad_s).sum::<f64>() / samples.len() as f64;
    for x in samples {
        let ph = 2.0 * PI * f * x.time_s;
        c += (x.speed_rad_s - mean) * ph.cos();
        s += (x.speed_rad_s - mean) * ph.sin();
    }
    2.0 * (c * c + s * s).sqrt() / samples.len() as f64
}

#[test]
fn sensor_passes_a_tone_with_its_averaging_gain() {
    // 480 teeth at 20 rev/s: ~48 edges per 5 ms interval, so the averaging window is one
    // interval to ±2 % and the gain is sinc(π f/f_s) to ≈ 0.5 % at 30 Hz.
    let ring = ToneRing::new(480, 200.0).unwrap();
    let (t, a, v) = wheel(2.0 * PI * 20.0, 0.5, 30.0, 4.0);
    let out = ring.measure(&t, &a, &v).unwrap();
    // One report per 5 ms; the first interval has no earlier edge to measure from.
    assert_eq!(out.len(), 799);
    let gain = fitted_amplitude(&out[10..], 30.0) / 0.5;
    let expected = ring.averaging_gain(30.0);
    assert!((gain - expected).abs() < 0.005, "gain {gain} vs sinc {expected}");
    // The mean speed is exact.
    let mean = out.iter().map(|s| s.speed_rad_s).sum::<f64>() / out.len() as f64;
    assert!((mean - 2.0 * PI * 20.0).abs() < 1e-2);
}

#[test]
fn sensor_folds_133_hz_to_67_hz() {
    let ring = ToneRing::default();
    assert_eq!((ring.teeth(), ring.sample_rate_hz()), (48, 200.0));
    // A 48-tooth ring at 25 rev/s (1200 edges/s) sees a 133 Hz ripple; reported at 200 Hz it
    // shows at |133 − 200| = 67 Hz.
    let (t, a, v) = wheel(2.0 * PI * 25.0, 0.5, 133.0, 5.0);
    let out = ring.measure(&t, &a, &v).unwrap();
    let x: Vec<f64> = out.iter().map(|s| s.speed_rad_s).collect();
    let s = amplitude_spectrum(&x, 200.0, Window::Hann).unwrap();
    let peak = find_peaks(&s.frequencies_hz, &s.amplitude, 0.0, 1)[0];
    assert_eq!(alias_frequency_hz(133.0, 200.0), 67.0);
    assert!((peak.frequency_hz - 67.0).abs() <= 200.0 / x.len() as f64, "{}", peak.frequency_hz);
    // Its size is the averaging gain at 133 Hz (|sinc(0.665π)| = 0.42) to within the
    // edge-quantisation jitter of a 6-edge window (≈ 15 %) and the bin's scalloping.
    let expected = 0.5 * ring.averaging_gain(133.0);
    assert!((peak.value / expected - 1.0).abs() < 0.25, "{} vs {expected}", peak.value);
}

#[test]
fn pitch_errors_show_at_wheel_orders() {
    let teeth = 48;
    let errors: Vec<f64> = (0..teeth).map(|k| 0.002 * (2.0 * PI * k as f64 / teeth as f64).sin()).collect();
    let ring = ToneRing::new(teeth, 200.0).unwrap().with_pitch_errors(errors).unwrap();
    // Constant 10 rev/s: a once-per-revolution pitch error gives a 10 Hz line.
    let (t, a, v) = wheel(2.0 * PI * 10.0, 0.0, 1.0, 4.0);
    let out = ring.measure(&t, &a, &v).unwrap();
    let x: Vec<f64> = out.iter().map(|s| s.speed_rad_s).collect();
    let s = amplitude_spectrum(&x, 200.0, Window::Hann).unwrap();
    let peak = find_peaks(&s.frequencies_hz, &s.amplitude, 0.0, 1)[0];
    assert!((peak.frequency_hz - 10.0).abs() < 0.1, "{}", peak.frequency_hz);
    assert!(ToneRing::new(48, 200.0).unwrap().with_pitch_errors(vec![0.0; 3]).is_err());
    assert!(ToneRing::new(0, 200.0).is_err());
}

#[test]
fn order_track_follows_a_chirp() {
    // A tone at engine order 2 of a speed rising 1200 → 2400 rpm over 10 s (40 → 80 Hz),
    // sampled at 400 Hz: the track reads its amplitude all along; order 6 (up to 240 Hz) is
    // above the 200 Hz band at the end and reads None there.
    let fs = 400.0;
    let n = 4000;
    let rpm = |t: f64| 1200.0 + 120.0 * t;
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            let phase = 2.0 * PI * 2.0 / 60.0 * (1200.0 * t + 60.0 * t * t);
            1.5 * phase.sin()
        })
        .collect();
    let s = spectral::spectrogram(&x, fs, 400, 200, Window::Hann).unwrap();
    let speeds: Vec<f64> = s.times_s.iter().map(|&t| rpm(t)).collect();
    let track = spectral::order_track(&s, &speeds, &[2.0, 6.0]);
    for row in &track {
        // Within a 1 s segment the tone sweeps 4 Hz over 1 Hz bins (the Hann window weights
        // the middle ≈ half of it): the reading lies between the full amplitude 1.5 and the
        // fully spread 1.5/√4 = 0.75; measured 1.34.
        let a = row[0].unwrap();
        assert!(a > 0.75 && a <= 1.5, "{a}");
    }
    assert!(track.last().unwrap()[1].is_none());
}
