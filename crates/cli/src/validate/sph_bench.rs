//! The SPH part of `deform bench`: the bar-wave sweep (resolution × kernel × integrator,
//! the same bar and error measure as the MPM sweep), the speed of the `docs/reference-cases.md`
//! cantilever (explicit and implicit), and implicit against explicit on the
//! 4000-particle 5 m bar over 20 s (wall time and error against the series).

use std::fmt::Write as _;

use super::sph_studies::{
    bar4000, bar_wave, cantilever_run, cantilever_solver_error, cantilever_speed_with,
    cantilever_static_tip, FEM_STATIC_TIP,
};
use deform_sph::{Integrator, KernelKind, NewtonParams, NonlinearMethod};

/// One SPH sweep configuration.
#[derive(Clone, Copy, Debug)]
pub struct SphBarConfig {
    /// Particles along L.
    pub n: usize,
    /// Kernel.
    pub kernel: KernelKind,
    /// Integrator.
    pub integrator: Integrator,
    /// Time step (None: ½ of the CFL step), s.
    pub dt: Option<f64>,
}

impl SphBarConfig {
    /// `cubic explicit`, `cosine newmark dt 0.1` …
    pub fn variant(&self) -> String {
        let k = match self.kernel {
            KernelKind::CubicSpline => "cubic",
            KernelKind::Cosine => "cosine",
        };
        match self.dt {
            Some(dt) => format!("{k} {} dt {dt}", self.integrator.name()),
            None => format!("{k} {}", self.integrator.name()),
        }
    }
}

/// The sweep's configurations up to `max_n` particles along L.
pub fn sweep_configs(max_n: usize) -> Vec<SphBarConfig> {
    let mut out = Vec::new();
    let ns: Vec<usize> = [20usize, 40, 80, 100, 160, 320]
        .into_iter()
        .filter(|&n| n <= max_n)
        .collect();
    for kernel in [KernelKind::CubicSpline, KernelKind::Cosine] {
        for &n in &ns {
            out.push(SphBarConfig {
                n,
                kernel,
                integrator: Integrator::SymplecticEuler,
                dt: None,
            });
        }
    }
    // Implicit steps cost a two-ring Hessian assembly (O(stencil²) per particle) and a
    // sparse Cholesky per Newton iteration: only the coarse bars.
    for dt in [0.2] {
        for &n in ns.iter().filter(|&&n| n <= 40) {
            out.push(SphBarConfig {
                n,
                kernel: KernelKind::CubicSpline,
                integrator: Integrator::Newmark,
                dt: Some(dt),
            });
        }
    }
    out
}

/// One sweep point: (error, wall s, particles, steps), or the failure.
pub fn run_config(cfg: &SphBarConfig) -> Result<(f64, f64, usize, usize), String> {
    bar_wave(cfg.n, cfg.kernel, cfg.integrator, cfg.dt, 1.0)
        .map(|r| (r.error, r.wall_s, r.particles, r.steps))
        .map_err(|e| e.to_string())
}

/// The cantilever speed table (markdown) and its JSON: explicit, Newton with a reused
/// factor, full Newton, and the quasi-Newton solver with Newmark at tolerance 0.01
/// (0.1 diverges: Newmark does not damp what an inexact solve leaves) and with backward
/// Euler at 0.1. The quasi-Newton tip trajectories over 500 steps (1 s, through the
/// largest deflection at 0.96 s) are compared with the converged ones of the same
/// integrator.
pub fn cantilever_table(progress: &mut dyn FnMut(&str)) -> (String, serde_json::Value) {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "| discretisation | integrator | dt (s) | timed steps | ns per particle-step | wall s per simulated s | Newton iterations per step | factorisations per step | tip deflection at the end (m) | largest tip deviation from the converged trajectory / largest deflection | linear solver |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    let mut json = Vec::new();
    let quasi = |tolerance| NewtonParams {
        method: NonlinearMethod::QuasiNewton,
        tolerance,
        ..Default::default()
    };
    let reuse = NewtonParams {
        reuse_factor: true,
        ..Default::default()
    };
    for (second, name, integrator, dt, steps, newton) in [
        (
            false,
            "symplectic-euler",
            Integrator::SymplecticEuler,
            1e-4,
            200usize,
            None,
        ),
        (
            true,
            "symplectic-euler",
            Integrator::SymplecticEuler,
            1e-4,
            200usize,
            None,
        ),
        (
            false,
            "newmark (reused factor)",
            Integrator::Newmark,
            2e-3,
            20,
            Some(reuse),
        ),
        (
            false,
            "newmark",
            Integrator::Newmark,
            2e-3,
            3,
            Some(NewtonParams::default()),
        ),
        (
            false,
            "newmark (quasi-Newton, tolerance 0.01)",
            Integrator::Newmark,
            2e-3,
            500,
            Some(quasi(0.01)),
        ),
        (
            false,
            "backward-euler (quasi-Newton, tolerance 0.1)",
            Integrator::BackwardEuler,
            2e-3,
            500,
            Some(quasi(0.1)),
        ),
        (
            true,
            "backward-euler (quasi-Newton, tolerance 0.1)",
            Integrator::BackwardEuler,
            2e-3,
            500,
            Some(quasi(0.1)),
        ),
    ] {
        let disc = discretisation(second);
        progress(&format!("cantilever {disc} {name} dt {dt}"));
        let quasi = newton
            .as_ref()
            .is_some_and(|n| n.method == NonlinearMethod::QuasiNewton);
        let result = match newton {
            Some(n) if quasi => cantilever_solver_error(integrator, n, steps, second)
                .map(|(r, reference, dev)| (r, Some(dev / reference.largest_deflection()))),
            Some(n) => cantilever_run(integrator, dt, 5, steps, n, second, 0.1).map(|r| (r, None)),
            None => {
                cantilever_speed_with(integrator, dt, steps, false, second, 0.1).map(|r| (r, None))
            }
        };
        match result {
            Ok((r, deviation)) => {
                let dev = deviation.map_or("—".to_string(), |d| format!("{:.3} %", d * 100.0));
                let _ = writeln!(
                    md,
                    "| {disc} | {name} | {dt:e} | {steps} | {:.0} | {:.2} | {:.2} | {:.2} | {:.5} | {dev} | {} |",
                    r.ns_per_particle_step,
                    r.wall_per_simulated_s,
                    r.newton_per_step,
                    r.factorisations_per_step,
                    r.tip,
                    r.linear
                );
                json.push(serde_json::json!({
                    "discretisation": disc,
                    "integrator": name, "dt": dt, "steps": steps,
                    "ns_per_particle_step": r.ns_per_particle_step,
                    "wall_s_per_simulated_s": r.wall_per_simulated_s,
                    "newton_iterations_per_step": r.newton_per_step,
                    "factorisations_per_step": r.factorisations_per_step,
                    "tip_deflection_m": r.tip, "simulated_s": r.time, "linear_solver": r.linear,
                    "tip_deviation_relative": deviation,
                }));
            }
            Err(e) => {
                let _ = writeln!(
                    md,
                    "| {disc} | {name} | {dt:e} | {steps} | failed: {e} | | | | | | |"
                );
            }
        }
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "| discretisation | static tip deflection (m) | against 3D FEM ({FEM_STATIC_TIP} m) | wall s of the static solve |"
    );
    let _ = writeln!(md, "|---|---|---|---|");
    for second in [false, true] {
        let disc = discretisation(second);
        progress(&format!("cantilever {disc} static tip"));
        match cantilever_static_tip(second) {
            Ok((tip, wall)) => {
                let rel = tip / FEM_STATIC_TIP - 1.0;
                let _ = writeln!(
                    md,
                    "| {disc} | {tip:.4} | {:+.2} % | {wall:.1} |",
                    rel * 100.0
                );
                json.push(serde_json::json!({
                    "discretisation": disc, "static_tip_m": tip,
                    "static_tip_error_relative": rel, "static_wall_s": wall,
                }));
            }
            Err(e) => {
                let _ = writeln!(md, "| {disc} | failed: {e} | | |");
            }
        }
    }
    (md, serde_json::Value::Array(json))
}

/// The name of a cantilever discretisation in the tables.
fn discretisation(second_order: bool) -> &'static str {
    if second_order {
        "second order, face clamp (6900 particles)"
    } else {
        "first order (7800 particles)"
    }
}

/// Implicit vs explicit on the 4000-particle bar (0.2 N, ε0 = 0.002), 20 s simulated
/// (one period): markdown and JSON.
pub fn bar4000_table(progress: &mut dyn FnMut(&str)) -> (String, serde_json::Value) {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "| integrator (implicit: reused factor) | dt (s) | steps | wall s for 20 s | period error | amplitude error | max deviation from the series / (ε₀ L) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    let mut json = Vec::new();
    for (integrator, dt) in [
        (Integrator::SymplecticEuler, None),
        (Integrator::Newmark, Some(0.1)),
        (Integrator::Newmark, Some(0.25)),
    ] {
        progress(&format!("4000-particle bar {} {dt:?}", integrator.name()));
        // Implicit runs reuse the factor (modified Newton): a full Newton step on this
        // bar costs a two-ring assembly and a factorisation per iteration.
        match bar4000(0.002, integrator, dt, 20.0, integrator.is_implicit()) {
            Ok((dp, da, dev, wall, steps)) => {
                let dts = dt.map_or("CFL/2".to_string(), |d| format!("{d}"));
                let _ = writeln!(
                    md,
                    "| {} | {dts} | {steps} | {wall:.2} | {:+.2} % | {:+.2} % | {dev:.3} |",
                    integrator.name(),
                    dp * 100.0,
                    da * 100.0
                );
                json.push(serde_json::json!({
                    "integrator": integrator.name(), "dt": dt, "steps": steps,
                    "wall_s": wall, "period_error": dp, "amplitude_error": da,
                    "max_deviation": dev,
                }));
            }
            Err(e) => {
                let _ = writeln!(
                    md,
                    "| {} | {dt:?} | failed: {e} | | | | |",
                    integrator.name()
                );
            }
        }
    }
    (md, serde_json::Value::Array(json))
}
