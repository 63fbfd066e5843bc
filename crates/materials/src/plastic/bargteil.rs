//! The multiplicative plasticity heuristic (Bargteil, Wojtan, Hodgins & Turk
//! 2007, "A finite element method for animating large viscoplastic flow", §4, eq. 9–11).
//!
//! In the principal frame of the trial Fe = U F̂ Vᵀ, F̂ = diag(σ):
//!
//! F̂* = det(F̂)^(−1/3) F̂ (the isochoric part),
//! γ = clamp(μ_p (‖s‖ − P_Y − K α) / ‖s‖, 0, 1),
//! F̂p = (F̂*)^γ, Fe ← U F̂ F̂p⁻¹ Vᵀ, Fp ← F̂p Fp,
//!
//! where ‖s‖ is the norm of the deviatoric Cauchy stress of the elastic law at Fe
//! (pressure is left out: F̂* has unit determinant, so flow cannot relieve it, and
//! including it would make pure compression flow forever), P_Y = `yield_stress`,
//! K = `hardening`, μ_p = `plastic_flow_rate` (the fraction of the overstress removed per
//! return, dimensionless, 0 < μ_p ≤ 1). In log stretches the update is
//! e ← e − γ dev e, so it is isochoric (det Fp = 1 is kept). The hardening variable is
//! the equivalent plastic strain, α ← α + √(2/3) γ ‖dev e‖.
//!
//! It is a heuristic, not a return map: with μ_p = 1 it lands on the yield surface only
//! where ‖s‖ is proportional to ‖dev e‖ (small elastic strain); a stiffening law lands
//! inside, a softening one slightly outside, and repeated returns converge to the surface
//! (the admissible states are exactly its fixed points). Reported yield function:
//! ‖s‖ / (P_Y + K α) − 1.

use deform_core::material::{MaterialError, ParamSpec, Params, PlasticState};
use deform_core::math::{Mat3, Real, Vec3};
use deform_core::Material;

use super::{
    deviator, from_log, principal_log, sqrt_two_thirds, PlasticInfo, PlasticModel, HARDENING,
    YIELD_STRESS,
};

/// Value of `plasticity` that selects this model.
pub const NAME: &str = "bargteil";

/// Fraction μ_p of the overstress relieved per return, dimensionless, default 1.
pub const PLASTIC_FLOW_RATE: ParamSpec = ParamSpec::positive(
    "plastic_flow_rate",
    "1",
    "μ_p: fraction of the overstress removed per return (1 = full)",
)
.with_max(1.0, true)
.with_default(1.0);

/// Bargteil 2007 plasticity: yield stress P_Y and hardening K (Pa), flow rate μ_p.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bargteil<T> {
    /// Yield stress P_Y, Pa.
    pub yield_stress: T,
    /// Hardening modulus K, Pa.
    pub hardening: T,
    /// Flow rate μ_p, dimensionless.
    pub flow_rate: T,
}

impl<T: Real> Bargteil<T> {
    /// From `yield_stress`, `hardening`, `plastic_flow_rate` in the table.
    pub fn from_params(model: &str, p: &mut Params) -> Result<Self, MaterialError> {
        Ok(Self {
            yield_stress: T::lit(p.take_spec(model, &YIELD_STRESS)?),
            hardening: T::lit(p.take_spec(model, &HARDENING)?),
            flow_rate: T::lit(p.take_spec(model, &PLASTIC_FLOW_RATE)?),
        })
    }

    /// ‖dev σ‖ of the elastic law at F̂ = diag(σ), Pa.
    fn deviatoric_cauchy_norm<E: Material<T>>(elastic: &E, s: &Vec3<T>) -> T {
        let p = elastic.first_piola(&Mat3::from_diagonal(s));
        let j = s.product();
        let cauchy = Vec3::new(p[(0, 0)] * s[0], p[(1, 1)] * s[1], p[(2, 2)] * s[2]) / j;
        deviator(&cauchy).norm()
    }
}

impl<T: Real> PlasticModel<T> for Bargteil<T> {
    fn project<E: Material<T>>(
        &self,
        elastic: &E,
        fe: &Mat3<T>,
        state: &PlasticState<T>,
    ) -> Option<(Mat3<T>, PlasticState<T>)> {
        let (d, e) = principal_log(fe)?;
        let s = Self::deviatoric_cauchy_norm(elastic, &d.sigma);
        let k = self.yield_stress + self.hardening * state.plastic_strain;
        if !(s > k) {
            return None;
        }
        let gamma = (self.flow_rate * (s - k) / s).max(T::zero()).min(T::one());
        let dev = deviator(&e);
        let e_new = e - dev * gamma;
        let state_new = PlasticState {
            plastic_strain: state.plastic_strain + sqrt_two_thirds::<T>() * gamma * dev.norm(),
            volume_ratio: state.volume_ratio,
        };
        Some((from_log(&d, &e_new), state_new))
    }

    fn yield_function<E: Material<T>>(
        &self,
        elastic: &E,
        fe: &Mat3<T>,
        state: &PlasticState<T>,
    ) -> Option<T> {
        Some(match principal_log(fe) {
            Some((d, _)) => {
                Self::deviatoric_cauchy_norm(elastic, &d.sigma)
                    / (self.yield_stress + self.hardening * state.plastic_strain)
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
        summary: "Bargteil et al. 2007 heuristic: Fp ← (det^(-1/3) F̂)^γ, γ = clamp(μ_p(‖s‖ − P_Y − Kα)/‖s‖, 0, 1); isochoric",
        source: "Bargteil et al. 2007, A finite element method for animating large viscoplastic flow, §4",
        params: vec![YIELD_STRESS, HARDENING, PLASTIC_FLOW_RATE],
    }
}
