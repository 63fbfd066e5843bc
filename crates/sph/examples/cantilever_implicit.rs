//! The implicit BENCH.md cantilever (Newmark, dt 2e-3) for profiling and tuning:
//! `cantilever_implicit [method] [steps] [tolerance] [history] [max-iterations]` with
//! method `newton`, `newton-reuse` or `quasi-newton` (default), 5 warm-up steps, then
//! `steps` timed ones. With `compare` as the sixth argument, the tip trajectory is
//! compared with a converged run (quasi-Newton to 1e-9, which agrees with Newton to
//! round-off on the first steps).
use deform_sph::validation::cantilever_run;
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
    match method.as_str() {
        "newton" => {}
        "newton-reuse" => newton.reuse_factor = true,
        _ => newton.method = NonlinearMethod::QuasiNewton,
    }
    let r = cantilever_run(Integrator::Newmark, 2e-3, 5, steps, newton, false, 0.1).unwrap();
    let mut short = r.clone();
    short.tip_history.clear();
    println!("{short:?}");
    if arg(6).is_some_and(|a| a == "compare") {
        let path = format!("/tmp/cantilever_reference_{steps}.txt");
        let reference: Vec<f64> = match std::fs::read_to_string(&path) {
            Ok(s) => s.lines().map(|l| l.parse().unwrap()).collect(),
            Err(_) => {
                let reference = NewtonParams {
                    tolerance: 1e-9,
                    max_iterations: 100,
                    method: NonlinearMethod::QuasiNewton,
                    ..Default::default()
                };
                let r = cantilever_run(Integrator::Newmark, 2e-3, 5, steps, reference, false, 0.1)
                    .unwrap();
                let text: Vec<String> = r.tip_history.iter().map(|v| format!("{v:e}")).collect();
                std::fs::write(&path, text.join("\n")).unwrap();
                r.tip_history
            }
        };
        let scale = reference.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let dev = r
            .tip_history
            .iter()
            .zip(&reference)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        println!(
            "tip at the end {:.6} m (reference {:.6}), largest deviation {:.3e} m = {:.4} % of the largest deflection",
            r.tip_history.last().unwrap(),
            reference.last().unwrap(),
            dev,
            100.0 * dev / scale
        );
    }
}
