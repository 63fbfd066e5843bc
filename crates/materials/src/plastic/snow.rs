//! Snow-style plasticity by singular-value clamping (Stomakhin, Schroeder, Chai, Teran &
//! Selle 2013, "A material point method for snow simulation", §5, eq. 7–9).
//!
//! With Fe = U diag(σ) Vᵀ, each stretch is clamped to [1 − θc, 1 + θs]
//! (θc = `critical_compression`, θs = `critical_stretch`); the excess goes into Fp:
//! Fe ← U diag(clamp σ) Vᵀ, and det Fp ← det Fp · Π σᵢ / Π clamp(σᵢ). The flow changes
//! volume (`volume_ratio` = det Fp is tracked); F = Fe Fp is unchanged. The return is
//! exact and idempotent. Hardening variable: α ← α + √(2/3) ‖ln σ − ln clamp σ‖.
//! Yield function: the largest stretch excess max(σᵢ − 1 − θs, 1 − θc − σᵢ) (dimensionless).
//!
//! **Not included:** the paper's hardening of the *elastic* moduli,
//! μ, λ ← μ₀, λ₀ · exp(ξ (1 − Jp)). Deform's [`Material`] energy Ψ(F) takes no plastic
//! state, so a law cannot scale its moduli by det Fp; the solver would have to do it.
//! This model therefore has no `hardening` parameter.

use deform_core::material::{MaterialError, ParamSpec, Params, PlasticState};
use deform_core::math::{Mat3, Real};
use deform_core::Material;

use super::{principal_log, sqrt_two_thirds, PlasticInfo, PlasticModel};

/// Value of `plasticity` that selects this model.
pub const NAME: &str = "snow";

/// θc: largest compression before flow, dimensionless.
pub const CRITICAL_COMPRESSION: ParamSpec = ParamSpec::positive(
    "critical_compression",
    "1",
    "θc: stretches below 1 − θc flow plastically",
)
.with_max(1.0, false)
.with_default(2.5e-2);

/// θs: largest stretch before flow, dimensionless.
pub const CRITICAL_STRETCH: ParamSpec = ParamSpec::positive(
    "critical_stretch",
    "1",
    "θs: stretches above 1 + θs flow plastically",
)
.with_default(7.5e-3);

/// Snow plasticity with critical compression θc and stretch θs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snow<T> {
    /// θc, dimensionless.
    pub critical_compression: T,
    /// θs, dimensionless.
    pub critical_stretch: T,
}

impl<T: Real> Snow<T> {
    /// From `critical_compression`, `critical_stretch` in the table.
    pub fn from_params(model: &str, p: &mut Params) -> Result<Self, MaterialError> {
        Ok(Self {
            critical_compression: T::lit(p.take_spec(model, &CRITICAL_COMPRESSION)?),
            critical_stretch: T::lit(p.take_spec(model, &CRITICAL_STRETCH)?),
        })
    }
}

impl<T: Real> PlasticModel<T> for Snow<T> {
    fn project<E: Material<T>>(
        &self,
        _elastic: &E,
        fe: &Mat3<T>,
        state: &PlasticState<T>,
    ) -> Option<(Mat3<T>, PlasticState<T>)> {
        let (d, e) = principal_log(fe)?;
        let lo = T::one() - self.critical_compression;
        let hi = T::one() + self.critical_stretch;
        let clamped = d.sigma.map(|s| s.max(lo).min(hi));
        if clamped == d.sigma {
            return None;
        }
        let de = e - clamped.map(|s| s.ln());
        let state_new = PlasticState {
            plastic_strain: state.plastic_strain + sqrt_two_thirds::<T>() * de.norm(),
            volume_ratio: state.volume_ratio * (d.sigma.product() / clamped.product()),
        };
        Some((
            d.u * Mat3::from_diagonal(&clamped) * d.v.transpose(),
            state_new,
        ))
    }

    fn yield_function<E: Material<T>>(
        &self,
        _elastic: &E,
        fe: &Mat3<T>,
        _state: &PlasticState<T>,
    ) -> Option<T> {
        Some(match principal_log(fe) {
            Some((d, _)) => {
                let lo = T::one() - self.critical_compression;
                let hi = T::one() + self.critical_stretch;
                d.sigma
                    .iter()
                    .fold(-T::one(), |m, &s| m.max(s - hi).max(lo - s))
            }
            None => -T::one(),
        })
    }
}

/// Description for listings.
pub fn info() -> PlasticInfo {
    PlasticInfo {
        name: NAME,
        summary: "snow: clamp Fe's singular values to [1 − θc, 1 + θs], excess to Fp (volume-changing); no modulus hardening",
        source: "Stomakhin et al. 2013, A material point method for snow simulation, §5",
        params: vec![CRITICAL_COMPRESSION, CRITICAL_STRETCH],
    }
}
