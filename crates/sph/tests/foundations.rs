//! Foundations: forces are the exact negative gradient of the energy; the
//! 8-node bar gives E A Δx / L and sqrt(k/m).

mod common;

use common::*;
use deform_core::solver::{run_until, ProbeReading, Solver};
use deform_core::Vec3;
use deform_sph::*;

fn lcg(s: &mut u64) -> f64 {
    *s = s
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
}

#[test]
fn forces_are_minus_energy_gradient() {
    use deform_sph::corrected_gradient::GradientOrder::{Linear, Quadratic};
    for (case, (kernel, support, hg, gradient)) in [
        (KernelKind::CubicSpline, Support::Spacings(2.0), 0.0, Linear),
        (KernelKind::CubicSpline, Support::Spacings(2.0), 0.5, Linear),
        (KernelKind::Cosine, Support::Spacings(1.8), 0.3, Linear),
        (
            KernelKind::Cosine,
            Support::Adaptive {
                factor: 2.5,
                h_factor: 1.01,
            },
            0.2,
            Linear,
        ),
        (
            KernelKind::CubicSpline,
            Support::Spacings(2.5),
            0.0,
            Quadratic,
        ),
        (
            KernelKind::CubicSpline,
            Support::Spacings(2.5),
            0.5,
            Quadratic,
        ),
        // Two layers thick: the quadratic fit cannot resolve ζ² and drops it, so the
        // hourglass residual's orthogonality holds only on the monomials it keeps.
        (
            KernelKind::CubicSpline,
            Support::Spacings(2.5),
            0.7,
            Quadratic,
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let top = if case == 6 { 0.1 } else { 0.2 };
        let set = ParticleSet::lattice([0.0; 3], [0.3, 0.2, top], 0.1, Centering::Node).unwrap();
        let params = SphParams {
            kernel,
            support,
            hourglass: hg,
            gradient,
            fixed_energy: true,
            ..Default::default()
        };
        for mat in [
            fixed_corotated(1000.0, 0.3),
            neo_hookean(1000.0, 0.3),
            local_neo_hookean(1000.0, 0.3),
        ] {
            let mut s = SphSolver::new(
                vec![body(set.clone(), mat, 10.0)],
                params.clone(),
                Boundary::default(),
            )
            .unwrap();
            let mut seed = 7u64;
            let x: Vec<Vec3<f64>> = s
                .rest_positions()
                .iter()
                .map(|p| {
                    let q = Vec3::new(1.2 * p.x + 0.1 * p.y, 0.9 * p.y, 1.1 * p.z - 0.05 * p.x);
                    q + Vec3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 0.02
                })
                .collect();
            s.set_positions(&x).unwrap();
            let f = s.internal_forces().to_vec();
            let scale = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
            let eps = 1e-6;
            for i in (0..x.len()).step_by(5) {
                for d in 0..3 {
                    let mut xp = x.clone();
                    xp[i][d] += eps;
                    let mut xm = x.clone();
                    xm[i][d] -= eps;
                    let fd = -(s.energy_at(&xp) - s.energy_at(&xm)) / (2.0 * eps);
                    assert!(
                        (fd - f[i][d]).abs() <= 1e-6 * scale,
                        "{kernel:?} {support:?} hg={hg} {gradient:?} particle {i} dir {d}: force {} vs −dE/dx {}",
                        f[i][d],
                        fd
                    );
                }
            }
            // Momentum: internal forces sum to zero, and their torque too (objective energy).
            let sum: Vec3<f64> = f.iter().sum();
            let torque: Vec3<f64> = x.iter().zip(&f).map(|(p, q)| p.cross(q)).sum();
            assert!(sum.norm() < 1e-10 * scale, "{sum}");
            assert!(torque.norm() < 1e-10 * scale, "{torque}");
        }
    }
}

#[test]
fn affine_motion_is_reproduced_and_costs_no_hourglass_energy() {
    let set = ParticleSet::lattice([0.0; 3], [0.4, 0.3, 0.2], 0.1, Centering::Node).unwrap();
    let params = SphParams {
        hourglass: 1.0,
        ..Default::default()
    };
    let mut s = SphSolver::new(
        vec![body(set, fixed_corotated(100.0, 0.2), 1.0)],
        params,
        Boundary::default(),
    )
    .unwrap();
    let a = deform_core::Mat3::new(1.1, 0.2, 0.0, -0.1, 0.9, 0.3, 0.05, 0.0, 1.2);
    let x: Vec<Vec3<f64>> = s
        .rest_positions()
        .iter()
        .map(|p| a * p + Vec3::new(1.0, 2.0, 3.0))
        .collect();
    s.set_positions(&x).unwrap();
    for f in s.deformation_gradients() {
        assert!((f - a).norm() < 1e-12);
    }
    let (_, hg) = s.energies();
    assert!(hg.abs() < 1e-20, "{hg}");
}

/// The second-order gradient differentiates every quadratic motion exactly at every
/// particle, surface and corner ones (one-sided stencils) included, and its hourglass
/// residual charges nothing for it; the first-order one does not (the reason beams were
/// too soft). The face-corrected lattice quadrature integrates y² exactly.
#[test]
fn quadratic_motion_is_reproduced_by_the_second_order_gradient() {
    use deform_sph::corrected_gradient::GradientOrder;
    let set = ParticleSet::lattice([0.0; 3], [0.5, 0.3, 0.3], 0.1, Centering::Cell).unwrap();
    // x = X + A X + ½ quadratic terms (a smooth bending-plus-twist motion).
    let a = deform_core::Mat3::new(0.1, 0.2, 0.0, -0.1, -0.05, 0.3, 0.05, 0.0, 0.2);
    let motion = |p: &Vec3<f64>| {
        p + a * p
            + Vec3::new(
                0.3 * p.x * p.y - 0.2 * p.z * p.z,
                0.5 * p.x * p.x + 0.1 * p.y * p.z,
                -0.4 * p.x * p.z + 0.2 * p.y * p.y,
            )
    };
    let grad = |p: &Vec3<f64>| {
        deform_core::Mat3::identity()
            + a
            + deform_core::Mat3::new(
                0.3 * p.y,
                0.3 * p.x,
                -0.4 * p.z,
                p.x,
                0.1 * p.z,
                0.1 * p.y,
                -0.4 * p.z,
                0.4 * p.y,
                -0.4 * p.x,
            )
    };
    for (order, tol) in [
        (GradientOrder::Quadratic, 1e-10),
        (GradientOrder::Linear, -1.0),
    ] {
        let mut s = SphSolver::new(
            vec![body(set.clone(), fixed_corotated(100.0, 0.2), 1.0)],
            SphParams {
                hourglass: 1.0,
                gradient: order,
                support: Support::Spacings(2.5),
                ..Default::default()
            },
            Boundary::default(),
        )
        .unwrap();
        let x: Vec<Vec3<f64>> = s.rest_positions().iter().map(motion).collect();
        s.set_positions(&x).unwrap();
        let worst = s
            .rest_positions()
            .iter()
            .zip(s.deformation_gradients())
            .map(|(p, f)| (f - grad(p)).norm())
            .fold(0.0, f64::max);
        let (_, hg) = s.energies();
        if tol > 0.0 {
            assert!(worst < tol, "{order:?}: |F − ∇x| up to {worst}");
            assert!(hg.abs() < 1e-18, "{order:?}: hourglass energy {hg}");
        } else {
            // First order: exact inside, not on the one-sided surface stencils.
            assert!(worst > 1e-3, "{order:?}: {worst}");
        }
    }
    // Quadrature: Σ w (y − ȳ)² = ∫ (y − ȳ)² dV for the corrected lattice, both centrings.
    for c in [Centering::Cell, Centering::Node] {
        for n in [3usize, 4, 5, 7] {
            let h = 0.1;
            let set = ParticleSet::lattice_corrected([0.0; 3], [1.0, h, h], [h / n as f64; 3], c)
                .unwrap();
            let i2: f64 = set
                .position
                .iter()
                .zip(&set.quadrature)
                .map(|(p, w)| w * (p.y - 0.5 * h).powi(2))
                .sum();
            let vol: f64 = set.quadrature.iter().sum();
            let mass: f64 = set.volume.iter().sum();
            assert!(
                (i2 / (h.powi(4) / 12.0) - 1.0).abs() < 1e-12,
                "{c:?} {n}: {i2}"
            );
            assert!((vol / (h * h) - 1.0).abs() < 1e-12 && (mass / (h * h) - 1.0).abs() < 1e-12);
        }
    }
}

fn free_face_force(s: &SphSolver) -> f64 {
    let mut r: Vec<ProbeReading> = Vec::new();
    s.probe_readings(&mut r);
    r[0].force[0]
}

#[test]
fn bar8_free_face_force_is_ea_dx_over_l() {
    // E = 100, A = 1e−4, Δx = 0.002 L = 2e−5, L = 0.01: E A Δx / L = 2e−5 N (restoring).
    for params in [
        SphParams::default(),
        SphParams {
            kernel: KernelKind::Cosine,
            support: Support::Adaptive {
                factor: 4.5,
                h_factor: 1.01,
            },
            ..Default::default()
        },
    ] {
        for mat in [fixed_corotated(100.0, 0.0), neo_hookean(100.0, 0.0)] {
            let s = bar8(mat, 0.002, params.clone());
            let f = free_face_force(&s);
            let expect = -2e-5;
            assert!(
                (f / expect - 1.0).abs() < 0.01,
                "free-face force {f} vs {expect}"
            );
        }
    }
}

/// Free-end x(t) of the 8-node bar after release from a 0.002 L stretch.
fn bar8_frequency(integrator: Integrator, dt: f64, t_end: f64) -> (f64, Vec<f64>, Vec<f64>) {
    let params = SphParams {
        integrator,
        ..Default::default()
    };
    let mut s = bar8(fixed_corotated(100.0, 0.0), 0.002, params);
    let mut t = vec![0.0];
    let mut xs = vec![0.0];
    let mut r = Vec::new();
    s.probe_readings(&mut r);
    xs[0] = r[0].position[0];
    run_until(
        &mut s,
        t_end,
        1e-12,
        |_| dt,
        |s| {
            s.probe_readings(&mut r);
            t.push(s.time());
            xs.push(r[0].position[0]);
        },
    )
    .unwrap();
    let c = crossings(&t, &xs, 0.01);
    let periods = (c.len() - 1) as f64;
    let omega = 2.0 * std::f64::consts::PI * periods / (c[c.len() - 1] - c[0]);
    (omega, t, xs)
}

#[test]
fn bar8_explicit_frequency() {
    let (omega, _, xs) = bar8_frequency(Integrator::SymplecticEuler, 1e-4, 0.5);
    let expect = (1.0f64 / (4.0 * 100.0 * 1e-6 / 8.0)).sqrt();
    assert!((expect - 141.42).abs() < 0.01);
    assert!(
        (omega / expect - 1.0).abs() < 0.01,
        "ω = {omega} vs {expect}"
    );
    // Amplitude kept (symplectic, no damping).
    let amp_end = xs[xs.len() - 400..]
        .iter()
        .map(|x| (x - 0.01).abs())
        .fold(0.0, f64::max);
    assert!((amp_end / 2e-5 - 1.0).abs() < 0.02, "amplitude {amp_end}");
}

#[test]
fn bar8_implicit_frequency() {
    let expect = 141.421;
    let (w_nm, _, xs) = bar8_frequency(Integrator::Newmark, 2e-3, 0.5);
    // Newmark average acceleration: frequency error ≈ −(ω dt)²/12 (−0.67 % here), no damping.
    assert!((w_nm / expect - 1.0).abs() < 0.01, "Newmark ω = {w_nm}");
    let amp_end = xs[xs.len() - 50..]
        .iter()
        .map(|x| (x - 0.01).abs())
        .fold(0.0, f64::max);
    assert!(
        (amp_end / 2e-5 - 1.0).abs() < 0.02,
        "Newmark amplitude {amp_end}"
    );
    // Backward Euler at ω dt = 0.28: frequency atan(ω dt)/(ω dt) − 1 ≈ −2.7 %, heavy damping.
    let (w_be, t, xs) = bar8_frequency(Integrator::BackwardEuler, 2e-3, 0.2);
    let wdt = expect * 2e-3;
    let predicted = expect * wdt.atan() / wdt;
    assert!(
        (w_be / predicted - 1.0).abs() < 0.01,
        "BE ω = {w_be} vs {predicted}"
    );
    // Amplitude ratio per period: 1/sqrt(1 + (ω dt)²)^(steps per period).
    let period = 2.0 * std::f64::consts::PI / w_be;
    let k = t.iter().position(|&x| x >= period).unwrap();
    let a1 = xs[k..2 * k]
        .iter()
        .map(|x| (x - 0.01).abs())
        .fold(0.0, f64::max);
    let a0 = xs[..k].iter().map(|x| (x - 0.01).abs()).fold(0.0, f64::max);
    let ratio = a1 / a0;
    let predicted_ratio = (1.0 + wdt * wdt).powf(-0.5 * period / 2e-3);
    eprintln!("backward Euler: ω = {w_be:.3} rad/s ({:+.2} %), amplitude ratio per period {ratio:.3} (predicted {predicted_ratio:.3})", (w_be / expect - 1.0) * 100.0);
    assert!(
        (ratio / predicted_ratio - 1.0).abs() < 0.15,
        "{ratio} vs {predicted_ratio}"
    );
}

/// The explicit step is bit-identical on 1 and 2 threads (every particle's F, stress
/// and force gather is a sequential sum in a fixed order), with and without hourglass
/// control, first and second order.
#[test]
fn explicit_steps_are_bit_identical_across_thread_counts() {
    use deform_sph::corrected_gradient::GradientOrder;
    for (hourglass, gradient, support) in [
        (0.0, GradientOrder::Linear, 2.0),
        (0.1, GradientOrder::Linear, 2.0),
        (0.1, GradientOrder::Quadratic, 2.5),
    ] {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let set =
                    ParticleSet::lattice([0.0; 3], [2.4, 0.3, 0.2], 0.05, Centering::Cell).unwrap();
                let mut s = SphSolver::new(
                    vec![body(set, neo_hookean(1e5, 0.3), 1000.0)],
                    SphParams {
                        hourglass,
                        gradient,
                        support: Support::Spacings(support),
                        gravity: [0.0, -9.81, 0.0],
                        ..Default::default()
                    },
                    Boundary {
                        fixed: vec![Region::Box {
                            min: [-1.0; 3],
                            max: [0.1, 1.0, 1.0],
                        }],
                        ..Default::default()
                    },
                )
                .unwrap();
                for _ in 0..20 {
                    s.step(1e-4).unwrap();
                }
                s.positions().to_vec()
            })
        };
        let (a, b) = (run(1), run(2));
        assert!(a.len() > 1000, "enough particles for several chunks");
        assert!(
            a.iter().zip(&b).all(|(p, q)| p == q),
            "{hourglass} {gradient:?}: 1 and 2 threads differ"
        );
    }
}

/// Large stretches of the 8-node bar (0.2 L and 1.0 L) stay stable: J > 0 and no energy
/// drift over 10,000 explicit steps.
#[test]
fn bar8_large_stretch_neo_hookean_is_stable() {
    for stretch in [0.2, 1.0] {
        let mut s = bar8(neo_hookean(100.0, 0.0), stretch, SphParams::default());
        let e0 = {
            let d = s.diagnostics();
            d.kinetic_energy + d.elastic_energy
        };
        let mut jmin = f64::INFINITY;
        let mut energy = Vec::new();
        for _ in 0..10000 {
            s.step(1e-4).unwrap();
            let d = s.diagnostics();
            jmin = jmin.min(d.min_jacobian);
            energy.push(d.kinetic_energy + d.elastic_energy);
        }
        // Symplectic Euler's energy oscillates within a band of O(ω dt); it must not drift:
        // the band of the last 2000 steps stays within that of the first 2000.
        let first = energy[..2000].iter().fold(0.0f64, |a, &b| a.max(b));
        let last = energy[8000..].iter().fold(0.0f64, |a, &b| a.max(b));
        eprintln!(
            "stretch {stretch} L: min J {jmin:.4}, band max first/initial {:.5}, last/first {:.6}",
            first / e0,
            last / first
        );
        assert!(jmin > 0.0);
        assert!(
            last <= first * (1.0 + 1e-3),
            "energy grew: {last} vs {first}"
        );
    }
}
