//! # knowles
//!
//! Generalized Neo-Hookean hyperelasticity of Knowles (1977, "The finite anti-plane
//! shear field near the tip of a crack for a class of incompressible elastic solids",
//! Int. J. Fracture 13:611, eq. 2.8), made compressible with a volumetric penalty
//! (`docs/conventions.md`), as a deform material plugin:
//!
//! Ψ = μ/(2b) [(1 + b (Ī1 − 3)/n)^n − 1] + κ/2 (J − 1)²,
//!
//! parameters `mu` (shear modulus, Pa), `b` (> 0, default 1), `n` (> 0, default 1) and
//! `kappa` (Pa). n = 1 is Neo-Hookean (μ/2 (Ī1 − 3)); n > 1 stiffens, n < 1 softens at
//! large stretch. ∂W/∂Ī1 = μ/2 (1 + b (Ī1 − 3)/n)^(n−1), so the reference shear modulus is
//! μ and the P-wave modulus κ + 4μ/3. Not invertible: Ψ = +∞ and P = NaN for J ≤ 0.

use deform_core::material::invariants::{quadratic_volumetric, InvariantEnergy, Isochoric};
use deform_core::material::{isotropic, MaterialError, ParamSpec, Params};
use deform_core::math::{Mat3, Real};
use deform_core::plugin::MaterialPlugin;
use deform_core::Material;

/// Knowles' generalized Neo-Hookean law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Knowles<T> {
    /// Shear modulus μ, Pa.
    pub mu: T,
    /// Stiffening parameter b, dimensionless.
    pub b: T,
    /// Exponent n, dimensionless.
    pub n: T,
    /// Bulk modulus κ, Pa.
    pub kappa: T,
}

impl<T: Real> InvariantEnergy<T> for Knowles<T> {
    fn isochoric(&self, i1: T, _i2: T) -> (T, [T; 2], [[T; 2]; 2]) {
        let z = T::one() + self.b * (i1 - T::lit(3.0)) / self.n;
        let half_mu = T::lit(0.5) * self.mu;
        let w = half_mu / self.b * (z.powf(self.n) - T::one());
        let w1 = half_mu * z.powf(self.n - T::one());
        let w11 = half_mu * self.b * (self.n - T::one()) / self.n * z.powf(self.n - T::lit(2.0));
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

impl<T: Real> Material<T> for Knowles<T> {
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
}

/// The plugin (marker type for the export macro).
pub struct Plugin;

const PARAMS: [ParamSpec; 4] = [
    ParamSpec::positive("mu", "Pa", "shear modulus μ"),
    ParamSpec::positive("b", "1", "stiffening parameter b").with_default(1.0),
    ParamSpec::positive("n", "1", "exponent n (1: Neo-Hookean)").with_default(1.0),
    ParamSpec::positive("kappa", "Pa", "bulk modulus κ of the penalty κ/2 (J − 1)²"),
];

impl MaterialPlugin for Plugin {
    type Law<T: Real> = Knowles<T>;
    const NAME: &'static str = "knowles";
    const SUMMARY: &'static str = "generalized Neo-Hookean (Knowles 1977) for rubbers of limited compressibility (plugin crate)";
    const ENERGY: &'static str = "μ/(2b) [(1 + b (Ī1 − 3)/n)^n − 1] + κ/2 (J − 1)²";
    const SOURCE: &'static str = "Knowles 1977, Int. J. Fracture 13:611, eq. 2.8";
    const PARAMS: &'static [ParamSpec] = &PARAMS;

    fn create<T: Real>(mut p: Params) -> Result<Knowles<T>, MaterialError> {
        let v: Vec<f64> = PARAMS
            .iter()
            .map(|s| p.take_spec(Self::NAME, s))
            .collect::<Result<_, _>>()?;
        p.finish(Self::NAME, &Self::accepted())?;
        Ok(Knowles {
            mu: T::lit(v[0]),
            b: T::lit(v[1]),
            n: T::lit(v[2]),
            kappa: T::lit(v[3]),
        })
    }
}

deform_core::export_material_plugin!(Plugin);
