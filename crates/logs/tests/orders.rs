//! Order tracking and resonance fitting against closed forms and hidden truths.

use logs::{Log, ResonanceOptions, TrackOptions, find_resonances, track_orders};
use std::f64::consts::PI;

/// A 200 Hz log of `seconds` at engine speed `rpm(t)` whose rear-left wheel speed is
/// `30 + Σ A_o cos(o φ + θ_o)` plus a deterministic pseudo-noise of amplitude `noise`.
fn log(seconds: f64, rpm: impl Fn(f64) -> f64, orders: &[(f64, f64)], noise: f64) -> Log {
    let fs = 200.0;
    let n = (seconds * fs) as usize;
    let times: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let engine: Vec<f64> = times.iter().map(|&t| rpm(t)).collect();
    let mut phi = vec![0.0];
    for i in 1..n {
        phi.push(phi[i - 1] + PI / 60.0 * (engine[i] + engine[i - 1]) / fs);
    }
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut uniform = || {
        state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let wheel = (0..n)
        .map(|i| 30.0 + orders.iter().map(|&(o, a)| a * (o * phi[i] + 0.3 * o).cos()).sum::<f64>() + noise * uniform())
        .collect();
    Log {
        source: "synthetic".into(),
        times_s: times,
        engine_rpm: engine,
        gears: None,
        wheels: vec![("rear_left".into(), wheel)],
    }
}

/// At 3000 rpm orders 2 (100 Hz = Nyquist), 4 (200 Hz = fs, alias 0) collide with the
/// Nyquist frequency and the mean; 1.5 (75 Hz), 3 (150 Hz → 50 Hz) and 5 (250 Hz → 50 Hz)
/// show how two orders sharing an alias are both refused, and separable ones are exact.
#[test]
fn aliased_orders_are_recovered_and_collisions_refused() {
    let orders = [(1.5, 0.01), (2.5, 0.004), (3.5, 0.002), (3.0, 0.003), (5.0, 0.001)];
    let l = log(4.0, |_| 2900.0, &orders, 0.0);
    let options = TrackOptions { orders: vec![1.5, 2.5, 3.5, 3.0, 5.0], window_s: 1.0, hop_s: 1.0 };
    let tracks = track_orders(&l, &options).unwrap();
    for t in &tracks {
        let truth = orders.iter().find(|o| o.0 == t.order).unwrap().1;
        // 2900 rpm: order 3 at 145 Hz → 55 Hz, 5 at 241.7 Hz → 41.7 Hz, 2.5 at 120.8 → 79.2 Hz,
        // 3.5 at 169.2 → 30.8 Hz, 1.5 at 72.5 Hz: all apart by more than the 1 Hz bandwidth.
        for a in &t.amplitudes_rad_s {
            let a = a.expect("separable at 2900 rpm");
            // Exact sines, no noise: the fit is exact to rounding (1e-9 relative).
            assert!((a - truth).abs() <= 1e-9 * truth, "order {}: {a} vs {truth}", t.order);
        }
        assert_eq!(t.bandwidth_hz, 1.0);
    }
    // At 3000 rpm orders 3 (150 → 50 Hz) and 5 (250 → 50 Hz) alias together, and so do 1.5
    // (75 Hz) and 2.5 (125 → 75 Hz): all four refused; 3.5 (175 → 25 Hz) stays exact.
    let l = log(2.0, |_| 3000.0, &orders, 0.0);
    let tracks = track_orders(&l, &options).unwrap();
    for t in tracks.iter().filter(|t| t.order != 3.5) {
        assert!(t.amplitudes_rad_s.iter().all(Option::is_none), "order {}", t.order);
    }
    let a = tracks.iter().find(|t| t.order == 3.5).unwrap().amplitudes_rad_s[0].unwrap();
    assert!((a - 0.002).abs() <= 1e-9 * 0.002, "{a}");
}

/// Noise: the amplitude's standard error is honest — the error of the estimate over many
/// windows is of the size the fit reports (within a factor 2).
#[test]
fn amplitude_errors_are_of_the_reported_size() {
    let l = log(60.0, |_| 1750.0, &[(2.0, 0.005)], 0.02);
    let tracks = track_orders(&l, &TrackOptions { orders: vec![2.0], window_s: 1.0, hop_s: 1.0 }).unwrap();
    let t = &tracks[0];
    let errors: Vec<f64> = t.amplitudes_rad_s.iter().map(|a| a.unwrap() - 0.005).collect();
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    let reported = t.amplitude_std_rad_s.iter().map(|s| s.unwrap()).sum::<f64>() / errors.len() as f64;
    assert!(rms < 2.0 * reported && rms > 0.5 * reported, "rms {rms:e} vs reported {reported:e}");
}

/// Hidden truth: a run-up through a single-degree-of-freedom resonance at 46 Hz with 3 %
/// damping, excited by order 1.5; the fit finds f_n and ζ within its reported errors.
#[test]
fn a_resonance_is_found_with_its_damping() {
    let (fn_hz, zeta) = (46.0, 0.03);
    let h = |f: f64| {
        let r = f / fn_hz;
        0.0004 / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt()
    };
    // 1000 → 3000 rpm in 40 s: order 1.5 sweeps 25 … 75 Hz. The amplitude follows the
    // response at the instantaneous frequency (slow sweep: 1.25 Hz/s ≪ ζ f_n² = 63 Hz/s).
    let rpm = |t: f64| 1000.0 + 50.0 * t;
    let fs = 200.0;
    let n = (40.0 * fs) as usize;
    let mut l = log(40.0, rpm, &[], 0.0);
    let mut phi = 0.0;
    let mut state = 7u64;
    for i in 0..n {
        let t = i as f64 / fs;
        if i > 0 {
            phi += PI / 60.0 * (rpm(t) + rpm(t - 1.0 / fs)) / fs;
        }
        state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        let noise = 2e-4 * ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
        l.wheels[0].1[i] = 30.0 + h(1.5 * rpm(t) / 60.0) * (1.5 * phi).cos() + noise;
    }
    let options = TrackOptions { orders: vec![1.5], window_s: 1.0, hop_s: 0.25 };
    let tracks = track_orders(&l, &options).unwrap();
    let found = find_resonances(&tracks, &ResonanceOptions::default());
    assert_eq!(found.len(), 1, "{found:?}");
    let r = &found[0];
    assert!((r.frequency_hz - fn_hz).abs() <= 3.0 * r.frequency_std_hz.max(0.05), "{r:?}");
    assert!((r.damping_ratio - zeta).abs() <= 3.0 * r.damping_std.max(0.002), "{r:?}");
    assert!(r.frequency_std_hz < 0.5 && (r.frequency_hz - fn_hz).abs() < 0.02 * fn_hz, "{r:?}");
}

/// Two independent routes agree: computed order tracking (resampling to the crank angle)
/// and the least-squares filter give the same amplitude for orders below a quarter of the
/// fifth of the sample rate, on a run-up with noise: within 2 % of the strongest order (the
/// cubic resampling's error on that order, [`logs::COT_MAX_FREQUENCY_FRACTION`], spreads to
/// the others as the resampling offsets vary).
#[test]
fn resampled_and_least_squares_tracks_agree_below_the_aliases() {
    let l = log(20.0, |t| 900.0 + 30.0 * t, &[(1.0, 0.004), (2.0, 0.01)], 1e-4);
    let options = TrackOptions { orders: vec![1.0, 2.0, 3.0], window_s: 1.0, hop_s: 1.0 };
    let ls = track_orders(&l, &options).unwrap();
    let cot = logs::track_orders_resampled(&l, &options).unwrap();
    let mut compared = 0;
    for (a, b) in ls.iter().zip(&cot) {
        assert_eq!((a.order, &a.wheel), (b.order, &b.wheel));
        assert!(b.method.contains("computed order tracking"));
        for (x, y) in a.amplitudes_rad_s.iter().zip(&b.amplitudes_rad_s) {
            if let (Some(x), Some(y)) = (x, y) {
                let truth = [0.004, 0.01, 0.0][(a.order - 1.0) as usize];
                if truth > 0.0 {
                    assert!((y - x).abs() <= 0.02 * 0.01, "order {}: {x} vs {y}", a.order);
                    compared += 1;
                }
            }
        }
    }
    assert!(compared >= 20, "{compared}");
    // Above a fifth of the sample rate the resampled track says nothing.
    let order3 = cot.iter().find(|t| t.order == 3.0).unwrap();
    assert!(order3.amplitudes_rad_s.iter().zip(&order3.speeds_rpm).all(|(a, r)| a.is_none() || 3.0 * r / 60.0 <= 31.0));
}
