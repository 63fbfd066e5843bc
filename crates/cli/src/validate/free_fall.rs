//! Free fall of the `bench-cube` scene (`docs/reference-cases.md`): while nothing touches a
//! wall the discrete answer is exact, v_y = −1 − k dt g and
//! mean y = 0.5 − dt (k + g dt k(k+1)/2) after k steps (k = 500: v_y = −1.4905,
//! mean y = 0.437712975).

use std::time::Instant;

use super::bench_cube::{bench_cube_solver, BenchVariant, BENCH_DT};
use deform_core::solver::Solver;
use deform_core::Real;

use super::{CaseResult, Plot, Report};

fn one<T: Real>(steps: usize, tol: f64, label: &str, r: &mut Report) {
    let t0 = Instant::now();
    let mut s = match bench_cube_solver::<T>(BenchVariant::Small, None) {
        Ok(s) => s,
        Err(e) => {
            r.notes.push(format!("free fall ({label}): {e}"));
            return;
        }
    };
    let mass: f64 = {
        let d = s.diagnostics();
        // Σ m v_y / v_y at rest velocity −1.
        -d.momentum[1]
    };
    let g = 9.81;
    let mut traj = vec![(0.0, 0.5)];
    let mut exact = vec![(0.0, 0.5)];
    let mut failed = None;
    for k in 1..=steps {
        if let Err(e) = s.step(BENCH_DT) {
            failed = Some(e.to_string());
            break;
        }
        let kf = k as f64;
        if k % 10 == 0 || k == steps {
            traj.push((s.time(), s.diagnostics().center_of_mass[1]));
            exact.push((
                kf * BENCH_DT,
                0.5 - BENCH_DT * (kf + g * BENCH_DT * kf * (kf + 1.0) / 2.0),
            ));
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let kf = steps as f64;
    let d = s.diagnostics();
    let vy = d.momentum[1] / mass;
    let y = d.center_of_mass[1];
    let vy_exact = -1.0 - kf * BENCH_DT * g;
    let y_exact = 0.5 - BENCH_DT * (kf + g * BENCH_DT * kf * (kf + 1.0) / 2.0);
    let (ev, ey) = match failed {
        None => ((vy - vy_exact).abs(), (y - y_exact).abs()),
        Some(e) => {
            r.notes.push(format!("free fall ({label}) failed: {e}"));
            (f64::INFINITY, f64::INFINITY)
        }
    };
    let res = format!("64³ grid, {} particles, {steps} steps", s.particle_count());
    r.results.push(CaseResult::below(
        "free-fall",
        "mpm",
        &format!("quadratic APIC {label}"),
        res.clone(),
        "abs(v_y − exact) (m/s)",
        ev,
        tol,
        wall,
    ));
    r.results.push(CaseResult::below(
        "free-fall",
        "mpm",
        &format!("quadratic APIC {label}"),
        res,
        "abs(mean y − exact) (m)",
        ey,
        tol,
        wall,
    ));
    if label == "f64" {
        r.plots.push(Plot {
            file: "free_fall.svg".into(),
            title: "bench-cube free fall: mean height".into(),
            x_label: "t (s)".into(),
            y_label: "mean y (m)".into(),
            log: false,
            curves: vec![
                ("exact discrete answer".into(), exact, true),
                ("MPM f64".into(), traj, false),
            ],
        });
    }
}

/// Runs the case: f64 (tolerance 1e−9) and f32 (1e−4), 500 steps (100 with `quick`).
pub fn run(quick: bool, r: &mut Report) {
    let steps = if quick { 100 } else { 500 };
    one::<f64>(steps, 1e-9, "f64", r);
    one::<f32>(steps, 1e-4, "f32", r);
}
