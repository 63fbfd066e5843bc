//! A two-finger pinch at 0.5 m/s does not tunnel: after every step no particle is
//! inside a finger (checked against the finger's own signed distance field) and none
//! has crossed to the outer side of a finger.

mod common;

use deform_core::collider::TriangleMesh;
use deform_sim::Simulation;
use nalgebra::Vector3;

/// Runs the pinch; returns (worst φ over all particles and steps, particles found
/// beyond a finger's outer face, largest grip force on the left finger N, steps).
fn pinch(sim: &mut Simulation, check: bool) -> (f64, usize, f64, usize) {
    let left = sim.tool_index("left_finger").unwrap();
    let right = sim.tool_index("right_finger").unwrap();
    // Close at 0.5 m/s each for 28 ms (gap 5.2 cm → 2.4 cm: the 4 cm ball is squeezed
    // to 60 %), hold 5 ms, lift 2 mm at 0.1 m/s.
    let phases = [(0.028, 0.5, 0.0), (0.033, 0.0, 0.0), (0.053, 0.0, 0.1)];
    let mut worst: f64 = f64::INFINITY;
    let mut crossed = 0;
    let mut grip: f64 = 0.0;
    let mut steps = 0;
    for (end, vx, vy) in phases {
        sim.set_tool_velocity(left, [vx, vy, 0.0], [0.0; 3])
            .unwrap();
        sim.set_tool_velocity(right, [-vx, vy, 0.0], [0.0; 3])
            .unwrap();
        while sim.time() < end {
            sim.step().unwrap();
            steps += 1;
            grip = grip.max(-sim.tool_wrench(left).force[0]);
            if !check {
                continue;
            }
            let tl = sim.tool_state_now(left).unwrap();
            let tr = sim.tool_state_now(right).unwrap();
            let (lx, rx) = (tl.pose.position.x - 0.003, tr.pose.position.x + 0.003);
            let (y0, y1) = (tl.pose.position.y - 0.025, tl.pose.position.y + 0.025);
            for x in sim.particles().positions() {
                let x = Vector3::new(x.x, x.y, x.z);
                worst = worst
                    .min(tl.signed_distance(&x).0)
                    .min(tr.signed_distance(&x).0);
                let beside = x.y > y0 && x.y < y1 && x.z > 0.03 && x.z < 0.09;
                if beside && (x.x < lx || x.x > rx) {
                    crossed += 1;
                }
            }
        }
    }
    (worst, crossed, grip, steps)
}

fn finger_mesh() -> TriangleMesh {
    TriangleMesh::cuboid([0.003, 0.025, 0.03])
}

#[test]
fn a_two_finger_pinch_at_half_a_metre_per_second_does_not_tunnel() {
    for mesh in [false, true] {
        let mut sim = common::sim(&common::pinch_scene(0.004, 2), "pinch.toml");
        if mesh {
            // The fingers as triangle meshes through their signed distance fields
            // (1 mm nodes); the check below uses those same fields.
            for name in ["left_finger", "right_finger"] {
                let i = sim.tool_index(name).unwrap();
                sim.set_tool_mesh(i, &finger_mesh(), 0.001).unwrap();
            }
        }
        let (worst, crossed, grip, steps) = pinch(&mut sim, true);
        eprintln!(
            "mesh = {mesh}: {} particles, {steps} steps, min φ = {worst:.3e} m, crossed = {crossed}, max grip {grip:.3} N",
            sim.particles().len()
        );
        assert!(
            worst >= 0.0,
            "a particle ended a step inside a finger: φ = {worst}"
        );
        assert_eq!(crossed, 0, "particles passed through a finger");
        // The fingers really squeezed the ball (not a vacuous pass).
        assert!(grip > 0.5, "grip force only {grip} N");
    }
}

#[test]
fn grid_contact_alone_lets_particles_into_the_fingers() {
    // Documents why the push-out exists: with it disabled, the same pinch leaves
    // particles inside the fingers (the grid condition acts on nodes, and a particle's
    // velocity blends nodes inside and outside the finger).
    let scene = deform_scene::Scene::parse(&common::pinch_scene(0.004, 2), "p.toml").unwrap();
    let registry = deform_materials::registry();
    let mut params = deform_sim::build::params(&scene).unwrap();
    params.particle_pushout = false;
    let materials = deform_sim::build::solver(&scene, &registry)
        .unwrap()
        .materials()
        .to_vec();
    let bodies: Vec<deform_mpm::Body> = scene
        .bodies
        .iter()
        .map(|b| {
            let s = deform_scene::sampling::sample_body(b, params.domain_min, params.dx);
            deform_mpm::Body::new(
                b.material,
                s.positions,
                deform_mpm::Volume::Uniform(s.volume),
            )
        })
        .collect();
    let colliders = scene
        .colliders
        .iter()
        .map(|c| deform_sim::build::collider(c, "p.toml").unwrap())
        .collect();
    let solver = deform_mpm::MpmSolver::new(params, materials, bodies, colliders, vec![]).unwrap();
    let mut sim = Simulation::from_solver(solver, "no-pushout", deform_sim::StepSize::Stable);
    let (worst, _, grip, _) = pinch(&mut sim, true);
    eprintln!("without push-out: min φ = {worst:.3e} m, max grip {grip:.3} N");
    assert!(worst < 0.0);
}

#[test]
fn mesh_fingers_from_a_scene_file_do_not_tunnel() {
    // The fingers of the pinch scene as `shape = "mesh"` colliders: the left one an
    // OBJ in metres, the right one a binary STL in millimetres (scale = 0.001), both a
    // 6 × 50 × 60 mm box centred on its own origin, placed at the primitive fingers'
    // centres. Distance fields at the default spacing dx / 2 = 2 mm.
    let dir = std::env::temp_dir().join(format!("deform-sim-mesh-pinch-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    let m = finger_mesh();
    let mut obj = String::from("# finger, m\n");
    for v in &m.vertices {
        obj += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    for t in &m.triangles {
        obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(dir.join("meshes/finger.obj"), obj).unwrap();
    std::fs::write(
        dir.join("meshes/finger_mm.stl"),
        m.scaled(1000.0).to_binary_stl(),
    )
    .unwrap();
    let text = common::pinch_scene(0.004, 2)
        .replace(
            "shape = \"box\"\nmin = [0.028, 0.018, 0.03]\nmax = [0.034, 0.068, 0.09]",
            "shape = \"mesh\"\nfile = \"meshes/finger.obj\"\nposition = [0.031, 0.043, 0.06]",
        )
        .replace(
            "shape = \"box\"\nmin = [0.086, 0.018, 0.03]\nmax = [0.092, 0.068, 0.09]",
            "shape = \"mesh\"\nfile = \"meshes/finger_mm.stl\"\nscale = 0.001\nposition = [0.089, 0.043, 0.06]",
        );
    assert_eq!(text.matches("shape = \"mesh\"").count(), 2);
    let mut sim = common::sim(&text, &dir.join("pinch_mesh.toml").display().to_string());
    // Solid at the origin (the exact −3 mm is interpolated as −2 mm there: the medial
    // plane of a 6 mm slab falls between field nodes 2 mm apart).
    for name in ["left_finger", "right_finger"] {
        let s = sim.tool_state_now(sim.tool_index(name).unwrap()).unwrap();
        let phi = s.signed_distance(&s.pose.position).0;
        assert!(phi < -0.0019, "{name}: φ = {phi} m at its origin");
    }
    let (worst, crossed, grip, steps) = pinch(&mut sim, true);
    eprintln!(
        "mesh fingers from the scene: {} particles, {steps} steps, min φ = {worst:.3e} m, crossed = {crossed}, max grip {grip:.3} N",
        sim.particles().len()
    );
    assert!(
        worst >= 0.0,
        "a particle ended a step inside a finger: φ = {worst}"
    );
    assert_eq!(crossed, 0, "particles passed through a finger");
    assert!(grip > 0.5, "grip force only {grip} N");
}
