//! One cycle's torque of a four-cylinder engine on 1440 samples (0.5°), its harmonics, and
//! a cached operating-point lookup.

use criterion::{Criterion, criterion_group, criterion_main};
use engine::{Engine, HarmonicsCache, samples};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let engine = Engine::new(samples::a4_2_0_tdi()).unwrap();
    let grid = crank::CycleGrid::new(1440);
    c.bench_function("torque_cycle_4cyl_1440", |b| b.iter(|| black_box(engine.torque_cycle(&grid, 1750.0))));
    c.bench_function("torque_harmonics_4cyl_1440", |b| b.iter(|| black_box(engine.torque_harmonics(&grid))));
    c.bench_function("engine_new_4cyl", |b| b.iter(|| black_box(Engine::new(samples::a4_2_0_tdi()).unwrap())));
    let cache = HarmonicsCache::new(engine.clone(), 1440);
    let op = engine.spec().operating_point;
    cache.get(&op).unwrap();
    c.bench_function("harmonics_cache_hit", |b| b.iter(|| black_box(cache.get(black_box(&op)).unwrap())));
}

criterion_group!(benches, bench);
criterion_main!(benches);
