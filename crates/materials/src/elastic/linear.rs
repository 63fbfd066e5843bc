//! Linear (small-strain) elasticity, the isotropic 6×6 stiffness C:
//!
//! ε = ½(F + Fᵀ) − I, Ψ = μ ε:ε + λ/2 (tr ε)², P = σ = 2μ ε + λ (tr ε) I,
//! dP = μ (dF + dFᵀ) + λ (tr dF) I (constant tangent).
//!
//! Valid only for small displacement gradients: the law is **not objective** (a rigid
//! rotation of 90° costs energy) — why small-strain SPH fails at
//! large deformation (`docs/reference-cases.md`).
//! Ψ is a convex quadratic of F defined for every F, so J ≤ 0 has finite energy and a
//! force back towards F + Fᵀ = 2I: [`Material::invertible`] is true.

use std::sync::Arc;

use deform_core::material::{lame_from_params, MaterialError, MaterialInfo, Params};
use deform_core::math::{Mat3, Real};
use deform_core::Material;

/// Name users type.
pub const NAME: &str = "linear";

/// Small-strain isotropic law with Lamé parameters μ, λ (Pa).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linear<T> {
    /// Shear modulus μ, Pa.
    pub mu: T,
    /// First Lamé parameter λ, Pa.
    pub lambda: T,
}

impl<T: Real> Linear<T> {
    /// From Lamé parameters (Pa).
    pub fn new(mu: f64, lambda: f64) -> Self {
        Self {
            mu: T::lit(mu),
            lambda: T::lit(lambda),
        }
    }

    #[inline(always)]
    fn strain(f: &Mat3<T>) -> Mat3<T> {
        (f + f.transpose()) * T::lit(0.5) - Mat3::identity()
    }
}

impl<T: Real> Material<T> for Linear<T> {
    fn energy_density(&self, f: &Mat3<T>) -> T {
        let e = Self::strain(f);
        let tr = e.trace();
        self.mu * e.norm_squared() + T::lit(0.5) * self.lambda * tr * tr
    }
    fn first_piola(&self, f: &Mat3<T>) -> Mat3<T> {
        let e = Self::strain(f);
        e * (T::lit(2.0) * self.mu) + Mat3::identity() * (self.lambda * e.trace())
    }
    fn first_piola_differential(&self, _f: &Mat3<T>, df: &Mat3<T>) -> Mat3<T> {
        (df + df.transpose()) * self.mu + Mat3::identity() * (self.lambda * df.trace())
    }
    fn p_wave_modulus(&self) -> T {
        self.lambda + T::lit(2.0) * self.mu
    }
    fn invertible(&self) -> bool {
        true
    }
}

/// Description for the registry.
pub fn info() -> MaterialInfo {
    super::info(
        NAME,
        "linear small-strain elasticity (not objective: small deformations only)",
        "ε = ½(F + Fᵀ) − I, Ψ = μ ε:ε + λ/2 (tr ε)²",
        "Hooke's law, isotropic 6×6 stiffness (e.g. Bonet & Wood, Nonlinear Continuum Mechanics, §6.2)",
        &[],
    )
}

/// Registry constructor.
pub fn create<T: Real>(mut p: Params) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let (mu, lambda) = lame_from_params(NAME, &mut p)?;
    crate::plastic::compose(NAME, Linear::<T>::new(mu, lambda), mu, lambda, p, &[])
}
