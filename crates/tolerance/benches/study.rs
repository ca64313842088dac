//! Issue 15's speed target: 10 000 variants × 169 speeds × 6 gears in ≤ 60 s on this 2-core
//! machine. A run of that size takes minutes, so the benchmark times 100 variants of the same
//! study (the A4 with the shipped ±10 % specification, every gear, 800:5000:25 rpm) with all
//! threads. Cost is linear in the variants plus a fixed part (the nominal car, the first
//! chunk's buffers): 0.61 s here against 51 s for the full 10 000 (docs/scale-out.md has the
//! full-size runs).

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
    // The amplitude sketches' share: one chunk's update of a block of cells (512 sketches ×
    // 64 variants, values spread over two decades as an order's amplitude over the variants).
    let values: Vec<f64> = (0..512 * 64).map(|i| 1e-3 * 10f64.powf(2.0 * linalg::random::uniform(1, 0, i))).collect();
    group.bench_function("sketch_add_512_cells_x_64", |b| {
        let mut sketches = vec![tolerance::sketch::LogSketch::default(); 512];
        let rows: Vec<&[f64]> = values.chunks(512).collect();
        b.iter(|| {
            tolerance::sketch::LogSketch::add_rows(&mut sketches, &rows);
            black_box(&sketches);
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
