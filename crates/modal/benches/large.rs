//! Issue 11: modal analysis of large models (targets live here, never in timed tests).
//!
//! `cargo bench -p wheelspeed-modal --bench large`. Chains and combs (branched trees) of
//! `driveline::samples::lumped_chain`, and the 10 000-body steel shaft:
//! * `all_undamped/N` — every mode with vectors and energy shares (target at 1000: ≤ 20 ms);
//! * `all_damped/N` — the same with damped modes (target at 1000: ≤ 100 ms);
//! * `lowest20/N` — the 20 lowest modes, damped (the band route, O(n) per mode);
//! * `shaft10000_below_10khz` — the shaft's modes below 10 kHz (its first is at 795 Hz; the
//!   issue's 10 000-body target is the modes below 400 Hz of a car model ≤ 1 s).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use driveline::Driveline;
use driveline::samples;
use modal::ModeSelection;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("large");
    group.sample_size(10);
    for branched in [false, true] {
        let kind = if branched { "comb" } else { "chain" };
        for n in [19, 100, 1000] {
            let asm = Driveline::new(samples::lumped_chain(n, branched)).unwrap().assemble(None).unwrap();
            group.bench_with_input(BenchmarkId::new(format!("all_undamped_{kind}"), n), &asm, |b, asm| {
                b.iter(|| modal::Modes::undamped(black_box(asm)).unwrap())
            });
            group.bench_with_input(BenchmarkId::new(format!("all_damped_{kind}"), n), &asm, |b, asm| {
                b.iter(|| modal::Modes::new(black_box(asm)).unwrap())
            });
        }
        for n in [100, 1000, 10_000] {
            let asm = Driveline::new(samples::lumped_chain(n, branched)).unwrap().assemble(None).unwrap();
            group.bench_with_input(BenchmarkId::new(format!("lowest20_{kind}"), n), &asm, |b, asm| {
                b.iter(|| modal::Modes::selected(black_box(asm), ModeSelection::Lowest(20)).unwrap())
            });
        }
    }
    let shaft = Driveline::new(samples::steel_shaft_fixed_free(9999)).unwrap().assemble(None).unwrap();
    group.bench_function("shaft10000_below_10khz", |b| {
        b.iter(|| modal::Modes::selected(black_box(&shaft), ModeSelection::BelowHz(10_000.0)).unwrap())
    });
    // Every mode of a 3000-body shaft: near the top of its spectrum every relative gap is
    // below 1e-3, the case that chained ~900 modes into one cluster (3.1 s before clusters
    // were capped at 64).
    let shaft3000 = Driveline::new(samples::steel_shaft_fixed_free(2999)).unwrap().assemble(None).unwrap();
    group.bench_function("shaft3000_all_undamped", |b| {
        b.iter(|| modal::Modes::undamped(black_box(&shaft3000)).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
