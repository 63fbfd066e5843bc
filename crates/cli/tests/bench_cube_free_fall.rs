//! `docs/reference-cases.md` free-fall check on the small bench cube: after k = 500 steps,
//! v_y = −1 − k dt g = −1.4905 and mean y = 0.5 − dt (k + g dt k(k+1)/2) = 0.437712975.
//! A test of `deform-mpm`, here because the bench cube lives in this crate
//! (`src/validate/bench_cube.rs`).

use deform_cli::bench_cube::{bench_cube_solver, BenchVariant, BENCH_DT};
use deform_core::solver::Solver;

#[test]
fn small_cube_free_fall_matches_the_exact_discrete_answer() {
    let mut s = bench_cube_solver::<f64>(BenchVariant::Small, Some(2)).unwrap();
    assert_eq!(s.particle_count(), 17_576);
    let k = 500;
    for _ in 0..k {
        s.step(BENCH_DT).unwrap();
    }
    let d = s.diagnostics();
    let m: f64 = s.particles().masses().iter().sum();
    let vy = d.momentum[1] / m;
    let (kf, g, dt) = (k as f64, 9.81, BENCH_DT);
    let vy_exact = -1.0 - kf * dt * g;
    let y_exact = 0.5 - dt * (kf + g * dt * kf * (kf + 1.0) / 2.0);
    assert!((vy_exact + 1.4905).abs() < 1e-12 && (y_exact - 0.437712975).abs() < 1e-12);
    assert!((vy - vy_exact).abs() < 1e-9, "v_y = {vy}, exact {vy_exact}");
    assert!(
        (d.center_of_mass[1] - y_exact).abs() < 1e-9,
        "mean y = {}, exact {y_exact}",
        d.center_of_mass[1]
    );
    assert!((d.center_of_mass[0] - 0.5).abs() < 1e-12 && (d.center_of_mass[2] - 0.5).abs() < 1e-12);
    // Nothing deforms in free fall.
    assert!(
        (d.min_jacobian - 1.0).abs() < 1e-9,
        "min J = {}",
        d.min_jacobian
    );
}

#[test]
fn small_cube_free_fall_f32() {
    let mut s = bench_cube_solver::<f32>(BenchVariant::Small, Some(2)).unwrap();
    for _ in 0..500 {
        s.step(BENCH_DT).unwrap();
    }
    let d = s.diagnostics();
    let m: f64 = s.particles().masses().iter().map(|&x| x as f64).sum();
    assert!(
        (d.momentum[1] / m + 1.4905).abs() < 2e-4,
        "v_y = {}",
        d.momentum[1] / m
    );
    assert!(
        (d.center_of_mass[1] - 0.437712975).abs() < 2e-5,
        "mean y = {}",
        d.center_of_mass[1]
    );
}
