//! Issue 13's benchmark: fitting two parameters to a 20 s run-up (target: seconds, not
//! minutes, on 2 cores) — by the resonances (exact eigen-derivatives) and by the order
//! tracks (the model's own run through the same sensor per evaluation).

use criterion::{Criterion, criterion_group, criterion_main};
use engine::Load;
use logs::{ResonanceOptions, TrackOptions};
use spectral::ToneRing;
use std::hint::black_box;
use wheelspeed::{Car, MeasuredResonance, SpeedProfile};

fn car(k6: f64) -> Car {
    let line = driveline::Driveline::new(driveline::samples::a4_tdi_quattro()).unwrap();
    let line = line.with_scaled_parameter("k6", k6).unwrap();
    Car::new(line, engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap()).unwrap()
}

fn bench(c: &mut Criterion) {
    let ring = ToneRing::new(48, 200.0).unwrap();
    let profile = SpeedProfile::ramp(1000.0, 2000.0, 20.0).unwrap();
    let log = car(0.9).record(Some(4), &profile, 20.0, &Load::Preset, &ring).unwrap();
    let track = TrackOptions { orders: vec![2.0], window_s: 1.0, hop_s: 0.5 };
    let names = vec!["k6".to_owned(), "J12".to_owned()];
    let base = car(1.0);
    let mut group = c.benchmark_group("fit");
    group.sample_size(10);
    group.bench_function("resonances_two_params_20s", |b| {
        b.iter(|| {
            let a = wheelspeed::analyse_run(&log, &ring, &track, &ResonanceOptions::default()).unwrap();
            let m: Vec<MeasuredResonance> = a
                .resonances
                .iter()
                .map(|r| MeasuredResonance { frequency_hz: r.frequency_hz, std_hz: r.frequency_std_hz })
                .collect();
            black_box(wheelspeed::fit_resonances(base.driveline(), Some(4), "elements", &names, &m).unwrap())
        })
    });
    group.bench_function("orders_two_params_20s", |b| {
        b.iter(|| {
            black_box(
                wheelspeed::fit_orders(&base, Some(4), &Load::Preset, "elements", &names, &log, &track, &ring).unwrap(),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
