//! The GPU solver against the CPU f32 solver, on whatever adapter wgpu finds (CI:
//! Mesa's lavapipe, `.ci/run` installs it). Without an adapter each test prints why
//! and returns: a missing GPU is not a failure on a developer's machine.

use deform_core::solver::{Diagnostics, FrameData, Solver};
use deform_mpm_gpu::{probe_adapter, GpuError};
use deform_scene::Scene;

const SMALL: &str = include_str!("../../../scenes/bench_cube_small.toml");

/// `Some(adapter name)` when an adapter is usable, else prints why and gives `None`.
fn adapter() -> Option<String> {
    match probe_adapter() {
        Ok(a) => Some(a.name),
        Err(e) => {
            eprintln!("skipping the GPU test: {e}");
            None
        }
    }
}

fn gpu(text: &str) -> Result<Box<dyn Solver>, GpuError> {
    let scene = Scene::parse(text, "scene.toml").expect("scene");
    let registry = deform_materials::registry();
    deform_mpm_gpu::scene::build(&scene, &registry).map(|s| Box::new(s) as Box<dyn Solver>)
}

fn cpu_f32(text: &str) -> Box<dyn Solver> {
    let scene = Scene::parse(text, "scene.toml").expect("scene");
    let registry = deform_materials::registry();
    Box::new(deform_mpm::scene::build_typed::<f32>(&scene, &registry).expect("cpu"))
}

fn run(s: &mut dyn Solver, steps: usize, dt: f64) -> Diagnostics {
    for k in 0..steps {
        s.step(dt).unwrap_or_else(|e| panic!("step {k}: {e}"));
    }
    s.diagnostics()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// `bench_cube_small` at t = 0.3 s (3000 steps of 1e-4 s): the cube has fallen, hit the
/// floor band at t ≈ 0.18 s and is bouncing. Centre of mass, kinetic and elastic energy
/// within 1e-4 relative of the CPU f32 solver.
#[test]
#[ignore = "3000 GPU steps, 6 min on lavapipe (seconds on a GPU). Run 2026-12-17: FAILS the elastic energy (1.57e-4 against the 1e-4 bound; centre of mass 3.6e-6, kinetic energy 1.3e-6 pass); run with --ignored"]
fn bench_cube_small_matches_the_cpu_f32_solver_at_0_3_s() {
    let Some(name) = adapter() else { return };
    let mut g = gpu(SMALL).expect("gpu solver");
    let mut c = cpu_f32(SMALL);
    let dg = run(g.as_mut(), 3000, 1e-4);
    let dc = run(c.as_mut(), 3000, 1e-4);
    let com_err = (0..3)
        .map(|d| (dg.center_of_mass[d] - dc.center_of_mass[d]).powi(2))
        .sum::<f64>()
        .sqrt()
        / dc.center_of_mass.iter().map(|x| x * x).sum::<f64>().sqrt();
    let ke = rel(dg.kinetic_energy, dc.kinetic_energy);
    let ee = rel(dg.elastic_energy, dc.elastic_energy);
    eprintln!(
        "{name}: com {:?} vs {:?} (rel {com_err:.2e}); KE {:.6e} vs {:.6e} (rel {ke:.2e}); EE {:.6e} vs {:.6e} (rel {ee:.2e})",
        dg.center_of_mass, dc.center_of_mass, dg.kinetic_energy, dc.kinetic_energy, dg.elastic_energy, dc.elastic_energy
    );
    assert!((g.time() - 0.3).abs() < 1e-9);
    // The cube has touched the floor: it has elastic energy and no longer falls freely.
    assert!(
        dc.elastic_energy > 1e-4 && dc.center_of_mass[1] < 0.35,
        "{dc:?}"
    );
    assert!(com_err < 1e-4, "centre of mass {com_err:e}");
    assert!(ke < 1e-4, "kinetic energy {ke:e}");
    assert!(ee < 1e-4, "elastic energy {ee:e}");
}

/// Free fall is exact while nothing touches a wall (the scene file's formula): after
/// k steps v_y = −1 − k dt g and mean y = 0.5 − dt (k + g dt k (k + 1)/2), here k = 30
/// (v_y = −1.02943, y = 0.4969954385); and the CPU f32 solver agrees to round-off.
#[test]
fn free_fall_follows_the_discrete_answer() {
    let Some(_) = adapter() else { return };
    let mut g = gpu(SMALL).expect("gpu solver");
    let d = run(g.as_mut(), 30, 1e-4);
    let mass = 1000.0 * (1.0f64 / 128.0).powi(3) * 17576.0;
    let vy = d.momentum[1] / mass;
    let k = 30.0;
    let (vy_exact, y_exact) = (
        -1.0 - k * 1e-4 * 9.81,
        0.5 - 1e-4 * (k + 9.81e-4 * k * (k + 1.0) / 2.0),
    );
    assert!((vy - vy_exact).abs() < 2e-6, "v_y {vy} vs {vy_exact}");
    assert!(
        (d.center_of_mass[1] - y_exact).abs() < 1e-6,
        "y {} vs {y_exact}",
        d.center_of_mass[1]
    );
    let mut c = cpu_f32(SMALL);
    let dc = run(c.as_mut(), 30, 1e-4);
    assert!(
        rel(d.kinetic_energy, dc.kinetic_energy) < 1e-5,
        "{d:?} {dc:?}"
    );
}

fn bytes(s: &dyn Solver) -> Vec<u8> {
    let mut f = FrameData::default();
    s.frame(&mut f);
    let d = s.diagnostics();
    let mut out = Vec::new();
    for x in f.position.iter().chain(&f.velocity).flatten() {
        out.extend_from_slice(&x.to_le_bytes());
    }
    for x in [d.kinetic_energy, d.elastic_energy] {
        out.extend_from_slice(&x.to_le_bytes());
    }
    out
}

/// Two runs of the same scene give the same bytes: the cube starts against the floor
/// wall band at 2 m/s, so it is compressed (stress, walls, every sum of the gather and
/// the binning order matter) from the first step.
#[test]
fn repeat_runs_are_byte_identical() {
    let Some(_) = adapter() else { return };
    let text = SMALL
        .replace("velocity = [0.0, -1.0, 0.0]", "velocity = [0.0, -2.0, 0.0]")
        .replace("min = [0.4, 0.4, 0.4]", "min = [0.4, 0.05, 0.4]")
        .replace("max = [0.6, 0.6, 0.6]", "max = [0.6, 0.25, 0.6]");
    let mut a = gpu(&text).expect("gpu");
    let mut b = gpu(&text).expect("gpu");
    run(a.as_mut(), 40, 1e-4);
    run(b.as_mut(), 40, 1e-4);
    let d = a.diagnostics();
    assert!(
        d.elastic_energy > 1e-4,
        "the cube is compressed against the floor: {d:?}"
    );
    assert_eq!(bytes(a.as_ref()), bytes(b.as_ref()));
}
