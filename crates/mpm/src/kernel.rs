//! B-spline interpolation kernels (quadratic and cubic) in the form the transfers use:
//! for a particle at grid coordinate f = (x − domain_min)/dx along one axis, the first
//! node `base`, the weights of the N nodes base … base + N − 1, and the offset
//! `f − base` (so that node i sits at (i − (f − base))·dx from the particle).

use deform_core::Real;

/// A tensor-product B-spline kernel. Monomorphised into the transfer loops.
pub(crate) trait Stencil: Copy + Send + Sync + 'static {
    /// Nodes per axis.
    const N: usize;
    /// D⁻¹ dx²: the APIC inertia tensor is D = dx²/D_INV_DX2 · I.
    const D_INV_DX2: f64;
    /// First node index along one axis for grid coordinate `f` (exactly the same
    /// floating-point operations wherever a particle is binned or transferred).
    fn base<T: Real>(f: T) -> i32;
    /// Weights of the N nodes from `base` on; entries past N are zero.
    fn weights<T: Real>(frac: T) -> [T; 4];
}

/// ⌊f⌋ as an integer without a libm call (the portable x86-64 target has no
/// `roundsd`): truncate, then step down for negative non-integers. `f` is a grid
/// coordinate, far inside the i32 range (positions are checked to stay in the domain).
#[inline(always)]
pub(crate) fn floor_i32<T: Real>(f: T) -> i32 {
    let t = f.to_f64() as i32;
    if T::lit(t as f64) > f {
        t - 1
    } else {
        t
    }
}

/// Quadratic B-spline, support 3 nodes, D = dx²/4.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Quadratic;

/// Cubic B-spline, support 4 nodes, D = dx²/3.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cubic;

impl Stencil for Quadratic {
    const N: usize = 3;
    const D_INV_DX2: f64 = 4.0;
    #[inline(always)]
    fn base<T: Real>(f: T) -> i32 {
        floor_i32(f - T::lit(0.5))
    }
    #[inline(always)]
    fn weights<T: Real>(fr: T) -> [T; 4] {
        // fr ∈ [0.5, 1.5)
        let h = T::lit(0.5);
        let a = T::lit(1.5) - fr;
        let b = fr - T::one();
        let c = fr - h;
        [h * a * a, T::lit(0.75) - b * b, h * c * c, T::zero()]
    }
}

impl Stencil for Cubic {
    const N: usize = 4;
    const D_INV_DX2: f64 = 3.0;
    #[inline(always)]
    fn base<T: Real>(f: T) -> i32 {
        floor_i32(f) - 1
    }
    #[inline(always)]
    fn weights<T: Real>(fr: T) -> [T; 4] {
        // fr ∈ [1, 2): distances fr, fr − 1, 2 − fr, 3 − fr.
        let sixth = T::lit(1.0 / 6.0);
        let two3 = T::lit(2.0 / 3.0);
        let h = T::lit(0.5);
        let near = |d: T| h * d * d * d - d * d + two3;
        let a = T::lit(2.0) - fr;
        let d = fr - T::one();
        [sixth * a * a * a, near(d), near(a), sixth * d * d * d]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moments<K: Stencil>() {
        for s in 0..97 {
            let f = 10.0 + s as f64 / 97.0 * 3.0;
            let base = K::base(f);
            let fr = f - base as f64;
            let w = K::weights(fr);
            let (mut m0, mut m1, mut m2) = (0.0, 0.0, 0.0);
            for i in 0..K::N {
                assert!(w[i] >= 0.0);
                let d = i as f64 - fr;
                m0 += w[i];
                m1 += w[i] * d;
                m2 += w[i] * d * d;
            }
            assert!(
                (m0 - 1.0).abs() < 1e-14 && m1.abs() < 1e-14,
                "partition of unity, first moment"
            );
            assert!(
                (m2 - 1.0 / K::D_INV_DX2).abs() < 1e-14,
                "second moment = D/dx²"
            );
        }
    }

    #[test]
    fn quadratic_and_cubic_moments() {
        moments::<Quadratic>();
        moments::<Cubic>();
    }
}

/// Stencil of a particle: first node per axis, weights per axis, and the offset
/// `f − base` per axis (node `base + i` sits at `(i − frac)·dx` from the particle).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Weights<T> {
    pub base: [i32; 3],
    pub w: [[T; 4]; 3],
    pub frac: [T; 3],
}

/// The stencil of the particle at `x` (m), with `origin` = domain_min, `inv_dx` = 1/dx.
#[inline(always)]
pub(crate) fn stencil<T: Real, K: Stencil>(
    x: &deform_core::Vec3<T>,
    origin: &deform_core::Vec3<T>,
    inv_dx: T,
) -> Weights<T> {
    let mut base = [0; 3];
    let mut w = [[T::zero(); 4]; 3];
    let mut frac = [T::zero(); 3];
    for d in 0..3 {
        let f = (x[d] - origin[d]) * inv_dx;
        let b = K::base(f);
        let fr = f - T::lit(b as f64);
        base[d] = b;
        frac[d] = fr;
        w[d] = K::weights(fr);
    }
    Weights { base, w, frac }
}
