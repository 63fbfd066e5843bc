//! Restoring a checkpoint validates like loading a scene (issue 13): a corrupt or
//! crafted state — a keyframed motion without keyframes or with unsorted times, a
//! non-unit quaternion, a non-finite or out-of-domain particle — is an error, never a
//! panic, and leaves the solver unchanged. Every single-bit flip and every truncation of
//! a real checkpoint is tried, with the digest recomputed so that the reader's checks
//! (not the digest) must catch it.

use std::sync::Arc;

use deform_core::solver::{FrameData, Solver};
use deform_mpm::checkpoint::fnv1a;
use deform_mpm::{
    Body, Boundary, Collider, Keyframe, MaterialGroup, Motion, MpmParams, MpmSolver, Pose, Shape,
    Volume,
};

/// A small cube with three colliders (static rotated half-space, a moving box, a
/// keyframed sphere), stepped a few times.
fn solver() -> MpmSolver<f64> {
    let law = deform_materials::registry()
        .create::<f64>(
            "fixed-corotated",
            deform_core::material::Params::new()
                .with("youngs_modulus", 2.0e4)
                .with("poisson_ratio", 0.3),
        )
        .unwrap();
    let params = MpmParams::new([0.0; 3], [1.0; 3], 1.0 / 16.0);
    let h = 1.0 / 32.0;
    let positions: Vec<[f64; 3]> = (0..27)
        .map(|i| {
            [
                0.45 + h * (i % 3) as f64,
                0.3 + h * (i / 3 % 3) as f64,
                0.45 + h * (i / 9) as f64,
            ]
        })
        .collect();
    let body = Body::new(0, positions, Volume::Uniform(h * h * h)).with_velocity([0.0, -0.5, 0.0]);
    let ground = Collider {
        motion: Motion::Static {
            pose: Pose::new([0.0, 0.2, 0.0], [0.99, 0.1, 0.0, 0.05]),
        },
        ..Collider::new_static(
            "ground",
            Shape::HalfSpace {
                normal: [0.0, 1.0, 0.0],
            },
            [0.0; 3],
        )
    };
    let pusher = Collider {
        motion: Motion::Constant {
            pose: Pose::at([0.2, 0.5, 0.5]),
            linear_velocity: [0.1, 0.0, 0.0],
            angular_velocity: [0.0, 0.0, 0.5],
        },
        boundary: Boundary::Slip,
        ..Collider::new_static(
            "pusher",
            Shape::Box {
                half_extents: [0.05; 3],
            },
            [0.0; 3],
        )
    };
    let key = |time: f64, x: f64| Keyframe {
        time,
        position: [x, 0.8, 0.5],
        orientation: [1.0, 0.0, 0.0, 0.0],
    };
    let ball = Collider {
        motion: Motion::Keyframed {
            keyframes: vec![key(0.0, 0.3), key(0.5, 0.5), key(1.0, 0.7)],
        },
        boundary: Boundary::Separate,
        friction: 0.3,
        ..Collider::new_static("ball", Shape::Sphere { radius: 0.05 }, [0.0; 3])
    };
    let materials = vec![MaterialGroup {
        name: "jelly".into(),
        law: Arc::clone(&law),
        density: 1000.0,
    }];
    let mut s = MpmSolver::new(
        params,
        materials,
        vec![body],
        vec![ground, pusher, ball],
        vec![],
    )
    .unwrap();
    for _ in 0..3 {
        let dt = s.stable_dt();
        s.step(dt).unwrap();
    }
    s
}

fn state(s: &MpmSolver<f64>) -> Vec<u8> {
    let mut v = Vec::new();
    s.save_state(&mut v);
    v
}

/// Replaces the trailing digest by that of the (edited) body.
fn redigest(mut b: Vec<u8>) -> Vec<u8> {
    let n = b.len() - 8;
    let d = fnv1a(&b[..n]);
    b[n..].copy_from_slice(&d.to_le_bytes());
    b
}

/// Byte offset of the first collider's motion tag.
fn colliders_at(b: &[u8]) -> usize {
    let plen = u64::from_le_bytes(b[16..24].try_into().unwrap()) as usize;
    24 + plen + 5 * 8 + 4 * 8
}

fn frame(s: &MpmSolver<f64>) -> FrameData {
    let mut f = FrameData::default();
    Solver::frame(s, &mut f);
    f
}

/// Restores `bytes` into `s` (a restore replaces the whole state, so one solver serves
/// every trial): it must not panic; on error the solver is unchanged; on success one
/// more step must not panic either.
fn try_restore(bytes: &[u8], s: &mut MpmSolver<f64>, step: bool) -> Result<(), String> {
    let before = frame(s);
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let r = s.restore_state(bytes).map_err(|e| e.to_string());
        if r.is_ok() && step {
            let dt = s.stable_dt().min(1e-3);
            let _ = s.step(dt);
        }
        r
    }));
    match r {
        Ok(Err(e)) => {
            assert!(
                frame(s) == before,
                "a failed restore changed the solver: {e}"
            );
            Err(e)
        }
        Ok(Ok(())) => Ok(()),
        Err(_) => panic!(
            "restore of {} bytes (or the step after it) panicked",
            bytes.len()
        ),
    }
}

#[test]
fn crafted_colliders_and_particles_are_errors_not_panics() {
    let mut fresh = solver();
    let good = state(&fresh);
    let at = colliders_at(&good);
    // ground: tag 0, pose (3 + 4 f64); the quaternion's w at +1 + 24.
    assert_eq!(good[at], 0);
    let mut q = good.clone();
    q[at + 25..at + 33].copy_from_slice(&2.0f64.to_le_bytes());
    let e = try_restore(&redigest(q), &mut fresh, true).unwrap_err();
    assert!(e.contains("ground") && e.contains("unit quaternion"), "{e}");
    let mut q = good.clone();
    q[at + 25..at + 33].copy_from_slice(&f64::NAN.to_le_bytes());
    assert!(try_restore(&redigest(q), &mut fresh, true).is_err());

    // ground's shape (tag 0 + normal), boundary, friction, reference point; then the
    // pusher: motion tag 1 + pose + 2 vectors, shape tag 1 + half extents, boundary,
    // friction, reference point; then the ball's keyframed motion.
    let ground_len = 1 + 56 + 1 + 24 + 1 + 8 + 24;
    let pusher_len = 1 + 56 + 48 + 1 + 24 + 1 + 8 + 24;
    let ball = at + ground_len + pusher_len;
    assert_eq!(good[ball], 2, "the ball's keyframed motion tag");
    let count = u64::from_le_bytes(good[ball + 1..ball + 9].try_into().unwrap());
    assert_eq!(count, 3);
    // No keyframes (the three removed).
    let mut z = good[..ball + 1].to_vec();
    z.extend_from_slice(&0u64.to_le_bytes());
    z.extend_from_slice(&good[ball + 9 + 3 * 64..]);
    let e = try_restore(&redigest(z), &mut fresh, true).unwrap_err();
    assert!(
        e.contains("ball") && e.contains("at least one keyframe"),
        "{e}"
    );
    // Unsorted keyframes: the second at t = 2 s.
    let mut u = good.clone();
    u[ball + 9 + 64..ball + 9 + 72].copy_from_slice(&2.0f64.to_le_bytes());
    let e = try_restore(&redigest(u), &mut fresh, true).unwrap_err();
    assert!(e.contains("ball") && e.contains("increase strictly"), "{e}");
    // The pusher's half extent negative.
    let mut h = good.clone();
    let he = at + ground_len + 1 + 56 + 48 + 1;
    h[he..he + 8].copy_from_slice(&(-0.05f64).to_le_bytes());
    let e = try_restore(&redigest(h), &mut fresh, true).unwrap_err();
    assert!(e.contains("pusher") && e.contains("half_extents"), "{e}");

    // The particle section: the first position's x outside the domain, then NaN; the
    // time NaN.
    let n = 27;
    let parts = good.len() - 8 - n * (26 * 8 + 8);
    for bad in [5.0, f64::NAN, f64::INFINITY] {
        let mut p = good.clone();
        p[parts..parts + 8].copy_from_slice(&bad.to_le_bytes());
        let e = try_restore(&redigest(p), &mut fresh, true).unwrap_err();
        assert!(e.contains("slot 0"), "{e}");
    }
    let time_at = 24 + u64::from_le_bytes(good[16..24].try_into().unwrap()) as usize + 40;
    let mut t = good.clone();
    t[time_at..time_at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    assert!(try_restore(&redigest(t), &mut fresh, true).is_err());
    // The untouched state restores.
    try_restore(&good, &mut fresh, true).unwrap();
}

#[test]
fn every_bit_flip_and_truncation_is_an_error_or_a_valid_state() {
    let mut fresh = solver();
    let good = state(&fresh);
    let body = good.len() - 8;
    let (mut refused, mut accepted) = (0, 0);
    for at in 0..body {
        for bit in 0..8 {
            let mut b = good.clone();
            b[at] ^= 1 << bit;
            // Step after an accepted flip for a sample (every flip of a byte's top bit).
            match try_restore(&redigest(b), &mut fresh, bit == 7) {
                Ok(()) => accepted += 1,
                Err(_) => refused += 1,
            }
        }
    }
    // Flips of low mantissa bits give valid states; flips in tags, counts, ids and
    // exponents are refused.
    assert!(
        accepted > 0 && refused > 0,
        "{accepted} accepted, {refused} refused"
    );
    for len in 0..good.len() {
        let cut = good[..len].to_vec();
        assert!(
            try_restore(&cut, &mut fresh, false).is_err(),
            "truncated to {len} bytes"
        );
        if len > 8 {
            assert!(try_restore(&redigest(cut), &mut fresh, false).is_err());
        }
    }
    // The unflipped digest catches a flip before any parsing.
    let mut b = good.clone();
    b[body / 2] ^= 1;
    assert!(try_restore(&b, &mut fresh, false)
        .unwrap_err()
        .contains("digest"));
}
