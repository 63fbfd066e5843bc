//! SPH checkpoints (`src/checkpoint.rs`): a solver restored from a state saved mid-run
//! continues bit for bit like the one that never stopped (positions, velocities, the
//! collider wrench, probes, frames), with plasticity and with history rows; a state of
//! another scene or a damaged one is refused and leaves the solver unchanged; an
//! implicit integrator declines to write one.

use deform_core::solver::{FrameData, ProbeReading, Solver, Wrench};
use deform_scene::Scene;
use deform_sph::SphSolver;

/// A von Mises dough block and a viscoelastic block dropped on a floor (penalty
/// contact), spinning; a probe on the dough.
const SCENE: &str = r#"
[simulation]
solver = "sph"
end_time = 1.0
dt = 2e-4
gravity = [0.0, -9.81, 0.0]

[[material]]
name = "dough"
model = "fixed-corotated"
youngs_modulus = 2.0e4
poisson_ratio = 0.3
density = 1000.0
plasticity = "von-mises"
yield_stress = 300.0

[[material]]
name = "gel"
model = "viscoelastic"
youngs_modulus = 2.0e4
poisson_ratio = 0.3
g1 = 0.5
tau1 = 0.02
density = 1000.0

[[body]]
material = "dough"
shape = "box"
min = [0.0, 0.011, 0.0]
max = [0.02, 0.031, 0.02]
angular_velocity = [0.0, 0.0, 3.0]

[[body]]
material = "gel"
shape = "box"
min = [0.04, 0.011, 0.0]
max = [0.06, 0.031, 0.02]
velocity = [0.0, -0.5, 0.0]

[[collider]]
name = "floor"
shape = "half-space"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
boundary = "separate"

[[probe]]
name = "dough"
region = { shape = "box", min = [-1.0, -1.0, -1.0], max = [0.03, 1.0, 1.0] }

[sph]
spacing = 0.005
contact = "penalty"
"#;

fn build(text: &str) -> SphSolver {
    let scene = Scene::parse(text, "ck.toml").unwrap();
    deform_sph::scene::build(&scene, &deform_materials::registry()).unwrap()
}

/// Bits of everything a run reports after a step.
fn record(s: &SphSolver) -> Vec<u64> {
    let mut bits = Vec::new();
    for x in s.positions().iter().chain(s.velocities()) {
        bits.extend(x.iter().map(|v| v.to_bits()));
    }
    let mut w: Vec<Wrench> = Vec::new();
    s.collider_wrenches(&mut w);
    let mut p: Vec<ProbeReading> = Vec::new();
    s.probe_readings(&mut p);
    bits.extend(w.iter().flat_map(|w| w.force).map(f64::to_bits));
    bits.extend(p.iter().flat_map(|p| p.force).map(f64::to_bits));
    let d = s.diagnostics();
    bits.push(d.elastic_energy.to_bits());
    let mut f = FrameData::default();
    s.frame(&mut f);
    bits.extend(f.stress.iter().flatten().map(|v| v.to_bits()));
    bits.extend(f.plastic_strain.iter().map(|v| v.to_bits()));
    bits
}

#[test]
fn a_restored_solver_continues_bit_for_bit() {
    let dt = 2e-4;
    let mut a = build(SCENE);
    for _ in 0..150 {
        a.step(dt).unwrap();
    }
    let mut saved = Vec::new();
    assert!(Solver::save_state(&a, &mut saved));
    let t_saved = a.time();
    let mut later = Vec::new();
    for _ in 0..150 {
        a.step(dt).unwrap();
        later.push(record(&a));
    }
    // The run did something worth checking: contact, flow, a moving history.
    let mut w: Vec<Wrench> = Vec::new();
    a.collider_wrenches(&mut w);
    assert!(w[0].force[1] > 0.0, "the floor carries the blocks");
    let flowed = {
        let mut f = FrameData::default();
        a.frame(&mut f);
        f.plastic_strain.iter().filter(|&&p| p > 0.0).count()
    };
    assert!(flowed > 0, "the dough flowed");

    let mut b = build(SCENE);
    Solver::restore_state(&mut b, &saved).unwrap();
    assert_eq!(b.time().to_bits(), t_saved.to_bits());
    assert_eq!(b.step_count(), Some(150));
    for (k, want) in later.iter().enumerate() {
        b.step(dt).unwrap();
        assert!(
            record(&b) == *want,
            "step {} after the restore differs",
            k + 1
        );
    }
}

#[test]
fn bad_states_are_refused_and_change_nothing() {
    let mut a = build(SCENE);
    for _ in 0..20 {
        a.step(2e-4).unwrap();
    }
    let mut saved = Vec::new();
    assert!(Solver::save_state(&a, &mut saved));
    // Another scene: one body fewer.
    let i = SCENE.find("[[body]]\nmaterial = \"gel\"").unwrap();
    let j = SCENE.find("[[collider]]").unwrap();
    let other = format!("{}{}", &SCENE[..i], &SCENE[j..]);
    let mut b = build(&other);
    let before = record(&b);
    let e = Solver::restore_state(&mut b, &saved).unwrap_err();
    assert!(e.contains("particles"), "{e}");
    assert!(record(&b) == before && b.time() == 0.0);
    // A damaged file.
    let mut c = build(SCENE);
    let mut damaged = saved.clone();
    damaged[100] ^= 1;
    let e = Solver::restore_state(&mut c, &damaged).unwrap_err();
    assert!(e.contains("digest"), "{e}");
    let e = Solver::restore_state(&mut c, &saved[..saved.len() / 2]).unwrap_err();
    assert!(e.contains("digest") || e.contains("truncated"), "{e}");
    assert_eq!(c.time(), 0.0);
    let e = Solver::restore_state(&mut c, b"not a checkpoint at all").unwrap_err();
    assert!(e.contains("magic"), "{e}");
}

#[test]
fn an_implicit_integrator_declines_to_write_a_checkpoint() {
    let i = SCENE.find("[[material]]\nname = \"gel\"").unwrap();
    let j = SCENE.find("[[body]]").unwrap();
    let k = SCENE.find("[[body]]\nmaterial = \"gel\"").unwrap();
    let l = SCENE.find("[[collider]]").unwrap();
    let elastic = format!("{}{}{}", &SCENE[..i], &SCENE[j..k], &SCENE[l..]).replace(
        "spacing = 0.005",
        "spacing = 0.005\nintegrator = \"backward-euler\"",
    );
    let s = build(&elastic);
    let mut out = Vec::new();
    assert!(!Solver::save_state(&s, &mut out));
    assert!(out.is_empty());
}
