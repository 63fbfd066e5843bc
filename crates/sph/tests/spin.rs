//! Rotation: a rigid rotation of a body has no strain (the corrected gradients give
//! F = R exactly, and no force), and a spinning free block (`angular_velocity`, as MPM
//! bodies take it) keeps its angular and linear momentum to round-off under the explicit
//! step, which conserves both exactly for forces that are the gradient of a
//! frame-indifferent energy (symplectic Euler: L_{n+1} − L_n = dt Σ x_n × f_n = 0).

mod common;

use common::{body, neo_hookean};
use deform_core::solver::Solver;
use deform_core::{Mat3, Vec3};
use deform_scene::Scene;
use deform_sph::*;

fn rotation(axis: [f64; 3], angle: f64) -> Mat3<f64> {
    let a = nalgebra::Unit::new_normalize(Vec3::from(axis));
    *nalgebra::Rotation3::from_axis_angle(&a, angle).matrix()
}

#[test]
fn a_rigid_rotation_has_no_strain_and_no_force() {
    let set = ParticleSet::lattice([0.0; 3], [0.04, 0.03, 0.02], 0.005, Centering::Node).unwrap();
    let params = SphParams {
        hourglass: 0.5,
        ..Default::default()
    };
    let mut s = SphSolver::new(
        vec![body(set, neo_hookean(1e4, 0.3), 1000.0)],
        params,
        Boundary::default(),
    )
    .unwrap();
    // The force scale: a 1 % stretch.
    let stretched: Vec<Vec3<f64>> = s
        .rest_positions()
        .iter()
        .map(|x| Vec3::new(1.01 * x.x, x.y, x.z))
        .collect();
    s.set_positions(&stretched).unwrap();
    let scale = s
        .internal_forces()
        .iter()
        .map(|f| f.norm())
        .fold(0.0, f64::max);
    let r = rotation([1.0, 2.0, 3.0], 1.1);
    let moved: Vec<Vec3<f64>> = s
        .rest_positions()
        .iter()
        .map(|x| r * x + Vec3::new(0.3, -0.2, 0.1))
        .collect();
    s.set_positions(&moved).unwrap();
    let strain = s
        .deformation_gradients()
        .iter()
        .map(|f| (f.transpose() * f - Mat3::identity()).abs().max())
        .fold(0.0, f64::max);
    let force = s
        .internal_forces()
        .iter()
        .map(|f| f.norm())
        .fold(0.0, f64::max);
    let (elastic, hourglass) = s.energies();
    println!("rigid rotation: |FᵀF − I| ≤ {strain:.1e}, force ≤ {force:.1e} N ({:.1e} of a 1 % stretch's), energy {elastic:.1e} + {hourglass:.1e} J", force / scale);
    assert!(strain < 1e-13, "{strain:e}");
    assert!(force < 1e-10 * scale, "{force:e} against {scale:e}");
    assert!(elastic.abs() < 1e-12 && hourglass.abs() < 1e-12);
}

/// A block spinning at 20 rad/s about a tilted axis through its centre, from a scene
/// (`angular_velocity` in `[[body]]`): 2,000 explicit steps, with hourglass control.
#[test]
fn a_spinning_free_block_keeps_its_angular_momentum() {
    let text = r#"
[simulation]
solver = "sph"
end_time = 1.0
dt = 1e-4
gravity = [0.0, 0.0, 0.0]

[[material]]
name = "jelly"
model = "neo-hookean"
youngs_modulus = 2.0e4
poisson_ratio = 0.3
density = 1000.0

[[body]]
material = "jelly"
shape = "box"
min = [0.0, 0.0, 0.0]
max = [0.04, 0.03, 0.02]
angular_velocity = [4.0, 8.0, 17.0]

[sph]
spacing = 0.005
hourglass = 0.3
"#;
    let scene = Scene::parse(text, "spin.toml").unwrap();
    let mut s = deform_sph::scene::build(&scene, &deform_materials::registry()).unwrap();
    // The initial velocity is ω × (X − centre) (the box's centre).
    let w = Vec3::new(4.0, 8.0, 17.0);
    let c = Vec3::new(0.02, 0.015, 0.01);
    for (x, v) in s.rest_positions().iter().zip(s.velocities()) {
        assert!((v - w.cross(&(x - c))).norm() < 1e-15);
    }
    let l0 = Vec3::from(s.diagnostics().angular_momentum);
    let p_scale = s
        .velocities()
        .iter()
        .zip(s.masses())
        .map(|(v, m)| v.norm() * m)
        .sum::<f64>();
    assert!(l0.norm() > 0.0);
    let dt = 1e-4;
    assert!(dt < s.stable_dt());
    let mut worst: f64 = 0.0;
    let mut worst_p: f64 = 0.0;
    let mut max_strain: f64 = 0.0;
    for _ in 0..2000 {
        s.step(dt).unwrap();
        let d = s.diagnostics();
        worst = worst.max((Vec3::from(d.angular_momentum) - l0).norm() / l0.norm());
        worst_p = worst_p.max(Vec3::from(d.momentum).norm() / p_scale);
        let e = s
            .deformation_gradients()
            .iter()
            .map(|f| (f.transpose() * f - Mat3::identity()).abs().max())
            .fold(0.0, f64::max);
        max_strain = max_strain.max(e);
    }
    println!(
        "spin over 0.2 s: |L − L0| / |L0| ≤ {worst:.1e}, |p| / Σ m|v| ≤ {worst_p:.1e}, largest Green strain {max_strain:.2e} (centrifugal)"
    );
    // The body did turn and stretch (the forces were not zero) …
    assert!(max_strain > 1e-4);
    // … and both momenta stayed put to round-off.
    assert!(worst < 1e-12, "angular momentum drifted by {worst:e}");
    assert!(worst_p < 1e-12, "linear momentum drifted by {worst_p:e}");
}
