//! Four-lane SIMD vectors for the hot transfer loops of the solvers.
//!
//! A grid node of the MPM solver carries four scalars (mass and momentum, or velocity
//! with an unused lane): one [`Lane4`] value. The lanes are `wide`'s portable vectors
//! (`f64x4`, `f32x4`), which compile to SSE2 on baseline x86-64, AVX with
//! `-C target-cpu=native` on machines that have it, and to scalar code elsewhere. Every
//! operation is the lane-wise IEEE operation (no fused multiply-add), so a loop written
//! with lanes gives the same bits as the same loop written with scalars.

use std::ops::{Add, AddAssign, Mul, Sub};

/// Four scalars operated on lane-wise.
pub trait Lane4<T>:
    Copy
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + AddAssign
    + std::fmt::Debug
    + 'static
{
    /// All four lanes `x`.
    fn splat(x: T) -> Self;
    /// The lanes from an array.
    fn from_array(a: [T; 4]) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> [T; 4];
}

macro_rules! lane4 {
    ($t:ty, $v:ty) => {
        impl Lane4<$t> for $v {
            #[inline(always)]
            fn splat(x: $t) -> Self {
                <$v>::splat(x)
            }
            #[inline(always)]
            fn from_array(a: [$t; 4]) -> Self {
                <$v>::new(a)
            }
            #[inline(always)]
            fn to_array(self) -> [$t; 4] {
                <$v>::to_array(self)
            }
        }
    };
}

lane4!(f64, wide::f64x4);
lane4!(f32, wide::f32x4);

#[cfg(test)]
mod tests {
    use super::*;

    fn lanewise<T: crate::Real>() {
        let a = [1.5, -2.0, 3.25, 1e-3].map(T::lit);
        let b = [0.5, 4.0, -1.0, 7.0].map(T::lit);
        let (va, vb) = (T::L4::from_array(a), T::L4::from_array(b));
        let mut acc = va * vb + va - vb;
        acc += T::L4::splat(T::lit(2.0));
        let want: [T; 4] = std::array::from_fn(|i| a[i] * b[i] + a[i] - b[i] + T::lit(2.0));
        assert_eq!(acc.to_array(), want);
    }

    #[test]
    fn lanes_are_the_scalar_operations() {
        lanewise::<f32>();
        lanewise::<f64>();
    }
}
