//! Compressible Neo-Hookean with a logarithmic volume term.
//!
//! Ψ = μ/2 (I1 − 3) − μ ln J + λ/2 (ln J)², P = μ (F − F⁻ᵀ) + λ ln J F⁻ᵀ,
//! dP = μ dF + (μ − λ ln J) F⁻ᵀ dFᵀ F⁻ᵀ + λ tr(F⁻¹ dF) F⁻ᵀ
//! (Bonet & Wood, Nonlinear Continuum Mechanics for FEA, eq. 6.27–6.28; Sifakis &
//! Barbič 2012, FEM simulation of 3D deformable solids, §3.4).
//!
//! J ≤ 0: Ψ = +∞ and P, dP are NaN (ln J is undefined); [`Material::invertible`] is
//! false, so a solver that meets J ≤ 0 stops with a clear error.

use std::sync::Arc;

use deform_core::material::{lame_from_params, MaterialError, MaterialInfo, Params};
use deform_core::math::{Mat3, Real};
use deform_core::Material;

/// Name users type.
pub const NAME: &str = "neo-hookean";

/// Neo-Hookean (ln J) law with Lamé parameters μ, λ (Pa).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeoHookean<T> {
    /// Shear modulus μ, Pa.
    pub mu: T,
    /// First Lamé parameter λ, Pa.
    pub lambda: T,
}

impl<T: Real> NeoHookean<T> {
    /// From Lamé parameters (Pa).
    pub fn new(mu: f64, lambda: f64) -> Self {
        Self {
            mu: T::lit(mu),
            lambda: T::lit(lambda),
        }
    }
}

/// J and F⁻ᵀ, or `None` when J ≤ 0 (or not finite).
#[inline(always)]
pub(crate) fn det_and_inv_t<T: Real>(f: &Mat3<T>) -> Option<(T, Mat3<T>)> {
    let cof = super::fixed_corotated::cofactor(f);
    let j = f.determinant();
    if j > T::zero() && j.is_finite() {
        Some((j, cof / j))
    } else {
        None
    }
}

impl<T: Real> Material<T> for NeoHookean<T> {
    fn energy_density(&self, f: &Mat3<T>) -> T {
        let j = f.determinant();
        if !(j > T::zero()) {
            return T::lit(f64::INFINITY);
        }
        let lj = j.ln();
        T::lit(0.5) * self.mu * (f.norm_squared() - T::lit(3.0)) - self.mu * lj
            + T::lit(0.5) * self.lambda * lj * lj
    }
    fn first_piola(&self, f: &Mat3<T>) -> Mat3<T> {
        match det_and_inv_t(f) {
            Some((j, fit)) => (f - fit) * self.mu + fit * (self.lambda * j.ln()),
            None => Mat3::repeat(T::lit(f64::NAN)),
        }
    }
    fn first_piola_differential(&self, f: &Mat3<T>, df: &Mat3<T>) -> Mat3<T> {
        match det_and_inv_t(f) {
            Some((j, fit)) => {
                let lj = j.ln();
                let tr = (fit.transpose() * df).trace();
                df * self.mu
                    + fit * df.transpose() * fit * (self.mu - self.lambda * lj)
                    + fit * (self.lambda * tr)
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
        "compressible Neo-Hookean, logarithmic volume term (J ≤ 0: infinite energy)",
        "μ/2 (I1 − 3) − μ ln J + λ/2 (ln J)²",
        "Bonet & Wood, Nonlinear Continuum Mechanics for FEA, 2nd ed., eq. 6.27",
        &[],
    )
}

/// Registry constructor.
pub fn create<T: Real>(mut p: Params) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let (mu, lambda) = lame_from_params(NAME, &mut p)?;
    crate::plastic::compose(NAME, NeoHookean::<T>::new(mu, lambda), mu, lambda, p, &[])
}
