//! Von Mises (J2) plasticity on the Hencky strain, exact radial return with linear
//! isotropic hardening — the standard model for clay and dough in MPM (Simo 1992,
//! "Algorithms for static and dynamic multiplicative plasticity", Box 1; Gao et al.
//! 2017, "An adaptive generalized interpolation MPM", §6.2).
//!
//! With Fe = U diag(σ) Vᵀ and the logarithmic (Hencky) strain e = ln σ, the Kirchhoff
//! stress deviator of the Hencky law is s = 2μ dev e (μ of the elastic law). Yield
//! function f = ‖s‖ − √(2/3) (σ_y + H α). When the trial f > 0 the return is exact in
//! log-principal-stretch space:
//!
//! Δγ = f / (2μ + ⅔H), e ← e − Δγ dev e / ‖dev e‖, α ← α + √(2/3) Δγ,
//!
//! which lands exactly on the updated yield surface (f = 0) and is idempotent. Only the
//! deviator changes, so det Fe and det Fp are kept (isochoric flow, `volume_ratio`
//! stays as it is). The criterion uses the Hencky stress whatever the elastic law; it
//! coincides with that law's stress at small elastic strain (and exactly for a Hencky
//! law). Reported yield function: ‖s‖ / (√(2/3) (σ_y + H α)) − 1.
//!
//! Most particles of a scene are inside the yield surface most of the time, so the
//! return first tries a test that needs no SVD ([`certainly_elastic`]): with
//! b̄ = J^(−2/3) Fe Feᵀ (eigenvalues μᵢ, Π μᵢ = 1) the deviatoric Hencky strain is
//! dev e = ½ ln μᵢ, and |ln μ| ≤ |μ − 1| / min(1, μ) with |μᵢ − 1| ≤ δ = ‖b̄ − I‖_F give
//! ‖dev e‖ ≤ ½ δ / (1 − δ). When that bound is below the yield radius the particle is
//! elastic for sure and is left alone; otherwise the exact criterion decides.
//!
//! The exact criterion and the return need no SVD either: dev e = ½ ln β̄ᵢ from the
//! eigenvalues β̄ᵢ of b̄ (closed form, `deform_core::math::sym3_eigenvalues`), and the
//! returned Fe is M Fe with M = exp(−k dev e) = Q diag(exp(−k dev eᵢ)) Qᵀ in b̄'s
//! eigenbasis Q, k = Δγ / ‖dev e‖, formed from b̄ and the three values alone
//! (`sym3_function`): with Fe = U diag(σ) Vᵀ and b̄'s eigenbasis U this is
//! U diag(σᵢ exp(−k dev eᵢ)) Vᵀ, the SVD return to round-off (tested against it).

use deform_core::material::{MaterialError, ParamSpec, Params, PlasticState};
use deform_core::math::{sym3_eigenvalues, sym3_function, Mat3, Real};
use deform_core::Material;

use super::{
    deviator, from_log, principal_log, sqrt_two_thirds, PlasticInfo, PlasticModel, HARDENING,
    YIELD_STRESS,
};

/// Value of `plasticity` that selects this model.
pub const NAME: &str = "von-mises";

/// Von Mises plasticity: shear modulus μ of the elastic law, yield stress σ_y and
/// hardening modulus H (all Pa).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VonMises<T> {
    /// Shear modulus μ of the elastic law, Pa.
    pub mu: T,
    /// Initial yield stress σ_y, Pa.
    pub yield_stress: T,
    /// Linear isotropic hardening modulus H, Pa.
    pub hardening: T,
}

impl<T: Real> VonMises<T> {
    /// From μ (Pa) and `yield_stress`, `hardening` in the table.
    pub fn from_params(model: &str, mu: f64, p: &mut Params) -> Result<Self, MaterialError> {
        Ok(Self {
            mu: T::lit(mu),
            yield_stress: T::lit(p.take_spec(model, &YIELD_STRESS)?),
            hardening: T::lit(p.take_spec(model, &HARDENING)?),
        })
    }

    fn radius(&self, alpha: T) -> T {
        sqrt_two_thirds::<T>() * (self.yield_stress + self.hardening * alpha)
    }

    /// The return by an SVD of Fe (module docs), for the states too anisotropic for the
    /// eigenvalue route: (returned Fe, Δγ), or `None` when elastic or det Fe ≤ 0.
    fn svd_return(&self, fe: &Mat3<T>, radius: T) -> Option<(Mat3<T>, T)> {
        let (d, e) = principal_log(fe)?;
        let dev = deviator(&e);
        let norm = dev.norm();
        let two_mu = T::lit(2.0) * self.mu;
        let f = two_mu * norm - radius;
        if !(f > T::zero()) {
            return None;
        }
        let dgamma = f / (two_mu + T::lit(2.0 / 3.0) * self.hardening);
        Some((from_log(&d, &(e - dev * (dgamma / norm))), dgamma))
    }
}

/// True when ‖dev ln σ(Fe)‖ is certainly ≤ `limit` (see the module docs), decided from
/// b̄ = J^(−2/3) Fe Feᵀ without an SVD; false when it may not be (then the exact path
/// decides). The bound is rigorous; a relative margin of √ε absorbs its own round-off.
#[inline]
pub fn certainly_elastic<T: Real>(fe: &Mat3<T>, limit: T) -> bool {
    match isochoric_left_cauchy_green(fe) {
        Some(bbar) => certainly_elastic_bbar(&bbar, limit),
        None => false,
    }
}

/// b̄ = Fe Feᵀ / (det Fe)^(2/3), or `None` for det Fe ≤ 0 or not finite (no plastic
/// flow is defined there). The cheap test and the exact criterion share it, so a
/// particle that the cheap test cannot call elastic pays for it once.
#[inline]
fn isochoric_left_cauchy_green<T: Real>(fe: &Mat3<T>) -> Option<Mat3<T>> {
    let j = fe.determinant();
    if !(j > T::zero() && j.is_finite()) {
        return None;
    }
    Some(fe * fe.transpose() / (j * j).cbrt())
}

/// [`certainly_elastic`] from b̄: ‖dev e‖ ≤ ½ δ / (1 − δ) with δ = ‖b̄ − I‖_F.
#[inline]
fn certainly_elastic_bbar<T: Real>(bbar: &Mat3<T>, limit: T) -> bool {
    let mut d2 = T::zero();
    for r in 0..3 {
        for c in 0..3 {
            let x = bbar[(r, c)] - if r == c { T::one() } else { T::zero() };
            d2 += x * x;
        }
    }
    let delta = d2.sqrt();
    let half = T::lit(0.5);
    delta < half && half * delta / (T::one() - delta) <= limit * (T::one() - T::eps().sqrt())
}

impl<T: Real> PlasticModel<T> for VonMises<T> {
    fn project<E: Material<T>>(
        &self,
        _elastic: &E,
        fe: &Mat3<T>,
        state: &PlasticState<T>,
    ) -> Option<(Mat3<T>, PlasticState<T>)> {
        let two_mu = T::lit(2.0) * self.mu;
        let radius = self.radius(state.plastic_strain);
        let bbar = isochoric_left_cauchy_green(fe);
        if let Some(b) = &bbar {
            if certainly_elastic_bbar(b, radius / two_mu) {
                return None;
            }
        }
        let (fe_new, dgamma) = match bbar.and_then(HenckyDeviator::from_bbar) {
            Some(h) => {
                let f = two_mu * h.norm - radius;
                if !(f > T::zero()) {
                    return None;
                }
                let dgamma = f / (two_mu + T::lit(2.0 / 3.0) * self.hardening);
                (h.scaled_back(fe, dgamma / h.norm), dgamma)
            }
            None => self.svd_return(fe, radius)?,
        };
        let state_new = PlasticState {
            plastic_strain: state.plastic_strain + sqrt_two_thirds::<T>() * dgamma,
            volume_ratio: state.volume_ratio,
        };
        Some((fe_new, state_new))
    }

    fn yield_function<E: Material<T>>(
        &self,
        _elastic: &E,
        fe: &Mat3<T>,
        state: &PlasticState<T>,
    ) -> Option<T> {
        let norm = match HenckyDeviator::of(fe) {
            Some(h) => Some(h.norm),
            None => principal_log(fe).map(|(_, e)| deviator(&e).norm()),
        };
        Some(match norm {
            Some(n) => T::lit(2.0) * self.mu * n / self.radius(state.plastic_strain) - T::one(),
            None => -T::one(),
        })
    }
}

/// The deviatoric Hencky strain of Fe from the eigenvalues of b̄ = J^(−2/3) Fe Feᵀ
/// (no SVD): dev e = ½ ln β̄ᵢ, the principal values in b̄'s eigenbasis.
struct HenckyDeviator<T: Real> {
    /// b̄.
    bbar: Mat3<T>,
    /// Its eigenvalues, ascending.
    beta: [T; 3],
    /// dev e, in the same order.
    dev: [T; 3],
    /// ‖dev e‖.
    norm: T,
}

impl<T: Real> HenckyDeviator<T> {
    /// `None` for det Fe ≤ 0 (no plastic flow is defined there) and for b̄ so
    /// anisotropic that its closed-form eigenvalues lose accuracy, β̄₁ < ε^(1/3) β̄₃
    /// (stretch ratios above ≈ 400 in f64, 14 in f32; elastic strains of a plastic
    /// material never come near): the SVD route takes those.
    #[inline]
    fn of(fe: &Mat3<T>) -> Option<Self> {
        isochoric_left_cauchy_green(fe).and_then(Self::from_bbar)
    }

    /// [`HenckyDeviator::of`] from b̄ ([`isochoric_left_cauchy_green`]).
    #[inline]
    fn from_bbar(bbar: Mat3<T>) -> Option<Self> {
        let beta = sym3_eigenvalues(&bbar);
        if !(beta[0] > beta[2] * T::eps().cbrt() && beta[2].is_finite()) {
            return None;
        }
        let l = beta.map(|b| b.ln());
        let mean = (l[0] + l[1] + l[2]) / T::lit(3.0);
        let half = T::lit(0.5);
        let dev = l.map(|x| half * (x - mean));
        let norm = (dev[0] * dev[0] + dev[1] * dev[1] + dev[2] * dev[2]).sqrt();
        Some(Self {
            bbar,
            beta,
            dev,
            norm,
        })
    }

    /// M Fe with M = exp(−k dev e) (in b̄'s eigenbasis, so M is symmetric and commutes
    /// with b̄): the principal log stretches become e − k dev e, the rotation and det
    /// Fe stay. M comes from [`sym3_function`] with divided differences of
    /// g(β) = exp(−k dev e(β)) formed as gᵢ expm1(−k ½ ln1p(Δ/βᵢ)) / Δ, accurate for
    /// close eigenvalues.
    #[inline]
    fn scaled_back(&self, fe: &Mat3<T>, k: T) -> Mat3<T> {
        let g = self.dev.map(|d| (-k * d).exp());
        let half = T::lit(0.5);
        let dd = |i: usize, j: usize| {
            let gap = self.beta[j] - self.beta[i];
            if gap > T::zero() {
                g[i] * (-k * half * (gap / self.beta[i]).ln_1p()).exp_m1() / gap
            } else {
                -g[i] * k * half / self.beta[i]
            }
        };
        sym3_function(&self.bbar, &self.beta, g[0], dd(0, 1), dd(1, 2)) * fe
    }
}

/// Description for listings.
pub fn info() -> PlasticInfo {
    PlasticInfo {
        name: NAME,
        summary: "von Mises (J2) plasticity on Hencky strain, exact radial return, linear isotropic hardening; isochoric",
        source: "Simo 1992, Comput. Methods Appl. Mech. Eng. 99, Box 1; Gao et al. 2017 §6.2",
        params: vec![YIELD_STRESS, HARDENING] as Vec<ParamSpec>,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use deform_core::math::svd3;

    /// The SVD-free test never calls a particle elastic that the exact criterion
    /// (‖dev ln σ‖ ≤ limit) calls plastic, and it does accept most clearly elastic ones.
    fn bound_is_safe<T: Real>() {
        let mut rng = deform_core::material::conformance::Rng::new(5);
        let mut rnd = || rng.uniform(-0.5, 0.5);
        let (mut accepted, mut elastic) = (0, 0);
        for k in 0..20_000 {
            let amp = [1e-4, 1e-3, 1e-2, 0.05, 0.2, 0.6][k % 6];
            let rot = nalgebra::Rotation3::new(nalgebra::Vector3::new(rnd(), rnd(), rnd()) * 6.0);
            let f = rot.matrix()
                * (Mat3::identity() * (1.0 + rnd()) + Mat3::from_fn(|_, _| rnd() * amp));
            let f: Mat3<T> = f.map(T::lit);
            let limit = T::lit([1e-4, 1e-3, 0.01, 0.04, 0.1][k % 5]);
            let sigma = svd3(&f).sigma;
            if !(sigma[2] > T::zero()) {
                continue;
            }
            let e = sigma.map(|s| s.ln());
            let exact = super::super::deviator(&e).norm();
            let fast = certainly_elastic(&f, limit);
            if exact <= limit * T::lit(0.5) {
                elastic += 1;
                accepted += fast as usize;
            }
            assert!(
                !fast || exact <= limit,
                "called elastic: ‖dev e‖ = {exact} > limit {limit} for F = {f}"
            );
        }
        assert!(
            accepted * 10 >= elastic * 9,
            "the test should accept most particles well inside: {accepted} of {elastic}"
        );
    }

    /// The eigenvalue return equals the SVD return: same decision, same Fe.
    fn matches_the_svd_return<T: Real>(tol: f64) {
        let m = VonMises {
            mu: T::lit(1e4),
            yield_stress: T::lit(1e3),
            hardening: T::lit(2e3),
        };
        let el = crate::elastic::fixed_corotated::FixedCorotated::<T>::new(1e4, 3e4);
        let mut rng = deform_core::material::conformance::Rng::new(11);
        let mut rnd = || rng.uniform(-0.5, 0.5);
        let (mut flowed, mut worst) = (0, 0.0f64);
        for k in 0..20_000 {
            let amp = [1e-3, 1e-2, 0.05, 0.2, 0.6, 1.5][k % 6];
            let rot = nalgebra::Rotation3::new(nalgebra::Vector3::new(rnd(), rnd(), rnd()) * 6.0);
            let mut f = Mat3::identity() * (1.0 + rnd()) + Mat3::from_fn(|_, _| rnd() * amp);
            if k % 7 == 0 {
                // Uniaxial states: two equal principal stretches.
                f = Mat3::from_diagonal(&nalgebra::Vector3::new(1.0 + amp, 1.0, 1.0));
            }
            let f: Mat3<T> = (rot.matrix() * f).map(T::lit);
            let alpha = T::lit(0.1 * (k % 3) as f64);
            let state = PlasticState {
                plastic_strain: alpha,
                volume_ratio: T::one(),
            };
            let fast = m.project(&el, &f, &state).map(|x| x.0);
            let exact = m.svd_return(&f, m.radius(alpha)).map(|x| x.0);
            match (fast, exact) {
                (Some(a), Some(b)) => {
                    flowed += 1;
                    let err = ((a - b).norm() / b.norm()).to_f64();
                    worst = worst.max(err);
                }
                (None, None) => {}
                (a, b) => {
                    // A state on the yield surface itself may go either way.
                    let y = m.yield_function(&el, &f, &state).unwrap_or(T::one());
                    assert!(
                        y.abs().to_f64() < 1e3 * tol,
                        "decisions differ for F = {f}: eigen {a:?}, svd {b:?}, f = {y}"
                    );
                }
            }
        }
        println!("{flowed} flowed; largest relative difference {worst:e}");
        assert!(flowed > 5000, "only {flowed} flowed");
        assert!(worst < tol, "largest relative difference {worst:e}");
    }

    #[test]
    fn eigenvalue_return_matches_the_svd_return_f64() {
        matches_the_svd_return::<f64>(1e-9);
    }

    #[test]
    fn eigenvalue_return_matches_the_svd_return_f32() {
        matches_the_svd_return::<f32>(2e-4);
    }

    /// Study (prints, asserts nothing about time): the eigenvalue and SVD returns timed
    /// in alternating rounds on the same flowing states, so machine load cancels in the
    /// ratio.
    #[test]
    #[ignore = "timing study: cargo test --release -p deform-materials return_speed -- --ignored --nocapture"]
    fn return_speed() {
        let m = VonMises {
            mu: 1e4f64,
            yield_stress: 1e3,
            hardening: 0.0,
        };
        let el = crate::elastic::fixed_corotated::FixedCorotated::<f64>::new(1e4, 3e4);
        let mut rng = deform_core::material::conformance::Rng::new(3);
        let fs: Vec<Mat3<f64>> = (0..4096)
            .map(|_| {
                let rot = nalgebra::Rotation3::new(nalgebra::Vector3::new(
                    rng.uniform(-3.0, 3.0),
                    rng.uniform(-3.0, 3.0),
                    rng.uniform(-3.0, 3.0),
                ));
                rot.matrix() * (Mat3::identity() + Mat3::from_fn(|_, _| rng.uniform(-0.08, 0.08)))
            })
            .collect();
        let state = PlasticState {
            plastic_strain: 0.0,
            volume_ratio: 1.0,
        };
        let (mut te, mut ts, mut sink) = (0.0, 0.0, 0.0);
        for _ in 0..50 {
            let t = std::time::Instant::now();
            for f in &fs {
                sink += m.project(&el, f, &state).map_or(0.0, |x| x.0[(0, 0)]);
            }
            te += t.elapsed().as_secs_f64();
            let t = std::time::Instant::now();
            for f in &fs {
                sink += m.svd_return(f, m.radius(0.0)).map_or(0.0, |x| x.0[(0, 0)]);
            }
            ts += t.elapsed().as_secs_f64();
        }
        let n = 50.0 * fs.len() as f64;
        println!(
            "eigenvalue return {:.1} ns, SVD return {:.1} ns per state, ratio {:.2} ({sink:.3})",
            te / n * 1e9,
            ts / n * 1e9,
            ts / te
        );
    }

    #[test]
    fn svd_free_elastic_test_is_safe_f64() {
        bound_is_safe::<f64>();
    }

    #[test]
    fn svd_free_elastic_test_is_safe_f32() {
        bound_is_safe::<f32>();
    }
}
