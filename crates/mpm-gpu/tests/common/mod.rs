//! Helpers shared by the GPU tests: the adapter probe, the soft block thrown at the floor
//! that the law tests run, and the end state of a run by particle id.

#![allow(dead_code)]

use deform_core::solver::{FrameData, Solver};
use deform_mpm_gpu::probe_adapter;

/// The adapter's name, or `None` (printing why) when there is none: the test returns.
pub fn adapter() -> Option<String> {
    match probe_adapter() {
        Ok(a) => Some(a.name),
        Err(e) => {
            eprintln!("skipping the GPU test: {e}");
            None
        }
    }
}

/// A soft block (512 particles, dx = 1 cm) thrown obliquely at 1.2 m/s against the
/// sticky floor wall band; `law` is the material's model and parameter lines.
pub fn block_scene(law: &str) -> String {
    format!(
        r#"
[simulation]
solver = "mpm"
end_time = 0.004
dt = 1e-4
gravity = [0.0, -9.81, 0.0]

[mpm]
domain_min = [0.0, 0.0, 0.0]
domain_max = [0.2, 0.2, 0.2]
dx = 0.01
wall = "sticky"

[[material]]
name = "block"
{law}
density = 1000

[[body]]
material = "block"
shape = "box"
min = [0.08, 0.025, 0.08]
max = [0.12, 0.065, 0.12]
particles_per_cell = 2
velocity = [0.6, -1.0, 0.3]
"#
    )
}

/// Positions and velocities by particle id, and the diagnostics of the end state.
pub struct End {
    pub x: Vec<[f64; 3]>,
    pub v: Vec<[f64; 3]>,
    pub elastic: f64,
    /// The largest accumulated plastic strain α.
    pub alpha: f64,
    /// `Solver::stable_dt` of the end state, s.
    pub stable_dt: f64,
    /// The smallest det F = det Fe det Fp.
    pub jmin: f64,
}

/// `steps` steps of `dt`, then the end state.
pub fn run(mut s: Box<dyn Solver>, steps: usize, dt: f64) -> End {
    for k in 0..steps {
        s.step(dt).unwrap_or_else(|e| panic!("step {k}: {e}"));
    }
    let mut f = FrameData::default();
    s.frame(&mut f);
    let n = f.position.len();
    let (mut x, mut v) = (f.position.clone(), f.velocity.clone());
    if f.id.len() == n {
        for k in 0..n {
            x[f.id[k] as usize] = f.position[k];
            v[f.id[k] as usize] = f.velocity[k];
        }
    }
    let d = s.diagnostics();
    End {
        x,
        v,
        elastic: d.elastic_energy,
        jmin: d.min_jacobian,
        alpha: f.plastic_strain.iter().cloned().fold(0.0, f64::max),
        stable_dt: s.stable_dt(),
    }
}

pub fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

pub fn max_dist(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| dist(p, q)).fold(0.0, f64::max)
}
