//! One scene, two discretisations (issue 6): the 5 m bar of
//! `scenes/seed_bar_4000.toml` (5 × 1 × 1 m, Neo-Hookean E = 100 Pa, ν = 0,
//! ρ = 100 kg/m³, face x = 0 fixed) released from the static stretch of its 20 N end
//! load (ε₀ = 0.2: nominal stress 20 Pa, stretch a = 1.2198), run by SPH (the scene's
//! 40 × 10 × 10 particles, spacing 0.128 × 0.111 m) and by MPM (quadratic APIC, 2
//! particles per cell per axis: 20 cells along L gives the same 0.125 m particle spacing,
//! 40 cells half of it), and compared with each other and with a converged 1D answer.
//!
//! Why a 1D answer is exact here: with ν = 0 the Neo-Hookean law has λ = 0, so
//! P = μ (F − F⁻ᵀ); under F = diag(a, 1, 1) the lateral stresses μ (1 − 1) vanish, so
//! the lateral stretches stay 1 and the bar is exactly the 1D problem
//! ρ ü = ∂P/∂X, P = μ (a − 1/a), a = ∂x/∂X. It is nonlinear (the unloading front
//! steepens into a shock because the wave speed sqrt(P'(a)/ρ) grows as a falls), so there
//! is no series; the reference is a 1D Lagrangian chain of 2000 elements (velocity
//! Verlet), whose period is converged to 1e−4 (1000 / 2000 / 4000 / 8000 elements:
//! 19.9054 / 19.9047 / 19.9049 / 19.9048 s over the 41 s window).
//!
//! Rows: the period of each solver against the reference, the SPH–MPM period
//! difference (issue 4: within 5 %) and the RMS difference of their free-end
//! trajectories relative to the initial end displacement.

use std::time::Instant;

use super::signal::trajectory_period;
use super::sph_studies::{bar4000_trajectory, neo_hookean_stretch};
use deform_core::material::Params;
use deform_core::solver::{run_until, Solver};
use deform_mpm::{Body, Collider, MaterialGroup, MpmParams, MpmSolver, Shape, Volume, Wall};
use deform_sph::Integrator;

use super::{CaseResult, Plot, Report};

/// Bar length, m.
const L: f64 = 5.0;
/// Young's modulus, Pa.
const E: f64 = 100.0;
/// Density, kg/m³.
const RHO: f64 = 100.0;
/// End load / (E A): the scene's 20 N on 1 m².
const EPS0: f64 = 0.2;

/// A trajectory: (t, u) of the free end, s and m.
pub type Trajectory = Vec<(f64, f64)>;

/// Linear interpolation of a trajectory at `t`.
fn at(traj: &[(f64, f64)], t: f64) -> f64 {
    let k = traj.partition_point(|p| p.0 < t);
    if k == 0 {
        return traj[0].1;
    }
    if k >= traj.len() {
        return traj[traj.len() - 1].1;
    }
    let (a, b) = (traj[k - 1], traj[k]);
    a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0).max(1e-300)
}

/// The converged 1D answer: a chain of `n` elements of P = μ (a − 1/a) (nominal stress
/// on the unit section), node 0 fixed, released from the uniform stretch `a0`;
/// central differences at 0.5 × the stiffest element's CFL step. Returns the
/// displacement of the material point X = `x_probe` every `sample` s up to `t_end`.
pub fn reference_1d(n: usize, a0: f64, x_probe: f64, t_end: f64, sample: f64) -> Trajectory {
    let mu = E / 2.0;
    let dx = L / n as f64;
    // Node masses (lumped), kg on the 1 m² section.
    let mut m = vec![RHO * dx; n + 1];
    m[0] *= 0.5;
    m[n] *= 0.5;
    let mut u: Vec<f64> = (0..=n).map(|i| (a0 - 1.0) * i as f64 * dx).collect();
    let mut v = vec![0.0; n + 1];
    let mut f = vec![0.0; n + 1];
    // Largest wave speed over the stretches reached (a ≥ 0.5 here): P'(a) = μ (1 + 1/a²).
    let c_max = (mu * (1.0 + 4.0) / RHO).sqrt();
    let dt = 0.5 * dx / c_max;
    let probe = |u: &[f64]| {
        let s = (x_probe / dx).clamp(0.0, n as f64);
        let k = (s.floor() as usize).min(n - 1);
        let w = s - k as f64;
        u[k] * (1.0 - w) + u[k + 1] * w
    };
    let mut out = vec![(0.0, probe(&u))];
    let mut t = 0.0;
    let mut next = sample;
    let forces = |u: &[f64], f: &mut [f64]| {
        f.iter_mut().for_each(|x| *x = 0.0);
        for e in 0..n {
            let a = 1.0 + (u[e + 1] - u[e]) / dx;
            let p = mu * (a - 1.0 / a);
            f[e] += p;
            f[e + 1] -= p;
        }
    };
    forces(&u, &mut f);
    while t < t_end {
        // Velocity Verlet (symplectic, second order).
        for i in 1..=n {
            v[i] += 0.5 * dt * f[i] / m[i];
            u[i] += dt * v[i];
        }
        forces(&u, &mut f);
        for i in 1..=n {
            v[i] += 0.5 * dt * f[i] / m[i];
        }
        t += dt;
        if t >= next - 1e-12 {
            out.push((t, probe(&u)));
            next += sample;
        }
    }
    out
}

/// The MPM run of the same bar: `cells` grid cells along L (dx = L / cells), 2 particles
/// per cell per axis, quadratic APIC, the root held by a sticky half-space, CFL dt.
/// Returns the trajectory of the last particle layer (X = L − dx/4), the wall time and
/// the particle count.
pub fn mpm_bar(cells: usize, a0: f64, t_end: f64) -> Result<(Trajectory, f64, usize), String> {
    let dx = L / cells as f64;
    let h = dx / 2.0;
    let x0 = 4.0 * dx;
    let side = 1.0;
    let n_side = (side / h).round() as usize;
    let mut params = MpmParams::new(
        [0.0; 3],
        [x0 + L * a0 + 6.0 * dx, side + 4.0 * dx, side + 4.0 * dx],
        dx,
    );
    params.gravity = [0.0; 3];
    params.wall = Wall::None;
    let law = deform_materials::registry()
        .create::<f64>(
            "neo-hookean",
            Params::new()
                .with("youngs_modulus", E)
                .with("poisson_ratio", 0.0),
        )
        .map_err(|e| e.to_string())?;
    let materials = vec![MaterialGroup {
        name: "bar".into(),
        law,
        density: RHO,
    }];
    let nx = (L / h).round() as usize;
    let (y0, z0) = (2.0 * dx, 2.0 * dx);
    let mut positions = Vec::with_capacity(nx * n_side * n_side);
    for i in 0..nx {
        for j in 0..n_side {
            for k in 0..n_side {
                let xr = (i as f64 + 0.5) * h;
                positions.push([
                    x0 + xr * a0,
                    y0 + (j as f64 + 0.5) * h,
                    z0 + (k as f64 + 0.5) * h,
                ]);
            }
        }
    }
    let mut body = Body::new(0, positions, Volume::Uniform(h * h * h));
    body.deformation_gradient = [[a0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let root = Collider::new_static(
        "root",
        Shape::HalfSpace {
            normal: [1.0, 0.0, 0.0],
        },
        [x0, 0.0, 0.0],
    );
    let mut s = MpmSolver::<f64>::new(params, materials, vec![body], vec![root], vec![])
        .map_err(|e| e.to_string())?;
    let x_tip = (nx as f64 - 0.5) * h;
    let layer = n_side * n_side;
    let tip_first = (nx - 1) * layer;
    let tip = |s: &MpmSolver<f64>| {
        let p = s.particles();
        let mut sum = 0.0;
        for (k, &id) in p.ids().iter().enumerate() {
            if id as usize >= tip_first {
                sum += p.positions()[k].x;
            }
        }
        sum / layer as f64 - x0 - x_tip
    };
    let mut out = vec![(0.0, tip(&s))];
    let t0 = Instant::now();
    run_until(
        &mut s,
        t_end,
        1e-12,
        |s| s.stable_dt().min(t_end - s.time() + 1e-12),
        |s| out.push((s.time(), tip(s))),
    )
    .map_err(|e| e.to_string())?;
    Ok((out, t0.elapsed().as_secs_f64(), s.particle_count()))
}

/// The case: SPH vs MPM vs the 1D reference on the 20 N bar (`quick`: 25 s, one period
/// of crossings, MPM at 20 cells; full: 41 s, two periods, MPM at 20 and 40 cells).
pub fn run(quick: bool, r: &mut Report) {
    let case = "bar-20N-two-discretisations";
    let t_end = if quick { 25.0 } else { 41.0 };
    let a0 = neo_hookean_stretch(E, EPS0);
    let u0 = (a0 - 1.0) * L;
    let t_ref = Instant::now();
    let reference = reference_1d(2000, a0, L, t_end, 0.01);
    let ref_wall = t_ref.elapsed().as_secs_f64();
    let p_ref = trajectory_period(&reference);
    r.notes.push(format!(
        "20 N bar: 1D reference (2000 elements) period {p_ref:.4} s (linear theory 4L/c = 20 s), initial end displacement {u0:.4} m"
    ));
    r.results.push(CaseResult::info(
        case,
        "1d-reference",
        "Lagrangian chain, velocity Verlet",
        "2000 elements",
        "period (s)",
        p_ref,
        ref_wall,
    ));
    let sph = bar4000_trajectory(EPS0, Integrator::SymplecticEuler, None, t_end, false);
    let mut curves = vec![(
        "1D reference".to_string(),
        reference.iter().step_by(10).cloned().collect::<Vec<_>>(),
        true,
    )];
    let mut sph_traj: Option<(Trajectory, f64)> = None;
    match sph {
        Ok(tr) => {
            let traj: Trajectory = tr.t.iter().copied().zip(tr.u.iter().copied()).collect();
            let p = trajectory_period(&traj);
            r.results.push(CaseResult::below(
                case,
                "sph",
                "cubic spline, explicit",
                format!("40 × 10 × 10 = 4000 particles, {} steps", tr.steps),
                "abs(period / reference − 1)",
                (p / p_ref - 1.0).abs(),
                0.05,
                tr.wall_s,
            ));
            let stride = (traj.len() / 300).max(1);
            curves.push((
                "SPH".into(),
                traj.iter().step_by(stride).cloned().collect(),
                false,
            ));
            sph_traj = Some((traj, p));
        }
        Err(e) => {
            r.notes.push(format!("20 N bar SPH failed: {e}"));
            r.results.push(CaseResult::below(
                case,
                "sph",
                "cubic spline, explicit",
                "4000 particles",
                "abs(period / reference − 1)",
                f64::INFINITY,
                0.05,
                0.0,
            ));
        }
    }
    let cells_list: &[usize] = if quick { &[20] } else { &[20, 40] };
    for &cells in cells_list {
        match mpm_bar(cells, a0, t_end) {
            Ok((traj, wall, n)) => {
                let p = trajectory_period(&traj);
                let res = format!("{cells} cells along L, {n} particles");
                r.results.push(CaseResult::below(
                    case,
                    "mpm",
                    "quadratic APIC f64",
                    res.clone(),
                    "abs(period / reference − 1)",
                    (p / p_ref - 1.0).abs(),
                    0.05,
                    wall,
                ));
                let stride = (traj.len() / 300).max(1);
                curves.push((
                    format!("MPM {cells} cells"),
                    traj.iter().step_by(stride).cloned().collect(),
                    false,
                ));
                if let Some((ts, ps)) = &sph_traj {
                    let dp = (ps / p - 1.0).abs();
                    r.results.push(CaseResult::below(
                        case,
                        "sph vs mpm",
                        "same scene",
                        format!("4000 SPH particles / {res}"),
                        "abs(period SPH / period MPM − 1)",
                        dp,
                        0.05,
                        0.0,
                    ));
                    let samples = 400;
                    let rms = ((0..=samples)
                        .map(|k| {
                            let t = t_end * k as f64 / samples as f64;
                            (at(ts, t) - at(&traj, t)).powi(2)
                        })
                        .sum::<f64>()
                        / (samples + 1) as f64)
                        .sqrt();
                    r.results.push(CaseResult::info(
                        case,
                        "sph vs mpm",
                        "same scene",
                        format!("4000 SPH particles / {res}"),
                        "RMS(u_SPH − u_MPM) / u(0)",
                        rms / u0,
                        0.0,
                    ));
                    r.notes.push(format!(
                        "20 N bar: period SPH {ps:.4} s, MPM ({cells} cells) {p:.4} s, reference {p_ref:.4} s; SPH−MPM period difference {:.2} %, RMS trajectory difference {:.2} % of u(0)",
                        dp * 100.0,
                        rms / u0 * 100.0
                    ));
                }
            }
            Err(e) => {
                r.notes
                    .push(format!("20 N bar MPM {cells} cells failed: {e}"));
                r.results.push(CaseResult::below(
                    case,
                    "mpm",
                    "quadratic APIC f64",
                    format!("{cells} cells"),
                    "abs(period / reference − 1)",
                    f64::INFINITY,
                    0.05,
                    0.0,
                ));
            }
        }
    }
    r.plots.push(Plot {
        file: "bar_20n_sph_mpm.svg".into(),
        title: "20 N bar (ε₀ = 0.2): free-end displacement, SPH vs MPM vs 1D reference".into(),
        x_label: "t after release (s)".into(),
        y_label: "u (m)".into(),
        log: false,
        curves,
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_1d_small_strain_matches_the_linear_period() {
        // ε₀ = 0.002: the chain must give 4L/c = 20 s within 0.5 %.
        let a0 = neo_hookean_stretch(E, 0.002);
        let tr = reference_1d(400, a0, L, 41.0, 0.01);
        let p = trajectory_period(&tr);
        assert!((p / 20.0 - 1.0).abs() < 0.005, "{p}");
    }

    #[test]
    #[ignore = "convergence of the 1D reference"]
    fn reference_1d_convergence() {
        let a0 = neo_hookean_stretch(E, EPS0);
        for n in [1000, 2000, 4000, 8000] {
            let p = trajectory_period(&reference_1d(n, a0, L, 41.0, 0.01));
            let q = trajectory_period(&reference_1d(n, a0, L, 25.0, 0.01));
            eprintln!("{n} elements: period {p:.5} s (41 s window), {q:.5} s (25 s window)");
        }
    }

    #[test]
    #[ignore = "long (about 20 s): prints the case (DEFORM_QUICK=1: the quick variant)"]
    fn bar_20n_full() {
        let mut r = Report::default();
        run(std::env::var("DEFORM_QUICK").is_ok(), &mut r);
        for row in &r.results {
            eprintln!("{row:?}");
        }
        for n in &r.notes {
            eprintln!("{n}");
        }
        assert!(r.results.iter().all(|row| row.pass));
    }
}
