//! Issue 14's must-shows on simulated drives of the A4 with tyres.

use tpms::{Drive, EstimatorOptions, RoadClass, Sources, Suppression, simulate_drive};

fn car() -> wheelspeed::Car {
    let line = driveline::Driveline::new(driveline::samples::with_tyres(driveline::samples::a4_tdi_quattro())).unwrap();
    wheelspeed::Car::new(line, engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap()).unwrap()
}

fn drive(rpm: f64, seconds: f64, losses: &[(&str, f64)], sources: Sources, suppression: Suppression) -> Drive {
    Drive {
        gear: Some(4),
        rpm,
        load: engine::Load::Preset,
        duration_s: seconds,
        losses: losses.iter().map(|(w, l)| ((*w).to_owned(), *l)).collect(),
        road: RoadClass::B,
        seed: 1,
        sources,
        suppression,
        estimator: EstimatorOptions::default(),
        ring: spectral::ToneRing::new(48, 200.0).unwrap(),
        profile: None,
    }
}

fn monitored(
    rpm: f64,
    seconds: f64,
    losses: &[(&str, f64)],
    engine: bool,
    suppression: Suppression,
) -> Vec<tpms::WheelOutcome> {
    let car = car();
    let mut d = drive(rpm, seconds, losses, Sources { engine, road: true, driveline: vec![] }, suppression);
    d.estimator.band_hz = tpms::tyre_band_hz(&car, Some(4)).unwrap();
    simulate_drive(&car, &d).unwrap()
}

/// A 20 % loss at the rear left on a class-B road (road only, 2000 rpm in 4th, 60 s) is
/// flagged on that wheel within 20 s (measured 10.5 s: the fifth window, the first the rule
/// allows), and on no other wheel; the same drive without the loss flags nothing.
#[test]
fn a_loss_is_detected_on_its_wheel_and_nowhere_else() {
    let lost = monitored(2000.0, 60.0, &[("rear_left", 0.2)], false, Suppression::None);
    assert_eq!(lost[0].wheel, "rear_left");
    let at = lost[0].detected_at_s.expect("the loss is detected");
    assert!(at <= 20.0, "{at}");
    assert!(lost[1..].iter().all(|w| w.detected_at_s.is_none()), "{lost:?}");
    let healthy = monitored(2000.0, 60.0, &[], false, Suppression::None);
    assert!(healthy.iter().all(|w| w.detected_at_s.is_none()));
    assert!(healthy.iter().all(|w| w.usable_share == 1.0));
}

/// A road-only drive in `gear` with its own tyre band.
fn road_only(car: &wheelspeed::Car, gear: usize, rpm: f64, seconds: f64, losses: &[(&str, f64)]) -> Drive {
    let mut d =
        drive(rpm, seconds, losses, Sources { engine: false, road: true, driveline: vec![] }, Suppression::None);
    d.gear = Some(gear);
    d.estimator.band_hz = tpms::tyre_band_hz(car, Some(gear)).unwrap();
    d
}

/// The standard error of a wheel's mean estimate: with the forgetting factor `λ` the
/// windows' estimates are correlated about as an AR(1) sequence of coefficient `λ`, whose
/// mean over `N` has the variance `σ² (1 + λ) / ((1 − λ) N)`.
fn standard_error(w: &tpms::WheelOutcome) -> f64 {
    let lambda = EstimatorOptions::default().forgetting;
    let n = w.usable_share * w.estimates.len() as f64;
    w.std_hz.unwrap() * ((1.0 + lambda) / ((1.0 - lambda) * n)).sqrt()
}

/// Issue 14's must-show, road only (every other disturbance off), 120 s drives in 2nd, 4th
/// and 6th, the rear left 10 % low (between the calibration's two pressures): the AR(2)
/// reads well below each wheel's tyre mode (measured −0.5 … −2.9 Hz: it fits the band's
/// weighted centroid, and the rim's response to the road rises below the resonance), and
/// that reading is the one the model predicts from its spectrum (`predict_readings`: the
/// time-domain synthesis, the edge sensor and the windowed least squares on one side, the
/// Yule–Walker limit of the model's spectrum on the other). With the calibrated model's
/// correction (placard pressures: it does not know the loss) every wheel's estimate
/// recovers its tyre mode within three standard errors — the lowered tyre too.
#[test]
fn the_road_only_estimate_recovers_the_tyre_mode_with_the_model_correction() {
    let car = car();
    for gear in [2, 4, 6] {
        let d = road_only(&car, gear, 2500.0, 120.0, &[("rear_left", 0.1)]);
        let out = simulate_drive(&car, &d).unwrap();
        let predicted = tpms::predict_readings(&car, &d).unwrap();
        for (w, p) in out.iter().zip(&predicted) {
            assert_eq!(w.wheel, p.wheel);
            let (bias, se) = (w.bias_hz.unwrap(), standard_error(w));
            let read = w.true_resonance_hz + bias;
            let corrected = p.corrected(read) - w.true_resonance_hz;
            eprintln!(
                "gear {gear} {}: bias {bias:+.3} ± {se:.3}, predicted {:+.3}, corrected {corrected:+.3}",
                w.wheel,
                p.expected_hz - w.true_resonance_hz
            );
            assert!(bias < -0.3 && bias.abs() > 5.0 * se, "gear {gear} {}: the raw bias {bias}", w.wheel);
            assert!(
                (read - p.expected_hz).abs() <= 3.0 * se,
                "gear {gear} {}: read {read}, predicted {}",
                w.wheel,
                p.expected_hz
            );
            assert!(corrected.abs() <= 3.0 * se, "gear {gear} {}: corrected bias {corrected} ± {se}", w.wheel);
        }
    }
}

/// Where the ring passes fewer teeth per second than twice the band's upper edge (1st gear at
/// 1000 rpm: 61 teeth/s against 109) its edges cannot carry the band: every window is blind,
/// no estimate is usable, nothing is detected and no bias is reported — where the AR(2)
/// would read the edges' aliasing (+5.5 Hz before this rule). The prediction refuses a ring
/// slower than its report rate.
#[test]
fn a_ring_too_slow_for_the_band_gives_no_estimate() {
    let car = car();
    let d = road_only(&car, 1, 1000.0, 20.0, &[("rear_left", 0.2)]);
    for w in simulate_drive(&car, &d).unwrap() {
        assert!(w.window_blind.iter().all(|&b| b) && !w.window_blind.is_empty(), "{}", w.wheel);
        assert_eq!(w.usable_share, 0.0);
        assert!(w.bias_hz.is_none() && w.detected_at_s.is_none());
    }
    let err = tpms::predict_readings(&car, &d).unwrap_err().to_string();
    assert!(err.contains("61 teeth per second") && err.contains("200 reports"), "{err}");
}

/// The firing order inside the band captures the estimator: at 1500 rpm (order 2 at 50 Hz)
/// the rear-left estimate moves by more than 3 Hz from the road-only value (measured
/// +5.65 Hz: the AR(2) locks onto the order); the notch at 50 Hz removes at least three
/// quarters of that (measured 92 %: 0.47 Hz left) at the price of a larger scatter
/// (measured 1.3 Hz per window against 0.02 Hz locked and 0.08 Hz road-only).
#[test]
fn the_firing_order_biases_the_estimate_and_a_notch_removes_it() {
    let road = monitored(1500.0, 60.0, &[], false, Suppression::None)[0].bias_hz.unwrap();
    let engine = monitored(1500.0, 60.0, &[], true, Suppression::None);
    let notched = monitored(1500.0, 60.0, &[], true, Suppression::Notch);
    let (e, n) = (engine[0].bias_hz.unwrap(), notched[0].bias_hz.unwrap());
    assert!((e - road).abs() > 3.0, "engine {e} vs road {road}");
    assert!((n - road).abs() < 0.25 * (e - road).abs(), "notched {n} vs road {road}, engine {e}");
    assert!(notched[0].notches_hz.iter().any(|f| (f - 50.0).abs() < 1e-9), "{:?}", notched[0].notches_hz);
    assert!(notched[0].std_hz.unwrap() > engine[0].std_hz.unwrap());
}

/// Masking skips what it cannot trust: at 1500 rpm (order 2 at 50 Hz in the band) every
/// window is masked, so no estimate counts and nothing is flagged, where the unmasked
/// monitor reports the locked estimate; on the road-only drive nothing is masked and the
/// estimate is the unmasked one.
#[test]
fn masking_skips_the_disturbed_band() {
    let masked = monitored(1500.0, 30.0, &[], true, Suppression::Mask);
    assert!(
        masked.iter().all(|w| w.masked && w.usable_share == 0.0 && w.bias_hz.is_none() && w.detected_at_s.is_none())
    );
    let free = monitored(2000.0, 30.0, &[], false, Suppression::Mask);
    let plain = monitored(2000.0, 30.0, &[], false, Suppression::None);
    assert!(free.iter().all(|w| !w.masked));
    assert_eq!(free[0].bias_hz, plain[0].bias_hz);
}

/// The engine can hide a loss: at 2000 rpm with the engine on, the 20 % loss at the rear
/// left goes undetected over 60 s (an engine order pulls the lost wheel's estimate up:
/// measured bias +0.64 Hz against −0.53 Hz road-only) — what the search pattern's free bands
/// are for. The model-based cancellation gives the loss back: flagged as on the road-only
/// drive (measured 10.5 s, the same window), nowhere else.
#[test]
fn the_engine_can_hide_a_loss() {
    let out = monitored(2000.0, 60.0, &[("rear_left", 0.2)], true, Suppression::None);
    assert!(out[0].detected_at_s.is_none(), "{:?}", out[0]);
    let cancelled = monitored(2000.0, 60.0, &[("rear_left", 0.2)], true, Suppression::Model);
    assert!(cancelled[0].detected_at_s.is_some_and(|t| t <= 20.0), "{:?}", cancelled[0]);
    assert!(cancelled[1..].iter().all(|w| w.detected_at_s.is_none()));
}

#[test]
fn drives_that_cannot_be_simulated_are_refused() {
    let plain = wheelspeed::Car::new(
        driveline::Driveline::new(driveline::samples::a4_tdi_quattro()).unwrap(),
        engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap(),
    )
    .unwrap();
    let d = drive(2000.0, 10.0, &[], Sources::default(), Suppression::None);
    assert!(simulate_drive(&plain, &d).unwrap_err().to_string().contains("no tyre model"));
    let bad = drive(2000.0, 10.0, &[("rear_left", 1.5)], Sources::default(), Suppression::None);
    assert!(simulate_drive(&car(), &bad).unwrap_err().to_string().contains("0 … 1"));
    let none = drive(2000.0, -1.0, &[], Sources::default(), Suppression::None);
    assert!(simulate_drive(&car(), &none).unwrap_err().to_string().contains("duration"));
    let fast = drive(1e9, 5.0, &[], Sources::default(), Suppression::None);
    assert!(simulate_drive(&car(), &fast).unwrap_err().to_string().contains("teeth per second"));
    for seconds in [1e-4, 1.0] {
        let short = drive(2000.0, seconds, &[], Sources::default(), Suppression::Model);
        let err = simulate_drive(&car(), &short).unwrap_err().to_string();
        assert!(err.contains("shorter than the estimator's"), "{err}");
    }
}

/// The wheel-speed deviation's RMS of a monitored signal \[rad/s\].
fn rms(signal: &[f64]) -> f64 {
    let mean = signal.iter().sum::<f64>() / signal.len() as f64;
    (signal.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / signal.len() as f64).sqrt()
}

/// Model-based cancellation with the true model: with the firing order in the band (1500 rpm)
/// the estimate is the road-only one (bias within 0.01 Hz, scatter within 10 %: measured
/// equal to 1e-3 Hz), where the uncancelled one is captured by the order (+5.65 Hz). On an
/// engine-only drive (no road, a perfect ring: the sensor itself adds nothing) the engine
/// orders are removed to 1e-5 of their RMS (measured 1.1e-6: what is left is the
/// simulation's own sensor model, whose edges come from a cubic Hermite interpolation of the
/// angle between 2 kHz samples, off by `(ωh)⁴/384` = 1.6e-6 of the 50 Hz order's angle).
#[test]
fn model_based_cancellation_removes_the_engine_orders() {
    let road = monitored(1500.0, 60.0, &[], false, Suppression::None);
    let cancelled = monitored(1500.0, 60.0, &[], true, Suppression::Model);
    for (r, c) in road.iter().zip(&cancelled) {
        assert!((r.bias_hz.unwrap() - c.bias_hz.unwrap()).abs() < 0.01, "{}: {r:?} vs {c:?}", r.wheel);
        assert!((r.std_hz.unwrap() - c.std_hz.unwrap()).abs() < 0.1 * r.std_hz.unwrap());
    }
    let car = car();
    let engine_only = Sources { engine: true, road: false, driveline: vec![] };
    let plain = simulate_drive(&car, &drive(1500.0, 10.0, &[], engine_only.clone(), Suppression::None)).unwrap();
    let model = simulate_drive(&car, &drive(1500.0, 10.0, &[], engine_only, Suppression::Model)).unwrap();
    for (p, m) in plain.iter().zip(&model) {
        let (before, after) = (rms(&p.signal_rad_s), rms(&m.signal_rad_s));
        assert!(after <= 1e-5 * before, "{}: {after:e} left of {before:e}", p.wheel);
    }
}

/// A driveline source reaches the monitored signal as the model predicts it: the Cardan
/// joint alone (engine and road off) shows at its sensor frequency with the sensor-seen
/// amplitude of its line (projection over the whole record, within 3 %: the ideal averaging
/// gain is for windows of exactly `1/f_s`, the sensor's span whole tooth intervals, 2.2 ms
/// here, so that they vary by ±44 % around 5 ms; measured 1.7 %), and a drive asking for a
/// source the vehicle's RON does not describe is refused.
#[test]
fn a_cardan_joint_reaches_the_signal_as_its_line_predicts() {
    let car = car();
    let cardan = Sources { engine: false, road: false, driveline: vec![wheelspeed::SourceKind::Cardan] };
    let d = drive(2000.0, 10.0, &[], cardan.clone(), Suppression::None);
    let out = simulate_drive(&car, &d).unwrap();
    let solver = wheelspeed::SteadyStateSolver::new(&car, Some(4), wheelspeed::SteadyOptions::default()).unwrap();
    let line = &solver.source_lines(2000.0, &[wheelspeed::SourceKind::Cardan]).unwrap()[0];
    let fs = d.ring.sample_rate_hz();
    let seen = spectral::alias_frequency_hz(line.frequency_hz, fs);
    for (i, w) in out.iter().enumerate() {
        let s = &w.signal_rad_s;
        let mean = s.iter().sum::<f64>() / s.len() as f64;
        let projection: linalg::c64 = s
            .iter()
            .enumerate()
            .map(|(k, v)| {
                (v - mean) * linalg::c64::from_polar(1.0, -2.0 * std::f64::consts::PI * seen * (k + 1) as f64 / fs)
            })
            .sum::<linalg::c64>()
            * (2.0 / s.len() as f64);
        let expected = line.speed[i].norm() * d.ring.averaging_gain(line.frequency_hz);
        assert!(
            (projection.norm() - expected).abs() <= 0.03 * expected,
            "{}: {} vs {expected}",
            w.wheel,
            projection.norm()
        );
    }
    let mut topology = driveline::samples::with_tyres(driveline::samples::a4_tdi_quattro());
    topology.sources = None;
    let bare = car.with_driveline(driveline::Driveline::new(topology).unwrap()).unwrap();
    let err = simulate_drive(&bare, &d).unwrap_err().to_string();
    assert!(err.contains("no `sources` section") && err.contains("cardan"), "{err}");
}

/// A run-up in 4th from 1200 to 2400 rpm over 20 s.
fn run_up(sources: Sources, suppression: Suppression) -> (Drive, Vec<tpms::WheelOutcome>) {
    let car = car();
    let mut d = drive(0.0, 20.0, &[], sources, suppression);
    d.profile = Some(tpms::DriveProfile::new(vec![0.0, 20.0], vec![1200.0, 2400.0], vec![Some(4), Some(4)]).unwrap());
    d.estimator.band_hz = tpms::tyre_band_hz(&car, Some(4)).unwrap();
    let out = simulate_drive(&car, &d).unwrap();
    (d, out)
}

/// The firing order follows the profile: on an engine-only run-up the strongest line of each
/// 1 s stretch of the signal between 30 and 90 Hz sits at order 2 of the stretch's mean
/// engine speed (within 1.5 Hz: the periodogram's 1 Hz bins and the order's 2 Hz/s sweep).
#[test]
fn a_profile_sweeps_the_orders_with_the_engine_speed() {
    let (d, out) = run_up(Sources { engine: true, road: false, driveline: vec![] }, Suppression::None);
    let fs = d.ring.sample_rate_hz();
    let s = &out[0].signal_rad_s;
    let second = fs as usize;
    for start in (2..18).map(|k| k * second) {
        // The stretch with its linear trend (the run-up's rising mean speed) removed, under a
        // Hann window.
        let piece = spectral::detrend(&s[start..start + second], spectral::Detrend::Linear);
        let len = piece.len() as f64;
        let power = |f: f64| {
            piece
                .iter()
                .enumerate()
                .map(|(k, v)| {
                    let hann = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / len).cos();
                    v * hann * linalg::c64::from_polar(1.0, -2.0 * std::f64::consts::PI * f * k as f64 / fs)
                })
                .sum::<linalg::c64>()
                .norm()
        };
        let peak = (30..=90).map(f64::from).max_by(|a, b| power(*a).total_cmp(&power(*b))).unwrap();
        let t_mid = (start + second / 2 + 1) as f64 / fs;
        let rpm = 1200.0 + 60.0 * t_mid;
        assert!((peak - 2.0 * rpm / 60.0).abs() <= 1.5, "t = {t_mid}: peak {peak} Hz, order 2 at {}", 2.0 * rpm / 60.0);
    }
}

/// Over a profile masking acts window by window: on the run-up every window in which the
/// firing order crosses the band (38–55 Hz: 1140–1650 rpm, the first 7.5 s) is masked, and
/// some later ones are not (other strong orders cross the band later: 1.5 up to 2200 rpm,
/// order 1 from 2290 rpm); the model-based cancellation reads the road-only estimate (bias
/// within 0.05 Hz, measured 0.02) over the whole run-up.
#[test]
fn over_a_profile_masking_acts_window_by_window() {
    let (d, masked) = run_up(Sources::default(), Suppression::Mask);
    let w = &masked[0];
    let band = d.estimator.band_hz;
    for (e, &m) in w.estimates.iter().zip(&w.window_masked) {
        // The firing order's frequency over the window (t − 2 s, t].
        let f = |t: f64| 2.0 * (1200.0 + 60.0 * t) / 60.0;
        let (lo, hi) = (f(e.time_s - d.estimator.window_s), f(e.time_s));
        if hi > band[0] && lo < band[1] {
            assert!(m, "window ending {}: order 2 at {lo:.1}–{hi:.1} Hz in the band {band:?}", e.time_s);
        }
    }
    assert!(w.window_masked.iter().any(|&m| m) && w.window_masked.iter().any(|&m| !m));
    let (_, road) = run_up(Sources { engine: false, road: true, driveline: vec![] }, Suppression::None);
    let (_, model) = run_up(Sources::default(), Suppression::Model);
    for (r, m) in road.iter().zip(&model) {
        assert!(
            (r.bias_hz.unwrap() - m.bias_hz.unwrap()).abs() < 0.05,
            "{}: {:?} vs {:?}",
            r.wheel,
            r.bias_hz,
            m.bias_hz
        );
    }
}

/// Profiles that cannot be driven are refused with the sample named.
#[test]
fn bad_profiles_are_refused() {
    let err = |times: Vec<f64>, rpm: Vec<f64>| {
        let gears = vec![Some(4); times.len()];
        tpms::DriveProfile::new(times, rpm, gears).unwrap_err().to_string()
    };
    assert!(err(vec![0.0, 1.0, 1.0], vec![1000.0; 3]).contains("sample 3"));
    assert!(err(vec![0.0, 1.0], vec![1000.0, -5.0]).contains("sample 2"));
    assert!(err(vec![], vec![]).contains("one time"));
    let p = tpms::DriveProfile::new(vec![1.0, 3.0], vec![1000.0, 2000.0], vec![Some(3), Some(4)]).unwrap();
    assert_eq!(p.at(0.0), (1000.0, 0));
    assert_eq!(p.at(2.0), (1500.0, 0));
    assert_eq!(p.at(3.0), (2000.0, 1));
    assert_eq!(p.at(9.0), (2000.0, 1));
    assert_eq!(p.gears(), [Some(3), Some(4)]);
}
