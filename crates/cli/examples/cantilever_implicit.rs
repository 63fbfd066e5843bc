//! The implicit reference cantilever (Newmark, dt 2e-3) for profiling and tuning:
//! `cantilever_implicit [method] [steps] [tolerance] [history] [max-iterations] [compare]`
//! with method `newton`, `newton-reuse` or `quasi-newton` (default); 5 warm-up steps,
//! then `steps` timed ones. With `compare`, the tip trajectory is compared with the
//! converged one (`sph_studies::cantilever_solver_error`). `BE=1` in the environment:
//! backward Euler instead of Newmark. `SECOND_ORDER=1`: the second-order discretisation
//! with the clamp on the face (`sph_studies::cantilever_solver`).
use deform_cli::sph_studies::{cantilever_run, cantilever_solver_error};
use deform_sph::{Integrator, NewtonParams, NonlinearMethod};

fn main() {
    let arg = |k: usize| std::env::args().nth(k);
    let method = arg(1).unwrap_or_else(|| "quasi-newton".into());
    let steps = arg(2).and_then(|s| s.parse().ok()).unwrap_or(50);
    let mut newton = NewtonParams::default();
    if let Some(t) = arg(3).and_then(|s| s.parse().ok()) {
        newton.tolerance = t;
    }
    if let Some(m) = arg(4).and_then(|s| s.parse().ok()) {
        newton.lbfgs_history = m;
    }
    if let Some(m) = arg(5).and_then(|s| s.parse().ok()) {
        newton.max_iterations = m;
    }
    let integrator = if std::env::var("BE").is_ok() {
        Integrator::BackwardEuler
    } else {
        Integrator::Newmark
    };
    let second = std::env::var("SECOND_ORDER").is_ok();
    match method.as_str() {
        "newton" => {}
        "newton-reuse" => newton.reuse_factor = true,
        _ => newton.method = NonlinearMethod::QuasiNewton,
    }
    let print = |r: &deform_cli::sph_studies::CantileverSpeed| {
        println!(
            "{:.0} ns per particle-step, {:.2} wall s per simulated s, {:.2} iterations and {:.2} factorisations per step, tip {:.6} m at {:.3} s, {}",
            r.ns_per_particle_step,
            r.wall_per_simulated_s,
            r.newton_per_step,
            r.factorisations_per_step,
            r.tip,
            r.time,
            r.linear
        )
    };
    if arg(6).is_some_and(|a| a == "compare") {
        let (r, reference, dev) =
            cantilever_solver_error(integrator, newton, steps, second).unwrap();
        print(&r);
        let scale = reference.largest_deflection();
        println!(
            "reference tip {:.6} m; largest tip deviation {dev:.3e} m = {:.4} % of the largest deflection",
            reference.tip,
            100.0 * dev / scale
        );
    } else {
        let r = cantilever_run(integrator, 2e-3, 5, steps, newton, second, 0.1).unwrap();
        print(&r);
    }
}
