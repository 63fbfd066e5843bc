//! Isotropic laws written in the isochoric invariants, Ψ = W(Ī1, Ī2) + U(J)
//! (Mooney–Rivlin and its generalisations, Knowles, Yeoh, Gent…), turned into a
//! [`PrincipalEnergy`] so P and dP come from the principal-stretch helper.
//!
//! With principal stretches s = (σ1, σ2, σ3), J = σ1σ2σ3, I1 = Σ σk², I2 = Σ_{k<l} σk²σl²,
//! Ī1 = J^(−2/3) I1 and Ī2 = J^(−4/3) I2 (`docs/conventions.md`), the chain rule gives
//!
//! * ∂Ī1/∂σk = q g_k with q = J^(−2/3), g_k = 2σk − (2/3) I1/σk;
//! * ∂²Ī1/∂σk∂σl = q [ (4/9) I1/(σkσl) − (4/3)(σk/σl + σl/σk) + δkl (2 + (2/3) I1/σk²) ];
//! * ∂Ī2/∂σk = p (h_k − (4/3) I2/σk) with p = J^(−4/3), h_k = ∂I2/∂σk = 2σk (I1 − σk²);
//! * ∂²Ī2/∂σk∂σl = p [ h_kl − (4/3)(h_k/σl + h_l/σk) + (16/9) I2/(σkσl) + δkl (4/3) I2/σk² ],
//!   h_kk = 2(I1 − σk²), h_kl = 4σkσl (k ≠ l);
//! * ∂J/∂σk = J/σk, ∂²J/∂σk∂σl = σm (the third stretch) for k ≠ l, 0 for k = l;
//!
//! and ∂ψ/∂σ = W₁ ∇Ī1 + W₂ ∇Ī2 + U′ ∇J, ∇²ψ = Σ_ab W_ab ∇Īa ∇Ībᵀ + W₁ ∇²Ī1 + W₂ ∇²Ī2
//! + U″ ∇J ∇Jᵀ + U′ ∇²J.
//!
//! The formulas divide by the stretches: they hold for J > 0. Such laws are not
//! invertible; [`Isochoric`] returns Ψ = +∞ and NaN derivatives for J ≤ 0, as the
//! [`crate::Material`] contract allows for non-invertible laws.

use super::isotropic::PrincipalEnergy;
use crate::math::{Mat3, Real, Vec3};

/// W(Ī1, Ī2) + U(J) with derivatives.
pub trait InvariantEnergy<T: Real> {
    /// (W, [∂W/∂Ī1, ∂W/∂Ī2], [[W₁₁, W₁₂], [W₁₂, W₂₂]]), Pa.
    fn isochoric(&self, i1: T, i2: T) -> (T, [T; 2], [[T; 2]; 2]);
    /// (U, U′, U″) of the volumetric part, Pa.
    fn volumetric(&self, j: T) -> (T, T, T);
}

/// The volumetric penalty κ/2 (J − 1)²: (U, U′, U″).
#[inline(always)]
pub fn quadratic_volumetric<T: Real>(kappa: T, j: T) -> (T, T, T) {
    let d = j - T::one();
    (T::lit(0.5) * kappa * d * d, kappa * d, kappa)
}

/// Adapter: an [`InvariantEnergy`] as a [`PrincipalEnergy`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Isochoric<E>(pub E);

struct Parts<T: Real> {
    i1b: T,
    i2b: T,
    j: T,
    g1: Vec3<T>,
    g2: Vec3<T>,
    gj: Vec3<T>,
}

fn parts<T: Real>(s: &Vec3<T>) -> Parts<T> {
    let j = s.product();
    let sq = s.component_mul(s);
    let i1 = sq.sum();
    let i2 = sq[0] * sq[1] + sq[1] * sq[2] + sq[0] * sq[2];
    let q = T::one() / j.cbrt().powi(2);
    let p = q * q;
    let two = T::lit(2.0);
    let third = T::lit(1.0 / 3.0);
    let g1 = Vec3::from_fn(|k, _| q * (two * s[k] - two * third * i1 / s[k]));
    let g2 =
        Vec3::from_fn(|k, _| p * (two * s[k] * (i1 - sq[k]) - T::lit(4.0) * third * i2 / s[k]));
    let gj = Vec3::new(s[1] * s[2], s[0] * s[2], s[0] * s[1]);
    Parts {
        i1b: q * i1,
        i2b: p * i2,
        j,
        g1,
        g2,
        gj,
    }
}

impl<T: Real, E: InvariantEnergy<T>> PrincipalEnergy<T> for Isochoric<E> {
    fn psi(&self, s: &Vec3<T>) -> T {
        let j = s.product();
        if j <= T::zero() {
            return T::lit(f64::INFINITY);
        }
        let pt = parts(s);
        self.0.isochoric(pt.i1b, pt.i2b).0 + self.0.volumetric(j).0
    }

    fn dpsi(&self, s: &Vec3<T>) -> Vec3<T> {
        if s.product() <= T::zero() {
            return Vec3::repeat(T::lit(f64::NAN));
        }
        let pt = parts(s);
        let (_, w, _) = self.0.isochoric(pt.i1b, pt.i2b);
        let (_, u1, _) = self.0.volumetric(pt.j);
        pt.g1 * w[0] + pt.g2 * w[1] + pt.gj * u1
    }

    fn d2psi(&self, s: &Vec3<T>) -> Mat3<T> {
        if s.product() <= T::zero() {
            return Mat3::repeat(T::lit(f64::NAN));
        }
        let pt = parts(s);
        let j = pt.j;
        let sq = s.component_mul(s);
        let i1 = sq.sum();
        let i2 = sq[0] * sq[1] + sq[1] * sq[2] + sq[0] * sq[2];
        let q = T::one() / j.cbrt().powi(2);
        let p = q * q;
        let (_, w, ww) = self.0.isochoric(pt.i1b, pt.i2b);
        let (_, u1, u2) = self.0.volumetric(j);
        let c49 = T::lit(4.0 / 9.0);
        let c43 = T::lit(4.0 / 3.0);
        let c23 = T::lit(2.0 / 3.0);
        let c169 = T::lit(16.0 / 9.0);
        let h = Vec3::from_fn(|k, _| T::lit(2.0) * s[k] * (i1 - sq[k]));
        Mat3::from_fn(|k, l| {
            let (sk, sl) = (s[k], s[l]);
            let mut h1 = c49 * i1 / (sk * sl) - c43 * (sk / sl + sl / sk);
            let hkl;
            let mut h2;
            let hj;
            if k == l {
                h1 += T::lit(2.0) + c23 * i1 / (sk * sk);
                hkl = T::lit(2.0) * (i1 - sq[k]);
                h2 = c43 * i2 / (sk * sk);
                hj = T::zero();
            } else {
                hkl = T::lit(4.0) * sk * sl;
                h2 = T::zero();
                hj = s[3 - k - l];
            }
            h2 += hkl - c43 * (h[k] / sl + h[l] / sk) + c169 * i2 / (sk * sl);
            let (a, b) = (pt.g1, pt.g2);
            ww[0][0] * a[k] * a[l]
                + ww[0][1] * (a[k] * b[l] + b[k] * a[l])
                + ww[1][1] * b[k] * b[l]
                + w[0] * q * h1
                + w[1] * p * h2
                + u2 * pt.gj[k] * pt.gj[l]
                + u1 * hj
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// W = a (Ī1 − 3) + b (Ī2 − 3) + c (Ī1 − 3)(Ī2 − 3), U = κ/2 (J − 1)².
    struct Poly;
    impl InvariantEnergy<f64> for Poly {
        fn isochoric(&self, i1: f64, i2: f64) -> (f64, [f64; 2], [[f64; 2]; 2]) {
            let (x, y) = (i1 - 3.0, i2 - 3.0);
            (
                1.5 * x + 0.7 * y + 0.4 * x * y + 0.3 * x * x,
                [1.5 + 0.4 * y + 0.6 * x, 0.7 + 0.4 * x],
                [[0.6, 0.4], [0.4, 0.0]],
            )
        }
        fn volumetric(&self, j: f64) -> (f64, f64, f64) {
            quadratic_volumetric(20.0, j)
        }
    }

    #[test]
    fn gradient_and_hessian_match_finite_differences() {
        let law = Isochoric(Poly);
        for s in [
            Vec3::new(1.3, 0.8, 1.1),
            Vec3::new(0.5, 2.0, 0.9),
            Vec3::new(1.0, 1.0, 1.0),
        ] {
            let g = law.dpsi(&s);
            let hm = law.d2psi(&s);
            let e = 1e-6;
            for k in 0..3 {
                let mut sp = s;
                let mut sm = s;
                sp[k] += e;
                sm[k] -= e;
                let fd = (law.psi(&sp) - law.psi(&sm)) / (2.0 * e);
                assert!(
                    (fd - g[k]).abs() < 1e-7 * (1.0 + g[k].abs()),
                    "dpsi {k} at {s}: {fd} vs {}",
                    g[k]
                );
                let fdh = (law.dpsi(&sp) - law.dpsi(&sm)) / (2.0 * e);
                for l in 0..3 {
                    assert!(
                        (fdh[l] - hm[(l, k)]).abs() < 1e-6 * (1.0 + hm[(l, k)].abs()),
                        "d2psi at {s}"
                    );
                }
            }
        }
        // Rest state: no stress.
        assert!(law.dpsi(&Vec3::repeat(1.0)).norm() < 1e-14);
        // Out of the domain.
        assert_eq!(law.psi(&Vec3::new(1.0, 1.0, -0.5)), f64::INFINITY);
    }
}
