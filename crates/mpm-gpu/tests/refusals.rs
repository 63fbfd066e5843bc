//! Scenes the GPU solver cannot run are refused with the scene key (and, where the
//! scene has one, file:line:column) before any device is opened; a scene too large for
//! the adapter is refused before any buffer is made.

use deform_mpm_gpu::GpuError;
use deform_scene::Scene;

const SMALL: &str = include_str!("../../../scenes/bench_cube_small.toml");

fn refusal(text: &str) -> String {
    let scene = Scene::parse(text, "scene.toml").expect("a valid scene");
    match deform_mpm_gpu::scene::check_scene(&scene) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted"),
    }
}

#[test]
fn the_bench_scene_is_accepted() {
    let scene = Scene::parse(SMALL, "scene.toml").unwrap();
    assert!(deform_mpm_gpu::scene::check_scene(&scene).is_ok());
}

#[test]
fn sph_scene_is_refused() {
    let text = include_str!("../../../scenes/cantilever.toml");
    let e = refusal(text);
    assert!(
        e.contains("`simulation.solver`") && e.contains("SPH"),
        "{e}"
    );
}

#[test]
fn explicit_f64_is_refused_where_it_is_written() {
    let text = SMALL.replace(
        "solver = \"mpm\"\n",
        "solver = \"mpm\"\nprecision = \"f64\"\n",
    );
    let e = refusal(&text);
    assert!(e.starts_with("scene.toml:8:"), "{e}");
    assert!(
        e.contains("`simulation.precision`") && e.contains("f32"),
        "{e}"
    );
}

#[test]
fn a_law_without_gpu_kernel_is_refused_by_name() {
    let text = SMALL.replace("model = \"fixed-corotated\"", "model = \"ogden\"");
    let e = refusal(&text);
    assert!(
        e.contains("`material.cube.model`") && e.contains("`ogden` has no GPU kernel"),
        "{e}"
    );
    for law in ["neo-hookean", "stvk"] {
        let text = SMALL.replace("model = \"fixed-corotated\"", &format!("model = \"{law}\""));
        let scene = Scene::parse(&text, "scene.toml").unwrap();
        assert!(deform_mpm_gpu::scene::check_scene(&scene).is_ok(), "{law}");
    }
    assert!(e.starts_with("scene.toml:23:"), "{e}");
}

#[test]
fn a_plastic_return_without_gpu_kernel_is_refused() {
    let pinch = include_str!("../../../scenes/gripper_pinch_dough.toml");
    let scene = Scene::parse(pinch, "pinch.toml").unwrap();
    assert!(
        deform_mpm_gpu::scene::check_scene(&scene).is_ok(),
        "von Mises runs on the GPU"
    );
    let text = pinch.replace("plasticity = \"von-mises\"", "plasticity = \"bargteil\"");
    let e = refusal(&text);
    assert!(
        e.contains("`material.dough.plasticity`") && e.contains("`bargteil` has no GPU kernel"),
        "{e}"
    );
    assert!(e.starts_with("scene.toml:"), "{e}");
}

/// The particle tool contact runs on the GPU (`shaders/contact.wgsl`): the shipped
/// robot scene, which uses it, is accepted as written.
#[test]
fn the_shipped_pinch_with_the_particle_tool_contact_is_accepted() {
    let shipped = include_str!("../../../scenes/gripper_pinch_dough.toml");
    assert!(shipped.contains("tool_contact = \"particle\""));
    let scene = Scene::parse(shipped, "gripper_pinch_dough.toml").unwrap();
    let laws = deform_mpm_gpu::scene::check_scene(&scene);
    assert!(laws.is_ok(), "{:?}", laws.err().map(|e| e.to_string()));
}

#[test]
fn cubic_kernel_flip_mesh_and_probes_are_refused() {
    let cubic = SMALL.replace("kernel = \"quadratic\"", "kernel = \"cubic\"");
    assert!(refusal(&cubic).contains("`mpm.kernel`"));
    let flip = SMALL.replace("transfer = \"apic\"", "transfer = \"flip\"");
    assert!(refusal(&flip).contains("`mpm.transfer`"));
    let probe = format!(
        "{SMALL}\n[[probe]]\nname = \"top\"\nregion = {{ shape = \"box\", min = [0.4, 0.59, 0.4], max = [0.6, 0.6, 0.6] }}\n"
    );
    assert!(refusal(&probe).contains("`probe.top`"));
}

/// A 1000³-cell grid needs a 16 GB node buffer: above every adapter's
/// maxStorageBufferBindingSize, refused before anything is allocated.
#[test]
fn a_grid_too_large_for_the_adapter_is_refused() {
    if let Err(e) = deform_mpm_gpu::probe_adapter() {
        eprintln!("skipping the GPU test: {e}");
        return;
    }
    let text = SMALL
        .replace("dx = 0.015625 ", "dx = 0.001 ")
        .replace("wall_thickness = 0.046875", "wall_thickness = 0.003")
        .replace("max = [0.6, 0.6, 0.6]", "max = [0.405, 0.405, 0.405]");
    let scene = Scene::parse(&text, "scene.toml").unwrap();
    let e = deform_mpm_gpu::scene::build(&scene, &deform_materials::registry()).unwrap_err();
    assert!(matches!(e, GpuError::TooLarge { .. }), "{e}");
    let m = e.to_string();
    assert!(m.contains("`mpm.dx`") && m.contains("does not fit"), "{m}");
}
