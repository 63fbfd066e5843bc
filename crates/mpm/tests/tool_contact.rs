//! Particle–tool contact (`ToolContact::Particle`): the Coulomb friction threshold of a
//! block held between two plates against its closed form.
//!
//! An elastic block rests on a frictionless floor; two vertical plates squeeze it to a
//! held normal force N (measured), then rise. A rigid hold needs a total friction equal
//! to the weight W, and each plate can give at most μN, so the block rises with the
//! plates iff μ > W / (2N). At 1.3 × that threshold it must rise with them (no slip
//! beyond a cell); at 0.7 × it must stay on the floor while the plates slide past it
//! with a friction force of 2μN.

mod common;
use common::lattice_box;
use std::sync::Arc;

use deform_core::solver::Solver;
use deform_materials::elastic::fixed_corotated::FixedCorotated;
use deform_mpm::{
    Body, Boundary, Collider, MaterialGroup, Motion, MpmParams, MpmSolver, Pose, Shape,
    ToolContact, Volume,
};

const G: f64 = 9.81;
const DX: f64 = 0.002;
/// Block: 16 mm cube centred at x = z = 0.05, on the floor at y = 0.02.
const HALF: f64 = 0.008;
const XC: f64 = 0.05;
/// Plate squeeze per side (m), speed while closing and while rising (m/s).
const SQUEEZE: f64 = 0.0003;
const V_CLOSE: f64 = 0.03;
const V_LIFT: f64 = 0.025;
const T_HOLD: f64 = 0.03;
const T_LIFT: f64 = 0.16;

fn plate(name: &str, x: f64, vx: f64, vy: f64, t0: f64, friction: f64) -> Collider {
    // 4 mm thick, 30 mm tall, 30 mm deep, centre at x; moving at (vx, vy) from t0.
    Collider {
        name: name.into(),
        shape: Shape::Box {
            half_extents: [0.002, 0.015, 0.015],
        },
        motion: Motion::Constant {
            pose: Pose::at([x - vx * t0, 0.03 - vy * t0, 0.05]),
            linear_velocity: [vx, vy, 0.0],
            angular_velocity: [0.0; 3],
        },
        boundary: Boundary::Separate,
        friction,
        reference_point: [0.0; 3],
    }
}

fn solver() -> MpmSolver<f64> {
    let mut params = MpmParams::new([0.0; 3], [0.1; 3], DX);
    params.tool_contact = ToolContact::Particle;
    params.threads = Some(2);
    // PIC, so the squeezed block settles instead of ringing.
    params.transfer = deform_mpm::Transfer::PicFlip;
    params.flip_ratio = 0.0;
    // E = 20 kPa, ν = 0.3.
    let (e, nu) = (2.0e4, 0.3);
    let mu = e / (2.0 * (1.0 + nu));
    let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let materials = vec![MaterialGroup {
        name: "block".into(),
        law: Arc::new(FixedCorotated::<f64>::new(mu, lambda)),
        density: 1000.0,
    }];
    let h = DX / 2.0;
    let lo = [XC - HALF, 0.02, 0.05 - HALF];
    let hi = [XC + HALF, 0.02 + 2.0 * HALF, 0.05 + HALF];
    let body = Body::new(0, lattice_box(lo, hi, h), Volume::Uniform(h * h * h));
    let floor = Collider::new_static(
        "floor",
        Shape::Box {
            half_extents: [0.05, 0.01, 0.05],
        },
        [0.05, 0.01, 0.05],
    )
    .with_boundary(Boundary::Separate, 0.0);
    // Plates start touching the block's faces and close at V_CLOSE.
    let left = plate("left", XC - HALF - 0.002, V_CLOSE, 0.0, 0.0, 0.0);
    let right = plate("right", XC + HALF + 0.002, -V_CLOSE, 0.0, 0.0, 0.0);
    MpmSolver::new(
        params,
        materials,
        vec![body],
        vec![floor, left, right],
        vec![],
    )
    .unwrap()
}

/// Steps until `t_end`; returns the time means over the steps after `from` of
/// (left normal force +x, right normal −x, left + right vertical force, floor vertical).
fn run(s: &mut MpmSolver<f64>, t_end: f64, from: f64) -> [f64; 4] {
    let mut acc = [0.0; 4];
    let mut t_acc = 0.0;
    let mut w = Vec::new();
    while s.time() < t_end - 1e-12 {
        let dt = s.stable_dt();
        s.step(dt).unwrap();
        if s.time() > from {
            s.collider_wrenches(&mut w);
            let f = [
                w[1].force[0],
                -w[2].force[0],
                w[1].force[1] + w[2].force[1],
                w[0].force[1],
            ];
            for d in 0..4 {
                acc[d] += f[d] * dt;
            }
            t_acc += dt;
        }
    }
    acc.map(|a| a / t_acc)
}

fn weight(s: &MpmSolver<f64>) -> f64 {
    s.particles().masses().iter().sum::<f64>() * G
}

#[test]
fn friction_threshold_of_a_block_lifted_between_two_plates() {
    let mut s = solver();
    let w_block = weight(&s);
    let t_close = SQUEEZE / V_CLOSE;
    // Close, then hold (plates stopped) and measure the normal force.
    run(&mut s, t_close, 0.0);
    let t0 = s.time();
    let xl = XC - HALF - 0.002 + SQUEEZE;
    let xr = XC + HALF + 0.002 - SQUEEZE;
    s.set_collider(1, plate("left", xl, 0.0, 0.0, t0, 0.0))
        .unwrap();
    s.set_collider(2, plate("right", xr, 0.0, 0.0, t0, 0.0))
        .unwrap();
    let hold = run(&mut s, t0 + T_HOLD, t0 + T_HOLD / 2.0);
    let n_hold = 0.5 * (hold[0] + hold[1]);
    let threshold = w_block / (2.0 * n_hold);
    eprintln!(
        "W = {w_block:.5} N, hold: N = {:.5} / {:.5} N, floor {:.5} N, μ* = W/(2N) = {threshold:.4}",
        hold[0], hold[1], hold[3]
    );
    assert!(
        (hold[0] - hold[1]).abs() < 0.02 * n_hold,
        "asymmetric squeeze"
    );
    let mut state = Vec::new();
    s.save_state(&mut state);
    for factor in [1.3, 0.7] {
        s.restore_state(&state).unwrap();
        let mu = factor * threshold;
        let t1 = s.time();
        let y0 = s.diagnostics().center_of_mass[1];
        s.set_collider(1, plate("left", xl, 0.0, V_LIFT, t1, mu))
            .unwrap();
        s.set_collider(2, plate("right", xr, 0.0, V_LIFT, t1, mu))
            .unwrap();
        // Means over the second half of the lift.
        let lift = run(&mut s, t1 + T_LIFT, t1 + T_LIFT / 2.0);
        let rise = s.diagnostics().center_of_mass[1] - y0;
        let plates = V_LIFT * T_LIFT;
        let n = 0.5 * (lift[0] + lift[1]);
        eprintln!(
            "μ = {factor} μ* = {mu:.4}: COM rise {:.3} mm of the plates' {:.1} mm; N = {n:.5} N, \
             friction (up) {:.5} N, 2μN = {:.5} N, floor {:.5} N",
            rise * 1e3,
            plates * 1e3,
            lift[2],
            2.0 * mu * n,
            lift[3]
        );
        if factor > 1.0 {
            assert!(
                rise > plates - DX,
                "the block slipped by more than a cell: rose {rise} of {plates} m"
            );
            assert!(
                lift[3].abs() < 0.05 * w_block,
                "the floor still carries {} N",
                lift[3]
            );
            assert!(
                (lift[2] - w_block).abs() < 0.05 * w_block,
                "the plates carry {} N of the weight {w_block} N",
                lift[2]
            );
        } else {
            assert!(
                rise.abs() < 0.25 * DX,
                "the block should stay on the floor: COM moved {rise} m"
            );
            assert!(
                (lift[2] - 2.0 * mu * n).abs() < 0.05 * 2.0 * mu * n,
                "sliding friction {} N against 2μN = {} N",
                lift[2],
                2.0 * mu * n
            );
        }
    }
}
