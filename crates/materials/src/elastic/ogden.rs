//! Compressible Ogden rubber, up to three terms (Ogden 1972, "Large deformation isotropic
//! elasticity – on the correlation of theory and experiment for incompressible
//! rubberlike solids", Proc. R. Soc. Lond. A 326:565, eq. 5), with the isochoric
//! stretches λ̄ᵢ = J^(−1/3) σᵢ and a volumetric penalty:
//!
//! ψ = Σₚ μₚ/αₚ (λ̄₁^αₚ + λ̄₂^αₚ + λ̄₃^αₚ − 3) + κ/2 (J − 1)².
//!
//! With Sₚ = Σᵢ λ̄ᵢ^αₚ and ∂λ̄ᵢ/∂σₖ = λ̄ᵢ (δᵢₖ − 1/3)/σₖ, the principal nominal stresses are
//! ∂ψ/∂σₖ = Σₚ μₚ (λ̄ₖ^αₚ − Sₚ/3)/σₖ + κ (J − 1) J/σₖ, and the second derivatives
//! ∂²ψ/∂σₖ∂σₗ = Σₚ μₚ [αₚ (λ̄ₖ^αₚ (δₖₗ − 1/3) − (λ̄ₗ^αₚ − Sₚ/3)/3) − δₖₗ (λ̄ₖ^αₚ − Sₚ/3)]/(σₖσₗ)
//! plus κ (J² (2 − δₖₗ) − J (1 − δₖₗ))/(σₖσₗ); P and dP follow from the
//! principal-stretch helper. The reference shear modulus is μ₀ = ½ Σₚ μₚ αₚ, the bulk
//! modulus κ (λ = κ − 2μ₀/3), the P-wave modulus κ + 4μ₀/3.
//!
//! Parameters `mu1`, `alpha1` (required), `mu2`, `alpha2`, `mu3`, `alpha3` (default 0: a
//! term with μₚ = 0 is unused), `kappa` (Pa); every used term needs αₚ ≠ 0, and μ₀ > 0.
//! Not invertible: ψ = +∞ and P = NaN for J ≤ 0.

use std::sync::Arc;

use deform_core::material::isotropic::{self, PrincipalEnergy};
use deform_core::material::{MaterialError, MaterialInfo, ParamSpec, Params};
use deform_core::math::{Mat3, Real, Vec3};
use deform_core::Material;

/// Name users type.
pub const NAME: &str = "ogden";

/// Three-term Ogden law (unused terms have μ = 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ogden<T> {
    /// μₚ, Pa.
    pub mu: [T; 3],
    /// αₚ, dimensionless.
    pub alpha: [T; 3],
    /// Bulk modulus κ, Pa.
    pub kappa: T,
}

impl<T: Real> Ogden<T> {
    /// Reference shear modulus μ₀ = ½ Σ μₚ αₚ, Pa.
    pub fn shear_modulus(&self) -> T {
        (0..3).fold(T::zero(), |a, p| a + self.mu[p] * self.alpha[p]) * T::lit(0.5)
    }
}

/// (λ̄ᵢ^α, S = Σ λ̄ᵢ^α) of the isochoric stretches.
#[inline(always)]
fn powers<T: Real>(bar: &Vec3<T>, alpha: T) -> (Vec3<T>, T) {
    let v = bar.map(|x| x.powf(alpha));
    (v, v.sum())
}

impl<T: Real> PrincipalEnergy<T> for Ogden<T> {
    fn psi(&self, s: &Vec3<T>) -> T {
        let j = s.product();
        if !(j > T::zero()) {
            return T::lit(f64::INFINITY);
        }
        let bar = s / j.cbrt();
        let mut w = T::lit(0.5) * self.kappa * (j - T::one()).powi(2);
        for p in 0..3 {
            if self.mu[p] != T::zero() {
                let (_, sum) = powers(&bar, self.alpha[p]);
                w += self.mu[p] / self.alpha[p] * (sum - T::lit(3.0));
            }
        }
        w
    }
    fn dpsi(&self, s: &Vec3<T>) -> Vec3<T> {
        let j = s.product();
        if !(j > T::zero()) {
            return Vec3::repeat(T::lit(f64::NAN));
        }
        let bar = s / j.cbrt();
        let third = T::lit(1.0 / 3.0);
        let mut g = Vec3::from_fn(|k, _| self.kappa * (j - T::one()) * j / s[k]);
        for p in 0..3 {
            if self.mu[p] != T::zero() {
                let (v, sum) = powers(&bar, self.alpha[p]);
                for k in 0..3 {
                    g[k] += self.mu[p] * (v[k] - sum * third) / s[k];
                }
            }
        }
        g
    }
    fn d2psi(&self, s: &Vec3<T>) -> Mat3<T> {
        let j = s.product();
        if !(j > T::zero()) {
            return Mat3::repeat(T::lit(f64::NAN));
        }
        let bar = s / j.cbrt();
        let third = T::lit(1.0 / 3.0);
        let mut h = Mat3::from_fn(|k, l| {
            let kl = s[k] * s[l];
            if k == l {
                self.kappa * j * j / kl
            } else {
                self.kappa * (T::lit(2.0) * j * j - j) / kl
            }
        });
        for p in 0..3 {
            if self.mu[p] == T::zero() {
                continue;
            }
            let (v, sum) = powers(&bar, self.alpha[p]);
            let (mu, a) = (self.mu[p], self.alpha[p]);
            for k in 0..3 {
                for l in 0..3 {
                    let d = if k == l { T::one() } else { T::zero() };
                    let dev_l = v[l] - sum * third;
                    let dev_k = v[k] - sum * third;
                    h[(k, l)] +=
                        mu * (a * (v[k] * (d - third) - dev_l * third) - d * dev_k) / (s[k] * s[l]);
                }
            }
        }
        h
    }
}

impl<T: Real> Material<T> for Ogden<T> {
    fn energy_density(&self, f: &Mat3<T>) -> T {
        isotropic::energy_density(self, f)
    }
    fn first_piola(&self, f: &Mat3<T>) -> Mat3<T> {
        isotropic::first_piola(self, f)
    }
    fn first_piola_differential(&self, f: &Mat3<T>, df: &Mat3<T>) -> Mat3<T> {
        isotropic::first_piola_differential(self, f, df)
    }
    fn p_wave_modulus(&self) -> T {
        self.kappa + T::lit(4.0 / 3.0) * self.shear_modulus()
    }
}

impl Ogden<f64> {
    /// ∂(∂ψ/∂σ)/∂θ at the stretches `s` for θ in [`PARAMS`] order (μ₁, α₁, μ₂, α₂, μ₃,
    /// α₃, κ): the parameter sensitivity of the principal nominal stresses, for the
    /// analytic Jacobian of `deform fit`.
    pub fn stress_sensitivity(&self, s: &Vec3<f64>) -> Vec<Vec3<f64>> {
        let j = s.product();
        let bar = s / j.cbrt();
        let mut out = Vec::with_capacity(7);
        for p in 0..3 {
            let a = self.alpha[p];
            if a == 0.0 {
                // An unused term: the limit α → 0 of ∂/∂μ is 0 (λ̄^α − S/3 → 0).
                out.push(Vec3::zeros());
                out.push(Vec3::zeros());
                continue;
            }
            let (v, sum) = powers(&bar, a);
            let lb = bar.map(f64::ln);
            // ∂(λ̄ₖ^α)/∂α = λ̄ₖ^α ln λ̄ₖ.
            let dsum: f64 = (0..3).map(|i| v[i] * lb[i]).sum();
            out.push(Vec3::from_fn(|k, _| (v[k] - sum / 3.0) / s[k]));
            out.push(Vec3::from_fn(|k, _| {
                self.mu[p] * (v[k] * lb[k] - dsum / 3.0) / s[k]
            }));
        }
        out.push(Vec3::from_fn(|k, _| (j - 1.0) * j / s[k]));
        out
    }
}

const fn any_real(name: &'static str, unit: &'static str, doc: &'static str) -> ParamSpec {
    ParamSpec::positive(name, unit, doc).with_min(f64::NEG_INFINITY, false)
}

/// The parameters, in the order of ψ.
pub const PARAMS: [ParamSpec; 7] = [
    any_real("mu1", "Pa", "modulus μ₁ of the first term"),
    any_real("alpha1", "1", "exponent α₁ of the first term (≠ 0)"),
    any_real("mu2", "Pa", "modulus μ₂ of the second term (0: unused)").with_default(0.0),
    any_real("alpha2", "1", "exponent α₂ of the second term").with_default(0.0),
    any_real("mu3", "Pa", "modulus μ₃ of the third term (0: unused)").with_default(0.0),
    any_real("alpha3", "1", "exponent α₃ of the third term").with_default(0.0),
    ParamSpec::positive("kappa", "Pa", "bulk modulus κ of the penalty κ/2 (J − 1)²"),
];

/// Description for the registry.
pub fn info() -> MaterialInfo {
    super::info_own(
        NAME,
        "compressible Ogden rubber, up to three terms, in isochoric stretches",
        "Σₚ μₚ/αₚ (λ̄₁^αₚ + λ̄₂^αₚ + λ̄₃^αₚ − 3) + κ/2 (J − 1)², λ̄ᵢ = J^(−1/3) σᵢ",
        "Ogden 1972, Proc. R. Soc. Lond. A 326:565, eq. 5",
        &PARAMS,
    )
}

/// The law from a table (the parameters of [`PARAMS`]; the rest is left in `p`).
pub fn from_params<T: Real>(p: &mut Params) -> Result<Ogden<T>, MaterialError> {
    let v: Vec<f64> = PARAMS
        .iter()
        .map(|s| p.take_spec(NAME, s))
        .collect::<Result<_, _>>()?;
    for t in 0..3 {
        if v[2 * t] != 0.0 && v[2 * t + 1] == 0.0 {
            return Err(MaterialError::OutOfRange {
                param: PARAMS[2 * t + 1].name.into(),
                value: 0.0,
                allowed: format!("≠ 0 when {} ≠ 0", PARAMS[2 * t].name),
            });
        }
    }
    let law = Ogden {
        mu: [T::lit(v[0]), T::lit(v[2]), T::lit(v[4])],
        alpha: [T::lit(v[1]), T::lit(v[3]), T::lit(v[5])],
        kappa: T::lit(v[6]),
    };
    let mu0 = 0.5 * (v[0] * v[1] + v[2] * v[3] + v[4] * v[5]);
    if !(mu0 > 0.0) {
        return Err(MaterialError::OutOfRange {
            param: "mu1".into(),
            value: v[0],
            allowed: format!("½ Σ μₚ αₚ > 0 (positive shear modulus; it is {mu0})"),
        });
    }
    Ok(law)
}

/// Registry constructor.
pub fn create<T: Real>(mut p: Params) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let law = from_params::<T>(&mut p)?;
    let mu0 = law.shear_modulus().to_f64();
    let names: Vec<&str> = PARAMS.iter().map(|s| s.name).collect();
    crate::plastic::compose_own(NAME, law, mu0, p, &names)
}
