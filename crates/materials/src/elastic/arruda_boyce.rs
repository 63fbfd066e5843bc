//! Compressible Arruda–Boyce rubber (Arruda & Boyce 1993, "A three-dimensional
//! constitutive model for the large stretch behavior of rubber elastic materials",
//! J. Mech. Phys. Solids 41:389), the eight-chain model in its usual five-term series of
//! the inverse Langevin function, with a volumetric penalty:
//!
//! ψ = μ Σᵢ₌₁⁵ Cᵢ / λm^(2i−2) (Ī1ⁱ − 3ⁱ) + κ/2 (J − 1)²,
//! C = (1/2, 1/20, 11/1050, 19/7000, 519/673750).
//!
//! λm is the locking stretch of a chain; λm → ∞ is Neo-Hookean. The reference shear
//! modulus is μ₀ = μ (1 + 3/(5λm²) + 99/(175λm⁴) + 513/(875λm⁶) + 42039/(67375λm⁸)),
//! the P-wave modulus κ + 4μ₀/3. P and dP from [`deform_core::material::invariants`].
//! Parameters `mu` (Pa), `lambda_m` (> 1, dimensionless), `kappa` (Pa). Not invertible:
//! ψ = +∞ and P = NaN for J ≤ 0.

use std::sync::Arc;

use deform_core::material::invariants::{quadratic_volumetric, InvariantEnergy, Isochoric};
use deform_core::material::{isotropic, MaterialError, MaterialInfo, ParamSpec, Params};
use deform_core::math::{Mat3, Real, Vec3};
use deform_core::Material;

/// Name users type.
pub const NAME: &str = "arruda-boyce";

/// Coefficients Cᵢ of the series.
const C: [f64; 5] = [0.5, 0.05, 11.0 / 1050.0, 19.0 / 7000.0, 519.0 / 673750.0];

/// Arruda–Boyce law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArrudaBoyce<T> {
    /// Modulus μ, Pa.
    pub mu: T,
    /// Locking stretch λm, dimensionless.
    pub lambda_m: T,
    /// Bulk modulus κ, Pa.
    pub kappa: T,
}

impl<T: Real> ArrudaBoyce<T> {
    /// (W, W₁, W₁₁) at Ī1.
    fn series(&self, i1: T) -> (T, T, T) {
        let inv = T::one() / (self.lambda_m * self.lambda_m);
        let (mut w, mut w1, mut w11) = (T::zero(), T::zero(), T::zero());
        let mut scale = self.mu; // μ / λm^(2i−2)
        for (i, c) in C.iter().enumerate() {
            let n = (i + 1) as i32;
            let c = T::lit(*c) * scale;
            w += c * (i1.powi(n) - T::lit(3f64.powi(n)));
            w1 += c * T::lit(n as f64) * i1.powi(n - 1);
            if n >= 2 {
                w11 += c * T::lit((n * (n - 1)) as f64) * i1.powi(n - 2);
            }
            scale *= inv;
        }
        (w, w1, w11)
    }

    /// Reference shear modulus μ₀ = 2 W₁(3), Pa.
    pub fn shear_modulus(&self) -> T {
        T::lit(2.0) * self.series(T::lit(3.0)).1
    }
}

impl<T: Real> InvariantEnergy<T> for ArrudaBoyce<T> {
    fn isochoric(&self, i1: T, _i2: T) -> (T, [T; 2], [[T; 2]; 2]) {
        let (w, w1, w11) = self.series(i1);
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

impl<T: Real> Material<T> for ArrudaBoyce<T> {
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
        self.kappa + T::lit(4.0 / 3.0) * self.shear_modulus()
    }
}

impl ArrudaBoyce<f64> {
    /// ∂(∂ψ/∂σ)/∂θ at the stretches `s` for θ in [`PARAMS`] order (μ, λm, κ).
    pub fn stress_sensitivity(&self, s: &Vec3<f64>) -> Vec<Vec3<f64>> {
        let (i1b, g1, gj) = super::first_invariant_gradient(s);
        let (_, w1, _) = self.series(i1b);
        // ∂W₁/∂λm = μ Σ i Cᵢ Ī1^(i−1) · (2 − 2i) λm^(1−2i).
        let dw1: f64 = C
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let n = (i + 1) as i32;
                self.mu
                    * c
                    * n as f64
                    * i1b.powi(n - 1)
                    * (2 - 2 * n) as f64
                    * self.lambda_m.powi(1 - 2 * n)
            })
            .sum();
        let j = s.product();
        vec![g1 * (w1 / self.mu), g1 * dw1, gj * (j - 1.0)]
    }
}

/// The parameters.
pub const PARAMS: [ParamSpec; 3] = [
    ParamSpec::positive("mu", "Pa", "modulus μ (the shear modulus as λm → ∞)"),
    ParamSpec::positive("lambda_m", "1", "locking stretch λm of a chain (> 1)")
        .with_min(1.0, false),
    ParamSpec::positive("kappa", "Pa", "bulk modulus κ of the penalty κ/2 (J − 1)²"),
];

/// Description for the registry.
pub fn info() -> MaterialInfo {
    super::info_own(
        NAME,
        "compressible Arruda–Boyce eight-chain rubber (five-term inverse Langevin series)",
        "μ Σᵢ₌₁⁵ Cᵢ λm^(2−2i) (Ī1ⁱ − 3ⁱ) + κ/2 (J − 1)², C = (1/2, 1/20, 11/1050, 19/7000, 519/673750)",
        "Arruda & Boyce 1993, J. Mech. Phys. Solids 41:389",
        &PARAMS,
    )
}

/// Registry constructor.
pub fn create<T: Real>(mut p: Params) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let v: Vec<f64> = PARAMS
        .iter()
        .map(|s| p.take_spec(NAME, s))
        .collect::<Result<_, _>>()?;
    let law = ArrudaBoyce {
        mu: T::lit(v[0]),
        lambda_m: T::lit(v[1]),
        kappa: T::lit(v[2]),
    };
    let mu0 = law.shear_modulus().to_f64();
    let names: Vec<&str> = PARAMS.iter().map(|s| s.name).collect();
    crate::plastic::compose_own(NAME, law, mu0, p, &names)
}
