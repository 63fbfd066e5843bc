//! The SPH scenes in `scenes/` parse, build, and step; the 8-node bar scene's free face
//! force is E A Δx / L.

use std::path::Path;

use deform_core::scene::Scene;
use deform_core::solver::Solver;

fn load(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    Scene::load(&p).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn sph_scenes_build_and_step() {
    let registry = deform_materials::registry();
    for name in [
        "seed_bar_8.toml",
        "seed_bar_8_implicit.toml",
        "seed_bar_4000.toml",
        "seed_bar_4000_small.toml",
        "clamped_bar_long.toml",
        "clamped_bar_bend.toml",
        "cantilever.toml",
    ] {
        let scene = load(name);
        let mut s =
            deform_sph::scene::build(&scene, &registry).unwrap_or_else(|e| panic!("{name}: {e}"));
        let dt = match scene.simulation.dt {
            deform_core::scene::TimeStep::Fixed(dt) => dt,
            deform_core::scene::TimeStep::Auto => scene.simulation.cfl * s.stable_dt(),
        };
        let n = if name == "cantilever.toml" { 1 } else { 3 };
        for _ in 0..n {
            s.step(dt).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        let mut r = Vec::new();
        s.probe_readings(&mut r);
        assert_eq!(r.len(), 1, "{name}: one probe `free_end`");
        assert_eq!(scene.probes[0].name, "free_end");
        if name == "seed_bar_4000.toml" {
            assert_eq!(s.particle_count(), 4000);
        }
        if name.starts_with("clamped") {
            assert_eq!(s.particle_count(), 1325);
        }
        if name == "cantilever.toml" {
            assert_eq!(s.particle_count(), 7800);
        }
    }
}

#[test]
fn seed_bar_8_scene_force_and_unknown_keys() {
    let registry = deform_materials::registry();
    let scene = load("seed_bar_8.toml");
    let s = deform_sph::scene::build(&scene, &registry).unwrap();
    let mut r = Vec::new();
    s.probe_readings(&mut r);
    assert!(
        (r[0].force[0] / -2e-5 - 1.0).abs() < 0.01,
        "{:?}",
        r[0].force
    );
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/seed_bar_8.toml");
    let text = std::fs::read_to_string(p)
        .unwrap()
        .replace("centering = \"node\"", "centring = \"node\"");
    let e = Scene::parse(&text, "bad.toml").unwrap_err().to_string();
    assert!(e.contains("centring"), "{e}");
}
