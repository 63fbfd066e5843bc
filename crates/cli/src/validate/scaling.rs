//! Scaling of the MPM step (`deform bench`): a falling fixed-corotated cube (the
//! `bench-cube` material and grid, `docs/reference-cases.md`) of m³ particles at spacing
//! dx/2 on the 64³ grid, 5 warm-up steps then `steps` timed steps at dt = 1e−4 s;
//! ns per particle-step = time / (steps × particles). Peak memory is the process's
//! VmHWM from /proc/self/status.

use std::sync::Arc;
use std::time::Instant;

use deform_core::solver::Solver;
use deform_materials::elastic::fixed_corotated::FixedCorotated;
use deform_mpm::{Body, MaterialGroup, MpmParams, MpmSolver, Volume};

/// One scaling measurement.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScalingPoint {
    /// Particles.
    pub particles: usize,
    /// Threads.
    pub threads: usize,
    /// Timed steps.
    pub steps: usize,
    /// ns per particle-step.
    pub ns_per_particle_step: f64,
    /// VmHWM after the run, MiB (peak of the whole process so far).
    pub peak_mib: f64,
}

/// Peak resident set size of this process (VmHWM), MiB; NaN where /proc is absent.
pub fn peak_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<f64>().ok())
            })
        })
        .map_or(f64::NAN, |kib| kib / 1024.0)
}

/// Times a cube of `m³` particles on `threads` threads.
pub fn cube(m: usize, threads: usize, steps: usize) -> Result<ScalingPoint, String> {
    let dx = 1.0 / 64.0;
    let h = dx / 2.0;
    let mut params = MpmParams::new([0.0; 3], [1.0; 3], dx);
    params.threads = Some(threads);
    let (e, nu, rho) = (1e5, 0.3, 1000.0);
    let (mu, lambda) = deform_core::material::lame(e, nu);
    let materials = vec![MaterialGroup {
        name: "fixed-corotated".into(),
        law: Arc::new(FixedCorotated::<f32>::new(mu, lambda)),
        density: rho,
    }];
    let lo = 0.5 - 0.5 * m as f64 * h;
    let mut positions = Vec::with_capacity(m * m * m);
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                positions.push([
                    lo + (i as f64 + 0.5) * h,
                    lo + (j as f64 + 0.5) * h,
                    lo + (k as f64 + 0.5) * h,
                ]);
            }
        }
    }
    let body = Body::new(0, positions, Volume::Uniform(h * h * h)).with_velocity([0.0, -1.0, 0.0]);
    let mut s = MpmSolver::<f32>::new(params, materials, vec![body], vec![], vec![])
        .map_err(|e| e.to_string())?;
    for _ in 0..5 {
        s.step(1e-4).map_err(|e| e.to_string())?;
    }
    let t0 = Instant::now();
    for _ in 0..steps {
        s.step(1e-4).map_err(|e| e.to_string())?;
    }
    let secs = t0.elapsed().as_secs_f64();
    let n = s.particle_count();
    Ok(ScalingPoint {
        particles: n,
        threads,
        steps,
        ns_per_particle_step: secs * 1e9 / (steps as f64 * n as f64),
        peak_mib: peak_mib(),
    })
}
