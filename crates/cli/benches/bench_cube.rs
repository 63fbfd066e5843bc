//! Criterion bench of the `docs/reference-cases.md` bench cube: time per step of the small and
//! big cube, f64 and f32, 1 and 2 threads (50 warm-up steps first). Divide the reported
//! time per iteration (one step) by the particle count (17,576 small, 140,608 big) for
//! ns per particle-step; `cargo run --release -p deform-cli --example bench_cube` prints
//! it directly with the full protocol (1000 timed steps).

use criterion::{criterion_group, criterion_main, Criterion};
use deform_cli::bench_cube::{bench_cube_solver, BenchVariant, BENCH_DT};
use deform_core::solver::Solver;
use deform_core::Real;

fn case<T: Real>(c: &mut Criterion, name: &str, variant: BenchVariant, threads: usize) {
    let mut s = bench_cube_solver::<T>(variant, Some(threads)).expect("bench scene");
    for _ in 0..50 {
        s.step(BENCH_DT).expect("warm-up step");
    }
    let n = s.particle_count();
    c.bench_function(&format!("{name}/{n}_particles/{threads}_threads"), |b| {
        b.iter(|| s.step(BENCH_DT).expect("step"))
    });
}

fn bench(c: &mut Criterion) {
    for threads in [1, 2] {
        case::<f64>(c, "bench_cube_small_f64", BenchVariant::Small, threads);
        case::<f32>(c, "bench_cube_small_f32", BenchVariant::Small, threads);
        case::<f64>(c, "bench_cube_big_f64", BenchVariant::Big, threads);
        case::<f32>(c, "bench_cube_big_f32", BenchVariant::Big, threads);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(std::time::Duration::from_secs(1));
    targets = bench
}
criterion_main!(benches);
