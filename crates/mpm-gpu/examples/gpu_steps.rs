//! Times steps of a scene on the GPU: `gpu_steps [scene.toml] [steps]`.
use deform_core::solver::Solver;
use deform_scene::Scene;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .map_or("scenes/bench_cube_small.toml", |s| s.as_str());
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let scene = Scene::load(std::path::Path::new(path)).expect("scene");
    let t0 = std::time::Instant::now();
    let mut s = deform_mpm_gpu::scene::build(&scene, &deform_materials::registry()).expect("gpu");
    eprintln!(
        "build {:.2} s on {}",
        t0.elapsed().as_secs_f64(),
        s.adapter_name()
    );
    let t0 = std::time::Instant::now();
    for _ in 0..steps {
        s.step(1e-4).expect("step");
    }
    let _ = s.stable_dt();
    let dt = t0.elapsed().as_secs_f64();
    let d = s.diagnostics();
    eprintln!(
        "{steps} steps in {dt:.2} s: {:.0} ns per particle-step; com {:?}",
        dt * 1e9 / (steps as f64 * s.particle_count() as f64),
        d.center_of_mass
    );
}
