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
//! elastic for sure and is left alone; otherwise the exact SVD path decides.

use deform_core::material::{MaterialError, ParamSpec, Params, PlasticState};
use deform_core::math::{Mat3, Real};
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
}

/// True when ‖dev ln σ(Fe)‖ is certainly ≤ `limit` (see the module docs), decided from
/// b = Fe Feᵀ without an SVD; false when it may not be (then the exact path decides).
/// The bound is rigorous; a relative margin of √ε absorbs its own round-off.
#[inline]
pub fn certainly_elastic<T: Real>(fe: &Mat3<T>, limit: T) -> bool {
    let b = fe * fe.transpose();
    let j2 = b.determinant();
    if !(j2 > T::zero() && j2.is_finite()) {
        return false;
    }
    let bbar = b / j2.cbrt();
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
        if certainly_elastic(fe, self.radius(state.plastic_strain) / two_mu) {
            return None;
        }
        let (d, e) = principal_log(fe)?;
        let dev = deviator(&e);
        let norm = dev.norm();
        let f = two_mu * norm - self.radius(state.plastic_strain);
        if !(f > T::zero()) {
            return None;
        }
        let dgamma = f / (two_mu + T::lit(2.0 / 3.0) * self.hardening);
        let e_new = e - dev * (dgamma / norm);
        let state_new = PlasticState {
            plastic_strain: state.plastic_strain + sqrt_two_thirds::<T>() * dgamma,
            volume_ratio: state.volume_ratio,
        };
        Some((from_log(&d, &e_new), state_new))
    }

    fn yield_function<E: Material<T>>(
        &self,
        _elastic: &E,
        fe: &Mat3<T>,
        state: &PlasticState<T>,
    ) -> Option<T> {
        Some(match principal_log(fe) {
            Some((_, e)) => {
                T::lit(2.0) * self.mu * deviator(&e).norm() / self.radius(state.plastic_strain)
                    - T::one()
            }
            None => -T::one(),
        })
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

    #[test]
    fn svd_free_elastic_test_is_safe_f64() {
        bound_is_safe::<f64>();
    }

    #[test]
    fn svd_free_elastic_test_is_safe_f32() {
        bound_is_safe::<f32>();
    }
}
