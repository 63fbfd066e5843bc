//! # generalized-mooney-rivlin
//!
//! Generalized (polynomial) Mooney–Rivlin hyperelasticity (`docs/conventions.md`; Rivlin
//! & Saunders 1951, Phil. Trans. R. Soc. A 243), as a deform material plugin:
//!
//! Ψ = Σ_{1 ≤ i+j ≤ 3} Cij (Ī1 − 3)^i (Ī2 − 3)^j + κ/2 (J − 1)²,
//!
//! with parameters `c10, c01, c20, c11, c02, c30, c21, c12, c03` (Pa, default 0) and
//! `kappa` (Pa). Only C10 and C01 act in the reference state: μ = 2 (C10 + C01) > 0 is
//! required, and the P-wave modulus is κ + 4μ/3. With only C10 and C01 it is
//! Mooney–Rivlin; with only Ci0 it is Yeoh's model (Yeoh 1993, Rubber Chem. Technol. 66).
//! Not invertible: Ψ = +∞ and P = NaN for J ≤ 0.

use deform_core::material::invariants::{quadratic_volumetric, InvariantEnergy, Isochoric};
use deform_core::material::{isotropic, MaterialError, ParamSpec, Params};
use deform_core::math::{Mat3, Real};
use deform_core::plugin::MaterialPlugin;
use deform_core::Material;

/// The exponents (i, j) of the coefficients, in the order of [`GeneralizedMooneyRivlin::c`].
pub const TERMS: [(i32, i32); 9] = [
    (1, 0),
    (0, 1),
    (2, 0),
    (1, 1),
    (0, 2),
    (3, 0),
    (2, 1),
    (1, 2),
    (0, 3),
];

/// Generalized Mooney–Rivlin law; coefficients in Pa.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeneralizedMooneyRivlin<T> {
    /// Cij for the exponents of [`TERMS`], Pa.
    pub c: [T; 9],
    /// Bulk modulus κ, Pa.
    pub kappa: T,
}

/// x^n for small n ≥ 0 (x^0 = 1 even for x = 0).
#[inline(always)]
fn pw<T: Real>(x: T, n: i32) -> T {
    if n <= 0 {
        T::one()
    } else {
        x.powi(n)
    }
}

impl<T: Real> InvariantEnergy<T> for GeneralizedMooneyRivlin<T> {
    fn isochoric(&self, i1: T, i2: T) -> (T, [T; 2], [[T; 2]; 2]) {
        let (x, y) = (i1 - T::lit(3.0), i2 - T::lit(3.0));
        let (mut w, mut g, mut h) = (T::zero(), [T::zero(); 2], [[T::zero(); 2]; 2]);
        for (&(i, j), &c) in TERMS.iter().zip(&self.c) {
            let (fi, fj) = (T::lit(i as f64), T::lit(j as f64));
            w += c * pw(x, i) * pw(y, j);
            g[0] += c * fi * pw(x, i - 1) * pw(y, j);
            g[1] += c * fj * pw(x, i) * pw(y, j - 1);
            h[0][0] += c * fi * (fi - T::one()) * pw(x, i - 2) * pw(y, j);
            h[0][1] += c * fi * fj * pw(x, i - 1) * pw(y, j - 1);
            h[1][1] += c * fj * (fj - T::one()) * pw(x, i) * pw(y, j - 2);
        }
        h[1][0] = h[0][1];
        (w, g, h)
    }
    fn volumetric(&self, j: T) -> (T, T, T) {
        quadratic_volumetric(self.kappa, j)
    }
}

impl<T: Real> Material<T> for GeneralizedMooneyRivlin<T> {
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
        self.kappa + T::lit(8.0 / 3.0) * (self.c[0] + self.c[1])
    }
}

/// The plugin (marker type for the export macro).
pub struct Plugin;

const fn coef(name: &'static str, doc: &'static str) -> ParamSpec {
    ParamSpec::positive(name, "Pa", doc)
        .with_min(f64::NEG_INFINITY, false)
        .with_default(0.0)
}

const PARAMS: [ParamSpec; 10] = [
    coef("c10", "coefficient of (Ī1 − 3)"),
    coef("c01", "coefficient of (Ī2 − 3)"),
    coef("c20", "coefficient of (Ī1 − 3)²"),
    coef("c11", "coefficient of (Ī1 − 3)(Ī2 − 3)"),
    coef("c02", "coefficient of (Ī2 − 3)²"),
    coef("c30", "coefficient of (Ī1 − 3)³"),
    coef("c21", "coefficient of (Ī1 − 3)²(Ī2 − 3)"),
    coef("c12", "coefficient of (Ī1 − 3)(Ī2 − 3)²"),
    coef("c03", "coefficient of (Ī2 − 3)³"),
    ParamSpec::positive("kappa", "Pa", "bulk modulus κ of the penalty κ/2 (J − 1)²"),
];

impl MaterialPlugin for Plugin {
    type Law<T: Real> = GeneralizedMooneyRivlin<T>;
    const NAME: &'static str = "generalized-mooney-rivlin";
    const SUMMARY: &'static str =
        "polynomial Mooney–Rivlin rubber, Cij with i + j ≤ 3 (plugin crate)";
    const ENERGY: &'static str = "Σ Cij (Ī1 − 3)^i (Ī2 − 3)^j + κ/2 (J − 1)², 1 ≤ i + j ≤ 3";
    const SOURCE: &'static str = "Rivlin & Saunders 1951, Phil. Trans. R. Soc. A 243:251";
    const PARAMS: &'static [ParamSpec] = &PARAMS;

    fn create<T: Real>(mut p: Params) -> Result<GeneralizedMooneyRivlin<T>, MaterialError> {
        let mut c = [0.0; 9];
        for (ci, spec) in c.iter_mut().zip(&PARAMS[..9]) {
            *ci = p.take_spec(Self::NAME, spec)?;
        }
        let kappa = p.take_spec(Self::NAME, &PARAMS[9])?;
        p.finish(Self::NAME, &Self::accepted())?;
        if c[0] + c[1] <= 0.0 {
            return Err(MaterialError::OutOfRange {
                param: "c10".into(),
                value: c[0],
                allowed: format!("c10 + c01 > 0 (positive shear modulus; c01 = {})", c[1]),
            });
        }
        Ok(GeneralizedMooneyRivlin {
            c: c.map(T::lit),
            kappa: T::lit(kappa),
        })
    }
}

deform_core::export_material_plugin!(Plugin);
