//! St. Venant–Kirchhoff: Hooke's law on the Green–Lagrange strain.
//!
//! E = ½(C − I), Ψ = μ E:E + λ/2 (tr E)², S = 2μ E + λ (tr E) I, P = F S,
//! dP = dF S + F dS with dS = 2μ dE + λ (tr dE) I, dE = ½(dFᵀF + FᵀdF)
//! (Bonet & Wood, Nonlinear Continuum Mechanics, eq. 6.20).
//!
//! Ψ depends on F only through C = FᵀF, so it is finite for every F but cannot tell an
//! inverted F from its reflection (Ψ(diag(1, 1, −1)) = 0): no restoring force for J ≤ 0,
//! [`Material::invertible`] is false. Under strong compression the stress turns back
//! towards zero (the law softens and can collapse).

use std::sync::Arc;

use deform_core::material::{lame_from_params, MaterialError, MaterialInfo, Params};
use deform_core::math::{Mat3, Real};
use deform_core::Material;

/// Name users type.
pub const NAME: &str = "stvk";

/// St. Venant–Kirchhoff law with Lamé parameters μ, λ (Pa).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StVenantKirchhoff<T> {
    /// Shear modulus μ, Pa.
    pub mu: T,
    /// First Lamé parameter λ, Pa.
    pub lambda: T,
}

impl<T: Real> StVenantKirchhoff<T> {
    /// From Lamé parameters (Pa).
    pub fn new(mu: f64, lambda: f64) -> Self {
        Self {
            mu: T::lit(mu),
            lambda: T::lit(lambda),
        }
    }

    #[inline(always)]
    fn green(f: &Mat3<T>) -> Mat3<T> {
        (f.transpose() * f - Mat3::identity()) * T::lit(0.5)
    }

    #[inline(always)]
    fn second_piola(&self, e: &Mat3<T>) -> Mat3<T> {
        e * (T::lit(2.0) * self.mu) + Mat3::identity() * (self.lambda * e.trace())
    }
}

impl<T: Real> Material<T> for StVenantKirchhoff<T> {
    fn energy_density(&self, f: &Mat3<T>) -> T {
        let e = Self::green(f);
        let tr = e.trace();
        self.mu * e.norm_squared() + T::lit(0.5) * self.lambda * tr * tr
    }
    fn first_piola(&self, f: &Mat3<T>) -> Mat3<T> {
        f * self.second_piola(&Self::green(f))
    }
    fn first_piola_differential(&self, f: &Mat3<T>, df: &Mat3<T>) -> Mat3<T> {
        let s = self.second_piola(&Self::green(f));
        let ftdf = f.transpose() * df;
        let de = (ftdf + ftdf.transpose()) * T::lit(0.5);
        df * s + f * self.second_piola(&de)
    }
    fn p_wave_modulus(&self) -> T {
        self.lambda + T::lit(2.0) * self.mu
    }
}

/// Description for the registry.
pub fn info() -> MaterialInfo {
    super::info(
        NAME,
        "St. Venant–Kirchhoff (Hooke's law on Green strain; softens in compression)",
        "E = ½(FᵀF − I), Ψ = μ E:E + λ/2 (tr E)²",
        "Bonet & Wood, Nonlinear Continuum Mechanics for FEA, 2nd ed., eq. 6.20",
        &[],
    )
}

/// Registry constructor.
pub fn create<T: Real>(mut p: Params) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let (mu, lambda) = lame_from_params(NAME, &mut p)?;
    crate::plastic::compose(
        NAME,
        StVenantKirchhoff::<T>::new(mu, lambda),
        mu,
        lambda,
        p,
        &[],
    )
}
