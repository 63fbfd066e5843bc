//! Symmetric 3×3 matrices without an eigenvector solve: the eigenvalues in closed
//! form, and a matrix function g(A) = Q diag(g(λᵢ)) Qᵀ from the values g(λᵢ) alone, by
//! Newton's interpolation polynomial evaluated at A (the polynomial of degree ≤ 2 that
//! takes the values g(λᵢ) at the eigenvalues is g on the spectrum, so it *is* g(A)).
//!
//! Eigenvalues: the trigonometric closed form of the characteristic cubic (Smith 1961)
//! where they are well apart; near a double eigenvalue, where its angle loses half the
//! digits (which an interpolated matrix function would turn into first-order errors),
//! cyclic Jacobi rotations of the matrix itself without eigenvectors (Golub & Van
//! Loan, "Matrix Computations", §8.5), accurate to round-off at every spread.
//!
//! Interpolation: with λ₁ ≤ λ₂ ≤ λ₃, g(A) = g₁ I + g[λ₁, λ₂] (A − λ₁I) + g[λ₁, λ₂, λ₃]
//! (A − λ₁I)(A − λ₂I). The caller supplies the first divided differences, which it can
//! form without cancellation for close eigenvalues (e.g. with `exp_m1`/`ln_1p`); the
//! second one is formed here over λ₃ − λ₁ ≥ both gaps, and multiplies a matrix of norm
//! ≤ (λ₃ − λ₁)², so its cancellation never shows.

use super::{Mat3, Real};

/// Eigenvalues of the symmetric matrix `a` (only its upper triangle is read), in
/// ascending order: the trigonometric closed form (Smith 1961, "Eigenvalues of a
/// symmetric 3 × 3 matrix", CACM 4(4): 168) where the eigenvalues are well apart, and
/// cyclic Jacobi rotations ([`sym3_eigenvalues_jacobi`]) near a double eigenvalue,
/// where the closed form's angle loses half the digits. Accurate to ≈ 1e-13 ‖A‖.
pub fn sym3_eigenvalues<T: Real>(a: &Mat3<T>) -> [T; 3] {
    let three = T::lit(3.0);
    let q = (a[(0, 0)] + a[(1, 1)] + a[(2, 2)]) / three;
    let off = a[(0, 1)] * a[(0, 1)] + a[(0, 2)] * a[(0, 2)] + a[(1, 2)] * a[(1, 2)];
    let (d0, d1, d2) = (a[(0, 0)] - q, a[(1, 1)] - q, a[(2, 2)] - q);
    let p2 = d0 * d0 + d1 * d1 + d2 * d2 + T::lit(2.0) * off;
    if p2 == T::zero() {
        return [q; 3];
    }
    let p = (p2 / T::lit(6.0)).sqrt();
    // r = det((A − qI) / p) / 2 ∈ [−1, 1]; |r| = 1 at a double eigenvalue.
    let (b00, b11, b22) = (d0 / p, d1 / p, d2 / p);
    let (b01, b02, b12) = (a[(0, 1)] / p, a[(0, 2)] / p, a[(1, 2)] / p);
    let det = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02)
        + b02 * (b01 * b12 - b11 * b02);
    let r = det / T::lit(2.0);
    // dφ/dr = −1 / (3 √(1 − r²)): keep the closed form where that amplifies round-off
    // by less than ≈ 70.
    if r.abs() >= T::one() - T::lit(1e-4) || !r.is_finite() {
        return sym3_eigenvalues_jacobi(a);
    }
    let phi = r.acos() / three;
    let two_p = T::lit(2.0) * p;
    let largest = q + two_p * phi.cos();
    let smallest = q + two_p * (phi + T::lit(2.0 * std::f64::consts::PI / 3.0)).cos();
    [smallest, three * q - largest - smallest, largest]
}

/// Eigenvalues of the symmetric matrix `a` (upper triangle read), ascending, by cyclic
/// Jacobi rotations on the matrix alone (no eigenvectors are accumulated): accurate to
/// round-off relative to ‖A‖ at every spread.
pub fn sym3_eigenvalues_jacobi<T: Real>(a: &Mat3<T>) -> [T; 3] {
    let (mut d, mut o) = (
        [a[(0, 0)], a[(1, 1)], a[(2, 2)]],
        // o[k] is the entry off the diagonal opposite index k: (1,2), (0,2), (0,1).
        [a[(1, 2)], a[(0, 2)], a[(0, 1)]],
    );
    let eps = T::eps();
    for _sweep in 0..10 {
        let mut rotated = false;
        for (p, q, k) in [(0usize, 1usize, 2usize), (0, 2, 1), (1, 2, 0)] {
            let apq = o[k];
            if apq == T::zero() || apq.abs() <= eps * (d[p].abs() * d[q].abs()).sqrt() {
                continue;
            }
            rotated = true;
            let theta = (d[q] - d[p]) / (T::lit(2.0) * apq);
            let t = if theta == T::zero() {
                T::one()
            } else {
                theta.signum() / (theta.abs() + (theta * theta + T::one()).sqrt())
            };
            let c = T::one() / (t * t + T::one()).sqrt();
            let s = t * c;
            d[p] -= t * apq;
            d[q] += t * apq;
            o[k] = T::zero();
            // The one remaining index r: entries (r, p) and (r, q).
            let r = 3 - p - q;
            let (irp, irq) = (3 - r - p, 3 - r - q);
            let (arp, arq) = (o[irp], o[irq]);
            o[irp] = c * arp - s * arq;
            o[irq] = s * arp + c * arq;
        }
        if !rotated {
            break;
        }
    }
    let mut e = d;
    if e[1] < e[0] {
        e.swap(0, 1);
    }
    if e[2] < e[1] {
        e.swap(1, 2);
        if e[1] < e[0] {
            e.swap(0, 1);
        }
    }
    e
}

/// g(A) for the symmetric `a` with ascending eigenvalues `lambda` (from
/// [`sym3_eigenvalues`]), given g₁ = g(λ₁) and the first divided differences
/// `d12` = g[λ₁, λ₂] and `d23` = g[λ₂, λ₃] (see the module docs).
pub fn sym3_function<T: Real>(a: &Mat3<T>, lambda: &[T; 3], g1: T, d12: T, d23: T) -> Mat3<T> {
    let id = Mat3::<T>::identity();
    let a1 = a - id * lambda[0];
    let spread = lambda[2] - lambda[0];
    let mut m = id * g1 + a1 * d12;
    if spread > T::zero() {
        let d123 = (d23 - d12) / spread;
        let a2 = a - id * lambda[1];
        m += a1 * a2 * d123;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::svd3;
    use nalgebra::{Rotation3, Vector3};

    fn rotated(eig: [f64; 3], axis: [f64; 3]) -> Mat3<f64> {
        let q = Rotation3::new(Vector3::from(axis)).into_inner();
        q * Mat3::from_diagonal(&Vector3::from(eig)) * q.transpose()
    }

    #[test]
    fn eigenvalues_of_rotated_diagonals() {
        let cases = [
            [0.5, 1.0, 2.0],
            [1.0, 1.0, 1.0],
            [1.0, 1.0, 3.0],
            [0.2, 4.0, 4.0],
            [1.0 - 1e-9, 1.0, 1.0 + 1e-9],
            [1e-6, 1.0, 1e6],
            [-2.0, 0.5, 7.0],
        ];
        for eig in cases {
            for axis in [[0.0, 0.0, 0.0], [0.3, -1.2, 0.7], [2.0, 0.1, -0.4]] {
                let a = rotated(eig, axis);
                let got = sym3_eigenvalues(&a);
                let jac = sym3_eigenvalues_jacobi(&a);
                let scale = eig.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                for ((g, j), w) in got.iter().zip(&jac).zip(&eig) {
                    assert!((g - w).abs() <= 1e-13 * scale, "{eig:?} {axis:?}: {got:?}");
                    assert!((j - w).abs() <= 1e-14 * scale, "{eig:?} {axis:?}: {jac:?}");
                }
            }
        }
    }

    #[test]
    fn eigenvalues_match_the_svd_of_spd_matrices() {
        let mut s = 7u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..2000 {
            let f = Mat3::<f64>::from_fn(|i, j| if i == j { 1.0 } else { 0.0 } + rnd());
            let b = f * f.transpose();
            let got = sym3_eigenvalues(&b);
            let sigma = svd3(&f).sigma;
            let want = [
                sigma[2] * sigma[2],
                sigma[1] * sigma[1],
                sigma[0] * sigma[0],
            ];
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).abs() <= 1e-13 * want[2], "{got:?} vs {want:?}");
            }
        }
    }

    /// g(A) = A^p by the interpolation equals Q diag(λᵢ^p) Qᵀ, distinct, double and
    /// nearly equal eigenvalues alike.
    #[test]
    fn matrix_power_by_interpolation() {
        let p = -0.3;
        let dd = |a: f64, b: f64| {
            if a == b {
                p * a.powf(p - 1.0)
            } else {
                a.powf(p) * (p * ((b - a) / a).ln_1p()).exp_m1() / (b - a)
            }
        };
        for eig in [
            [0.5, 1.0, 2.0],
            [1.0, 1.0, 3.0],
            [0.2, 4.0, 4.0],
            [1.0, 1.0 + 1e-10, 1.0 + 2e-10],
            [0.9, 1.0, 1.0 + 1e-12],
        ] {
            for axis in [[0.0, 0.0, 0.0], [0.3, -1.2, 0.7]] {
                let a = rotated(eig, axis);
                let l = sym3_eigenvalues(&a);
                let m = sym3_function(&a, &l, l[0].powf(p), dd(l[0], l[1]), dd(l[1], l[2]));
                let want = rotated(eig.map(|x| x.powf(p)), axis);
                assert!((m - want).norm() <= 1e-13, "{eig:?}: {m} vs {want}");
            }
        }
    }
}
