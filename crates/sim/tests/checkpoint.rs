//! Resume from a checkpoint equals an uninterrupted run, byte for byte.

mod common;

use deform_sim::{SimError, Simulation};

/// Tool commands by step number: close, then lift.
fn command(sim: &mut Simulation, step: u64) {
    let left = sim.tool_index("left_finger").unwrap();
    let right = sim.tool_index("right_finger").unwrap();
    match step {
        0 => {
            sim.set_tool_velocity(left, [0.5, 0.0, 0.0], [0.0; 3])
                .unwrap();
            sim.set_tool_velocity(right, [-0.5, 0.0, 0.0], [0.0, 0.0, 2.0])
                .unwrap();
        }
        61 => {
            sim.set_tool_velocity(left, [0.0, 0.1, 0.0], [0.0; 3])
                .unwrap();
            sim.set_tool_velocity(right, [0.0, 0.1, 0.0], [0.0; 3])
                .unwrap();
        }
        _ => {}
    }
}

fn run(sim: &mut Simulation, from: u64, to: u64) {
    for s in from..to {
        command(sim, s);
        sim.step().unwrap();
    }
}

#[test]
fn resuming_from_a_checkpoint_continues_bit_identically() {
    let text = common::pinch_scene(0.005, 2);
    let total = 100;
    // Uninterrupted.
    let mut a = common::sim(&text, "pinch.toml");
    run(&mut a, 0, total);
    // Interrupted at step 37 (not a multiple of the re-sort period 8), saved to a
    // file, restored into a freshly built simulation, continued.
    let dir = std::env::temp_dir().join(format!("deform-sim-ck-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ck.bin");
    let mut b = common::sim(&text, "pinch.toml");
    run(&mut b, 0, 37);
    b.save_checkpoint(&path).unwrap();
    drop(b);
    let mut c = common::sim(&text, "pinch.toml");
    c.restore(&path).unwrap();
    assert_eq!(c.steps(), 37);
    run(&mut c, 37, total);
    assert!(a.diagnostics().kinetic_energy > 0.0);
    assert!(
        a.solver().plastic_flow_count() > 0
            || a.particles()
                .plastic_states()
                .iter()
                .any(|p| p.plastic_strain > 0.0)
    );
    let (ba, bc) = (a.checkpoint_bytes(), c.checkpoint_bytes());
    assert_eq!(ba.len(), bc.len());
    assert!(ba == bc, "states differ after resuming");
    // Also what an observer sees: wrenches and frames.
    assert_eq!(a.tool_wrenches(), c.tool_wrenches());
    let (mut fa, mut fc) = (Default::default(), Default::default());
    a.frame(&mut fa);
    c.frame(&mut fc);
    assert_eq!(fa, fc);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_checkpoint_of_another_scene_or_a_damaged_file_is_refused() {
    let mut a = common::sim(&common::pinch_scene(0.005, 2), "pinch.toml");
    run(&mut a, 0, 3);
    let bytes = a.checkpoint_bytes();
    let mut other = common::sim(&common::pinch_scene(0.006, 2), "pinch.toml");
    assert!(matches!(
        other.restore_bytes(&bytes),
        Err(SimError::SceneMismatch { .. })
    ));
    let mut same = common::sim(&common::pinch_scene(0.005, 2), "pinch.toml");
    let mut bad = bytes.clone();
    let k = bad.len() / 2;
    bad[k] ^= 1;
    assert!(matches!(
        same.restore_bytes(&bad),
        Err(SimError::Checkpoint(_))
    ));
    assert!(same.restore_bytes(&bytes[..bytes.len() - 5]).is_err());
    assert_eq!(
        same.steps(),
        0,
        "a failed restore leaves the simulation unchanged"
    );
    same.restore_bytes(&bytes).unwrap();
    assert_eq!(same.checkpoint_bytes(), bytes);
}
