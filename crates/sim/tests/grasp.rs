//! Grasps with the particle tool contact (`[mpm] tool_contact = "particle"`): a
//! mirror-placed pinch grips equally with both fingers wherever the grid falls, and
//! (ignored, long) the shipped `gripper_pinch_dough` scenes lift the dough.

mod common;

/// A 2 cm dough ball (strain-hardening von Mises) pinched by two mirror-placed 6 mm
/// fingers closing at 0.5 m/s for 28 ms, then held; the grid (and with it the particle
/// lattice) is shifted by `shift` cells against everything else.
fn pinch_scene(dx: f64, shift: f64) -> String {
    let lo = -shift * dx;
    let hi = 0.12 + lo;
    format!(
        r#"
[simulation]
solver = "mpm"
end_time = 0.04
dt = "auto"
cfl = 0.5
threads = 2

[mpm]
domain_min = [{lo}, {lo}, {lo}]
domain_max = [{hi}, {hi}, {hi}]
dx = {dx}
tool_contact = "particle"

[[material]]
name = "dough"
model = "fixed-corotated"
youngs_modulus = 3.0e4
poisson_ratio = 0.4
plasticity = "von-mises"
yield_stress = 1.0e3
hardening = 3.0e3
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
min = [-0.01, -0.01, -0.01]
max = [0.13, 0.016, 0.13]
boundary = "separate"
friction = 0.5

[[collider]]
name = "left_finger"
shape = "box"
min = [0.028, 0.018, 0.03]
max = [0.034, 0.068, 0.09]
boundary = "separate"
friction = 0.5
motion = "keyframes"
keyframes = [
  {{ time = 0.0, position = [0.031, 0.043, 0.06] }},
  {{ time = 0.028, position = [0.045, 0.043, 0.06] }},
]

[[collider]]
name = "right_finger"
shape = "box"
min = [0.086, 0.018, 0.03]
max = [0.092, 0.068, 0.09]
boundary = "separate"
friction = 0.5
motion = "keyframes"
keyframes = [
  {{ time = 0.0, position = [0.089, 0.043, 0.06] }},
  {{ time = 0.028, position = [0.075, 0.043, 0.06] }},
]
"#
    )
}

/// Window means of the left and right grip forces (N, the fingers' normal pushes on
/// the dough) while closing (0–28 ms) and holding (28–40 ms).
fn grips(dx: f64, shift: f64) -> [[f64; 2]; 2] {
    let mut sim = common::sim(&pinch_scene(dx, shift), "pinch.toml");
    let left = sim.tool_index("left_finger").unwrap();
    let right = sim.tool_index("right_finger").unwrap();
    let mut acc = [[0.0; 2]; 2];
    let mut time = [0.0; 2];
    while sim.time() < 0.04 {
        let info = sim.step().unwrap();
        let k = usize::from(sim.time() > 0.028);
        // tool_wrench is the force on the tool: the left finger is pushed to −x.
        acc[k][0] += -sim.tool_wrench(left).force[0] * info.dt;
        acc[k][1] += sim.tool_wrench(right).force[0] * info.dt;
        time[k] += info.dt;
    }
    [0, 1].map(|k| acc[k].map(|a| a / time[k]))
}

#[test]
fn a_mirror_placed_pinch_grips_equally_on_any_grid() {
    let dx = 0.004;
    for shift in [0.0, 1.0 / 3.0, 0.5] {
        let g = grips(dx, shift);
        for (k, phase) in ["closing", "holding"].iter().enumerate() {
            let [l, r] = g[k];
            let rel = (l - r).abs() / (0.5 * (l + r));
            eprintln!(
                "shift {shift:.3} dx, {phase}: left {l:.4} N, right {r:.4} N, |L − R| / mean = {:.2} %",
                rel * 100.0
            );
            assert!(l > 0.1 && r > 0.1, "no grip: {l} / {r} N");
            assert!(rel < 0.05, "left {l} N vs right {r} N while {phase}");
        }
    }
}

#[test]
#[ignore = "full 3 mm scene, minutes: cargo test --release -p deform-sim --test grasp -- --ignored --nocapture"]
fn the_shipped_pinch_lifts_the_dough() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut sim = deform_sim::Simulation::load(&dir.join("gripper_pinch_dough.toml")).unwrap();
    let [table, left, right] =
        ["table", "left_finger", "right_finger"].map(|n| sim.tool_index(n).unwrap());
    let weight: f64 = sim.particles().masses().iter().sum::<f64>() * 9.81;
    let (mut y_lift, mut p0) = (None, 0.0);
    let (mut up, mut tab, mut time) = (0.0, 0.0, 0.0);
    while sim.time() < 0.39 - 1e-9 {
        let info = sim.step().unwrap();
        let t = sim.time();
        if y_lift.is_none() && t >= 0.04 {
            y_lift = Some(sim.diagnostics().center_of_mass[1]);
        }
        if t > 0.12 {
            if time == 0.0 {
                p0 = sim.diagnostics().momentum[1];
            }
            // tool_wrench is on the tool: the material pushes the fingers down.
            up -= (sim.tool_wrench(left).force[1] + sim.tool_wrench(right).force[1]) * info.dt;
            tab -= sim.tool_wrench(table).force[1] * info.dt;
            time += info.dt;
        }
    }
    let d = sim.diagnostics();
    let rise = d.center_of_mass[1] - y_lift.unwrap();
    let (up, tab) = (up / time, tab / time);
    let dp = (d.momentum[1] - p0) / time;
    eprintln!(
        "rise {:.2} mm; aloft: fingers {up:.4} N, table {tab:.4} N, weight {weight:.4} N, \
         momentum rate {dp:.4} N",
        rise * 1e3
    );
    assert!(rise > 0.008, "rose {rise} m of 0.01");
    assert!(tab.abs() < 0.01 * weight, "the table still carries {tab} N");
    // Held aloft for 270 ms, the fingers carry the weight (the bounce averages out).
    assert!(
        (up - weight).abs() < 0.05 * weight,
        "the fingers carry {up} N of the weight {weight} N"
    );
    // Momentum balance of the held ball: fingers − weight = d p / dt (it bounces).
    assert!(
        (up - weight - dp).abs() < 0.05 * weight,
        "{up} − {weight} ≠ {dp}"
    );
}
