//! The quasi-Newton implicit solver (L-BFGS with the prefactorised Laplacian): it
//! minimises the same incremental potential as Newton, so both reach the same positions;
//! it stays stable through a large rotation; the scene keys select it.

mod common;

use common::*;
use deform_core::solver::Solver;
use deform_sph::{
    Boundary, Centering, Integrator, NewtonParams, NonlinearMethod, ParticleSet, Region, SphParams,
    SphSolver, Support,
};

/// A 1.2 × 0.2 × 0.2 m cantilever (cell-centred at 0.05 m, 4 × 4 across), neo-Hookean
/// E = 1e5, ν = 0.3, ρ = 1000, clamped over x < 0, gravity: soft enough to swing
/// through a large rotation in a second.
fn cantilever(integrator: Integrator, newton: NewtonParams, hourglass: f64) -> SphSolver {
    damped_cantilever(integrator, newton, hourglass, 0.0)
}

/// [`cantilever`] with mass-proportional damping `damping` (1/s).
fn damped_cantilever(
    integrator: Integrator,
    newton: NewtonParams,
    hourglass: f64,
    damping: f64,
) -> SphSolver {
    let set =
        ParticleSet::lattice([-0.1, 0.0, 0.0], [1.2, 0.2, 0.2], 0.05, Centering::Cell).unwrap();
    SphSolver::new(
        vec![body(set, neo_hookean(1e5, 0.3), 1000.0)],
        SphParams {
            integrator,
            hourglass,
            newton,
            support: Support::Spacings(2.0),
            gravity: [0.0, -9.81, 0.0],
            damping,
            ..Default::default()
        },
        Boundary {
            fixed: vec![Region::Box {
                min: [-1.0; 3],
                max: [0.0, 1.0, 1.0],
            }],
            ..Default::default()
        },
    )
    .unwrap()
}

fn largest_difference(a: &SphSolver, b: &SphSolver) -> f64 {
    a.positions()
        .iter()
        .zip(b.positions())
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max)
}

/// Both methods converged tightly give the same trajectory (to the tolerance, far
/// below the motion), for Newmark and backward Euler, with and without hourglass
/// control; the quasi-Newton iterations are counted.
#[test]
fn quasi_newton_reaches_the_newton_solution() {
    for (integrator, hourglass) in [
        (Integrator::Newmark, 0.1),
        (Integrator::BackwardEuler, 0.1),
        (Integrator::Newmark, 0.0),
    ] {
        let tight = NewtonParams {
            tolerance: 1e-9,
            max_iterations: 300,
            fail_on_no_convergence: true,
            ..Default::default()
        };
        let mut newton = cantilever(integrator, tight.clone(), hourglass);
        let mut quasi = cantilever(
            integrator,
            NewtonParams {
                method: NonlinearMethod::QuasiNewton,
                ..tight
            },
            hourglass,
        );
        let mut iterations = 0;
        for _ in 0..20 {
            newton.step(5e-3).unwrap();
            quasi.step(5e-3).unwrap();
            iterations += quasi.stats().newton.iterations;
            assert!(quasi.stats().newton.converged);
        }
        let tip_motion = newton
            .positions()
            .iter()
            .zip(newton.rest_positions())
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
        let diff = largest_difference(&newton, &quasi);
        eprintln!(
            "{integrator:?} hourglass {hourglass}: largest motion {tip_motion:.4e} m, quasi-Newton − Newton {diff:.2e} m, {:.1} quasi-Newton iterations per step",
            iterations as f64 / 20.0
        );
        assert!(tip_motion > 1e-3, "the beam moved");
        assert!(diff < 1e-8 * tip_motion, "{diff}");
    }
}

/// Through a large swing (this soft beam folds down past the vertical within the second:
/// the tip ends 0.77 m below and 2.2 m behind its rest place), the constant
/// rotation-invariant preconditioner keeps working: every step converges to 1e-3, and
/// the tip stays within 1 % of Newton's (converged to 1e-8).
#[test]
fn quasi_newton_is_stable_through_a_large_rotation() {
    let loose = NewtonParams {
        tolerance: 1e-3,
        max_iterations: 100,
        fail_on_no_convergence: true,
        method: NonlinearMethod::QuasiNewton,
        ..Default::default()
    };
    let mut quasi = cantilever(Integrator::Newmark, loose, 0.1);
    let mut newton = cantilever(
        Integrator::Newmark,
        NewtonParams {
            tolerance: 1e-8,
            ..Default::default()
        },
        0.1,
    );
    let tip = |s: &SphSolver| {
        let (k, _) = s
            .rest_positions()
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.x.total_cmp(&b.1.x))
            .unwrap();
        s.positions()[k] - s.rest_positions()[k]
    };
    let mut worst = 0usize;
    for _ in 0..100 {
        quasi.step(1e-2).unwrap();
        newton.step(1e-2).unwrap();
        worst = worst.max(quasi.stats().newton.iterations);
    }
    let (tq, tn) = (tip(&quasi), tip(&newton));
    eprintln!(
        "after 1 s: tip displacement quasi-Newton {tq:?}, Newton {tn:?}, most quasi-Newton iterations in a step {worst}"
    );
    assert!(tn.y < -0.3, "a large deflection: {tn:?}");
    assert!((tq - tn).norm() < 1e-2 * tn.norm(), "{tq:?} vs {tn:?}");
}

/// A body coming to rest under its load: the residual of the predictor vanishes with
/// the velocity, so a tolerance relative to it alone would chase round-off to the
/// iteration limit; relative to at least ‖f_ext‖ (the weight) the steps near rest
/// converge in a few iterations, and the beam hangs where a tightly converged run
/// (1e−9 of the load) puts it.
#[test]
fn quasi_newton_at_rest_converges_against_the_load() {
    let quasi = |tolerance| NewtonParams {
        tolerance,
        max_iterations: 200,
        method: NonlinearMethod::QuasiNewton,
        ..Default::default()
    };
    let mut q = damped_cantilever(Integrator::BackwardEuler, quasi(1e-3), 0.1, 5.0);
    let mut tight = damped_cantilever(Integrator::BackwardEuler, quasi(1e-9), 0.1, 5.0);
    let mut last = Vec::new();
    for k in 0..300 {
        q.step(2e-2).unwrap();
        tight.step(2e-2).unwrap();
        if k >= 280 {
            last.push(q.stats().newton);
        }
    }
    let speed = q.velocities().iter().fold(0.0f64, |a, v| a.max(v.norm()));
    let worst = last.iter().map(|s| s.iterations).max().unwrap();
    let gap = largest_difference(&q, &tight);
    let sag = q.positions()[..]
        .iter()
        .zip(q.rest_positions())
        .fold(0.0f64, |a, (x, x0)| a.max((x - x0).norm()));
    eprintln!(
        "at rest (largest speed {speed:.2e} m/s, sag {sag:.3} m): most iterations in the last 20 steps {worst}, all converged {}, largest distance from the tight run {gap:.2e} m",
        last.iter().all(|s| s.converged)
    );
    assert!(speed < 1e-3, "not at rest: {speed:e} m/s");
    assert!(sag > 0.1, "no sag under the weight: {sag} m");
    assert!(last.iter().all(|s| s.converged), "{last:?}");
    assert!(worst <= 3, "{last:?}");
    assert!(gap < 1e-3 * sag, "{gap:e} m from the tight run");
}

/// `nonlinear_solver` and `lbfgs_history` from a scene (bad values: `scenes.rs`,
/// `sph_errors_are_located`).
#[test]
fn quasi_newton_scene_keys() {
    let text = r#"
[simulation]
solver = "sph"
end_time = 0.01
dt = 1e-3

[[material]]
name = "m"
model = "neo-hookean"
youngs_modulus = 1e5
poisson_ratio = 0.3
density = 1000.0

[[body]]
material = "m"
shape = "box"
min = [0.0, 0.0, 0.0]
max = [0.2, 0.1, 0.1]

[sph]
spacing = 0.05
integrator = "newmark"
nonlinear_solver = "quasi-newton"
lbfgs_history = 4
"#;
    let scene = deform_scene::Scene::parse(text, "q.toml").unwrap();
    let p = deform_sph::scene::params(&scene, scene.sph.as_ref().unwrap()).unwrap();
    assert_eq!(p.newton.method, NonlinearMethod::QuasiNewton);
    assert_eq!(p.newton.lbfgs_history, 4);
    let mut s = deform_sph::scene::build(&scene, &deform_materials::registry()).unwrap();
    s.step(1e-3).unwrap();
    assert!(s.stats().newton.iterations >= 1);
}
