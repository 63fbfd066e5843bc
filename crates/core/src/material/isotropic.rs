//! Isotropic laws written once in principal stretches.
//!
//! An isotropic energy is a symmetric function ψ(σ1, σ2, σ3) of the singular values
//! of F. With the rotation-variant SVD F = U diag(σ) Vᵀ ([`crate::math::svd3`]):
//!
//! * P = U diag(∂ψ/∂σ) Vᵀ;
//! * dP = U dP̂ Vᵀ with dF̂ = Uᵀ dF V and, in the principal frame,
//!   dP̂_ii = Σ_j ψ_ij dF̂_jj, and for each pair i ≠ j
//!   dP̂_ij = a dF̂_ij + b dF̂_ji, dP̂_ji = b dF̂_ij + a dF̂_ji, where
//!   a = ½ (s + t), b = ½ (s − t), s = (ψ_i − ψ_j)/(σ_i − σ_j), t = (ψ_i + ψ_j)/(σ_i + σ_j)
//!   (Teran, Sifakis, Irving & Fedkiw 2005, "Robust quasistatic finite elements and
//!   flesh simulation", §4–5). When σ_i ≈ σ_j the quotient s is replaced by its limit
//!   ψ_ii − ψ_ij; when σ_i + σ_j ≈ 0 the denominator of t is clamped away from zero.
//!
//! Because the SVD puts the sign of det F on σ3, a law written for σ > 0 that stays
//! finite for σ3 < 0 (fixed corotated, for instance) gives inverted states a restoring
//! force.

use crate::math::{svd3, Mat3, Real, Svd3, Vec3};

/// An isotropic energy in principal stretches.
pub trait PrincipalEnergy<T: Real> {
    /// ψ(σ), J/m³.
    fn psi(&self, s: &Vec3<T>) -> T;
    /// ∂ψ/∂σ_i, Pa.
    fn dpsi(&self, s: &Vec3<T>) -> Vec3<T>;
    /// ∂²ψ/∂σ_i∂σ_j (symmetric), Pa.
    fn d2psi(&self, s: &Vec3<T>) -> Mat3<T>;
    /// (ψ_i − ψ_j)/(σ_i − σ_j) for i ≠ j. The default divides when the stretches are
    /// apart and takes the limit ψ_ii − ψ_ij when they are close; override it with a
    /// closed form where one exists (it is more accurate near σ_i = σ_j).
    fn dpsi_quotient(&self, s: &Vec3<T>, dpsi: &Vec3<T>, d2psi: &Mat3<T>, i: usize, j: usize) -> T {
        let ds = s[i] - s[j];
        let scale = s[i].abs().max(s[j].abs()).max(T::one());
        if ds.abs() > T::eps().sqrt() * scale {
            (dpsi[i] - dpsi[j]) / ds
        } else {
            d2psi[(i, i)] - d2psi[(i, j)]
        }
    }
}

/// Ψ(F) of a principal-stretch law.
pub fn energy_density<T: Real, E: PrincipalEnergy<T> + ?Sized>(law: &E, f: &Mat3<T>) -> T {
    law.psi(&svd3(f).sigma)
}

/// P(F) of a principal-stretch law.
pub fn first_piola<T: Real, E: PrincipalEnergy<T> + ?Sized>(law: &E, f: &Mat3<T>) -> Mat3<T> {
    let d = svd3(f);
    first_piola_from_svd(law, &d)
}

/// P from a precomputed SVD.
pub fn first_piola_from_svd<T: Real, E: PrincipalEnergy<T> + ?Sized>(
    law: &E,
    d: &Svd3<T>,
) -> Mat3<T> {
    let g = law.dpsi(&d.sigma);
    d.u * Mat3::from_diagonal(&g) * d.v.transpose()
}

/// dP(F)[dF] of a principal-stretch law.
pub fn first_piola_differential<T: Real, E: PrincipalEnergy<T> + ?Sized>(
    law: &E,
    f: &Mat3<T>,
    df: &Mat3<T>,
) -> Mat3<T> {
    let d = svd3(f);
    let s = d.sigma;
    let g = law.dpsi(&s);
    let h = law.d2psi(&s);
    let dfh = d.u.transpose() * df * d.v;
    let mut dph = Mat3::zeros();
    for i in 0..3 {
        dph[(i, i)] = h[(i, 0)] * dfh[(0, 0)] + h[(i, 1)] * dfh[(1, 1)] + h[(i, 2)] * dfh[(2, 2)];
    }
    for &(i, j) in &[(0usize, 1usize), (0, 2), (1, 2)] {
        let sq = law.dpsi_quotient(&s, &g, &h, i, j);
        let sum = s[i] + s[j];
        let floor = T::eps().sqrt() * s[i].abs().max(s[j].abs()).max(T::one());
        let sum = if sum.abs() < floor {
            if sum < T::zero() {
                -floor
            } else {
                floor
            }
        } else {
            sum
        };
        let t = (g[i] + g[j]) / sum;
        let a = T::lit(0.5) * (sq + t);
        let b = T::lit(0.5) * (sq - t);
        dph[(i, j)] = a * dfh[(i, j)] + b * dfh[(j, i)];
        dph[(j, i)] = b * dfh[(i, j)] + a * dfh[(j, i)];
    }
    d.u * dph * d.v.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ψ = μ Σ (σ_i − 1)² + λ/2 (J − 1)²: fixed corotated, a law with a closed-form P
    /// (P = 2μ(F − R) + λ(J − 1) J F⁻ᵀ) to check the helper against.
    struct Corot {
        mu: f64,
        lambda: f64,
    }

    impl PrincipalEnergy<f64> for Corot {
        fn psi(&self, s: &Vec3<f64>) -> f64 {
            let j = s.product();
            self.mu * (s - Vec3::repeat(1.0)).norm_squared() + 0.5 * self.lambda * (j - 1.0).powi(2)
        }
        fn dpsi(&self, s: &Vec3<f64>) -> Vec3<f64> {
            let j = s.product();
            Vec3::new(
                2.0 * self.mu * (s[0] - 1.0) + self.lambda * (j - 1.0) * s[1] * s[2],
                2.0 * self.mu * (s[1] - 1.0) + self.lambda * (j - 1.0) * s[0] * s[2],
                2.0 * self.mu * (s[2] - 1.0) + self.lambda * (j - 1.0) * s[0] * s[1],
            )
        }
        fn d2psi(&self, s: &Vec3<f64>) -> Mat3<f64> {
            let j = s.product();
            let c = [s[1] * s[2], s[0] * s[2], s[0] * s[1]];
            Mat3::from_fn(|a, b| {
                let mut v = self.lambda * c[a] * c[b];
                if a == b {
                    v += 2.0 * self.mu;
                } else {
                    let k = 3 - a - b;
                    v += self.lambda * (j - 1.0) * s[k];
                }
                v
            })
        }
    }

    fn rand_f(seed: &mut u64) -> Mat3<f64> {
        Mat3::identity()
            + Mat3::from_fn(|_, _| {
                *seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1.2
            })
    }

    #[test]
    fn helper_matches_closed_form_and_finite_differences() {
        let law = Corot {
            mu: 3.0,
            lambda: 5.0,
        };
        let mut seed = 3;
        for _ in 0..300 {
            let f = rand_f(&mut seed);
            let p = first_piola(&law, &f);
            let r = svd3(&f).rotation();
            let j = f.determinant();
            let closed = 2.0 * law.mu * (f - r)
                + law.lambda * (j - 1.0) * j * f.try_inverse().unwrap().transpose();
            assert!(
                (p - closed).norm() < 1e-10 * closed.norm().max(1.0),
                "P at {f}"
            );
            let df = rand_f(&mut seed) - Mat3::identity();
            let h = 1e-6;
            let fd =
                (first_piola(&law, &(f + df * h)) - first_piola(&law, &(f - df * h))) / (2.0 * h);
            let dp = first_piola_differential(&law, &f, &df);
            assert!(
                (dp - fd).norm() < 1e-6 * fd.norm().max(1.0),
                "dP at {f}: {dp} vs {fd}"
            );
        }
    }

    #[test]
    fn differential_at_repeated_stretches() {
        let law = Corot {
            mu: 3.0,
            lambda: 5.0,
        };
        for f in [
            Mat3::identity(),
            Mat3::identity() * 1.3,
            Mat3::from_diagonal(&Vec3::new(1.2, 1.2, 0.7)),
        ] {
            let df = Mat3::new(0.3, -0.2, 0.1, 0.5, 0.2, -0.4, 0.1, 0.7, -0.3);
            let h = 1e-6;
            let fd =
                (first_piola(&law, &(f + df * h)) - first_piola(&law, &(f - df * h))) / (2.0 * h);
            let dp = first_piola_differential(&law, &f, &df);
            assert!(
                (dp - fd).norm() < 1e-6 * fd.norm().max(1.0),
                "dP at {f}: {dp} vs {fd}"
            );
        }
    }
}
