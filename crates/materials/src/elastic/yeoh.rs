//! Compressible Yeoh rubber (Yeoh 1993, "Some forms of the strain energy function for
//! rubber", Rubber Chem. Technol. 66:754, eq. 8), three terms in the first isochoric
//! invariant with a volumetric penalty:
//!
//! ψ = C10 (Ī1 − 3) + C20 (Ī1 − 3)² + C30 (Ī1 − 3)³ + κ/2 (J − 1)².
//!
//! ∂W/∂Ī1 = C10 + 2 C20 (Ī1 − 3) + 3 C30 (Ī1 − 3)², ∂²W/∂Ī1² = 2 C20 + 6 C30 (Ī1 − 3);
//! P and dP follow from [`deform_core::material::invariants`]. The reference shear
//! modulus is μ₀ = 2 C10, the P-wave modulus κ + 8 C10/3. Parameters `c10` (> 0), `c20`,
//! `c30` (any sign, default 0) and `kappa`, Pa. Not invertible: ψ = +∞ and P = NaN for
//! J ≤ 0.

use std::sync::Arc;

use deform_core::material::invariants::{quadratic_volumetric, InvariantEnergy, Isochoric};
use deform_core::material::{isotropic, MaterialError, MaterialInfo, ParamSpec, Params};
use deform_core::math::{Mat3, Real, Vec3};
use deform_core::Material;

/// Name users type.
pub const NAME: &str = "yeoh";

/// Yeoh law; coefficients in Pa.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Yeoh<T> {
    /// C10, C20, C30, Pa.
    pub c: [T; 3],
    /// Bulk modulus κ, Pa.
    pub kappa: T,
}

impl<T: Real> InvariantEnergy<T> for Yeoh<T> {
    fn isochoric(&self, i1: T, _i2: T) -> (T, [T; 2], [[T; 2]; 2]) {
        let x = i1 - T::lit(3.0);
        let [c1, c2, c3] = self.c;
        let w = x * (c1 + x * (c2 + x * c3));
        let w1 = c1 + x * (T::lit(2.0) * c2 + T::lit(3.0) * c3 * x);
        let w11 = T::lit(2.0) * c2 + T::lit(6.0) * c3 * x;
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

impl<T: Real> Material<T> for Yeoh<T> {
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
        self.kappa + T::lit(8.0 / 3.0) * self.c[0]
    }
}

impl Yeoh<f64> {
    /// ∂(∂ψ/∂σ)/∂θ at the stretches `s` for θ in [`PARAMS`] order (C10, C20, C30, κ).
    pub fn stress_sensitivity(&self, s: &Vec3<f64>) -> Vec<Vec3<f64>> {
        let (i1b, g1, gj) = super::first_invariant_gradient(s);
        let x = i1b - 3.0;
        let j = s.product();
        vec![g1, g1 * (2.0 * x), g1 * (3.0 * x * x), gj * (j - 1.0)]
    }
}

/// The parameters, in the order of ψ.
pub const PARAMS: [ParamSpec; 4] = [
    ParamSpec::positive("c10", "Pa", "coefficient C10 of (Ī1 − 3)"),
    ParamSpec::positive("c20", "Pa", "coefficient C20 of (Ī1 − 3)²")
        .with_min(f64::NEG_INFINITY, false)
        .with_default(0.0),
    ParamSpec::positive("c30", "Pa", "coefficient C30 of (Ī1 − 3)³")
        .with_min(f64::NEG_INFINITY, false)
        .with_default(0.0),
    ParamSpec::positive("kappa", "Pa", "bulk modulus κ of the penalty κ/2 (J − 1)²"),
];

/// Description for the registry.
pub fn info() -> MaterialInfo {
    super::info_own(
        NAME,
        "compressible Yeoh rubber: a cubic in the first isochoric invariant",
        "C10 (Ī1 − 3) + C20 (Ī1 − 3)² + C30 (Ī1 − 3)³ + κ/2 (J − 1)²",
        "Yeoh 1993, Rubber Chem. Technol. 66:754, eq. 8",
        &PARAMS,
    )
}

/// Registry constructor.
pub fn create<T: Real>(mut p: Params) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let v: Vec<f64> = PARAMS
        .iter()
        .map(|s| p.take_spec(NAME, s))
        .collect::<Result<_, _>>()?;
    let law = Yeoh {
        c: [T::lit(v[0]), T::lit(v[1]), T::lit(v[2])],
        kappa: T::lit(v[3]),
    };
    let names: Vec<&str> = PARAMS.iter().map(|s| s.name).collect();
    crate::plastic::compose_own(NAME, law, 2.0 * v[0], p, &names)
}
