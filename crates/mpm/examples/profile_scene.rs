//! Runs an MPM scene file without output and prints where the step time goes.
//!
//! `cargo run --release -p deform-mpm --example profile_scene -- SCENE.toml [steps] [threads] [rows]`
//!
//! With `rows` it also reads what a `series.csv` row needs after every step (the
//! diagnostics and the collider wrenches, as `deform run` does) and prints that as one
//! more phase; from the first such read the solver ends each step with the τ and Ψ pass
//! of `energy.rs` (counted in the plastic phase, where it runs).
//!
//! It steps at the scene's dt (or the solver's stable dt, which includes the scene's
//! `cfl`, for `dt = "auto"`) for `steps`
//! steps (default 200) and prints ns per particle-step per phase: binning, P2G (with
//! the stress), grid update (walls and colliders), G2P, plastic return, CFL wave-speed estimate.

use std::path::Path;

use deform_core::solver::Solver;
use deform_mpm::scene::build_typed;
use deform_scene::{Scene, TimeStep};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        eprintln!("usage: profile_scene SCENE.toml [steps] [threads]");
        std::process::exit(2);
    };
    let steps: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(200);
    let threads: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2);
    let rows = args.get(3).is_some_and(|a| a == "rows");
    let mut scene = match Scene::load(Path::new(path)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    scene.simulation.threads = Some(threads);
    let registry = deform_materials::registry();
    let mut s = match build_typed::<f64>(&scene, &registry) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let fixed = match scene.simulation.dt {
        TimeStep::Fixed(dt) => Some(dt),
        TimeStep::Auto => None,
    };
    let clock = std::time::Instant::now();
    let mut row_seconds = 0.0;
    let mut wrenches = Vec::new();
    let mut sink = 0.0;
    for k in 0..steps {
        let dt = fixed.unwrap_or_else(|| s.stable_dt());
        if let Err(e) = s.step(dt) {
            eprintln!("step {k}: {e}");
            break;
        }
        if rows {
            let t = std::time::Instant::now();
            sink += s.diagnostics().elastic_energy;
            s.collider_wrenches(&mut wrenches);
            row_seconds += t.elapsed().as_secs_f64();
        }
    }
    std::hint::black_box(sink);
    let wall = clock.elapsed().as_secs_f64();
    let t = s.phase_times();
    let per = |x: f64| x * 1e9 / (t.steps.max(1) as f64 * s.particle_count() as f64);
    println!(
        "{path}: {} particles, {} steps, {threads} threads, {:.1} ns per particle-step (bin {:.1}, p2g {:.1}, grid {:.1}, g2p {:.1}, plastic {:.1}, cfl {:.1}, rows {:.1}); simulated {:.4} s in {wall:.2} s",
        s.particle_count(),
        t.steps,
        per(wall),
        per(t.bin),
        per(t.p2g),
        per(t.grid_update),
        per(t.g2p),
        per(t.plastic),
        per(t.cfl),
        per(row_seconds),
        s.time(),
    );
}
