//! Fixed corotated elasticity (Stomakhin, Howes, Schroeder & Teran 2012, "Energetically
//! consistent invertible elasticity", eq. 2):
//!
//! Ψ = μ ‖F − R‖² + λ/2 (J − 1)², P = 2μ (F − R) + λ (J − 1) J F⁻ᵀ,
//!
//! with R the rotation of the polar decomposition taken from the rotation-variant SVD,
//! and J F⁻ᵀ = cof F, which stays finite for J ≤ 0: the law is invertible.

use std::sync::Arc;

use deform_core::material::{isotropic, lame_from_params, MaterialError, MaterialInfo, Params};
use deform_core::math::{polar_rotation, svd3, Mat3, Real, Vec3};
use deform_core::Material;

/// Name users type.
pub const NAME: &str = "fixed-corotated";

/// Fixed corotated law with Lamé parameters μ, λ (Pa).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedCorotated<T> {
    /// Shear modulus μ, Pa.
    pub mu: T,
    /// First Lamé parameter λ, Pa.
    pub lambda: T,
}

impl<T: Real> FixedCorotated<T> {
    /// From Lamé parameters.
    pub fn new(mu: f64, lambda: f64) -> Self {
        Self {
            mu: T::lit(mu),
            lambda: T::lit(lambda),
        }
    }
}

/// Cofactor matrix cof F = J F⁻ᵀ, from core's math module.
pub use deform_core::math::cofactor;

impl<T: Real> isotropic::PrincipalEnergy<T> for FixedCorotated<T> {
    fn psi(&self, s: &Vec3<T>) -> T {
        let j = s.product();
        self.mu * (s - Vec3::repeat(T::one())).norm_squared()
            + T::lit(0.5) * self.lambda * (j - T::one()).powi(2)
    }
    fn dpsi(&self, s: &Vec3<T>) -> Vec3<T> {
        let j1 = s.product() - T::one();
        let two_mu = T::lit(2.0) * self.mu;
        Vec3::new(
            two_mu * (s[0] - T::one()) + self.lambda * j1 * s[1] * s[2],
            two_mu * (s[1] - T::one()) + self.lambda * j1 * s[0] * s[2],
            two_mu * (s[2] - T::one()) + self.lambda * j1 * s[0] * s[1],
        )
    }
    fn d2psi(&self, s: &Vec3<T>) -> Mat3<T> {
        let j1 = s.product() - T::one();
        let c = [s[1] * s[2], s[0] * s[2], s[0] * s[1]];
        Mat3::from_fn(|a, b| {
            let mut v = self.lambda * c[a] * c[b];
            if a == b {
                v += T::lit(2.0) * self.mu;
            } else {
                v += self.lambda * j1 * s[3 - a - b];
            }
            v
        })
    }
    fn dpsi_quotient(&self, s: &Vec3<T>, _g: &Vec3<T>, _h: &Mat3<T>, i: usize, j: usize) -> T {
        // (ψ_i − ψ_j)/(σ_i − σ_j) = 2μ − λ (J − 1) σ_k, exactly.
        T::lit(2.0) * self.mu - self.lambda * (s.product() - T::one()) * s[3 - i - j]
    }
}

impl<T: Real> Material<T> for FixedCorotated<T> {
    fn energy_density(&self, f: &Mat3<T>) -> T {
        isotropic::energy_density(self, f)
    }
    fn first_piola(&self, f: &Mat3<T>) -> Mat3<T> {
        let r = svd3(f).rotation();
        let j = f.determinant();
        (f - r) * (T::lit(2.0) * self.mu) + cofactor(f) * (self.lambda * (j - T::one()))
    }
    fn first_piola_differential(&self, f: &Mat3<T>, df: &Mat3<T>) -> Mat3<T> {
        isotropic::first_piola_differential(self, f, df)
    }
    fn p_wave_modulus(&self) -> T {
        self.lambda + T::lit(2.0) * self.mu
    }
    fn invertible(&self) -> bool {
        true
    }
    /// Ψ = μ ‖F − R‖² + λ/2 (J − 1)² with R from the Newton polar iteration (the SVD
    /// for J ≤ 0): the same value as the principal form μ Σ (σᵢ − 1)² + …, without an
    /// SVD per particle (the solvers' energy diagnostics call this every step).
    fn energy_density_batch(&self, f: &[Mat3<T>], out: &mut [T]) {
        debug_assert_eq!(f.len(), out.len());
        let half = T::lit(0.5);
        for (o, fi) in out.iter_mut().zip(f) {
            let r = polar_rotation(fi);
            let j = fi.determinant() - T::one();
            *o = self.mu * (fi - r).norm_squared() + half * self.lambda * j * j;
        }
    }
    /// τ = 2μ (F − R) Fᵀ + λ J (J − 1) I, with R from the Newton polar iteration
    /// ([`polar_rotation`], the SVD for J ≤ 0).
    fn kirchhoff_batch(&self, f: &[Mat3<T>], out: &mut [Mat3<T>]) {
        debug_assert_eq!(f.len(), out.len());
        let two_mu = T::lit(2.0) * self.mu;
        for (o, fi) in out.iter_mut().zip(f) {
            let r = polar_rotation(fi);
            let j = fi.determinant();
            let mut tau = (fi - r) * fi.transpose() * two_mu;
            let vol = self.lambda * j * (j - T::one());
            tau[(0, 0)] += vol;
            tau[(1, 1)] += vol;
            tau[(2, 2)] += vol;
            *o = tau;
        }
    }
    /// Both of the above with one polar decomposition per particle (the same
    /// arithmetic, so the same bits, particle by particle).
    fn kirchhoff_energy_batch(&self, f: &[Mat3<T>], tau: &mut [Mat3<T>], psi: &mut [T]) -> bool {
        debug_assert_eq!(f.len(), tau.len());
        debug_assert_eq!(f.len(), psi.len());
        let two_mu = T::lit(2.0) * self.mu;
        let half = T::lit(0.5);
        for ((t, e), fi) in tau.iter_mut().zip(psi.iter_mut()).zip(f) {
            let r = polar_rotation(fi);
            let j = fi.determinant();
            let mut s = (fi - r) * fi.transpose() * two_mu;
            let vol = self.lambda * j * (j - T::one());
            s[(0, 0)] += vol;
            s[(1, 1)] += vol;
            s[(2, 2)] += vol;
            *t = s;
            let jm1 = j - T::one();
            *e = self.mu * (fi - r).norm_squared() + half * self.lambda * jm1 * jm1;
        }
        true
    }
}

/// Description for the registry.
pub fn info() -> MaterialInfo {
    super::info(
        NAME,
        "fixed corotated elasticity, invertible (the MPM workhorse)",
        "μ ‖F − R‖² + λ/2 (J − 1)²",
        "Stomakhin et al. 2012, Energetically consistent invertible elasticity, eq. 2",
        &[],
    )
}

/// Registry constructor.
pub fn create<T: Real>(mut p: Params) -> Result<Arc<dyn Material<T>>, MaterialError> {
    let (mu, lambda) = lame_from_params(NAME, &mut p)?;
    crate::plastic::compose(
        NAME,
        FixedCorotated::<T>::new(mu, lambda),
        mu,
        lambda,
        p,
        &[],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use deform_core::material::conformance::Rng;

    /// The polar-based batched Ψ equals the principal-stretch Ψ, inverted F included.
    #[test]
    fn batched_energy_equals_the_principal_form() {
        let law = FixedCorotated::<f64>::new(3.0e4, 5.0e4);
        let mut rng = Rng::new(17);
        let fs: Vec<Mat3<f64>> = (0..2000)
            .map(|k| {
                let s = if k % 5 == 0 { -0.4 } else { 1.0 };
                rng.rotation()
                    * (Mat3::identity() * s + Mat3::from_fn(|_, _| rng.uniform(-0.6, 0.6)))
            })
            .collect();
        let mut psi = vec![0.0; fs.len()];
        law.energy_density_batch(&fs, &mut psi);
        for (f, p) in fs.iter().zip(&psi) {
            let want = law.energy_density(f);
            assert!(
                (p - want).abs() <= 1e-10 * want.abs().max(1.0),
                "{f}: {p} vs {want}"
            );
        }
    }

    /// The fused τ and Ψ are bit for bit the separate batched calls, whatever the batch
    /// boundaries (f64 and f32, inverted F included).
    #[test]
    fn fused_stress_and_energy_are_the_separate_calls_bit_for_bit() {
        fn check<T: Real>() {
            let law = FixedCorotated::<T>::new(3.0e4, 5.0e4);
            let mut rng = Rng::new(23);
            let fs: Vec<Mat3<T>> = (0..997)
                .map(|k| {
                    let s = if k % 5 == 0 { -0.4 } else { 1.0 };
                    let f = rng.rotation()
                        * (Mat3::identity() * s + Mat3::from_fn(|_, _| rng.uniform(-0.6, 0.6)));
                    f.map(T::lit)
                })
                .collect();
            let mut tau = vec![Mat3::zeros(); fs.len()];
            let mut psi = vec![T::zero(); fs.len()];
            law.kirchhoff_batch(&fs, &mut tau);
            law.energy_density_batch(&fs, &mut psi);
            assert!(law.kirchhoff_energy_batch(&[], &mut [], &mut []));
            for batch in [1, 7, 32, 64, 997] {
                let mut tau2 = vec![Mat3::zeros(); fs.len()];
                let mut psi2 = vec![T::zero(); fs.len()];
                for ((f, t), p) in fs
                    .chunks(batch)
                    .zip(tau2.chunks_mut(batch))
                    .zip(psi2.chunks_mut(batch))
                {
                    assert!(law.kirchhoff_energy_batch(f, t, p));
                }
                let bits = |m: &Mat3<T>| m.iter().map(|x| x.to_f64().to_bits()).collect::<Vec<_>>();
                for k in 0..fs.len() {
                    assert_eq!(
                        bits(&tau[k]),
                        bits(&tau2[k]),
                        "τ of particle {k}, batch {batch}"
                    );
                    assert_eq!(
                        psi[k].to_f64().to_bits(),
                        psi2[k].to_f64().to_bits(),
                        "Ψ of particle {k}, batch {batch}"
                    );
                }
            }
        }
        check::<f64>();
        check::<f32>();
    }
}
