//! Scenes shared by the deform-sim tests.
#![allow(dead_code)]

use deform_scene::Scene;
use deform_sim::Simulation;

/// Builds a simulation from scene text.
pub fn sim(text: &str, name: &str) -> Simulation {
    let scene = Scene::parse(text, name).unwrap_or_else(|e| panic!("{e}"));
    let registry = deform_materials::registry();
    Simulation::from_scene(&scene, &registry).unwrap_or_else(|e| panic!("{e}"))
}

/// A dough ball (radius 2 cm, dough parameters of `docs/materials.md`) on a table,
/// between two parallel fingers 6 mm thick, open 5.2 cm. `dx` sets the resolution.
pub fn pinch_scene(dx: f64, threads: usize) -> String {
    format!(
        r#"
[simulation]
solver = "mpm"
end_time = 0.1
dt = "auto"
cfl = 0.5
threads = {threads}

[mpm]
domain_min = [0.0, 0.0, 0.0]
domain_max = [0.12, 0.12, 0.12]
dx = {dx}
wall = "separate"

[[material]]
name = "dough"
model = "fixed-corotated"
youngs_modulus = 3.0e4
poisson_ratio = 0.4
plasticity = "von-mises"
yield_stress = 1.0e3
density = 1200

[[body]]
material = "dough"
shape = "sphere"
center = [0.06, 0.036, 0.06]
radius = 0.02
particles_per_cell = 2

[[collider]]
name = "table"
shape = "box"
min = [0.0, 0.0, 0.0]
max = [0.12, 0.016, 0.12]
boundary = "separate"
friction = 0.5

[[collider]]
name = "left_finger"
shape = "box"
min = [0.028, 0.018, 0.03]
max = [0.034, 0.068, 0.09]
boundary = "sticky"

[[collider]]
name = "right_finger"
shape = "box"
min = [0.086, 0.018, 0.03]
max = [0.092, 0.068, 0.09]
boundary = "sticky"
"#
    )
}
