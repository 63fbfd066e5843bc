//! `gripper_pinch_dough` as shipped (fixed corotated + von Mises dough, two keyframed
//! `separate` fingers with the particle tool contact and push-out, a frictional table):
//! the grip force on the left finger, step by step, on the GPU and on the CPU f32 solver
//! at the same fixed dt, within 2 % RMS over closing, holding and lifting, relative to
//! the peak grip.

use deform_core::solver::{Solver, Wrench};
use deform_scene::Scene;

const PINCH: &str = include_str!("../../../scenes/gripper_pinch_dough.toml");

fn trace(s: &mut dyn Solver, steps: usize, dt: f64) -> Vec<f64> {
    let mut w: Vec<Wrench> = Vec::new();
    (0..steps)
        .map(|k| {
            s.step(dt).unwrap_or_else(|e| panic!("step {k}: {e}"));
            s.collider_wrenches(&mut w);
            // The force the left finger exerts on the dough (the solvers' sign): the
            // squeeze pushes it along +x.
            w[1].force[0]
        })
        .collect()
}

#[test]
#[ignore = "600 GPU steps of 19,405 particles: 208 s on lavapipe (2026-12-17, 2-core machine), too long for the suite; run with --ignored"]
fn pinch_grip_force_trace_matches_the_cpu_f32_solver() {
    if let Err(e) = deform_mpm_gpu::probe_adapter() {
        eprintln!("skipping the GPU test: {e}");
        return;
    }
    // As shipped: the particle tool contact (`shaders/contact.wgsl`).
    let scene = Scene::parse(PINCH, "gripper_pinch_dough.toml").unwrap();
    let registry = deform_materials::registry();
    let mut g = deform_mpm_gpu::scene::build(&scene, &registry).expect("gpu");
    let mut c = deform_mpm::scene::build_typed::<f32>(&scene, &registry).expect("cpu");
    // 0.09 s at a fixed 1.5e-4 s (about 0.4 of the CFL limit of this dough).
    let (dt, steps) = (1.5e-4, 600);
    let tg = trace(&mut g, steps, dt);
    let tc = trace(&mut c, steps, dt);
    let peak = tc.iter().cloned().fold(0.0, f64::max);
    let rms = (tg
        .iter()
        .zip(&tc)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / steps as f64)
        .sqrt();
    eprintln!(
        "peak grip cpu {peak:.4} N, gpu {:.4} N; RMS difference {rms:.4e} N = {:.3} % of the peak",
        tg.iter().cloned().fold(0.0, f64::max),
        100.0 * rms / peak
    );
    assert!(peak > 0.05, "the fingers squeezed the dough: peak {peak} N");
    assert!(rms <= 0.02 * peak, "RMS {rms} N against a peak of {peak} N");
}
