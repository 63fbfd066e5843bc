//! Tool contact in SPH (`contact = "projection"`, the explicit default): the Coulomb
//! friction threshold of a block held between two plates against its closed form, the
//! SPH twin of the MPM test `deform-mpm/tests/tool_contact.rs`.
//!
//! An elastic block rests on a frictionless floor; two vertical plates squeeze it to a
//! held normal force N (measured), then rise. A rigid hold needs a total friction equal
//! to the weight W, and each plate can give at most μN, so the block rises with the
//! plates iff μ > W / (2N). At 1.3 × that threshold it must rise with them (no slip
//! beyond a particle spacing); at 0.7 × it must stay on the floor while the plates slide
//! past it with a friction force of 2μN.
//!
//! The projection contact acts per particle: a particle inside a tool is put back on
//! its surface, loses its normal velocity relative to the tool (the normal impulse
//! m |v_n|) and at most μ m |v_n| of its tangential one, so the friction of every
//! particle, hence of the tool, is bounded by μ times the normal impulse the same
//! contact transmits, in stick and in slip.

mod common;

use common::*;
use deform_core::collider::{Boundary, Collider, Keyframe, Motion, Shape};
use deform_core::solver::{Solver, Wrench};
use deform_sph::{Boundary as SphBoundary, Centering, ParticleSet, SphParams, SphSolver};

const G: f64 = 9.81;
/// Particle spacing, m.
const H: f64 = 0.001;
/// Block: 16 mm cube centred at x = z = 0.05 on the floor at y = 0.02; the outermost
/// particle centres sit half a spacing inside its faces.
const HALF: f64 = 0.008;
const XC: f64 = 0.05;
/// Plate half thickness, squeeze per side (m), closing time, hold, lift (s), lift speed.
const PLATE: f64 = 0.002;
const SQUEEZE: f64 = 0.0003;
const T_CLOSE: f64 = 0.01;
const T_HOLD: f64 = 0.03;
const T_LIFT: f64 = 0.08;
const V_LIFT: f64 = 0.025;

/// A plate on the `side` (−1 left, +1 right) of the block: it touches the outermost
/// particle centres at t = 0, closes by `SQUEEZE` until `T_CLOSE`, holds until
/// `T_CLOSE + T_HOLD`, then rises at `V_LIFT` for `T_LIFT`.
fn plate(side: f64, friction: f64) -> Collider {
    let x0 = XC + side * (HALF - 0.5 * H + PLATE);
    let x1 = x0 - side * SQUEEZE;
    let t1 = T_CLOSE + T_HOLD;
    let key = |time: f64, x: f64, y: f64| Keyframe {
        time,
        position: [x, y, 0.05],
        orientation: [1.0, 0.0, 0.0, 0.0],
    };
    Collider {
        name: if side < 0.0 { "left" } else { "right" }.into(),
        shape: Shape::Box {
            half_extents: [PLATE, 0.015, 0.015],
        },
        motion: Motion::Keyframed {
            keyframes: vec![
                key(0.0, x0, 0.03),
                key(T_CLOSE, x1, 0.03),
                key(t1, x1, 0.03),
                key(t1 + T_LIFT, x1, 0.03 + V_LIFT * T_LIFT),
            ],
        },
        boundary: Boundary::Separate,
        friction,
        reference_point: [0.0; 3],
    }
}

fn solver(friction: f64) -> SphSolver {
    let set = ParticleSet::lattice(
        [XC - HALF, 0.02, 0.05 - HALF],
        [XC + HALF, 0.02 + 2.0 * HALF, 0.05 + HALF],
        H,
        Centering::Cell,
    )
    .unwrap();
    let floor = Collider {
        boundary: Boundary::Separate,
        ..Collider::new_static(
            "floor",
            Shape::Box {
                half_extents: [0.05, 0.01, 0.05],
            },
            [0.05, 0.01, 0.05],
        )
    };
    SphSolver::new(
        vec![body(set, fixed_corotated(2.0e4, 0.3), 1000.0)],
        SphParams {
            gravity: [0.0, -G, 0.0],
            ..Default::default()
        },
        SphBoundary {
            colliders: vec![floor, plate(-1.0, friction), plate(1.0, friction)],
            ..Default::default()
        },
    )
    .unwrap()
}

/// Time means over [from, to] of (left normal force +x, right normal −x, left + right
/// vertical force, floor vertical), and the centre of mass height at `from` and `to`.
struct Window {
    from: f64,
    to: f64,
    mean: [f64; 4],
    com: [f64; 2],
}

/// Steps to `end` (at most the end of the lift); returns the hold window (second half
/// of the hold) and the lift window (second half of the lift).
fn run(s: &mut SphSolver, end: f64) -> [Window; 2] {
    let t1 = T_CLOSE + T_HOLD;
    let end = end.min(t1 + T_LIFT);
    let mut windows = [
        (T_CLOSE + 0.5 * T_HOLD, t1),
        (t1 + 0.5 * T_LIFT, t1 + T_LIFT),
    ]
    .map(|(from, to)| Window {
        from,
        to,
        mean: [0.0; 4],
        com: [0.0; 2],
    });
    let mut spans = [0.0; 2];
    let mut w = Vec::<Wrench>::new();
    let dt = 0.5 * s.stable_dt();
    let mut com_lift_start = 0.0;
    while s.time() < end - 1e-12 {
        let before = s.time();
        s.step(dt.min(end - before)).unwrap();
        let now = s.time();
        let step = now - before;
        if before < t1 && now >= t1 {
            com_lift_start = s.diagnostics().center_of_mass[1];
        }
        s.collider_wrenches(&mut w);
        let f = [
            w[1].force[0],
            -w[2].force[0],
            w[1].force[1] + w[2].force[1],
            w[0].force[1],
        ];
        for (win, span) in windows.iter_mut().zip(&mut spans) {
            if now > win.from && now <= win.to + 1e-12 {
                for d in 0..4 {
                    win.mean[d] += f[d] * step;
                }
                *span += step;
            }
        }
    }
    for (win, span) in windows.iter_mut().zip(spans) {
        if span > 0.0 {
            win.mean = win.mean.map(|m| m / span);
        }
    }
    windows[1].com = [com_lift_start, s.diagnostics().center_of_mass[1]];
    windows
}

#[test]
fn friction_threshold_of_a_block_lifted_between_two_plates() {
    // A first run to the end of the hold measures the held normal force, which sets the
    // threshold; each run then measures its own (friction barely changes the squeeze).
    let reference = run(&mut solver(0.5), T_CLOSE + T_HOLD);
    let probe = solver(0.0);
    let w_block = probe.masses().iter().sum::<f64>() * G;
    let n_ref = 0.5 * (reference[0].mean[0] + reference[0].mean[1]);
    let threshold = w_block / (2.0 * n_ref);
    eprintln!(
        "W = {w_block:.5} N, hold: N = {:.5} / {:.5} N, floor {:.5} N, μ* = W/(2N) = {threshold:.4}",
        reference[0].mean[0], reference[0].mean[1], reference[0].mean[3]
    );
    assert!(
        (reference[0].mean[0] - reference[0].mean[1]).abs() < 0.02 * n_ref,
        "asymmetric squeeze"
    );
    for factor in [1.3, 0.7] {
        let mu = factor * threshold;
        let [hold, lift] = run(&mut solver(mu), f64::INFINITY);
        let n_hold = 0.5 * (hold.mean[0] + hold.mean[1]);
        let n = 0.5 * (lift.mean[0] + lift.mean[1]);
        let rise = lift.com[1] - lift.com[0];
        let plates = V_LIFT * T_LIFT;
        eprintln!(
            "μ = {factor} μ* = {mu:.4} (this run's own hold: μ / (W/2N) = {:.3}): COM rise \
             {:.3} mm of the plates' {:.1} mm; N = {n:.5} N, friction (up) {:.5} N, \
             2μN = {:.5} N, floor {:.5} N",
            mu * 2.0 * n_hold / w_block,
            rise * 1e3,
            plates * 1e3,
            lift.mean[2],
            2.0 * mu * n,
            lift.mean[3]
        );
        if factor > 1.0 {
            assert!(
                mu * 2.0 * n_hold > w_block,
                "this run is not above its threshold"
            );
            assert!(
                rise > plates - H,
                "the block slipped by more than a spacing: rose {rise} of {plates} m"
            );
            assert!(
                lift.mean[3].abs() < 0.05 * w_block,
                "the floor still carries {} N",
                lift.mean[3]
            );
            assert!(
                (lift.mean[2] - w_block).abs() < 0.05 * w_block,
                "the plates carry {} N of the weight {w_block} N",
                lift.mean[2]
            );
        } else {
            assert!(
                mu * 2.0 * n_hold < w_block,
                "this run is not below its threshold"
            );
            assert!(
                rise.abs() < 0.25 * H,
                "the block should stay on the floor: COM moved {rise} m"
            );
            assert!(
                (lift.mean[2] - 2.0 * mu * n).abs() < 0.05 * 2.0 * mu * n,
                "sliding friction {} N against 2μN = {} N",
                lift.mean[2],
                2.0 * mu * n
            );
        }
    }
}
