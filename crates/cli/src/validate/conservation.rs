//! Conservation (`docs/reference-cases.md`): a free elastic cube (fixed corotated,
//! E = 1e4 Pa, ν = 0.3, ρ = 1000 kg/m³), translating and spinning, with no gravity, no
//! walls and no colliders. APIC conserves linear and angular momentum (the latter with
//! the affine part m D (C − Cᵀ)) to round-off; the total energy of an undamped body
//! stays within a stated bound (5 % here; APIC's transfers dissipate a little).

use std::sync::Arc;
use std::time::Instant;

use deform_core::solver::Solver;
use deform_materials::elastic::fixed_corotated::FixedCorotated;
use deform_mpm::{Body, MaterialGroup, MpmParams, MpmSolver, Volume, Wall};

use super::{CaseResult, Plot, Report};

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Runs the case: 300 steps (1500 without `quick`) at dt = stable_dt.
pub fn run(quick: bool, r: &mut Report) {
    let steps = if quick { 300 } else { 1500 };
    let dx = 1.0 / 32.0;
    let mut params = MpmParams::new([0.0; 3], [2.0; 3], dx);
    params.gravity = [0.0; 3];
    params.wall = Wall::None;
    let (e, nu, rho) = (1e4, 0.3, 1000.0);
    let (mu, lambda) = deform_core::material::lame(e, nu);
    let materials = vec![MaterialGroup {
        name: "fixed-corotated".into(),
        law: Arc::new(FixedCorotated::<f64>::new(mu, lambda)),
        density: rho,
    }];
    let h = dx / 2.0;
    let m = 16;
    let mut positions = Vec::new();
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                positions.push([
                    0.8 + (i as f64 + 0.5) * h,
                    0.8 + (j as f64 + 0.5) * h,
                    0.8 + (k as f64 + 0.5) * h,
                ]);
            }
        }
    }
    let mut body =
        Body::new(0, positions, Volume::Uniform(h * h * h)).with_velocity([0.05, 0.025, -0.0125]);
    body.angular_velocity = [1.0, 2.0, 0.5];
    let mut s = match MpmSolver::<f64>::new(params, materials, vec![body], vec![], vec![]) {
        Ok(s) => s,
        Err(e) => {
            r.notes.push(format!("conservation: {e}"));
            return;
        }
    };
    let d0 = s.diagnostics();
    let e0 = d0.kinetic_energy + d0.elastic_energy;
    let t0 = Instant::now();
    let (mut dp, mut dl, mut de) = (0.0f64, 0.0f64, 0.0f64);
    let mut energy = vec![(0.0, 1.0)];
    let mut failed = false;
    for k in 0..steps {
        let dt = s.stable_dt();
        if let Err(err) = s.step(dt) {
            r.notes.push(format!("conservation: step {k}: {err}"));
            failed = true;
            break;
        }
        let d = s.diagnostics();
        let p: [f64; 3] = std::array::from_fn(|i| d.momentum[i] - d0.momentum[i]);
        let l: [f64; 3] = std::array::from_fn(|i| d.angular_momentum[i] - d0.angular_momentum[i]);
        dp = dp.max(norm(p) / norm(d0.momentum));
        dl = dl.max(norm(l) / norm(d0.angular_momentum));
        let en = d.kinetic_energy + d.elastic_energy;
        de = de.max((en - e0).abs() / e0);
        energy.push((s.time(), en / e0));
    }
    let wall = t0.elapsed().as_secs_f64();
    if failed {
        dp = f64::INFINITY;
        dl = f64::INFINITY;
        de = f64::INFINITY;
    }
    let res = format!("dx = 1/32, {} particles, {steps} steps", s.particle_count());
    let v = "quadratic APIC f64";
    r.results.push(CaseResult::below(
        "conservation",
        "mpm",
        v,
        res.clone(),
        "max ‖ΔP‖ / ‖P₀‖",
        dp,
        1e-12,
        wall,
    ));
    r.results.push(CaseResult::below(
        "conservation",
        "mpm",
        v,
        res.clone(),
        "max ‖ΔL‖ / ‖L₀‖",
        dl,
        1e-10,
        wall,
    ));
    r.results.push(CaseResult::below(
        "conservation",
        "mpm",
        v,
        res,
        "max abs(ΔE) / E₀ (KE + Ψ)",
        de,
        0.05,
        wall,
    ));
    r.plots.push(Plot {
        file: "conservation_energy.svg".into(),
        title: "free spinning cube: total energy / initial".into(),
        x_label: "t (s)".into(),
        y_label: "E / E₀".into(),
        log: false,
        curves: vec![("MPM quadratic APIC".into(), energy, true)],
    });
}
