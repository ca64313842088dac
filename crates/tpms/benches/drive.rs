//! Issue 14's benchmark: a 10-minute drive of the A4 with tyres (engine and a class-B road,
//! 4th gear at 2000 rpm) simulated through the sensor and monitored on all four wheels.
//! Target: faster than real time by at least 100× on one core (≤ 6 s). `…_all_sources_model`
//! adds every driveline source of the preset and the model-based cancellation.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use tpms::{Drive, EstimatorOptions, RoadClass, Sources, Suppression, simulate_drive};

fn bench(c: &mut Criterion) {
    let line = driveline::Driveline::new(driveline::samples::with_tyres(driveline::samples::a4_tdi_quattro())).unwrap();
    let car = wheelspeed::Car::new(line, engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap()).unwrap();
    let drive = Drive {
        gear: Some(4),
        rpm: 2000.0,
        load: engine::Load::Preset,
        duration_s: 600.0,
        losses: vec![("rear_left".into(), 0.2)],
        road: RoadClass::B,
        seed: 1,
        sources: Sources::default(),
        suppression: Suppression::None,
        estimator: EstimatorOptions { band_hz: tpms::tyre_band_hz(&car, Some(4)).unwrap(), ..Default::default() },
        ring: spectral::ToneRing::new(48, 200.0).unwrap(),
        profile: None,
    };
    let mut group = c.benchmark_group("tpms");
    group.sample_size(10);
    group.bench_function("drive_10_min_4_wheels", |b| b.iter(|| simulate_drive(black_box(&car), &drive).unwrap()));
    let everything = Drive {
        sources: Sources { driveline: wheelspeed::SourceKind::ALL.to_vec(), ..Sources::default() },
        suppression: Suppression::Model,
        ..drive.clone()
    };
    group.bench_function("drive_10_min_4_wheels_all_sources_model", |b| {
        b.iter(|| simulate_drive(black_box(&car), &everything).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
