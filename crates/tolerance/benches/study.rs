//! Issue 15's speed target: 10 000 variants × 169 speeds × 6 gears in ≤ 60 s on this 2-core
//! machine. A run of that size takes minutes, so the benchmark times 100 variants of the same
//! study (the A4 with the shipped ±10 % specification, every gear, 800:5000:25 rpm) with all
//! threads; cost is linear in the variants (docs/scale-out.md has the full-size runs), so the
//! target is ≤ 0.6 s here.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use tolerance::{ShardId, StudyOptions, ToleranceSpec};

/// The allocator of the `wheelspeed` binary, so that the figure is the command's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn bench(c: &mut Criterion) {
    let car = wheelspeed::Car::new(
        driveline::Driveline::new(driveline::samples::a4_tdi_quattro()).unwrap(),
        engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap(),
    )
    .unwrap();
    let text = include_str!("../../../data/tolerances/a4-tdi-quattro-10pct.ron");
    let spec = ToleranceSpec::from_ron_str(text).unwrap();
    let options = StudyOptions {
        gears: (1..=6).map(Some).collect(),
        speeds_rpm: (0..169).map(|i| 800.0 + 25.0 * i as f64).collect(),
        load: engine::Load::Preset,
        search: Default::default(),
    };
    let mut group = c.benchmark_group("tolerance");
    group.sample_size(10);
    group.bench_function("a4_100_variants_169rpm_x_6gears", |b| {
        b.iter(|| {
            let shard = tolerance::run(&car, &spec, 100, 1, ShardId::WHOLE, &options, &|_| {}).unwrap();
            black_box(tolerance::merge(&[shard]).unwrap())
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
