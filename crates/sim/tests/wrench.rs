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

#[test]
fn a_plate_under_a_pressed_block_reads_its_weight_plus_the_pressing_force() {
    // A press (box tool) moves down 1 mm into the block's top in 20 ms and holds.
    let extra = r#"
[[collider]]
name = "press"
shape = "box"
min = [0.04, 0.04, 0.03]
max = [0.07, 0.05, 0.06]
boundary = "sticky"
motion = "keyframes"
keyframes = [
  { time = 0.0, position = [0.055, 0.045, 0.045] },
  { time = 0.02, position = [0.055, 0.044, 0.045] },
]
"#;
    let mut sim = common::sim(&scene(extra), "press.toml");
    let weight = mass_of(&sim, 0) * G;
    let w = mean_wrenches(&mut sim, 0.2, 0.08);
    let (plate, press) = (w[0], w[1]);
    let load = press[1]; // the material pushes the press up
    let total = -plate[1];
    eprintln!("plate F_y = {total} N; press F_y = {load} N; weight {weight} N");
    // The press load dominates the weight (so the sum is a real test of the readout).
    assert!(load > 5.0 * weight, "press load {load} N");
    assert!(
        (total - (weight + load)).abs() < 0.02 * (weight + load),
        "plate reads {total} N, weight + load = {} N",
        weight + load
    );
}
