//! Issue 4's targets (one core unless said): a steady-state operating point (orders ≤ 12,
//! cached torque) ≤ 20 µs; a 200-rpm × 6-gear sweep ≤ 30 ms with two threads; one simulated
//! second of the 19-body model with engine torque at a 10 µs step ≤ 20 ms; and (issue 6)
//! a search pattern over 169 speeds × 6 gears (1014 operating points).

use criterion::{Criterion, criterion_group, criterion_main};
use engine::{HarmonicsCache, Load};
use std::hint::black_box;
use wheelspeed::{Car, SimulationOptions, SpeedProfile, SteadyOptions, SteadyStateSolver};

fn car() -> Car {
    let line = driveline::Driveline::new(driveline::samples::a4_tdi_quattro()).unwrap();
    let engine = engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap();
    Car::new(line, engine).unwrap()
}

fn bench(c: &mut Criterion) {
    let car = car();
    let solver = SteadyStateSolver::new(&car, Some(4), SteadyOptions::default()).unwrap();
    let cache = HarmonicsCache::new(car.engine().clone(), wheelspeed::HARMONIC_GRID_SAMPLES);
    let op = car.engine().spec().operating_point;
    cache.get(&op).unwrap();
    c.bench_function("steady_state_point_orders12_cached", |b| {
        b.iter(|| {
            let h = cache.get(&op).unwrap();
            black_box(solver.solve(black_box(1750.0), &h).unwrap())
        })
    });
    let gears: Vec<Option<usize>> = (1..=6).map(Some).collect();
    let speeds: Vec<f64> = (0..200).map(|i| 1000.0 + 15.0 * i as f64).collect();
    let mut group = c.benchmark_group("heavy");
    group.sample_size(10);
    group.bench_function("sweep_200rpm_x_6gears", |b| {
        b.iter(|| black_box(car.sweep(&gears, &speeds, &Load::Preset, SteadyOptions::default()).unwrap()))
    });
    let profile = SpeedProfile::constant(2000.0).unwrap();
    let opts = SimulationOptions { step_s: 1e-5, duration_s: 1.0, ..SimulationOptions::default() };
    group.bench_function("simulate_1s_step_10us", |b| {
        b.iter(|| black_box(car.simulate(Some(4), &profile, &Load::Preset, &opts, &mut |_| {}).unwrap()))
    });
    // Issue 6: thousands of operating points of the search pattern in well under a second.
    let speeds_sp: Vec<f64> = (0..=168).map(|i| 800.0 + 25.0 * i as f64).collect();
    let sp_opts = wheelspeed::SearchOptions::default();
    group.bench_function("search_pattern_169rpm_x_6gears", |b| {
        b.iter(|| black_box(car.search_pattern(&gears, &speeds_sp, &Load::Preset, &sp_opts).unwrap()))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
