//! The robot scenes in `scenes/` load and build.

use std::path::Path;

use deform_sim::Simulation;

#[test]
fn robot_scenes_build() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    for (name, tools, at_least) in [
        ("gripper_pinch_dough.toml", 3, 18_000),
        ("gripper_pinch_dough_mesh.toml", 3, 18_000),
        ("rolling_pin.toml", 2, 5_000),
        ("band_on_pegs.toml", 2, 3_000),
    ] {
        let mut sim = Simulation::load(&dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(sim.tool_count(), tools, "{name}");
        let n = sim.particles().len();
        assert!(n >= at_least, "{name}: {n} particles");
        sim.step().unwrap_or_else(|e| panic!("{name}: {e}"));
        eprintln!("{name}: {n} particles, dt = {:.3e} s", sim.next_dt());
    }
}
