//! A plugin law on the GPU through its own WGSL (plugin ABI 1.1 `gpu_wgsl`,
//! `MaterialPlugin::GPU_WGSL`): the Mooney–Rivlin plugin ships `plugin_first_piola`, and
//! the GPU solver runs it with no entry of its own for the law (`GPU_LAWS` is the
//! built-in list), both linked statically (the registry's `mooney-rivlin`) and loaded
//! from its cdylib through the C ABI; a plugin law without WGSL stays refused by name.
//!
//! The scene and the tolerances are those of `tests/laws.rs` (a soft block thrown
//! obliquely onto the sticky floor, 512 particles, 40 steps; velocities and positions
//! within 1e-3 of their largest values, elastic energy within 1e-2, the worst-case f32
//! bounds argued there). The CPU runs the plugin's own Rust law in f32.

mod common;

use common::{adapter, block_scene, dist, max_dist, run};
use deform_core::material::MaterialRegistry;
use deform_core::solver::{FrameData, Solver};
use deform_scene::plugin::LoadPlugins;
use deform_scene::Scene;

const STEPS: usize = 40;
const DT: f64 = 1e-4;

/// Mooney–Rivlin with μ = 2 (C10 + C01) = 10 kPa, κ = 20 kPa (rest wave speed 5.2 m/s).
const LAW: &str = "model = \"mooney-rivlin\"\nc10 = 3.5e3\nc01 = 1.5e3\nkappa = 2.0e4";

/// GPU against CPU f32 with the laws of `registry`; `what` names the route.
fn compare(registry: &MaterialRegistry, what: &str) {
    let Some(name) = adapter() else { return };
    let scene = Scene::parse(&block_scene(LAW), "mr.toml").expect("scene");
    let x0 = {
        let c = deform_mpm::scene::build_typed::<f32>(&scene, registry).expect("cpu");
        let mut f = FrameData::default();
        c.frame(&mut f);
        let mut x = f.position.clone();
        for k in 0..x.len() {
            x[f.id[k] as usize] = f.position[k];
        }
        x
    };
    let g = run(
        Box::new(
            deform_mpm_gpu::scene::build(&scene, registry).expect("the plugin law runs on the GPU"),
        ),
        STEPS,
        DT,
    );
    let c = run(
        Box::new(deform_mpm::scene::build_typed::<f32>(&scene, registry).expect("cpu")),
        STEPS,
        DT,
    );
    let vmax = c.v.iter().map(|v| dist(v, &[0.0; 3])).fold(0.0, f64::max);
    let umax = max_dist(&c.x, &x0);
    let dv = max_dist(&g.v, &c.v) / vmax;
    let dx = max_dist(&g.x, &c.x) / umax;
    let de = (g.elastic - c.elastic).abs() / c.elastic;
    eprintln!(
        "{name}, mooney-rivlin {what}: gpu vs cpu f32: max |Δv| {dv:.3e} of max |v| ({vmax:.4} m/s), \
         max |Δx| {dx:.3e} of max displacement ({umax:.4e} m), elastic energy {:.6e} vs {:.6e} J \
         (rel {de:.3e})",
        g.elastic, c.elastic
    );
    // The plugin's `plugin_wave_speed2` bounds the CPU's probe from above: the GPU's
    // stable dt is at most the CPU's (to f32 rounding, 1e-6), and within a factor 2.
    eprintln!(
        "stable dt gpu {:.6e} s, cpu {:.6e} s",
        g.stable_dt, c.stable_dt
    );
    assert!(
        g.stable_dt <= c.stable_dt * (1.0 + 1e-6) && g.stable_dt >= 0.5 * c.stable_dt,
        "stable dt gpu {} s, cpu {} s",
        g.stable_dt,
        c.stable_dt
    );
    assert!(c.elastic > 1e-5, "the block is deformed: {} J", c.elastic);
    assert!(dv <= 1e-3, "velocities {dv:e}");
    assert!(dx <= 1e-3, "positions {dx:e}");
    assert!(de <= 1e-2, "elastic energy {de:e}");
}

#[test]
fn the_linked_mooney_rivlin_plugin_runs_on_the_gpu_from_its_wgsl() {
    assert!(
        !deform_mpm_gpu::scene::GPU_LAWS.contains(&"mooney-rivlin"),
        "the GPU crate has no entry of its own for the law"
    );
    compare(&deform_materials::registry(), "linked");
}

#[test]
fn the_mooney_rivlin_cdylib_runs_on_the_gpu_through_the_abi() {
    if adapter().is_none() {
        return;
    }
    let mut registry = deform_materials::registry();
    let lib = deform_plugin_testkit::cdylib("mooney-rivlin");
    // The loaded library replaces the linked copy of the same name.
    let model = registry.load_plugin(&lib).expect("load the cdylib");
    assert_eq!(model, "mooney-rivlin");
    let origin = &registry.get("mooney-rivlin").unwrap().info().origin;
    assert_eq!(
        *origin,
        lib.display().to_string(),
        "the law comes from the cdylib"
    );
    compare(&registry, "cdylib");
}

#[test]
fn a_plugin_law_without_wgsl_is_refused_by_name() {
    let text = block_scene("model = \"knowles\"\nmu = 1.0e4\nb = 0.6\nn = 2.5\nkappa = 2.0e4");
    let scene = Scene::parse(&text, "k.toml").expect("scene");
    let e = deform_mpm_gpu::scene::check_scene(&scene)
        .expect_err("knowles ships no WGSL")
        .to_string();
    assert!(
        e.contains("`material.block.model`") && e.contains("`knowles` has no GPU kernel"),
        "{e}"
    );
    assert!(e.starts_with("k.toml:"), "{e}");
}

/// A plugin's WGSL that does not compile is a located error naming the material key,
/// not a panic.
#[test]
fn plugin_wgsl_that_does_not_compile_is_an_error() {
    if adapter().is_none() {
        return;
    }
    let scene = Scene::parse(&block_scene(LAW), "mr.toml").expect("scene");
    let registry = deform_materials::registry();
    let cpu = deform_mpm::scene::build_typed::<f32>(&scene, &registry).expect("cpu");
    let mut laws = deform_mpm_gpu::scene::gpu_laws(&scene).expect("laws");
    let broken = "fn plugin_first_piola(f: mat3x3<f32>, k: array<f32, 8>) -> mat3x3<f32> { return f * nope; }";
    laws[0].plugin.as_mut().expect("a plugin law").0 = broken.into();
    let e = deform_mpm_gpu::GpuMpmSolver::from_cpu(&cpu, &laws, "mr.toml")
        .expect_err("does not compile")
        .to_string();
    assert!(
        e.contains("`material`") && e.contains("does not compile"),
        "{e}"
    );
}
