//! Prints ns per particle-step of the bench cube (`docs/reference-cases.md`).
//!
//! `cargo run --release -p deform-cli --example bench_cube -- [small|big] [f32|f64] [threads] [steps] [warmup]`

use deform_cli::bench_cube::{bench_cube_timed, BenchVariant, Precision};

/// User + system CPU seconds of this process (Linux `/proc/self/stat`, 100 Hz ticks).
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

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
    let cpu0 = cpu_seconds();
    let res = bench_cube_timed(variant, precision, warmup, steps, Some(threads));
    let cpu = cpu_seconds() - cpu0;
    if let Ok(r) = &res {
        println!(
            "cpu seconds (setup + warm-up + timed, all threads) {cpu:.2}; cpu ns per timed particle-step ≈ {:.1}",
            cpu * 1e9 / ((r.steps + warmup) as f64 * r.particles as f64)
        );
    }
    match res {
        Ok(r) => println!(
            "{variant:?} {precision:?} threads={threads} particles={} steps={} seconds={:.3} ns_per_particle_step={:.1} (bin {:.1}, p2g {:.1}, grid {:.1}, g2p {:.1}, plastic {:.1}, cfl {:.1})",
            r.particles, r.steps, r.seconds, r.ns_per_particle_step, r.phases_ns[0], r.phases_ns[1], r.phases_ns[2], r.phases_ns[3], r.phases_ns[4], r.phases_ns[5]
        ),
        Err(e) => {
            eprintln!("bench failed: {e}");
            std::process::exit(1);
        }
    }
}
