//! The `bench-cube` scene of `docs/reference-cases.md` built directly on the MPM solver
//! (no scene file), and a timer for it: used by `deform validate` (free fall), the
//! criterion bench `crates/cli/benches/bench_cube.rs`, the example
//! `crates/cli/examples/bench_cube.rs` and the MPM tests of this crate (free fall, no
//! allocation in a warm step). It lives here, not in `deform-mpm`, so that the solver
//! depends on the built-in laws only in its tests.

use std::sync::Arc;
use std::time::Instant;

use deform_core::solver::Solver;
use deform_core::Real;
use deform_materials::elastic::fixed_corotated::FixedCorotated;
use deform_mpm::{Body, MaterialGroup, MpmError, MpmParams, MpmSolver, Volume};
use deform_scene::sampling::lattice_points;
use deform_scene::Shape;

/// Which cube.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchVariant {
    /// [0.4, 0.6]³: 26³ = 17,576 particles.
    Small,
    /// [0.3, 0.7]³: 52³ = 140,608 particles.
    Big,
}

/// Scalar type of the run: the scene's `precision`.
pub use deform_scene::Precision;

/// The time step of the scene, s.
pub const BENCH_DT: f64 = 1e-4;

/// The bench-cube solver: n = 64 grid on [0, 1]³, fixed corotated E = 1e5 Pa, ν = 0.3,
/// ρ = 1000 kg/m³, 2×2×2 particles per cell, v₀ = (0, −1, 0), gravity −9.81 ŷ,
/// separate walls 3 nodes thick, quadratic APIC. `threads`: see `MpmParams::threads`.
pub fn bench_cube_solver<T: Real>(
    variant: BenchVariant,
    threads: Option<usize>,
) -> Result<MpmSolver<T>, MpmError> {
    let n = 64.0;
    let dx = 1.0 / n;
    let mut params = MpmParams::new([0.0; 3], [1.0; 3], dx);
    params.threads = threads;
    let (e, nu, rho) = (1e5, 0.3, 1000.0);
    let (mu, lambda) = deform_core::material::lame(e, nu);
    let materials = vec![MaterialGroup {
        name: "fixed-corotated".into(),
        law: Arc::new(FixedCorotated::<T>::new(mu, lambda)),
        density: rho,
    }];
    let (lo, hi) = match variant {
        BenchVariant::Small => (0.4, 0.6),
        BenchVariant::Big => (0.3, 0.7),
    };
    let h = dx / 2.0;
    let cube = Shape::Box {
        min: [lo; 3],
        max: [hi; 3],
    };
    let positions = lattice_points(&cube, [0.0; 3], dx, [2; 3]);
    let body = Body::new(0, positions, Volume::Uniform(h * h * h)).with_velocity([0.0, -1.0, 0.0]);
    MpmSolver::new(params, materials, vec![body], vec![], vec![])
}

/// Result of [`bench_cube_timed`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BenchResult {
    /// Particles.
    pub particles: usize,
    /// Timed steps.
    pub steps: usize,
    /// Wall-clock seconds of the timed steps.
    pub seconds: f64,
    /// seconds / (steps × particles), ns.
    pub ns_per_particle_step: f64,
    /// ns per particle-step by phase: bin, p2g, grid update, g2p, plastic, CFL estimate.
    pub phases_ns: [f64; 6],
}

fn run<T: Real>(
    variant: BenchVariant,
    warmup: usize,
    steps: usize,
    threads: Option<usize>,
) -> Result<BenchResult, String> {
    let mut s = bench_cube_solver::<T>(variant, threads).map_err(|e| e.to_string())?;
    for _ in 0..warmup {
        s.step(BENCH_DT).map_err(|e| e.to_string())?;
    }
    s.reset_phase_times();
    let t0 = Instant::now();
    for _ in 0..steps {
        s.step(BENCH_DT).map_err(|e| e.to_string())?;
    }
    let seconds = t0.elapsed().as_secs_f64();
    let particles = s.particle_count();
    let pt = s.phase_times();
    let per = |x: f64| x * 1e9 / (steps.max(1) as f64 * particles as f64);
    Ok(BenchResult {
        phases_ns: [
            per(pt.bin),
            per(pt.p2g),
            per(pt.grid_update),
            per(pt.g2p),
            per(pt.plastic),
            per(pt.cfl),
        ],
        particles,
        steps,
        seconds,
        ns_per_particle_step: seconds * 1e9 / (steps.max(1) as f64 * particles as f64),
    })
}

/// Times the bench cube: `warmup` steps, then `steps` timed steps (the protocol of
/// `docs/reference-cases.md` is 50 and 1000), on `threads` threads (`None`: rayon's global pool).
pub fn bench_cube_timed(
    variant: BenchVariant,
    precision: Precision,
    warmup: usize,
    steps: usize,
    threads: Option<usize>,
) -> Result<BenchResult, String> {
    match precision {
        Precision::F32 => run::<f32>(variant, warmup, steps, threads),
        Precision::F64 => run::<f64>(variant, warmup, steps, threads),
    }
}

/// ns per particle-step of the bench cube with 50 warm-up steps and `steps` timed steps
/// on rayon's global pool (NaN if the run failed, which the scene never does).
pub fn bench_cube(variant: BenchVariant, precision: Precision, steps: usize) -> f64 {
    bench_cube_timed(variant, precision, 50, steps, None)
        .map_or(f64::NAN, |r| r.ns_per_particle_step)
}
