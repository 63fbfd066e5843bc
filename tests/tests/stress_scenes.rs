//! Random scenes through the MPM solver (issue 6): random shapes (boxes, balls, one or
//! two bodies), materials (every built-in elastic law, some with plasticity, random
//! stiffness), velocities and spins up to the wave speed, kernels and transfers; each
//! run for a bounded number of steps at dt = stable_dt ("auto"), watched by
//! `deform_cli::stability::RunMonitor`. Also: a fixed dt above the stable limit is
//! refused with `StepError::Unstable` and a clear message, and "auto" never is.
//!
//! Run: `cargo test -p deform-tests --release --test stress_scenes`
//! (`STRESS_SCENES=N` runs N random scenes instead of the default 24).

use std::sync::Arc;

use deform_cli::stability::{FailureKind, RunMonitor, StabilityLimits};
use deform_core::material::conformance::Rng;
use deform_core::material::Params;
use deform_core::solver::{FrameData, Solver, StepError};
use deform_mpm::{Body, Kernel, MaterialGroup, MpmParams, MpmSolver, Transfer, Volume, Wall};

/// One random scene: the solver, a description, and whether every law is invertible.
struct RandomScene {
    solver: MpmSolver<f64>,
    what: String,
    invertible: bool,
    spacing: f64,
    plastic: bool,
}

const MODELS: [&str; 6] = [
    "linear",
    "stvk",
    "neo-hookean",
    "neo-hookean-j",
    "bounded-neo-hookean",
    "fixed-corotated",
];

fn random_scene(rng: &mut Rng) -> RandomScene {
    let reg = deform_materials::registry();
    let dx = 1.0 / 24.0;
    let mut params = MpmParams::new([0.0; 3], [1.0; 3], dx);
    params.gravity = [0.0; 3];
    params.kernel = if rng.uniform(0.0, 1.0) < 0.5 {
        Kernel::Quadratic
    } else {
        Kernel::Cubic
    };
    params.transfer = if rng.uniform(0.0, 1.0) < 0.7 {
        Transfer::Apic
    } else {
        Transfer::PicFlip
    };
    params.wall = Wall::Separate;
    if let Some(c) = std::env::var("STRESS_CFL")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        params.cfl = c;
    }
    let model = MODELS[(rng.next_u64() % MODELS.len() as u64) as usize];
    let e = 10f64.powf(rng.uniform(3.0, 5.0));
    let nu = rng.uniform(0.0, 0.45);
    let rho = 1000.0;
    let mut p = Params::new()
        .with("youngs_modulus", e)
        .with("poisson_ratio", nu)
        .with("density", rho);
    if model == "bounded-neo-hookean" {
        p = p.with("stress_bound", 0.3 * e);
    }
    let plastic = rng.uniform(0.0, 1.0) < 0.3;
    if plastic {
        p = p
            .with("plasticity", "von-mises")
            .with("yield_stress", 0.02 * e);
    }
    let law: Arc<dyn deform_core::Material<f64>> = reg.create(model, p).expect("valid params");
    let invertible = law.invertible();
    let c = (law.p_wave_modulus() / rho).sqrt();
    let materials = vec![MaterialGroup {
        name: model.into(),
        law,
        density: rho,
    }];
    let h = dx / 2.0;
    let nbodies = 1 + (rng.next_u64() % 2) as usize;
    let mut bodies = Vec::new();
    let mut what = format!(
        "{model} E={e:.3e} nu={nu:.2}{} {:?}/{:?}",
        if plastic { "+von-mises" } else { "" },
        params.kernel,
        params.transfer
    );
    for b in 0..nbodies {
        // Centres in separate halves so two bodies start apart.
        let cx = if nbodies == 2 {
            0.3 + 0.4 * b as f64
        } else {
            0.5
        };
        let centre = [cx, rng.uniform(0.35, 0.65), rng.uniform(0.35, 0.65)];
        let half = [
            rng.uniform(0.05, 0.12),
            rng.uniform(0.05, 0.12),
            rng.uniform(0.05, 0.12),
        ];
        let ball = rng.uniform(0.0, 1.0) < 0.4;
        let mut positions = Vec::new();
        let lo: [f64; 3] = std::array::from_fn(|d| centre[d] - half[d]);
        let n: [usize; 3] = std::array::from_fn(|d| (2.0 * half[d] / h).floor() as usize);
        for i in 0..n[0] {
            for j in 0..n[1] {
                for k in 0..n[2] {
                    let x = [
                        lo[0] + (i as f64 + 0.5) * h,
                        lo[1] + (j as f64 + 0.5) * h,
                        lo[2] + (k as f64 + 0.5) * h,
                    ];
                    let r2: f64 = (0..3).map(|d| ((x[d] - centre[d]) / half[d]).powi(2)).sum();
                    if !ball || r2 <= 1.0 {
                        positions.push(x);
                    }
                }
            }
        }
        // Speed up to half the wave speed (capped at 5 m/s so the bodies stay in the
        // box for the run), spin up to the same rim speed.
        let speed = rng.uniform(0.0, (0.5 * c).min(5.0));
        let dir = {
            let r = rng.rotation();
            [r[(0, 0)], r[(1, 0)], r[(2, 0)]]
        };
        let omega = rng.uniform(0.0, speed / half.iter().cloned().fold(0.0, f64::max));
        let axis = {
            let r = rng.rotation();
            [r[(0, 1)], r[(1, 1)], r[(2, 1)]]
        };
        let mut body = Body::new(0, positions, Volume::Uniform(h * h * h))
            .with_velocity(dir.map(|q| q * speed));
        body.angular_velocity = axis.map(|q| q * omega);
        what.push_str(&format!(
            "; body {b}: {} {} particles, |v| = {speed:.2} m/s, |w| = {omega:.1} rad/s",
            if ball { "ball" } else { "box" },
            body.positions.len()
        ));
        bodies.push(body);
    }
    let solver = MpmSolver::new(params, materials, bodies, vec![], vec![]).expect("valid scene");
    RandomScene {
        solver,
        what,
        invertible,
        spacing: h,
        plastic,
    }
}

/// Runs `steps` steps at dt = stable_dt; returns the classified failure, if any.
fn run_auto(scene: &mut RandomScene, steps: usize) -> Option<deform_cli::stability::Failure> {
    let s = &mut scene.solver;
    let mut frame = FrameData::default();
    s.frame(&mut frame);
    let limits = StabilityLimits {
        allow_inversion: scene.invertible,
        domain: Some(([0.0; 3], [1.0; 3])),
        rest_spacing: None,
        ..Default::default()
    };
    let _ = scene.spacing;
    let mut mon = RunMonitor::new(limits, s.diagnostics(), frame.clone());
    for k in 0..steps {
        let dt = s.stable_dt();
        if let Err(e) = s.step(dt) {
            return Some(mon.observe_error(s.time(), &e).clone());
        }
        // Walls only remove energy (separate, frictionless), so W_ext = 0 is an upper bound.
        if mon.observe(s.time(), &s.diagnostics(), 0.0).is_some() {
            return mon.failure.clone();
        }
        if k % 25 == 24 {
            s.frame(&mut frame);
            if mon.observe_frame(s.time(), &frame).is_some() {
                return mon.failure.clone();
            }
        }
    }
    None
}

#[test]
fn random_scenes_stay_finite_and_bounded_at_auto_dt() {
    let count: usize = std::env::var("STRESS_SCENES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(24);
    random_scenes(count);
}

/// Found by this test (`docs/stability.md`): scene 65 of this seed (two spinning,
/// colliding balls of the `linear` law, E = 2.1e3 Pa, ν = 0.44, quadratic APIC) blew up
/// at dt = "auto" with the default CFL number 0.5 (total energy 1.8 J → 8.6 J by
/// t = 0.355 s) because the step limit used the wave speed at rest. The small-strain
/// law's zero-energy set F = I + W makes a spinning body inflate, and its wave speed
/// grows as σ_max(F) · c₀; the limit now follows the current deformation
/// (`crates/mpm/src/cfl.rs`). The scene then stays bounded (checked to t = 2.7 s with
/// `STRESS_ONLY=65 STRESS_STEPS=2400 STRESS_SCENES=80`).
#[test]
fn random_scenes_80() {
    random_scenes(80);
}

fn random_scenes(count: usize) {
    let mut rng = Rng::new(0xD1CE);
    let mut bad = Vec::new();
    let mut classified = Vec::new();
    // Diagnostics: `STRESS_ONLY=i` runs scene i alone, `STRESS_STEPS=n` runs n steps.
    let only: Option<usize> = std::env::var("STRESS_ONLY")
        .ok()
        .and_then(|s| s.parse().ok());
    let steps: usize = std::env::var("STRESS_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(150);
    for i in 0..count {
        let mut scene = random_scene(&mut rng);
        if only.is_some_and(|o| o != i) {
            continue;
        }
        match run_auto(&mut scene, steps) {
            None => {}
            // A law that is not invertible may legitimately be driven through J = 0 by
            // an impact at half the wave speed: the solver stops with a clear, classified
            // error, which is the documented behaviour.
            Some(f) if f.kind == FailureKind::Inversion && !scene.invertible => {
                assert!(f.detail.contains("inverted"), "{f}");
                classified.push(format!("scene {i} ({}): {f}", scene.what));
            }
            Some(f) => bad.push(format!("scene {i} ({}): {f}", scene.what)),
        }
        if only.is_some() {
            let s = &scene.solver;
            eprintln!(
                "scene {i}: t = {:.4e} s after {} steps, c_wave {:.3} m/s (rest {:.3})",
                s.time(),
                s.steps(),
                s.current_wave_speed(),
                s.wave_speed()
            );
        }
        let _ = scene.plastic;
    }
    for c in &classified {
        eprintln!("classified (allowed): {c}");
    }
    assert!(
        bad.is_empty(),
        "{} of {count} scenes failed:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

#[test]
fn fixed_dt_above_the_limit_is_refused_with_a_clear_message() {
    let mut rng = Rng::new(0xBAD7);
    for _ in 0..6 {
        let mut scene = random_scene(&mut rng);
        let s = &mut scene.solver;
        // The limit the solver enforces is dx / (c_wave + |v|max) (CFL number 1);
        // stable_dt() is cfl = 0.5 of it.
        let limit = 2.0 * s.stable_dt();
        let dt = 1.5 * limit;
        match s.step(dt) {
            Err(StepError::Unstable {
                dt: d,
                limit: l,
                why,
            }) => {
                assert_eq!(d, dt);
                assert!((l - limit).abs() <= 1e-12 * limit, "{l} vs {limit}");
                let msg = StepError::Unstable {
                    dt: d,
                    limit: l,
                    why: why.clone(),
                }
                .to_string();
                assert!(
                    msg.contains("exceeds the stable limit") && msg.contains("CFL"),
                    "{msg}"
                );
                let f = deform_cli::stability::classify_step_error(
                    &StepError::Unstable {
                        dt: d,
                        limit: l,
                        why,
                    },
                    0.0,
                );
                assert_eq!(f.kind, FailureKind::TimeStep);
            }
            other => panic!(
                "dt = {dt:e} > limit {limit:e} accepted: {other:?} ({})",
                scene.what
            ),
        }
        // The refused step left the state as it was: an auto step still works.
        assert_eq!(s.time(), 0.0);
        let dt = s.stable_dt();
        s.step(dt).expect("auto dt after a refused step");
    }
}

/// A fixed dt just below the enforced limit (0.9 × dx / (c + |v|)) held for many steps,
/// with the velocity allowed to grow: either the solver refuses a later step (the limit
/// follows |v|max) or the run stays bounded; it never blows up unnoticed.
#[test]
fn fixed_dt_near_the_limit_is_caught_or_stable() {
    let mut rng = Rng::new(0x7E57);
    for _ in 0..4 {
        let mut scene = random_scene(&mut rng);
        let s = &mut scene.solver;
        let dt = 0.9 * 2.0 * s.stable_dt();
        let mut frame = FrameData::default();
        s.frame(&mut frame);
        let mut mon = RunMonitor::new(
            StabilityLimits {
                allow_inversion: scene.invertible,
                ..Default::default()
            },
            s.diagnostics(),
            frame,
        );
        for _ in 0..150 {
            match s.step(dt) {
                Ok(()) => {
                    if let Some(f) = mon.observe(s.time(), &s.diagnostics(), 0.0) {
                        assert!(
                            f.kind == FailureKind::Inversion && !scene.invertible,
                            "unnoticed failure at fixed dt {dt:e}: {f} ({})",
                            scene.what
                        );
                        break;
                    }
                }
                Err(e) => {
                    let f = mon.observe_error(s.time(), &e);
                    assert!(
                        matches!(f.kind, FailureKind::TimeStep | FailureKind::Inversion),
                        "{f} ({})",
                        scene.what
                    );
                    break;
                }
            }
        }
    }
}
