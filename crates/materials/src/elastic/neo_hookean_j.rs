//! Compressible Neo-Hookean with a quadratic (J − 1)² volume term.
//!
//! Ψ = μ/2 (I1 − 3) − μ ln J + λ/2 (J − 1)², P = μ (F − F⁻ᵀ) + λ (J − 1) J F⁻ᵀ,
//! dP = μ dF + μ F⁻ᵀ dFᵀ F⁻ᵀ + λ [(2J − 1) J tr(F⁻¹ dF) F⁻ᵀ − (J − 1) J F⁻ᵀ dFᵀ F⁻ᵀ]
//! (the volume term of Stomakhin et al. 2012 / Smith, de Goes & Kim 2018 with the
//! μ ln J correction that makes P(I) = 0).
//!
//! J ≤ 0: the −μ ln J term makes Ψ = +∞ and P, dP NaN; [`Material::invertible`] is
//! false.

use std::sync::Arc;

use deform_core::material::{lame_from_params, MaterialError, MaterialInfo, Params};
use deform_core::math::{Mat3, Real};
use deform_core::Material;

use super::neo_hookean::det_and_inv_t;

/// Name users type.
pub const NAME: &str = "neo-hookean-j";

/// Neo-Hookean ((J − 1)²) law with Lamé parameters μ, λ (Pa).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeoHookeanJ<T> {
    /// Shear modulus μ, Pa.
    pub mu: T,
    /// First Lamé parameter λ, Pa.
    pub lambda: T,
}

impl<T: Real> NeoHookeanJ<T> {
    /// From Lamé parameters (Pa).
    pub fn new(mu: f64, lambda: f64) -> Self {
        Self {
            mu: T::lit(mu),
            lambda: T::lit(lambda),
        }
    }
}

impl<T: Real> Material<T> for NeoHookeanJ<T> {
    fn energy_density(&self, f: &Mat3<T>) -> T {
        let j = f.determinant();
        if !(j > T::zero()) {
            return T::lit(f64::INFINITY);
        }
        let j1 = j - T::one();
        T::lit(0.5) * self.mu * (f.norm_squared() - T::lit(3.0)) - self.mu * j.ln()
            + T::lit(0.5) * self.lambda * j1 * j1
    }
    fn first_piola(&self, f: &Mat3<T>) -> Mat3<T> {
        match det_and_inv_t(f) {
            Some((j, fit)) => (f - fit) * self.mu + fit * (self.lambda * (j - T::one()) * j),
            None => Mat3::repeat(T::lit(f64::NAN)),
        }
    }
    fn first_piola_differential(&self, f: &Mat3<T>, df: &Mat3<T>) -> Mat3<T> {
        match det_and_inv_t(f) {
            Some((j, fit)) => {
                let tr = (fit.transpose() * df).trace();
                let m = fit * df.transpose() * fit;
                df * self.mu
                    + m * (self.mu - self.lambda * (j - T::one()) * j)
                    + fit * (self.lambda * (T::lit(2.0) * j - T::one()) * j * tr)
            }
            None => Mat3::repeat(T::lit(f64::NAN)),
        }
    }
    fn p_wave_modulus(&self) -> T {
        self.lambda + T::lit(2.0) * self.mu
    }
}

/// Description for the registry.
pub fn info() -> MaterialInfo {
    super::info(
        NAME,
        "compressible Neo-Hookean, quadratic volume term (J ≤ 0: infinite energy)",
        "μ/2 (I1 − 3) − μ ln J + λ/2 (J − 1)²",
        "docs/conventions.md; volume term as in Stomakhin et al. 2012, eq. 2",
        &[],
    )
}

/// Registry constructor.
pub fn create<T: Real>(mut p: Params) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let (mu, lambda) = lame_from_params(NAME, &mut p)?;
    crate::plastic::compose(NAME, NeoHookeanJ::<T>::new(mu, lambda), mu, lambda, p, &[])
}
