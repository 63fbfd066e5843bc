//! Prints ns per particle-step of the bench cube (`shared/BENCH.md`).
//!
//! `cargo run --release -p deform-mpm --example bench_cube -- [small|big] [f32|f64] [threads] [steps] [warmup]`

use deform_mpm::bench::{bench_cube_timed, BenchVariant, Precision};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let variant = match args.first().map(String::as_str) {
        Some("small") => BenchVariant::Small,
        _ => BenchVariant::Big,
    };
    let precision = match args.get(1).map(String::as_str) {
        Some("f32") => Precision::F32,
        _ => Precision::F64,
    };
    let threads = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2);
    let steps = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let warmup = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(50);
    match bench_cube_timed(variant, precision, warmup, steps, Some(threads)) {
        Ok(r) => println!(
            "{variant:?} {precision:?} threads={threads} particles={} steps={} seconds={:.3} ns_per_particle_step={:.1}",
            r.particles, r.steps, r.seconds, r.ns_per_particle_step
        ),
        Err(e) => {
            eprintln!("bench failed: {e}");
            std::process::exit(1);
        }
    }
}
