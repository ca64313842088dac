//! Benchmarks of the modal solve (targets live here, never in timed tests).
//!
//! Issue #2 target: modes of the 19-body 4WD model, with vectors, ≤ 10 µs on one core.
//! `eigen_19` is the bare symmetric-definite solve (values and M-normalised vectors), which
//! takes the forest route for every bundled driveline; `eigen_19_dense` is the same problem
//! on the dense faer route, for comparison;
//! `undamped_19` adds rigid-mode clamping, repeated-mode localisation and energy shares;
//! `damped_19` adds the 38 × 38 first-order eigenproblem.

use criterion::{Criterion, criterion_group, criterion_main};
use driveline::Driveline;
use driveline::samples::{self, InertiaRule};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let asm4 = Driveline::new(samples::rabeih_4wd(0.28, InertiaRule::Table)).unwrap().assemble(None).unwrap();
    let asm2 = Driveline::new(samples::rabeih_2wd()).unwrap().assemble(None).unwrap();
    c.bench_function("eigen_19", |b| {
        b.iter(|| {
            linalg::SymmetricDefiniteEigen::new(black_box(asm4.stiffness().as_ref()), asm4.mass().as_ref()).unwrap()
        })
    });
    c.bench_function("eigen_19_dense", |b| {
        b.iter(|| {
            linalg::SymmetricDefiniteEigen::dense(black_box(asm4.stiffness().as_ref()), asm4.mass().as_ref()).unwrap()
        })
    });
    c.bench_function("eigen_14", |b| {
        b.iter(|| {
            linalg::SymmetricDefiniteEigen::new(black_box(asm2.stiffness().as_ref()), asm2.mass().as_ref()).unwrap()
        })
    });
    c.bench_function("undamped_19", |b| b.iter(|| modal::Modes::undamped(black_box(&asm4)).unwrap()));
    c.bench_function("damped_19", |b| b.iter(|| modal::Modes::new(black_box(&asm4)).unwrap()));
}

criterion_group!(benches, bench);
criterion_main!(benches);
