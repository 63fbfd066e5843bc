//! The `viscoelastic` law (Reese & Govindjee 1998 Maxwell branches on a Neo-Hookean
//! base) in homogeneous tests against closed forms: stress relaxation of a held finite
//! stretch and of a held simple shear, creep under a held uniaxial stress (the
//! standard-linear-solid compliance), loading at two strain rates, and the facts every
//! law has (stress-free at rest, frame indifference, small-strain limits, elastic
//! limits), driven through the law's `HistoryLaw` as a solver drives it.

use std::sync::Arc;

use deform_core::material::{Increment, Params};
use deform_core::math::Mat3;
use deform_core::Material;

/// Instantaneous Lamé constants of the tests, Pa.
const MU0: f64 = 1000.0;
const LAMBDA0: f64 = 1500.0;

fn law(p: Params) -> Arc<dyn Material<f64>> {
    deform_materials::registry()
        .create::<f64>("viscoelastic", p)
        .unwrap()
}

fn params(branches: &[(f64, f64)]) -> Params {
    let mut p = Params::new().with("mu", MU0).with("lambda", LAMBDA0);
    for (k, (g, tau)) in branches.iter().enumerate() {
        p.insert(&format!("g{}", k + 1), *g);
        p.insert(&format!("tau{}", k + 1), *tau);
    }
    p
}

/// One material point driven as the MPM solver drives a particle.
struct Point {
    law: Arc<dyn Material<f64>>,
    row: Vec<f64>,
    f: Mat3<f64>,
    t: f64,
    n: u64,
}

impl Point {
    fn new(law: Arc<dyn Material<f64>>) -> Self {
        let h = law.history().expect("the law has a history");
        let mut row = vec![0.0; h.len()];
        h.init(&Mat3::identity(), 0, &mut row);
        Self {
            law,
            row,
            f: Mat3::identity(),
            t: 0.0,
            n: 0,
        }
    }
    fn step(&mut self, f: Mat3<f64>, dt: f64) {
        let inc = Increment {
            time: self.t,
            dt,
            number: self.n + 1,
        };
        self.law
            .history()
            .unwrap()
            .advance_batch(&[f], &mut self.row, &[0], &inc);
        assert!(
            self.row.iter().all(|x| x.is_finite()),
            "row went non-finite"
        );
        self.f = f;
        self.t += dt;
        self.n += 1;
    }
    /// Cauchy stress at the current F.
    fn cauchy(&self) -> Mat3<f64> {
        self.cauchy_at(&self.f, &self.row)
    }
    fn cauchy_at(&self, f: &Mat3<f64>, row: &[f64]) -> Mat3<f64> {
        let mut out = [Mat3::zeros()];
        self.law
            .history()
            .unwrap()
            .kirchhoff_batch(&[*f], row, &mut out);
        out[0] / f.determinant()
    }
    fn kirchhoff(&self) -> Mat3<f64> {
        self.cauchy() * self.f.determinant()
    }
}

/// Isochoric uniaxial stretch with log strain ε along x.
fn isochoric(eps: f64) -> Mat3<f64> {
    Mat3::from_diagonal(&nalgebra::Vector3::new(
        eps.exp(),
        (-eps / 2.0).exp(),
        (-eps / 2.0).exp(),
    ))
}

/// Cauchy stress of the equilibrium Neo-Hookean (μ∞, λ∞) at an isochoric stretch:
/// σ = μ∞ (b − I) (ln J = 0), written out.
fn eq_cauchy_isochoric(eps: f64, mu_inf: f64) -> (f64, f64) {
    (
        mu_inf * ((2.0 * eps).exp() - 1.0),
        mu_inf * ((-eps).exp() - 1.0),
    )
}

/// Relaxation after a linear ramp of the log strain to ε₀ over t_r, held: the
/// branches' overstress in the isochoric stretch is 2μᵢ dev ε with dev ε = ε₀ (1, −½, −½),
/// scaled by the ramp response (τᵢ/t_r)(1 − e^{−t_r/τᵢ}) and decaying as e^{−(t−t_r)/τᵢ}
/// (for fixed principal axes the model is linear viscoelastic in the log strain).
#[test]
fn relaxation_of_a_held_finite_stretch_is_the_prony_series() {
    let branches = [(0.3, 0.5), (0.2, 5.0)];
    let mut pt = Point::new(law(params(&branches)));
    let gsum: f64 = branches.iter().map(|b| b.0).sum();
    let mu_inf = MU0 * (1.0 - gsum);
    let eps0 = 0.4; // a stretch of e^0.4 = 1.49
    let (ramp_steps, t_r) = (40, 0.04);
    for k in 1..=ramp_steps {
        pt.step(
            isochoric(eps0 * k as f64 / ramp_steps as f64),
            t_r / ramp_steps as f64,
        );
    }
    let dt = 0.01;
    let checks = [0.0, 0.1, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0];
    let mut worst_total: f64 = 0.0;
    let mut worst_over: f64 = 0.0;
    let mut held = 0.0;
    for &tc in &checks {
        while held < tc - 1e-9 {
            pt.step(isochoric(eps0), dt);
            held += dt;
        }
        let (e11, e22) = eq_cauchy_isochoric(eps0, mu_inf);
        let over: f64 = branches
            .iter()
            .map(|&(g, tau)| {
                2.0 * g * MU0 * eps0 * (tau / t_r) * (-(-t_r / tau).exp_m1()) * (-held / tau).exp()
            })
            .sum();
        let want11 = e11 + over;
        let want22 = e22 - 0.5 * over;
        let s = pt.cauchy();
        let err = ((s[(0, 0)] - want11).abs() / want11.abs())
            .max((s[(1, 1)] - want22).abs() / want22.abs());
        let err_over = ((s[(0, 0)] - e11) - over).abs() / over.abs();
        println!(
            "t - t_r = {held:5.2} s: sigma11 = {:.6} Pa (closed form {want11:.6}), rel. err {err:.2e}, overstress rel. err {err_over:.2e}",
            s[(0, 0)]
        );
        worst_total = worst_total.max(err);
        worst_over = worst_over.max(err_over);
        // Off-diagonal and lateral symmetry.
        assert!(s[(0, 1)].abs() < 1e-9 * MU0 && (s[(1, 1)] - s[(2, 2)]).abs() < 1e-9 * MU0);
    }
    println!("relaxation: worst relative error {worst_total:.2e} (overstress {worst_over:.2e})");
    // The must-show is 1 %; the update is exact for this history, so round-off is all.
    assert!(worst_total < 1e-2 && worst_over < 1e-2);
    assert!(
        worst_total < 1e-9,
        "the update is exact for a ramp-and-hold: {worst_total:e}"
    );
}

/// A true step: the held deformation is applied in one increment of 1 ns, then held.
/// In simple shear (principal axes not those of the frame) the overstress is
/// 2μ₁ dev ln V e^{−t/τ₁}, ln V = ln λ (n₁⊗n₁ − n₂⊗n₂) with λ = γ/2 + √(1 + γ²/4) and
/// n₁ = (cos θ, sin θ, 0), tan 2θ = 2/γ (the Eulerian axes of simple shear).
#[test]
fn relaxation_of_a_held_simple_shear_step() {
    let (g, tau) = (0.5, 1.0);
    let mut pt = Point::new(law(params(&[(g, tau)])));
    let gamma = 0.8;
    let mut f = Mat3::identity();
    f[(0, 1)] = gamma;
    let dt0 = 1e-9;
    pt.step(f, dt0);
    // Equilibrium Neo-Hookean (J = 1): σ = μ∞ (b − I).
    let mu_inf = MU0 * (1.0 - g);
    let b = f * f.transpose();
    let eq = (b - Mat3::identity()) * mu_inf;
    let lam: f64 = gamma / 2.0 + (1.0 + gamma * gamma / 4.0).sqrt();
    let theta = 0.5 * (2.0 / gamma).atan();
    let n1 = nalgebra::Vector3::new(theta.cos(), theta.sin(), 0.0);
    let n2 = nalgebra::Vector3::new(-theta.sin(), theta.cos(), 0.0);
    let ln_v = (n1 * n1.transpose() - n2 * n2.transpose()) * lam.ln();
    let dt = 0.005;
    let mut worst: f64 = 0.0;
    for &tc in &[0.0, 0.25, 0.5, 1.0, 2.0, 4.0] {
        while pt.t - dt0 < tc - 1e-9 {
            pt.step(f, dt);
        }
        let t = pt.t - dt0;
        // The 1 ns step is a linear ramp over its increment: factor φ(dt0/τ).
        let ramp = -(-dt0 / tau).exp_m1() / (dt0 / tau);
        let want = eq + ln_v * (2.0 * g * MU0 * ramp * (-t / tau).exp());
        let s = pt.cauchy();
        let err = (s - want).norm() / want.norm();
        println!(
            "simple shear t = {t:4.2} s: sigma12 = {:.6} Pa (closed form {:.6}), rel. err {err:.2e}",
            s[(0, 1)],
            want[(0, 1)]
        );
        worst = worst.max(err);
    }
    assert!(worst < 1e-2);
    assert!(worst < 1e-9, "a held F relaxes exactly: {worst:e}");
}

/// Creep under a held uniaxial Cauchy stress σ₀ in the small-strain limit, one branch
/// (a standard linear solid in shear, bulk elastic). Linear viscoelasticity with a
/// constant bulk modulus K and a shear relaxation G(t) = μ∞ + μ₁ e^{−t/τ} gives the
/// axial creep strain ε₁₁(t) = σ₀ (J_G(t)/3 + 1/(9K)) and the lateral one
/// ε₂₂(t) = σ₀ (−J_G(t)/6 + 1/(9K)), with the shear creep compliance
/// J_G(t) = 1/μ∞ − (1/μ∞ − 1/μ₀) e^{−t/τ_r}, τ_r = τ μ₀/μ∞ (the retardation time).
/// Each step solves for the homogeneous stretches (λ₁, λ₂ = λ₃) with Newton's method
/// (σ₁₁ = σ₀, σ₂₂ = 0).
#[test]
fn creep_under_a_held_stress_is_the_standard_linear_solid() {
    let (g, tau) = (0.6, 1.0);
    let mut pt = Point::new(law(params(&[(g, tau)])));
    let mu_inf = MU0 * (1.0 - g);
    let kappa = LAMBDA0 + 2.0 * MU0 / 3.0;
    let e0 = MU0 * (3.0 * LAMBDA0 + 2.0 * MU0) / (LAMBDA0 + MU0);
    let sigma0 = 1e-5 * e0;
    let tau_r = tau * MU0 / mu_inf;
    let j_g = |t: f64| 1.0 / mu_inf - (1.0 / mu_inf - 1.0 / MU0) * (-t / tau_r).exp();
    let m = pt.law.clone();
    let h = m.history().unwrap();
    let mut x = [0.0f64, 0.0]; // log strains (ε₁₁, ε₂₂)
    let fx = |x: &[f64; 2]| {
        Mat3::from_diagonal(&nalgebra::Vector3::new(x[0].exp(), x[1].exp(), x[1].exp()))
    };
    // Residual of a trial (ε₁₁, ε₂₂) over the increment from the current state.
    let residual = |pt: &Point, x: &[f64; 2], dt: f64| {
        let mut row = pt.row.clone();
        let inc = Increment {
            time: pt.t,
            dt,
            number: pt.n + 1,
        };
        h.advance_batch(&[fx(x)], &mut row, &[0], &inc);
        let s = pt.cauchy_at(&fx(x), &row);
        [s[(0, 0)] - sigma0, s[(1, 1)]]
    };
    let solve = |pt: &mut Point, dt: f64, x: &mut [f64; 2]| {
        for _ in 0..20 {
            let r = residual(pt, x, dt);
            if r[0].abs().max(r[1].abs()) < 1e-12 * sigma0 {
                break;
            }
            let d = 1e-9;
            let mut jac = nalgebra::Matrix2::zeros();
            for c in 0..2 {
                let mut xp = *x;
                xp[c] += d;
                let rp = residual(pt, &xp, dt);
                jac[(0, c)] = (rp[0] - r[0]) / d;
                jac[(1, c)] = (rp[1] - r[1]) / d;
            }
            let dx = jac
                .lu()
                .solve(&nalgebra::Vector2::new(-r[0], -r[1]))
                .unwrap();
            x[0] += dx[0];
            x[1] += dx[1];
        }
        let r = residual(pt, x, dt);
        assert!(
            r[0].abs().max(r[1].abs()) < 1e-9 * sigma0,
            "Newton did not converge"
        );
        pt.step(fx(x), dt);
    };
    // The load, applied in 1 ns, then held.
    let dt0 = 1e-9;
    solve(&mut pt, dt0, &mut x);
    let dt = tau / 200.0;
    let mut worst: f64 = 0.0;
    for &tc in &[0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 12.0] {
        while pt.t - dt0 < tc - 1e-9 {
            solve(&mut pt, dt, &mut x);
        }
        let t = pt.t;
        let want11 = sigma0 * (j_g(t) / 3.0 + 1.0 / (9.0 * kappa));
        let want22 = sigma0 * (-j_g(t) / 6.0 + 1.0 / (9.0 * kappa));
        let err11 = (x[0] - want11).abs() / want11.abs();
        let err22 = (x[1] - want22).abs() / want22.abs();
        println!(
            "creep t = {t:5.2} s: eps11 = {:.6e} (closed form {want11:.6e}) rel. err {err11:.2e}; eps22 rel. err {err22:.2e}",
            x[0]
        );
        worst = worst.max(err11).max(err22);
    }
    // The creep strain more than doubles from 1/E₀ towards 1/E∞.
    let e_inf = 9.0 * kappa * mu_inf / (3.0 * kappa + mu_inf);
    assert!(x[0] > 0.9 * sigma0 / e_inf && x[0] > 2.0 * sigma0 / e0);
    println!("creep: worst relative error {worst:.2e}");
    assert!(
        worst < 1e-2,
        "creep strain off the closed form by {worst:e}"
    );
}

/// Loading at a constant log-strain rate ε̇ to the same strain ε₁ at two rates: the
/// faster is stiffer, and each is the closed form
/// σ₁₁ = σ∞ + Σ 2μᵢ ε̇ τᵢ (1 − e^{−t/τᵢ}), t = ε₁/ε̇.
#[test]
fn faster_loading_is_stiffer() {
    let branches = [(0.4, 0.2), (0.2, 3.0)];
    let gsum: f64 = branches.iter().map(|b| b.0).sum();
    let eps1 = 0.3;
    let mut got = Vec::new();
    for rate in [0.05, 5.0] {
        let mut pt = Point::new(law(params(&branches)));
        let t1 = eps1 / rate;
        let n = 600;
        for k in 1..=n {
            pt.step(isochoric(eps1 * k as f64 / n as f64), t1 / n as f64);
        }
        let (e11, e22) = eq_cauchy_isochoric(eps1, MU0 * (1.0 - gsum));
        let over: f64 = branches
            .iter()
            .map(|&(g, tau)| 2.0 * g * MU0 * rate * tau * (-(-t1 / tau).exp_m1()))
            .sum();
        let s = pt.cauchy();
        let err = (s[(0, 0)] - (e11 + over)).abs() / (e11 + over);
        let err22 = (s[(1, 1)] - (e22 - 0.5 * over)).abs() / (e22 - 0.5 * over).abs();
        println!(
            "rate {rate}/s: sigma11 = {:.4} Pa at eps = {eps1} (closed form {:.4}), rel. err {err:.2e}",
            s[(0, 0)],
            e11 + over
        );
        assert!(
            err < 1e-9 && err22 < 1e-9,
            "constant-rate loading is exact: {err:e}"
        );
        got.push(s[(0, 0)]);
    }
    assert!(
        got[1] > 1.5 * got[0],
        "faster loading must be stiffer: {got:?}"
    );
}

/// At rest nothing happens: F = I held for many relaxation times gives zero stress and
/// energy and keeps the row.
#[test]
fn stress_free_at_rest() {
    for p in [
        params(&[(0.3, 0.1), (0.3, 10.0)]),
        params(&[(0.3, 0.1)])
            .with("plasticity", "von-mises")
            .with("yield_stress", 10.0),
    ] {
        let mut pt = Point::new(law(p));
        let row0 = pt.row.clone();
        for _ in 0..100 {
            pt.step(Mat3::identity(), 0.05);
        }
        assert!(pt.kirchhoff().norm() < 1e-12 * MU0);
        let mut e = [1.0];
        pt.law
            .history()
            .unwrap()
            .energy_density_batch(&[pt.f], &pt.row, &mut e);
        assert!(e[0].abs() < 1e-12 * MU0);
        for (a, b) in pt.row.iter().zip(&row0) {
            assert!((a - b).abs() < 1e-14);
        }
    }
}

fn rotation(axis: [f64; 3], angle: f64) -> Mat3<f64> {
    *nalgebra::Rotation3::from_axis_angle(
        &nalgebra::Unit::new_normalize(nalgebra::Vector3::from(axis)),
        angle,
    )
    .matrix()
}

/// A general deformation path F(t) and the same path with a superposed time-varying
/// rotation R(t) F(t): the Kirchhoff stresses are R τ Rᵀ at every step (with and
/// without plasticity on the equilibrium branch).
#[test]
fn frame_indifference_under_a_superposed_rotation() {
    for p in [
        params(&[(0.3, 0.05), (0.2, 1.0)]),
        params(&[(0.3, 0.05)])
            .with("plasticity", "von-mises")
            .with("yield_stress", 100.0)
            .with("hardening", 50.0),
    ] {
        let m = law(p);
        let mut a = Point::new(m.clone());
        let mut b = Point::new(m);
        let dt = 0.01;
        let mut worst: f64 = 0.0;
        for k in 1..=150 {
            let t = k as f64 * dt;
            let mut f = Mat3::identity();
            f[(0, 0)] += 0.4 * (2.0 * t).sin();
            f[(0, 1)] += 0.5 * t;
            f[(1, 2)] += 0.2 * (3.0 * t).cos() - 0.2;
            f[(2, 2)] -= 0.15 * t.min(1.0);
            let r = rotation([1.0, 2.0, -0.5], 1.3 * t);
            a.step(f, dt);
            b.step(r * f, dt);
            let want = r * a.kirchhoff() * r.transpose();
            let err = (b.kirchhoff() - want).norm() / want.norm().max(1e-3 * MU0);
            worst = worst.max(err);
        }
        println!("frame indifference: worst relative difference {worst:.2e}");
        assert!(worst < 1e-9, "{worst:e}");
    }
}

/// Linear isotropic Kirchhoff stress of a small strain ε: 2μ ε + λ tr ε I.
fn linear(mu: f64, lambda: f64, eps: &Mat3<f64>) -> Mat3<f64> {
    eps * (2.0 * mu) + Mat3::identity() * (lambda * eps.trace())
}

/// Small strain: the instantaneous response (loaded in 1 ns) is the linear law of
/// (μ₀, λ₀); after ≫ τ held it is that of (μ∞, κ unchanged).
#[test]
fn small_strain_limits_are_the_instantaneous_and_equilibrium_linear_laws() {
    let branches = [(0.35, 0.05), (0.25, 0.2)];
    let gsum: f64 = branches.iter().map(|b| b.0).sum();
    let (mu_inf, lambda_inf) = (MU0 * (1.0 - gsum), LAMBDA0 + 2.0 / 3.0 * MU0 * gsum);
    let mut h = Mat3::new(0.3, -0.7, 0.2, 0.1, 0.5, 0.4, -0.6, 0.2, -0.9);
    h /= h.norm();
    let delta = 1e-7;
    let eps = (h + h.transpose()) * (0.5 * delta);
    let mut pt = Point::new(law(params(&branches)));
    pt.step(Mat3::identity() + h * delta, 1e-9);
    let inst = linear(MU0, LAMBDA0, &eps);
    let err = (pt.kirchhoff() - inst).norm() / inst.norm();
    println!("instantaneous small-strain relative difference {err:.2e}");
    assert!(err < 1e-5, "{err:e}");
    // The point-wise methods are the instantaneous law too.
    let p = pt.law.first_piola(&(Mat3::identity() + h * delta));
    assert!((p - inst).norm() / inst.norm() < 1e-5);
    for _ in 0..400 {
        pt.step(Mat3::identity() + h * delta, 0.01); // 4 s = 20 τ₂
    }
    let equi = linear(mu_inf, lambda_inf, &eps);
    let err = (pt.kirchhoff() - equi).norm() / equi.norm();
    println!("equilibrium small-strain relative difference {err:.2e}");
    assert!(err < 1e-5, "{err:e}");
}

/// g → 0 is the base Neo-Hookean (μ₀, λ₀) exactly; τ → ∞ never relaxes: the response
/// along a path is the point-wise (instantaneous) law at every F.
#[test]
fn elastic_limits_reduce_to_the_base_law() {
    let nh = deform_materials::registry()
        .create::<f64>(
            "neo-hookean",
            Params::new().with("mu", MU0).with("lambda", LAMBDA0),
        )
        .unwrap();
    let path = |k: usize| {
        let t = k as f64 * 0.02;
        let mut f = Mat3::identity();
        f[(0, 0)] += 0.6 * t;
        f[(1, 0)] += 0.3 * t;
        f[(2, 2)] -= 0.2 * t;
        f
    };
    let mut zero = Point::new(law(params(&[(0.0, 0.3), (0.0, 1.0)])));
    let mut tiny = Point::new(law(params(&[(1e-9, 0.3)])));
    let mut frozen = Point::new(law(params(&[(0.3, 1e15), (0.2, 1e18)])));
    let mut worst = [0.0f64; 3];
    for k in 1..=50 {
        let f = path(k);
        zero.step(f, 0.02);
        tiny.step(f, 0.02);
        frozen.step(f, 0.02);
        let base = nh.first_piola(&f) * f.transpose();
        worst[0] = worst[0].max((zero.kirchhoff() - base).norm() / base.norm());
        worst[1] = worst[1].max((tiny.kirchhoff() - base).norm() / base.norm());
        let inst = frozen.law.first_piola(&f) * f.transpose();
        worst[2] = worst[2].max((frozen.kirchhoff() - inst).norm() / inst.norm());
    }
    println!(
        "elastic limits: g = 0 {:.2e}, g = 1e-9 {:.2e}, tau = 1e15 s {:.2e}",
        worst[0], worst[1], worst[2]
    );
    assert!(worst[0] < 1e-13, "g = 0: {:e}", worst[0]);
    assert!(worst[1] < 1e-8, "g = 1e-9: {:e}", worst[1]);
    assert!(worst[2] < 1e-10, "tau = 1e15 s: {:e}", worst[2]);
}

/// With von Mises plasticity on the equilibrium branch, a large held stretch yields:
/// the equilibrium branch ends on the yield surface (no hardening), while the branches' overstress still decays as
/// e^{−t/τ} of the elastic trial; the plastic strain is reported.
#[test]
fn plasticity_on_the_equilibrium_branch() {
    let (g, tau, sy) = (0.4, 0.5, 50.0);
    let mu_inf = MU0 * (1.0 - g);
    let p = params(&[(g, tau)])
        .with("plasticity", "von-mises")
        .with("yield_stress", sy);
    let mut pt = Point::new(law(p));
    let eps0 = 0.3;
    let dt0 = 1e-9;
    pt.step(isochoric(eps0), dt0);
    let h = pt.law.history().unwrap();
    assert!(h.plastic_strain(&pt.row).unwrap() > 0.1);
    let mut worst: f64 = 0.0;
    for _ in 0..5 {
        for _ in 0..50 {
            pt.step(isochoric(eps0), 0.01);
        }
        let t = pt.t;
        // The branch alone: 2μ₁ dev ε φ(dt0/τ) e^{−(t − dt0)/τ} (a ramp over the 1 ns increment).
        let ramp = -(-dt0 / tau).exp_m1() / (dt0 / tau);
        let over11 = 2.0 * g * MU0 * eps0 * ramp * (-(t - dt0) / tau).exp();
        let s = pt.kirchhoff();
        let dev_eq = s[(0, 0)] - s[(1, 1)] - 1.5 * over11;
        // The von Mises return puts the elastic Hencky strain of the equilibrium branch
        // on the surface 2μ∞ ‖dev e‖ = √(2/3) σ_y: e = σ_y / (3μ∞) along x, and the
        // Neo-Hookean (J = 1) there gives τ11 − τ22 = μ∞ (e^{2e} − e^{−e}).
        let e = sy / (3.0 * mu_inf);
        let want = mu_inf * ((2.0 * e).exp() - (-e).exp());
        let err = (dev_eq - want).abs() / want;
        println!("plastic equilibrium: t = {t:.2} s tau11 - tau22 - overstress = {dev_eq:.6} Pa (closed form {want:.6}), rel. err {err:.2e}");
        worst = worst.max(err);
    }
    assert!(worst < 1e-9, "{worst:e}");
}

/// Bad parameters are errors naming the key, never panics.
#[test]
fn bad_parameters_are_errors() {
    let r = deform_materials::registry();
    let err = |p: Params| {
        r.create::<f64>("viscoelastic", p)
            .err()
            .unwrap()
            .to_string()
    };
    let e = err(params(&[(0.6, 1.0), (0.5, 2.0)]));
    assert!(e.contains("g1 + g2") && e.contains("< 1"), "{e}");
    let e = err(params(&[]).with("g2", 0.3));
    assert!(e.contains("tau2"), "{e}");
    let e = err(params(&[(0.3, -1.0)]));
    assert!(e.contains("tau1"), "{e}");
    let e = err(params(&[(1.2, 1.0)]));
    assert!(e.contains("g1"), "{e}");
    let e = err(params(&[(0.3, 1.0)]).with("tau5", 1.0));
    assert!(e.contains("tau5") && e.contains("tau4"), "{e}");
    let e = err(Params::new().with("g1", 0.3).with("tau1", 1.0));
    assert!(e.contains("youngs_modulus"), "{e}");
    // f32 too.
    assert!(r
        .create::<f32>("viscoelastic", params(&[(0.3, 1.0)]))
        .is_ok());
}
