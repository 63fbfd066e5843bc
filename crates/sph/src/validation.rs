//! Validation studies returning numbers (for `deform validate` and the ignored long
//! tests in `tests/validation.rs`). Each compares with a closed form or a reference.

use std::sync::Arc;

use deform_core::material::Params;
use deform_core::solver::Solver;
use deform_core::Material;

use crate::boundary::{Probe, Region};
use crate::error::SphError;
use crate::particles::{Centering, ParticleSet};
use crate::solver::{BodySpec, Boundary, Integrator, SphParams, SphSolver, Support};

fn law(name: &str, e: f64, nu: f64) -> Result<Arc<dyn Material<f64>>, SphError> {
    Ok(deform_materials::registry().create::<f64>(
        name,
        Params::new()
            .with("youngs_modulus", e)
            .with("poisson_ratio", nu),
    )?)
}

fn body(p: ParticleSet, m: Arc<dyn Material<f64>>, rho: f64, f0: Option<f64>) -> BodySpec {
    BodySpec {
        particles: p,
        material: m,
        material_name: "m".into(),
        material_id: 0,
        density: rho,
        velocity: [0.0; 3],
        initial_deformation: f0
            .map(|a| ([[a, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.0; 3])),
    }
}

fn fixed_free(x_fix: f64, x_probe: f64) -> Boundary {
    Boundary {
        fixed: vec![Region::Box {
            min: [-1e9; 3],
            max: [x_fix, 1e9, 1e9],
        }],
        probes: vec![Probe {
            name: "free_end".into(),
            region: Region::Box {
                min: [x_probe, -1e9, -1e9],
                max: [1e9; 3],
            },
        }],
        ..Default::default()
    }
}

fn run(s: &mut SphSolver, dt: f64, t_end: f64) -> Result<(Vec<f64>, Vec<[f64; 3]>), SphError> {
    let mut t = vec![0.0];
    let mut r = Vec::new();
    s.probe_readings(&mut r);
    let mut x = vec![r[0].position];
    while s.time() < t_end - 1e-9 {
        s.step(dt).map_err(|e| SphError::Scene(e.to_string()))?;
        s.probe_readings(&mut r);
        t.push(s.time());
        x.push(r[0].position);
    }
    Ok((t, x))
}

/// Mean period from successive upward crossings of the mean, s.
fn period(t: &[f64], s: &[f64]) -> f64 {
    let mean = s.iter().sum::<f64>() / s.len() as f64;
    let mut c = Vec::new();
    for k in 1..s.len() {
        if s[k - 1] < mean && s[k] >= mean {
            let a = s[k - 1] - mean;
            let b = s[k] - mean;
            c.push(t[k - 1] + (t[k] - t[k - 1]) * (-a / (b - a)));
        }
    }
    if c.len() < 2 {
        return f64::NAN;
    }
    (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64
}

/// The 4000-particle bar (5 m, E = 100, ρ = 100, ν = 0) released from ε0: returns
/// (period error, amplitude error, max deviation from the series / (ε0 L), wall s, steps)
/// over two periods (40 s), explicit (dt from CFL) or implicit Newmark at `dt`.
pub fn bar4000(
    eps0: f64,
    integrator: Integrator,
    dt: Option<f64>,
) -> Result<(f64, f64, f64, f64, usize), SphError> {
    let (l, c) = (5.0, 1.0);
    let set = ParticleSet::lattice_per_axis(
        [0.0; 3],
        [l, 1.0, 1.0],
        [l / 39.0, 1.0 / 9.0, 1.0 / 9.0],
        Centering::Node,
    )?;
    let params = SphParams {
        integrator,
        support: Support::Spacings(2.5),
        ..Default::default()
    };
    // Neo-Hookean, ν = 0: uniaxial stress μ(a − 1/a) = E ε0 at the stretch a.
    let (mu, target) = (50.0, 100.0 * eps0);
    let a = (target / mu + ((target / mu).powi(2) + 4.0).sqrt()) / 2.0;
    let mut s = SphSolver::new(
        vec![body(set, law("neo-hookean", 100.0, 0.0)?, 100.0, Some(a))],
        params,
        fixed_free(0.0, l - 1e-6),
    )?;
    let dt = dt.unwrap_or(0.5 * s.stable_dt());
    let t_end = 2.0 * 4.0 * l / c;
    let start = std::time::Instant::now();
    let (t, x) = run(&mut s, dt, t_end)?;
    let wall = start.elapsed().as_secs_f64();
    let u: Vec<f64> = x.iter().map(|p| p[0] - l).collect();
    let amp_ref = (a - 1.0) * l;
    let series = |t: f64| -> f64 {
        (1..400)
            .map(|n| {
                let k = (2 * n - 1) as f64;
                let w = k * std::f64::consts::PI * c / (2.0 * l);
                8.0 * amp_ref * (w * t).cos() / (k * k * std::f64::consts::PI.powi(2))
            })
            .sum()
    };
    let dev = t
        .iter()
        .zip(&u)
        .map(|(&t, &u)| (u - series(t)).abs())
        .fold(0.0, f64::max)
        / amp_ref;
    let p = period(&t, &u);
    let amp = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let min = u.iter().fold(0.0f64, |m, &v| m.min(v));
    let amp_meas = 0.5 * (amp.max(u[0]) - min);
    Ok((
        p / (4.0 * l / c) - 1.0,
        amp_meas / amp_ref - 1.0,
        dev,
        wall,
        t.len() - 1,
    ))
}

/// The clamped bar of `shared/BENCH.md` (50 × 5 × 5 at 0.01 m + 3 fixed layers): the
/// longitudinal frequency after a 1 % pre-stretch (`bending` false) or the bending
/// frequency after v_y = 0.05 (x/L)² (`bending` true), Hz, explicit at `dt`.
pub fn clamped_bar(bending: bool, dt: f64, hourglass: f64) -> Result<f64, SphError> {
    let set = ParticleSet::lattice([-0.03, 0.0, 0.0], [0.5, 0.05, 0.05], 0.01, Centering::Cell)?;
    let params = SphParams {
        hourglass,
        ..Default::default()
    };
    let mut boundary = fixed_free(0.0, 0.49);
    if bending {
        boundary.velocity_profile = Some((1, 0, 0.05, 0.5, 2.0));
    }
    let f0 = (!bending).then_some(1.01);
    let mut s = SphSolver::new(
        vec![body(set, law("neo-hookean", 1e6, 0.3)?, 1000.0, f0)],
        params,
        boundary,
    )?;
    let t_end = if bending { 2.2 } else { 0.2 };
    let (t, x) = run(&mut s, dt, t_end)?;
    let comp = if bending { 1 } else { 0 };
    let sig: Vec<f64> = x.iter().map(|p| p[comp]).collect();
    Ok(1.0 / period(&t, &sig))
}

/// Cantilever of length `l`, square section `h`, spacing h / `n_across` (cell-centred),
/// E = 1e8, ν = 0, ρ = 1000, g = 9.81, clamped behind x = 0 by 3 fixed layers; static
/// tip deflection by damped backward Euler. Returns (deflection, Euler–Bernoulli
/// 3 ρ g L⁴ / (2 E h²)), m.
pub fn cantilever_static(l: f64, h: f64, n_across: usize) -> Result<(f64, f64), SphError> {
    let dx = h / n_across as f64;
    let set = ParticleSet::lattice([-3.0 * dx, 0.0, 0.0], [l, h, h], dx, Centering::Cell)?;
    let (e, rho, g) = (1e8, 1000.0, 9.81);
    let params = SphParams {
        integrator: Integrator::BackwardEuler,
        gravity: [0.0, -g, 0.0],
        ..Default::default()
    };
    let mut s = SphSolver::new(
        vec![body(set, law("neo-hookean", e, 0.0)?, rho, None)],
        params,
        fixed_free(0.0, l - 0.5 * dx - 1e-9),
    )?;
    // First bending period ≈ 1.79 L² sqrt(12 ρ / E) / h; steps of a quarter period, BE damps them.
    let t1 = 2.0 * std::f64::consts::PI / (3.516 * (e * h * h / 12.0 / rho).sqrt() / (l * l));
    let dt = 0.5 * t1;
    let mut r = Vec::new();
    let mut last = f64::NAN;
    for _ in 0..40 {
        s.step(dt).map_err(|e| SphError::Scene(e.to_string()))?;
        s.probe_readings(&mut r);
        let y = r[0].position[1] - 0.5 * h;
        if (y - last).abs() < 1e-6 * y.abs() {
            break;
        }
        last = y;
    }
    s.probe_readings(&mut r);
    Ok((
        r[0].position[1] - 0.5 * h,
        -3.0 * rho * g * l.powi(4) / (2.0 * e * h * h),
    ))
}

/// Speed on the cantilever of `shared/BENCH.md` (3.9 × 0.5 × 0.5 m at 0.05 m,
/// 7800 particles, 10 fixed layers, E = 5e6, ν = 0.33, ρ = 1000, gravity): `steps` steps
/// of `dt` after 5 warm-up steps. Returns (ns per particle-step, wall s per simulated s,
/// mean Newton iterations per step, tip deflection at the end, m).
pub fn cantilever_speed(
    integrator: Integrator,
    dt: f64,
    steps: usize,
) -> Result<(f64, f64, f64, f64), SphError> {
    let set = ParticleSet::lattice([-0.5, 0.0, 0.0], [3.4, 0.5, 0.5], 0.05, Centering::Cell)?;
    let params = SphParams {
        integrator,
        gravity: [0.0, -9.81, 0.0],
        ..Default::default()
    };
    let mut s = SphSolver::new(
        vec![body(set, law("neo-hookean", 5e6, 0.33)?, 1000.0, None)],
        params,
        fixed_free(0.0, 3.35),
    )?;
    let step = |s: &mut SphSolver| s.step(dt).map_err(|e| SphError::Scene(e.to_string()));
    for _ in 0..5 {
        step(&mut s)?;
    }
    let it0 = s.stats().total_newton_iterations;
    let start = std::time::Instant::now();
    for _ in 0..steps {
        step(&mut s)?;
    }
    let wall = start.elapsed().as_secs_f64();
    let mut r = Vec::new();
    s.probe_readings(&mut r);
    let n = s.particle_count() as f64;
    let iters = (s.stats().total_newton_iterations - it0) as f64 / steps as f64;
    Ok((
        wall * 1e9 / (steps as f64 * n),
        wall / (steps as f64 * dt),
        iters,
        r[0].position[1] - 0.25,
    ))
}
