//! Rotation-variant singular value decomposition of 3×3 matrices.
//!
//! `A = U diag(σ) Vᵀ` with `U`, `V` proper rotations (det = +1) and
//! `σ1 ≥ σ2 ≥ |σ3|`; the sign of `det A` is carried by `σ3`, so an inverted
//! deformation gradient (J < 0) has exactly one negative singular value, the
//! smallest. This is the form of Irving, Teran & Fedkiw 2004, "Invertible finite
//! elements for robust simulation of large deformation", §5, which gives inverted
//! elements a restoring force.
//!
//! Method: one-sided (Hestenes) Jacobi orthogonalises the columns of `A V`, the
//! columns are sorted by length, `V` is made proper, and a Givens QR of `A V`
//! yields `U` as a product of rotations with the diagonal of `R` as `σ`. Givens
//! rotations leave `r11, r22 ≥ 0`, so only `σ3` can be negative.

use super::{Mat3, Real, Vec3};

/// Result of [`svd3`]: `A = u * diag(sigma) * v^T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Svd3<T: Real> {
    /// Left rotation (det = +1).
    pub u: Mat3<T>,
    /// Singular values, `σ1 ≥ σ2 ≥ |σ3|`; `σ3 < 0` exactly when `det A < 0`.
    pub sigma: Vec3<T>,
    /// Right rotation (det = +1).
    pub v: Mat3<T>,
}

impl<T: Real> Svd3<T> {
    /// Recomposes `U diag(σ) Vᵀ`.
    pub fn recompose(&self) -> Mat3<T> {
        self.u * Mat3::from_diagonal(&self.sigma) * self.v.transpose()
    }

    /// The rotation of the polar decomposition `A = R S`: `R = U Vᵀ`.
    pub fn rotation(&self) -> Mat3<T> {
        self.u * self.v.transpose()
    }
}

/// Rotates columns `p` and `q` of `m` by the Givens pair `(c, s)`:
/// `m_p ← c m_p − s m_q`, `m_q ← s m_p + c m_q`.
#[inline(always)]
fn rotate_columns<T: Real>(m: &mut Mat3<T>, p: usize, q: usize, c: T, s: T) {
    for r in 0..3 {
        let a = m[(r, p)];
        let b = m[(r, q)];
        m[(r, p)] = c * a - s * b;
        m[(r, q)] = s * a + c * b;
    }
}

/// Computes the rotation-variant SVD of `a`. Never panics; non-finite input gives
/// non-finite output.
pub fn svd3<T: Real>(a: &Mat3<T>) -> Svd3<T> {
    let mut w = *a;
    let mut v = Mat3::<T>::identity();
    let tol = T::eps() * T::lit(4.0);
    // One-sided Jacobi: make the columns of W = A V mutually orthogonal.
    for _sweep in 0..12 {
        let mut rotated = false;
        for &(p, q) in &[(0usize, 1usize), (0, 2), (1, 2)] {
            let alpha = w.column(p).norm_squared();
            let beta = w.column(q).norm_squared();
            let gamma = w.column(p).dot(&w.column(q));
            if gamma == T::zero() || gamma.abs() <= tol * (alpha * beta).sqrt() {
                continue;
            }
            rotated = true;
            let zeta = (beta - alpha) / (T::lit(2.0) * gamma);
            let t = zeta.signum() / (zeta.abs() + (T::one() + zeta * zeta).sqrt());
            let t = if zeta == T::zero() { T::one() } else { t };
            let c = T::one() / (T::one() + t * t).sqrt();
            let s = c * t;
            rotate_columns(&mut w, p, q, c, s);
            rotate_columns(&mut v, p, q, c, s);
        }
        if !rotated {
            break;
        }
    }
    // Sort columns by decreasing length.
    let mut norms = [
        w.column(0).norm_squared(),
        w.column(1).norm_squared(),
        w.column(2).norm_squared(),
    ];
    for (i, j) in [(0usize, 1usize), (0, 2), (1, 2)] {
        if norms[j] > norms[i] {
            norms.swap(i, j);
            w.swap_columns(i, j);
            v.swap_columns(i, j);
        }
    }
    // Make V a proper rotation; the flip moves into W and then into σ3's sign.
    if v.determinant() < T::zero() {
        for r in 0..3 {
            v[(r, 2)] = -v[(r, 2)];
            w[(r, 2)] = -w[(r, 2)];
        }
    }
    // Givens QR of W: W = U R, R diagonal up to round-off.
    let mut u = Mat3::<T>::identity();
    for &(j, i, col) in &[(0usize, 1usize, 0usize), (0, 2, 0), (1, 2, 1)] {
        let x = w[(j, col)];
        let y = w[(i, col)];
        let r = (x * x + y * y).sqrt();
        if r == T::zero() {
            continue;
        }
        let c = x / r;
        let s = y / r;
        // Rows: w_j ← c w_j + s w_i, w_i ← −s w_j + c w_i.
        for k in 0..3 {
            let wj = w[(j, k)];
            let wi = w[(i, k)];
            w[(j, k)] = c * wj + s * wi;
            w[(i, k)] = -s * wj + c * wi;
        }
        // U ← U Gᵀ: columns u_j ← c u_j + s u_i, u_i ← −s u_j + c u_i.
        rotate_columns(&mut u, j, i, c, -s);
    }
    Svd3 {
        u,
        sigma: Vec3::new(w[(0, 0)], w[(1, 1)], w[(2, 2)]),
        v,
    }
}

/// The rotation R of the polar decomposition A = R S (S symmetric positive definite)
/// for `det A > 0`, by Newton's iteration X ← ½ (X + X⁻ᵀ) (Higham 1986, "Computing the
/// polar decomposition — with applications", §3), which converges quadratically and
/// costs one 3×3 cofactor matrix per iteration. For det A ≤ 0, a nearly singular A, or
/// no convergence within 12 iterations it returns the rotation-variant SVD's U Vᵀ
/// ([`svd3`]), so the result is always the same rotation as `svd3(a).rotation()` up
/// to round-off.
pub fn polar_rotation<T: Real>(a: &Mat3<T>) -> Mat3<T> {
    let scale = max_abs(a);
    let det_a = a.determinant();
    let well_conditioned = scale > T::zero() && det_a > T::lit(1e-3) * scale * scale * scale;
    if !well_conditioned {
        return svd3(a).rotation();
    }
    let stop = (T::eps() * T::lit(16.0)).sqrt();
    let mut x = *a / scale;
    for _ in 0..12 {
        let c = cofactor(&x);
        let det = x[(0, 0)] * c[(0, 0)] + x[(0, 1)] * c[(0, 1)] + x[(0, 2)] * c[(0, 2)];
        let positive = det > T::zero();
        if !positive {
            break;
        }
        let next = (x + c / det) * T::lit(0.5);
        let delta = max_abs(&(next - x));
        x = next;
        // Quadratic convergence: the error of `next` is of order δ², so δ ≤ √tol
        // means `next` is converged to round-off.
        if delta <= stop {
            return x;
        }
    }
    svd3(a).rotation()
}

/// Largest absolute entry (NaN-blind, as a plain comparison loop: nalgebra's generic
/// `abs().max()` costs several times more in the polar iteration's inner loop).
#[inline(always)]
fn max_abs<T: Real>(a: &Mat3<T>) -> T {
    let mut m = T::zero();
    for &x in a.iter() {
        let x = x.abs();
        if x > m {
            m = x;
        }
    }
    m
}

/// Cofactor matrix cof X = det(X) X⁻ᵀ (defined for singular X too).
#[inline(always)]
pub fn cofactor<T: Real>(f: &Mat3<T>) -> Mat3<T> {
    Mat3::new(
        f[(1, 1)] * f[(2, 2)] - f[(1, 2)] * f[(2, 1)],
        f[(1, 2)] * f[(2, 0)] - f[(1, 0)] * f[(2, 2)],
        f[(1, 0)] * f[(2, 1)] - f[(1, 1)] * f[(2, 0)],
        f[(0, 2)] * f[(2, 1)] - f[(0, 1)] * f[(2, 2)],
        f[(0, 0)] * f[(2, 2)] - f[(0, 2)] * f[(2, 0)],
        f[(0, 1)] * f[(2, 0)] - f[(0, 0)] * f[(2, 1)],
        f[(0, 1)] * f[(1, 2)] - f[(0, 2)] * f[(1, 1)],
        f[(0, 2)] * f[(1, 0)] - f[(0, 0)] * f[(1, 2)],
        f[(0, 0)] * f[(1, 1)] - f[(0, 1)] * f[(1, 0)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rand_mat(seed: &mut u64, scale: f64) -> Mat3<f64> {
        Mat3::from_fn(|_, _| {
            *seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * scale
        })
    }

    fn check(a: &Mat3<f64>) {
        let s = svd3(a);
        let scale = a.norm().max(1e-300);
        assert!((s.recompose() - a).norm() <= 1e-13 * scale, "recompose {a}");
        assert!((s.u.determinant() - 1.0).abs() < 1e-12);
        assert!((s.v.determinant() - 1.0).abs() < 1e-12);
        assert!((s.u.transpose() * s.u - Mat3::identity()).norm() < 1e-12);
        assert!((s.v.transpose() * s.v - Mat3::identity()).norm() < 1e-12);
        assert!(s.sigma[0] >= s.sigma[1] - 1e-14 * scale);
        assert!(s.sigma[1] >= s.sigma[2].abs() - 1e-14 * scale);
        assert!(s.sigma[0] >= 0.0 && s.sigma[1] >= 0.0);
        let det = a.determinant();
        if det.abs() > 1e-10 * scale.powi(3) {
            assert_eq!(det < 0.0, s.sigma[2] < 0.0, "sign of σ3 for {a}");
        }
    }

    #[test]
    fn random_matrices_decompose() {
        let mut seed = 7;
        for _ in 0..2000 {
            check(&rand_mat(&mut seed, 2.0));
        }
    }

    #[test]
    fn degenerate_and_special_matrices() {
        check(&Mat3::identity());
        check(&Mat3::zeros());
        check(&-Mat3::<f64>::identity());
        check(&Mat3::from_diagonal(&Vec3::new(1.0, -1.0, 1.0)));
        check(&Mat3::from_diagonal(&Vec3::new(1e3, 1e-3, 1.0)));
        check(&Mat3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 1.0, 1.0, 1.0)); // rank 2
        check(&Mat3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 3.0, 6.0, 9.0)); // rank 1
        let s = svd3(&Mat3::from_diagonal(&Vec3::new(2.0, 3.0, -0.5)));
        assert!((s.sigma - Vec3::new(3.0, 2.0, -0.5)).norm() < 1e-14);
    }

    #[test]
    fn f32_agrees_with_f64() {
        let mut seed = 11;
        for _ in 0..200 {
            let a = rand_mat(&mut seed, 2.0);
            let s64 = svd3(&a);
            let s32 = svd3(&a.map(|x| x as f32));
            assert!((s32.sigma.map(|x| x as f64) - s64.sigma).norm() < 1e-5 * a.norm());
        }
    }

    #[test]
    fn polar_rotation_matches_the_svd() {
        let mut seed = 5;
        for k in 0..3000 {
            // near-rotations, strong stretches, inverted and singular ones
            let scale = [0.05, 0.5, 2.0][k % 3];
            let a = Mat3::identity() + rand_mat(&mut seed, scale);
            let r = polar_rotation(&a);
            let r_svd = svd3(&a).rotation();
            assert!((r - r_svd).norm() < 1e-10, "{a}: {r} vs {r_svd}");
            assert!((r.transpose() * r - Mat3::identity()).norm() < 1e-12);
            let r32 = polar_rotation(&a.map(|x| x as f32));
            assert!((r32.map(|x| x as f64) - r_svd).norm() < 2e-4, "f32 at {a}");
        }
        assert_eq!(polar_rotation(&Mat3::<f64>::identity()), Mat3::identity());
        let r = polar_rotation(&Mat3::<f64>::zeros());
        assert!(r.iter().all(|x| x.is_finite()));
    }
}
