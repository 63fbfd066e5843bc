//! # mooney-rivlin
//!
//! Compressible Mooney–Rivlin hyperelasticity (`docs/conventions.md`; Mooney 1940, "A
//! theory of large elastic deformation", J. Appl. Phys. 11; Rivlin 1948, Phil. Trans. R.
//! Soc. A 241), as a deform material plugin:
//!
//! Ψ = C10 (Ī1 − 3) + C01 (Ī2 − 3) + κ/2 (J − 1)²,
//!
//! Ī1 = J^(−2/3) I1, Ī2 = J^(−4/3) I2. In the reference state the shear modulus is
//! μ = 2 (C10 + C01) and the bulk modulus κ, so the P-wave modulus is κ + 4μ/3.
//! P = C10 ∂Ī1/∂F + C01 ∂Ī2/∂F + κ (J − 1) J F⁻ᵀ with ∂Ī1/∂F = J^(−2/3) (2F − (2/3) I1 F⁻ᵀ),
//! ∂Ī2/∂F = J^(−4/3) (2 (I1 F − F C) − (4/3) I2 F⁻ᵀ); computed here in principal stretches
//! by [`deform_core::material::invariants`]. Not invertible: Ψ = +∞ and P = NaN for J ≤ 0.
//!
//! Parameters: `c10` (Pa), `c01` (Pa, default 0), `kappa` (Pa), with c10 + c01 > 0.
//! Linked statically into deform (`--material mooney-rivlin`) and loadable as a cdylib
//! (`--plugin libmooney_rivlin.so`, built with `--features dynamic`). Ships its P(F) in
//! WGSL (`mooney_rivlin.wgsl`, plugin ABI 1.1), so it also runs on the GPU solver.

use deform_core::material::invariants::{quadratic_volumetric, InvariantEnergy, Isochoric};
use deform_core::material::{isotropic, MaterialError, ParamSpec, Params};
use deform_core::math::{Mat3, Real};
use deform_core::plugin::MaterialPlugin;
use deform_core::Material;

/// Mooney–Rivlin law; coefficients in Pa.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MooneyRivlin<T> {
    /// C10, Pa.
    pub c10: T,
    /// C01, Pa.
    pub c01: T,
    /// Bulk modulus κ, Pa.
    pub kappa: T,
}

impl<T: Real> InvariantEnergy<T> for MooneyRivlin<T> {
    fn isochoric(&self, i1: T, i2: T) -> (T, [T; 2], [[T; 2]; 2]) {
        let three = T::lit(3.0);
        let w = self.c10 * (i1 - three) + self.c01 * (i2 - three);
        (w, [self.c10, self.c01], [[T::zero(); 2]; 2])
    }
    fn volumetric(&self, j: T) -> (T, T, T) {
        quadratic_volumetric(self.kappa, j)
    }
}

impl<T: Real> Material<T> for MooneyRivlin<T> {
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
        self.kappa + T::lit(8.0 / 3.0) * (self.c10 + self.c01)
    }
}

/// The plugin (marker type for the export macro).
pub struct Plugin;

const C10: ParamSpec =
    ParamSpec::positive("c10", "Pa", "Mooney–Rivlin coefficient C10 of (Ī1 − 3)")
        .with_min(f64::NEG_INFINITY, false);
const C01: ParamSpec =
    ParamSpec::positive("c01", "Pa", "Mooney–Rivlin coefficient C01 of (Ī2 − 3)")
        .with_min(f64::NEG_INFINITY, false)
        .with_default(0.0);
const KAPPA: ParamSpec =
    ParamSpec::positive("kappa", "Pa", "bulk modulus κ of the penalty κ/2 (J − 1)²");

impl MaterialPlugin for Plugin {
    type Law<T: Real> = MooneyRivlin<T>;
    const NAME: &'static str = "mooney-rivlin";
    const SUMMARY: &'static str = "compressible Mooney–Rivlin rubber (plugin crate)";
    const ENERGY: &'static str = "C10 (Ī1 − 3) + C01 (Ī2 − 3) + κ/2 (J − 1)²";
    const SOURCE: &'static str =
        "Mooney 1940, J. Appl. Phys. 11:582; Rivlin 1948, Phil. Trans. R. Soc. A 241:379";
    const PARAMS: &'static [ParamSpec] = &[C10, C01, KAPPA];
    /// P(F) for the GPU solver (plugin ABI 1.1).
    const GPU_WGSL: &'static str = include_str!("mooney_rivlin.wgsl");

    fn create<T: Real>(mut p: Params) -> Result<MooneyRivlin<T>, MaterialError> {
        let c10 = p.take_spec(Self::NAME, &C10)?;
        let c01 = p.take_spec(Self::NAME, &C01)?;
        let kappa = p.take_spec(Self::NAME, &KAPPA)?;
        p.finish(Self::NAME, &Self::accepted())?;
        if c10 + c01 <= 0.0 {
            return Err(MaterialError::OutOfRange {
                param: "c10".into(),
                value: c10,
                allowed: format!("c10 + c01 > 0 (positive shear modulus; c01 = {c01})"),
            });
        }
        Ok(MooneyRivlin {
            c10: T::lit(c10),
            c01: T::lit(c01),
            kappa: T::lit(kappa),
        })
    }
}

deform_core::export_material_plugin!(Plugin);
