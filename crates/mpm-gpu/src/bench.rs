//! The GPU speed cases of `deform bench --device gpu` (and `crates/mpm-gpu/bench.sh`):
//! the `bench-cube` big scene (140,608 particles), the same cube on a 128³ grid
//! (1,061,208 particles) and the gripper pinch, each timed on the GPU and on the CPU
//! f32 solver in the same run.

use std::time::Instant;

use deform_core::solver::Solver;
use deform_scene::Scene;

/// `scenes/bench_cube_big.toml`.
pub const BENCH_CUBE_BIG: &str = include_str!("../../../scenes/bench_cube_big.toml");

/// The big bench cube on a 128³ grid (dx = 1/128, walls 3 dx): 102³ = 1,061,208 particles.
pub fn bench_cube_128() -> String {
    BENCH_CUBE_BIG
        .replace("dx = 0.015625 ", "dx = 0.0078125 ")
        .replace("wall_thickness = 0.046875", "wall_thickness = 0.0234375")
}

/// One timing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Particles.
    pub particles: usize,
    /// Timed steps.
    pub steps: usize,
    /// Wall seconds of the timed steps (including the final wait for the device).
    pub seconds: f64,
}

impl Timing {
    /// ns per particle-step.
    pub fn ns_per_particle_step(&self) -> f64 {
        self.seconds * 1e9 / (self.steps.max(1) as f64 * self.particles.max(1) as f64)
    }
}

/// `warmup` then `steps` fixed steps of `dt` (the protocol of the bench cube: 50 and
/// 1000 at 1e-4 s), the clock stopped after the state is observed (so queued GPU work
/// is counted).
pub fn time_steps(
    solver: &mut dyn Solver,
    warmup: usize,
    steps: usize,
    dt: f64,
) -> Result<Timing, String> {
    for _ in 0..warmup {
        solver.step(dt).map_err(|e| e.to_string())?;
    }
    let _ = solver.stable_dt();
    let t0 = Instant::now();
    for _ in 0..steps {
        solver.step(dt).map_err(|e| e.to_string())?;
    }
    // Forces the queued steps to finish.
    let _ = solver.stable_dt();
    Ok(Timing {
        particles: solver.particle_count(),
        steps,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Builds the GPU solver (`gpu`) or the CPU f32 solver of a scene text.
pub fn solver(text: &str, name: &str, gpu: bool) -> Result<Box<dyn Solver>, String> {
    let scene = Scene::parse(text, name).map_err(|e| e.to_string())?;
    let registry = deform_materials::registry();
    if gpu {
        crate::scene::build(&scene, &registry)
            .map(|s| Box::new(s) as Box<dyn Solver>)
            .map_err(|e| e.to_string())
    } else {
        deform_mpm::scene::build_typed::<f32>(&scene, &registry)
            .map(|s| Box::new(s) as Box<dyn Solver>)
            .map_err(|e| e.to_string())
    }
}
