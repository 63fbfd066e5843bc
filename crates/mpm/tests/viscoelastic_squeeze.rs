//! The `viscoelastic` law (a law with a per-particle history) in the MPM solver: a
//! 12 mm block on a frictionless floor squeezed by a frictionless plate to 10 % at two
//! plate speeds. With Maxwell branches the faster squeeze needs a clearly larger plate
//! force at the same compression; with the branches off (g = 0: the instantaneous law,
//! elastic) the two speeds differ only by a few per cent of inertia, so the difference
//! is the law's rate dependence. A run saved and restored half-way (the history rows go
//! into the checkpoint) continues bit for bit.

mod common;
use common::lattice_box;
use deform_core::material::Params;
use deform_core::solver::Solver;
use deform_mpm::{
    Body, Boundary, Collider, MaterialGroup, Motion, MpmParams, MpmSolver, Pose, Shape, Transfer,
    Volume,
};

const DX: f64 = 0.002;
/// Block: 12 mm cube centred at x = z = 0.02 on the floor at y = 0.01.
const HALF: f64 = 0.006;
const C: f64 = 0.02;
const FLOOR: f64 = 0.01;
/// Plate travel: 10 % of the block's height.
const TRAVEL: f64 = 0.1 * 2.0 * HALF;
/// Relaxation time of the branch, s.
const TAU: f64 = 0.05;

fn plate(v: f64) -> Collider {
    // 4 mm thick, 20 mm wide; its lower face starts on the block's top face.
    Collider {
        name: "plate".into(),
        shape: Shape::Box {
            half_extents: [0.01, 0.002, 0.01],
        },
        motion: Motion::Constant {
            pose: Pose::at([C, FLOOR + 2.0 * HALF + 0.002, C]),
            linear_velocity: [0.0, -v, 0.0],
            angular_velocity: [0.0; 3],
        },
        boundary: Boundary::Separate,
        friction: 0.0,
        reference_point: [0.0; 3],
    }
}

fn solver(g1: f64, v: f64) -> MpmSolver<f64> {
    let mut params = MpmParams::new([0.0; 3], [0.04; 3], DX);
    params.gravity = [0.0; 3];
    params.threads = Some(2);
    // PIC, so the block follows the plate without ringing.
    params.transfer = Transfer::PicFlip;
    params.flip_ratio = 0.0;
    let law = deform_materials::registry()
        .create::<f64>(
            "viscoelastic",
            Params::new()
                .with("youngs_modulus", 2.0e4)
                .with("poisson_ratio", 0.3)
                .with("g1", g1)
                .with("tau1", TAU),
        )
        .unwrap();
    assert!(law.history().is_some());
    let materials = vec![MaterialGroup {
        name: "dough".into(),
        law,
        density: 1000.0,
    }];
    let h = DX / 2.0;
    let lo = [C - HALF, FLOOR, C - HALF];
    let hi = [C + HALF, FLOOR + 2.0 * HALF, C + HALF];
    let body = Body::new(0, lattice_box(lo, hi, h), Volume::Uniform(h * h * h));
    let floor = Collider::new_static(
        "floor",
        Shape::Box {
            half_extents: [0.02, FLOOR / 2.0, 0.02],
        },
        [0.02, FLOOR / 2.0, 0.02],
    )
    .with_boundary(Boundary::Separate, 0.0);
    MpmSolver::new(params, materials, vec![body], vec![floor, plate(v)], vec![]).unwrap()
}

/// Steps until the plate has travelled `TRAVEL`; returns the time mean of the plate's
/// vertical force magnitude over the last tenth of the travel, N.
fn squeeze(s: &mut MpmSolver<f64>, v: f64) -> f64 {
    let t_end = TRAVEL / v;
    let (mut acc, mut t_acc) = (0.0, 0.0);
    let mut w = Vec::new();
    while s.time() < t_end - 1e-12 {
        let dt = s.stable_dt().min(t_end - s.time());
        s.step(dt).unwrap();
        if s.time() > 0.9 * t_end {
            s.collider_wrenches(&mut w);
            acc += w[1].force[1].abs() * dt;
            t_acc += dt;
        }
    }
    acc / t_acc
}

#[test]
fn a_faster_squeeze_of_viscoelastic_dough_needs_more_force() {
    // Loading times 5 τ (slow) and τ (fast).
    let (slow, fast) = (TRAVEL / (5.0 * TAU), TRAVEL / TAU);
    let mut forces = Vec::new();
    for g1 in [0.0, 0.7] {
        let f_slow = squeeze(&mut solver(g1, slow), slow);
        let f_fast = squeeze(&mut solver(g1, fast), fast);
        eprintln!(
            "g1 = {g1}: plate force at 9-10 % compression: slow ({slow} m/s) {f_slow:.5} N, \
             fast ({fast} m/s) {f_fast:.5} N, ratio {:.3}",
            f_fast / f_slow
        );
        forces.push((f_slow, f_fast));
    }
    let (e_slow, e_fast) = forces[0];
    let (v_slow, v_fast) = forces[1];
    // Without branches the speeds differ only by the plate's inertial stress wave
    // (ρ c v ≈ 0.08 of the mean stress at the fast speed; measured ratio 1.04).
    let inertia = e_fast / e_slow;
    assert!(
        (inertia - 1.0).abs() < 0.1,
        "elastic control: {e_slow} vs {e_fast} N"
    );
    // With them the fast squeeze is much stiffer, beyond that inertial part, and both
    // lie below the instantaneous elastic response.
    let rate = v_fast / v_slow;
    assert!(
        rate > 1.5 * inertia,
        "viscoelastic: {v_slow} vs {v_fast} N (ratio {rate}, elastic control {inertia})"
    );
    assert!(v_slow < e_slow && v_fast < e_fast, "{forces:?}");
}

#[test]
fn a_viscoelastic_run_restored_from_a_checkpoint_continues_bit_for_bit() {
    let v = TRAVEL / TAU;
    let mut a = solver(0.7, v);
    let dt = 0.5 * a.stable_dt();
    for _ in 0..30 {
        a.step(dt).unwrap();
    }
    let mut state = Vec::new();
    a.save_state(&mut state);
    let mut b = solver(0.7, v);
    b.restore_state(&state).unwrap();
    assert!(a.particles().history_width() > 0);
    for _ in 0..30 {
        a.step(dt).unwrap();
        b.step(dt).unwrap();
    }
    assert_eq!(a.particles().history(), b.particles().history());
    let (mut wa, mut wb) = (Vec::new(), Vec::new());
    a.collider_wrenches(&mut wa);
    b.collider_wrenches(&mut wb);
    assert_eq!(wa[1].force, wb[1].force);
    assert!(wa[1].force[1].abs() > 0.0);
}

/// `scenes/dough_squeeze_viscoelastic.toml` builds through the scene path (the
/// registry's `viscoelastic`, history rows sized by the law) in f64 and f32 and steps;
/// a bad parameter is an error at its scene line.
#[test]
fn the_viscoelastic_dough_scene_builds_and_steps() {
    use deform_scene::Scene;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes/dough_squeeze_viscoelastic.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let registry = deform_materials::registry();
    let scene = Scene::parse(&text, "dough.toml").unwrap();
    let mut s = deform_mpm::scene::build_typed::<f64>(&scene, &registry).unwrap();
    // C_n (6) + Fp⁻¹, α, det Fp (11) + two branches (12).
    assert_eq!(s.particles().history_width(), 29);
    let mut s32 = deform_mpm::scene::build_typed::<f32>(&scene, &registry).unwrap();
    for _ in 0..3 {
        let dt = s.stable_dt();
        s.step(dt).unwrap();
        s32.step(dt).unwrap();
    }
    assert!(s.particles().history().iter().all(|x| x.is_finite()));
    assert!(s32.particles().history().iter().all(|x| x.is_finite()));
    // tau2 missing while g2 > 0: located at the material.
    let bad = text.replacen("tau2 = 1.0               # s\n", "", 1);
    assert_ne!(bad, text);
    let scene = Scene::parse(&bad, "dough.toml").unwrap();
    let e = match deform_mpm::scene::build_typed::<f64>(&scene, &registry) {
        Ok(_) => panic!("accepted g2 without tau2"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("dough.toml:") && e.contains("tau2"), "{e}");
    eprintln!("{e}");
}
