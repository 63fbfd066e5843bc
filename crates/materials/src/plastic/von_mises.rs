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

impl<T: Real> PlasticModel<T> for VonMises<T> {
    fn project<E: Material<T>>(
        &self,
        _elastic: &E,
        fe: &Mat3<T>,
        state: &PlasticState<T>,
    ) -> Option<(Mat3<T>, PlasticState<T>)> {
        let (d, e) = principal_log(fe)?;
        let dev = deviator(&e);
        let norm = dev.norm();
        let two_mu = T::lit(2.0) * self.mu;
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
