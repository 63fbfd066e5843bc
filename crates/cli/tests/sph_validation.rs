//! The SPH validation studies (`deform_cli::sph_studies`) against closed forms: quick
//! ones run in CI, long ones are ignored (run with
//! `cargo test -p deform-cli --release --test sph_validation -- --ignored --nocapture`).

use deform_cli::sph_studies::*;
use deform_sph::*;

#[test]
#[ignore = "long study (~1 min): the 4000-particle bar against the triangle-wave series"]
fn bar4000_small_matches_series() {
    let (dp, da, dev, wall, steps) =
        bar4000(0.002, Integrator::SymplecticEuler, None, 40.0, false).unwrap();
    eprintln!("explicit: period {:+.2} %, amplitude {:+.2} %, max deviation {:.2} of ε0 L, {wall:.1} s wall, {steps} steps", dp * 100.0, da * 100.0, dev);
    assert!(dp.abs() < 0.03 && da.abs() < 0.05);
}

#[test]
#[ignore = "long study (1–4 min on 2 loaded cores); second order: 15.808 Hz, −0.30 % (first order: 15.655 Hz, −1.26 %)"]
fn clamped_bar_longitudinal() {
    let f = clamped_bar_with(false, 5e-5, &BeamSetup::second_order(0.1)).unwrap();
    eprintln!(
        "longitudinal {f:.3} Hz ({:+.2} % vs 15.855)",
        (f / 15.855 - 1.0) * 100.0
    );
    assert!((f / 15.855 - 1.0).abs() < 0.01);
}

#[test]
#[ignore = "long study (1–4 min on 2 loaded cores); second order: 1.0129 Hz, −0.52 % (first order: 0.9065 Hz, −11 %)"]
fn clamped_bar_bending() {
    let f = clamped_bar_with(true, 5e-5, &BeamSetup::second_order(0.1)).unwrap();
    eprintln!(
        "bending {f:.4} Hz ({:+.2} % vs 1.0182)",
        (f / 1.0182 - 1.0) * 100.0
    );
    assert!((f / 1.0182 - 1.0).abs() < 0.01);
}

/// Cantilever vs Euler–Bernoulli with the second-order discretisation (quadratic MLS
/// gradient, face-corrected quadrature, clamp on the face x = 0), at the resolutions
/// that fit CI (3 and 4 particles across, ~10 s): within 5 %.
#[test]
fn cantilever_euler_bernoulli() {
    for n in [3, 4] {
        let (d, eb) = cantilever_static_with(1.0, 0.1, n, &BeamSetup::second_order(0.1)).unwrap();
        eprintln!(
            "n_across {n}: tip {d:.5} m, Euler–Bernoulli {eb:.5} m, {:+.2} %",
            (d / eb - 1.0) * 100.0
        );
        assert!((d / eb - 1.0).abs() < 0.05, "{n} across: {d} vs {eb}");
    }
}

/// The reference cantilever of docs/reference-cases.md with the second-order
/// discretisation and the clamp on the face: its static tip lies within 1 % of the 3D
/// finite-element −1.3860 m (measured −1.3944 m, +0.61 %; the first order gives
/// −1.4722 m, +6.2 %). About 35 s on 2 loaded cores.
#[test]
fn cantilever_static_tip_within_one_percent_of_fem() {
    let (tip, wall) = cantilever_static_tip(true).unwrap();
    let rel = tip / FEM_STATIC_TIP - 1.0;
    eprintln!(
        "second order: static tip {tip:.5} m, {:+.2} % of 3D FEM, {wall:.1} s",
        rel * 100.0
    );
    assert!(rel.abs() < 0.01, "{tip} m: {:+.2} %", rel * 100.0);
}

/// `scenes/cantilever_second_order.toml` is the discretisation the static-tip figure
/// was measured on: the same rest positions and, on a bent configuration, the same
/// internal forces bit for bit as `cantilever_solver(.., second_order = true, ..)`.
#[test]
fn second_order_scene_is_the_study_discretisation() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes/cantilever_second_order.toml");
    let scene = deform_scene::Scene::load(&path).unwrap();
    let mut from_scene = deform_sph::scene::build(&scene, &deform_materials::registry()).unwrap();
    let mut study = cantilever_solver(
        Integrator::BackwardEuler,
        NewtonParams::default(),
        true,
        0.1,
        0.0,
    )
    .unwrap();
    assert_eq!(from_scene.rest_positions(), study.rest_positions());
    let bent: Vec<deform_core::Vec3<f64>> = study
        .rest_positions()
        .iter()
        .map(|p| p + deform_core::Vec3::new(-0.01 * p.x * p.y, -0.02 * p.x * p.x, 0.003 * p.z))
        .collect();
    from_scene.set_positions(&bent).unwrap();
    study.set_positions(&bent).unwrap();
    assert_eq!(from_scene.internal_forces(), study.internal_forces());
}

#[test]
#[ignore = "long study: the convergence table of docs/sph.md (first and second order, 2…5 across)"]
fn cantilever_convergence_table() {
    for (name, setup) in [
        ("first order", BeamSetup::first_order(0.1)),
        ("second order", BeamSetup::second_order(0.1)),
    ] {
        for n in [2, 3, 4, 5] {
            let t = std::time::Instant::now();
            let (d, eb) = cantilever_static_with(1.0, 0.1, n, &setup).unwrap();
            eprintln!(
                "{name}: n_across {n}: tip {d:.5} m, Euler–Bernoulli {eb:.5} m, {:+.2} %, {:.1} s wall",
                (d / eb - 1.0) * 100.0,
                t.elapsed().as_secs_f64()
            );
        }
    }
}

#[test]
#[ignore = "long study: implicit Newmark on the 4000-particle bar (wall time and error)"]
fn bar4000_small_implicit() {
    for dt in [0.1, 0.25] {
        let (dp, da, dev, wall, steps) =
            bar4000(0.002, Integrator::Newmark, Some(dt), 40.0, true).unwrap();
        eprintln!("newmark dt {dt}: period {:+.2} %, amplitude {:+.2} %, max deviation {:.2} of ε0 L, {wall:.1} s wall, {steps} steps", dp * 100.0, da * 100.0, dev);
    }
}

#[test]
#[ignore = "speed study on the reference cantilever (not a timing assertion)"]
fn cantilever_speed_report() {
    let r = cantilever_speed(Integrator::SymplecticEuler, 1e-4, 100, false).unwrap();
    eprintln!("explicit dt 1e-4: {r:?}");
    for reuse in [true, false] {
        let mut r = cantilever_speed(Integrator::Newmark, 2e-3, 5, reuse).unwrap();
        r.tip_history.clear();
        eprintln!("newmark dt 2e-3 reuse {reuse}: {r:?}");
    }
    let quasi = deform_sph::NewtonParams {
        method: deform_sph::NonlinearMethod::QuasiNewton,
        tolerance: 0.01,
        ..Default::default()
    };
    let (mut r, reference, dev) =
        deform_cli::sph_studies::cantilever_solver_error(Integrator::Newmark, quasi, 100, false)
            .unwrap();
    r.tip_history.clear();
    let largest = reference.largest_deflection();
    eprintln!(
        "newmark dt 2e-3 quasi-Newton tolerance 0.01: {r:?}; largest tip deviation {dev:.3e} m of {largest:.4} m"
    );
}

/// The plastic squeeze that small-strain SPH failed (`docs/reference-cases.md`): point sets of 162, 1016 and 2025 particles
/// squeezed to half height by a kinematic plate, with the multiplicative
/// (Bargteil) model and von Mises. No blow-up (the run returns Ok: finite, no inverted
/// particle), volume within 2 %, a permanent set after the plate lifts, plastic strain
/// reported. Support 2.5 spacings, hourglass weight 0.1 (the default).
#[test]
fn plastic_squeeze_point_sets() {
    for n in [162, 1016, 2025] {
        for plasticity in ["bargteil", "von-mises"] {
            let r = plastic_squeeze(n, plasticity, 0.1)
                .unwrap_or_else(|e| panic!("{n} points, {plasticity}: {e}"));
            eprintln!(
                "{n} points ({} particles), {plasticity}: volume error max {:.3} %, end {:+.3} %, min det Fe {:.3}, |det Fp − 1| ≤ {:.1e}, plastic strain mean {:.3} max {:.3}, yielded {:.0} %, height at squeeze {:.3}, after lift {:.3}, {} steps, {:.1} s wall",
                r.particles,
                r.volume_error_max * 100.0,
                r.volume_error_end * 100.0,
                r.min_jacobian,
                r.plastic_volume_error,
                r.plastic_strain.0,
                r.plastic_strain.1,
                r.yielded_fraction * 100.0,
                r.height_ratio.0,
                r.height_ratio.1,
                r.steps,
                r.wall_s
            );
            assert!(r.volume_error_max < 0.02, "{n} {plasticity}: volume");
            assert!(r.min_jacobian > 0.0);
            assert!(r.plastic_volume_error < 1e-6, "isochoric flow");
            // Squeezed to half height, and it stays squeezed (permanent set).
            assert!(r.height_ratio.0 < 0.55, "{:?}", r.height_ratio);
            assert!(r.height_ratio.1 < 0.7, "{:?}", r.height_ratio);
            assert!(r.plastic_strain.0 > 0.2 && r.yielded_fraction > 0.5);
        }
    }
}

#[test]
#[ignore = "study: zero-energy-mode control on/off on the clamped bar in bending"]
fn hourglass_on_off() {
    for alpha in [0.0, 0.1] {
        let (s, fail) = hourglass_study(alpha, 1e-4, 1.0).unwrap();
        let last = s[s.len() - 1];
        let max = s.iter().map(|p| p.2).fold(0.0, f64::max);
        eprintln!(
            "α {alpha}: t {:.3} tip {:.5} m, hourglass measure end {:.3e} max {max:.3e}, {fail:?}",
            last.0, last.1, last.2
        );
    }
}
