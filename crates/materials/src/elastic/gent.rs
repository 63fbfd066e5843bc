//! Compressible Gent rubber (Gent 1996, "A new constitutive relation for rubber", Rubber
//! Chem. Technol. 69:59, eq. 5): limited chain extensibility in the first isochoric
//! invariant, with a volumetric penalty:
//!
//! ψ = −μ Jm/2 ln(1 − (Ī1 − 3)/Jm) + κ/2 (J − 1)².
//!
//! ∂W/∂Ī1 = μ/2 / (1 − (Ī1 − 3)/Jm), ∂²W/∂Ī1² = μ/(2 Jm) / (1 − (Ī1 − 3)/Jm)²; P and dP
//! from [`deform_core::material::invariants`]. μ is the reference shear modulus, the
//! P-wave modulus κ + 4μ/3; Jm → ∞ is Neo-Hookean. Parameters `mu`, `jm` (the largest
//! Ī1 − 3, dimensionless) and `kappa` (Pa). Outside the domain (J ≤ 0, or Ī1 − 3 ≥ Jm
//! where the chains are fully extended) ψ = +∞ and P = NaN; not invertible.

use std::sync::Arc;

use deform_core::material::invariants::{quadratic_volumetric, InvariantEnergy, Isochoric};
use deform_core::material::{isotropic, MaterialError, MaterialInfo, ParamSpec, Params};
use deform_core::math::{Mat3, Real, Vec3};
use deform_core::Material;

/// Name users type.
pub const NAME: &str = "gent";

/// Gent law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gent<T> {
    /// Shear modulus μ, Pa.
    pub mu: T,
    /// Extensibility limit Jm of Ī1 − 3, dimensionless.
    pub jm: T,
    /// Bulk modulus κ, Pa.
    pub kappa: T,
}

impl<T: Real> InvariantEnergy<T> for Gent<T> {
    fn isochoric(&self, i1: T, _i2: T) -> (T, [T; 2], [[T; 2]; 2]) {
        let r = T::one() - (i1 - T::lit(3.0)) / self.jm;
        if !(r > T::zero()) {
            let nan = T::lit(f64::NAN);
            return (T::lit(f64::INFINITY), [nan; 2], [[nan; 2]; 2]);
        }
        let half_mu = T::lit(0.5) * self.mu;
        let w = -half_mu * self.jm * r.ln();
        let w1 = half_mu / r;
        let w11 = half_mu / (self.jm * r * r);
        (
            w,
            [w1, T::zero()],
            [[w11, T::zero()], [T::zero(), T::zero()]],
        )
    }
    fn volumetric(&self, j: T) -> (T, T, T) {
        quadratic_volumetric(self.kappa, j)
    }
}

impl<T: Real> Material<T> for Gent<T> {
    fn energy_density(&self, f: &Mat3<T>) -> T {
        isotropic::energy_density(&Isochoric(*self), f)
    }
    fn first_piola(&self, f: &Mat3<T>) -> Mat3<T> {
        isotropic::first_piola(&Isochoric(*self), f)
    }
    fn first_piola_differential(&self, f: &Mat3<T>, df: &Mat3<T>) -> Mat3<T> {
        isotropic::first_piola_differential(&Isochoric(*self), f, df)
    }
    fn p_wave_modulus(&self) -> T {
        self.kappa + T::lit(4.0 / 3.0) * self.mu
    }
    fn in_domain(&self, f: &Mat3<T>) -> bool {
        let j = f.determinant();
        if !(j > T::zero()) {
            return false;
        }
        // Ī1 = J^(−2/3) tr(FᵀF), as the invariant energy computes it.
        let i1 = j.powf(T::lit(-2.0 / 3.0)) * (f.transpose() * f).trace();
        T::one() - (i1 - T::lit(3.0)) / self.jm > T::zero()
    }
}

impl Gent<f64> {
    /// ∂(∂ψ/∂σ)/∂θ at the stretches `s` for θ in [`PARAMS`] order (μ, Jm, κ).
    pub fn stress_sensitivity(&self, s: &Vec3<f64>) -> Vec<Vec3<f64>> {
        let (i1b, g1, gj) = super::first_invariant_gradient(s);
        let x = i1b - 3.0;
        let r = 1.0 - x / self.jm;
        let j = s.product();
        // ∂W₁/∂μ = 1/(2r); ∂W₁/∂Jm = −μ/2 · x/(Jm² r²).
        vec![
            g1 * (0.5 / r),
            g1 * (-0.5 * self.mu * x / (self.jm * self.jm * r * r)),
            gj * (j - 1.0),
        ]
    }
}

/// The parameters.
pub const PARAMS: [ParamSpec; 3] = [
    ParamSpec::positive("mu", "Pa", "shear modulus μ"),
    ParamSpec::positive("jm", "1", "extensibility limit Jm of Ī1 − 3"),
    ParamSpec::positive("kappa", "Pa", "bulk modulus κ of the penalty κ/2 (J − 1)²"),
];

/// Description for the registry.
pub fn info() -> MaterialInfo {
    super::info_own(
        NAME,
        "compressible Gent rubber: limited chain extensibility (Ī1 − 3 < Jm)",
        "−μ Jm/2 ln(1 − (Ī1 − 3)/Jm) + κ/2 (J − 1)²",
        "Gent 1996, Rubber Chem. Technol. 69:59, eq. 5",
        &PARAMS,
    )
}

/// Registry constructor.
pub fn create<T: Real>(mut p: Params) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let v: Vec<f64> = PARAMS
        .iter()
        .map(|s| p.take_spec(NAME, s))
        .collect::<Result<_, _>>()?;
    let law = Gent {
        mu: T::lit(v[0]),
        jm: T::lit(v[1]),
        kappa: T::lit(v[2]),
    };
    let names: Vec<&str> = PARAMS.iter().map(|s| s.name).collect();
    crate::plastic::compose_own(NAME, law, v[0], p, &names)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The domain ends where the chains lock: isochoric uniaxial stretch λ has
    /// Ī1 − 3 = λ² + 2/λ − 3, so with Jm = 1 the limit is the root λ* = 1.8794 of
    /// λ³ − 4λ + 2 = 0. Just below it the law is finite, just above Ψ = +∞ and P is NaN,
    /// and `in_domain` says which side F is on; J ≤ 0 is outside.
    #[test]
    fn the_domain_ends_at_the_locking_stretch() {
        let law = Gent {
            mu: 1.0e3,
            jm: 1.0,
            kappa: 1.0e4,
        };
        // Newton on λ³ − 4λ + 2 from 2.
        let mut l: f64 = 2.0;
        for _ in 0..50 {
            l -= (l * l * l - 4.0 * l + 2.0) / (3.0 * l * l - 4.0);
        }
        let f = |s: f64| Mat3::from_diagonal(&Vec3::new(s, 1.0 / s.sqrt(), 1.0 / s.sqrt()));
        let inside = f(l * (1.0 - 1e-6));
        let outside = f(l * (1.0 + 1e-6));
        assert!(law.in_domain(&Mat3::identity()));
        assert!(law.in_domain(&inside));
        assert!(law.energy_density(&inside).is_finite());
        assert!(law.first_piola(&inside).iter().all(|x| x.is_finite()));
        assert!(!law.in_domain(&outside));
        assert_eq!(law.energy_density(&outside), f64::INFINITY);
        assert!(law.first_piola(&outside).iter().any(|x| x.is_nan()));
        assert!(!law.in_domain(&-Mat3::<f64>::identity()));
    }
}
