//! Wrench readout: a plate carrying a block at rest reads the block's weight plus the
//! applied load, and the torque of that force about the plate's reference point.

mod common;

use deform_sim::Simulation;

const G: f64 = 9.81;

/// A 2 cm elastic block (E = 100 kPa, ν = 0.3, ρ = 1000) resting on a plate whose
/// reference point (its centre) is offset from the block in x and z; `extra` adds
/// more bodies/colliders. PIC transfer (flip_ratio 0) so the block settles.
fn scene(extra: &str) -> String {
    format!(
        r#"
[simulation]
solver = "mpm"
end_time = 1.0
dt = 1e-4
threads = 2

[mpm]
domain_min = [0.0, 0.0, 0.0]
domain_max = [0.1, 0.1, 0.1]
dx = 0.0025
transfer = "flip"
flip_ratio = 0.0

[[material]]
name = "block"
model = "fixed-corotated"
youngs_modulus = 1.0e5
poisson_ratio = 0.3
density = 1000

[[body]]
material = "block"
shape = "box"
min = [0.045, 0.02, 0.035]
max = [0.065, 0.04, 0.055]
particles_per_cell = 2

[[collider]]
name = "plate"
shape = "box"
min = [0.02, 0.01, 0.02]
max = [0.08, 0.02, 0.08]
boundary = "sticky"
{extra}
"#
    )
}

/// Steps to `t_end`; returns the time-mean wrenches of every tool over the last
/// `window` seconds.
fn mean_wrenches(sim: &mut Simulation, t_end: f64, window: f64) -> Vec<[f64; 6]> {
    let n = sim.tool_count();
    let mut acc = vec![[0.0; 6]; n];
    let mut t_acc = 0.0;
    while sim.time() < t_end - 1e-12 {
        let info = sim.step().unwrap();
        if sim.time() > t_end - window {
            for (a, w) in acc.iter_mut().zip(sim.tool_wrenches()) {
                for d in 0..3 {
                    a[d] += w.force[d] * info.dt;
                    a[3 + d] += w.torque[d] * info.dt;
                }
            }
            t_acc += info.dt;
        }
    }
    acc.iter().map(|a| a.map(|x| x / t_acc)).collect()
}

fn mass_of(sim: &Simulation, material: u32) -> f64 {
    let p = sim.particles();
    p.masses()
        .iter()
        .zip(p.materials())
        .filter(|(_, &m)| m == material)
        .map(|(m, _)| m)
        .sum()
}

#[test]
fn a_plate_under_a_block_with_a_dead_load_reads_the_total_weight_and_its_torque() {
    // Applied load: a steel-dense slab (ρ = 7800) resting on the block.
    let extra = r#"
[[material]]
name = "slab"
model = "fixed-corotated"
youngs_modulus = 1.0e5
poisson_ratio = 0.3
density = 7800

[[body]]
material = "slab"
shape = "box"
min = [0.045, 0.04, 0.035]
max = [0.065, 0.045, 0.055]
particles_per_cell = 2
"#;
    let mut sim = common::sim(&scene(extra), "dead_load.toml");
    let m_block = mass_of(&sim, 0);
    let m_slab = mass_of(&sim, 1);
    // Closed form: ρ V of each box.
    assert!((m_block - 1000.0 * 0.02 * 0.02 * 0.02).abs() < 1e-12);
    assert!((m_slab - 7800.0 * 0.02 * 0.005 * 0.02).abs() < 1e-12);
    let w = mean_wrenches(&mut sim, 0.25, 0.1)[0];
    let weight = (m_block + m_slab) * G;
    let fy = -w[1];
    eprintln!(
        "plate: F = {:?} N, T = {:?} N m; weight + load = {weight} N",
        &w[..3],
        &w[3..]
    );
    assert!(
        (fy - weight).abs() < 0.02 * weight,
        "F_y = {fy} N, want {weight} N"
    );
    assert!(w[0].abs() < 0.02 * weight && w[2].abs() < 0.02 * weight);
    // Torque about the plate centre (0.05, 0.015, 0.05) of −W ŷ applied at the block's
    // centre line (0.055, ·, 0.045): r × F = (r_z W, 0, −r_x W).
    let (rx, rz) = (0.055 - 0.05, 0.045 - 0.05);
    let (tx, tz) = (rz * weight, -rx * weight);
    assert!(
        (w[3] - tx).abs() < 0.02 * tx.abs(),
        "T_x = {} want {tx}",
        w[3]
    );
    assert!(
        (w[5] - tz).abs() < 0.02 * tz.abs(),
        "T_z = {} want {tz}",
        w[5]
    );
    assert!(w[4].abs() < 0.02 * tx.abs());
}

/// A press moving down 1 mm into the block's top in 20 ms and holding: a 30 × 10 ×
/// 30 mm box tool given by `shape_keys` (centred at (0.055, 0.045, 0.045) at t = 0).
fn press_scene(shape_keys: &str) -> String {
    scene(&format!(
        r#"
[[collider]]
name = "press"
{shape_keys}
boundary = "sticky"
motion = "keyframes"
keyframes = [
  {{ time = 0.0, position = [0.055, 0.045, 0.045] }},
  {{ time = 0.02, position = [0.055, 0.044, 0.045] }},
]
"#
    ))
}

const PRESS_BOX: &str = "shape = \"box\"\nmin = [0.04, 0.04, 0.03]\nmax = [0.07, 0.05, 0.06]";

/// Runs the press scene; returns (plate's total reading N, press load N, weight N).
fn press(text: &str, origin: &str) -> (f64, f64, f64) {
    let mut sim = common::sim(text, origin);
    let weight = mass_of(&sim, 0) * G;
    let w = mean_wrenches(&mut sim, 0.2, 0.08);
    let (plate, press) = (w[0], w[1]);
    // The material pushes the press up and the plate down.
    (-plate[1], press[1], weight)
}

#[test]
fn a_plate_under_a_pressed_block_reads_its_weight_plus_the_pressing_force() {
    let (total, load, weight) = press(&press_scene(PRESS_BOX), "press.toml");
    eprintln!("plate F_y = {total} N; press F_y = {load} N; weight {weight} N");
    // The press load dominates the weight (so the sum is a real test of the readout).
    assert!(load > 5.0 * weight, "press load {load} N");
    assert!(
        (total - (weight + load)).abs() < 0.02 * (weight + load),
        "plate reads {total} N, weight + load = {} N",
        weight + load
    );
}

#[test]
fn a_mesh_press_from_an_obj_file_reads_what_the_box_press_reads() {
    // The same press as a triangle mesh in a scene file: an OBJ box centred on its
    // own origin, placed by `position` and moved by the same keyframes.
    let dir = std::env::temp_dir().join(format!("deform-sim-mesh-press-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let m = deform_core::collider::TriangleMesh::cuboid([0.015, 0.005, 0.015]);
    let mut obj = String::new();
    for v in &m.vertices {
        obj += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    for t in &m.triangles {
        obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(dir.join("press.obj"), obj).unwrap();
    let mesh_keys = "shape = \"mesh\"\nfile = \"press.obj\"\nposition = [0.055, 0.045, 0.045]";
    let origin = dir.join("press_mesh.toml").display().to_string();
    let (total_m, load_m, weight) = press(&press_scene(mesh_keys), &origin);
    let (total_b, load_b, _) = press(&press_scene(PRESS_BOX), "press.toml");
    eprintln!(
        "mesh press: plate {total_m} N, press {load_m} N; box press: plate {total_b} N, press {load_b} N; weight {weight} N"
    );
    // The box's distance field is linear within the 5 mm under its bottom face, where
    // trilinear interpolation is exact, and a sticky tool uses only the sign of φ: the
    // mesh tool constrains the same nodes, so the readings agree to round-off (a
    // node within round-off of the face could flip; none does here).
    assert!(
        (load_m - load_b).abs() <= 1e-9 * load_b,
        "mesh {load_m} N vs box {load_b} N"
    );
    assert!((total_m - total_b).abs() <= 1e-9 * total_b);
    assert!(load_m > 5.0 * weight, "press load {load_m} N");
    assert!(
        (total_m - (weight + load_m)).abs() < 0.02 * (weight + load_m),
        "plate reads {total_m} N, weight + load = {} N",
        weight + load_m
    );
}
