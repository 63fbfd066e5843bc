//! Scalar trait and fixed-size linear algebra aliases used throughout deform.
//!
//! Everything numeric is generic over [`Real`], implemented for `f32` and `f64`.

mod lanes;
mod svd3;
mod sym3;

pub use lanes::Lane4;
pub use svd3::{cofactor, polar_rotation, svd3, Svd3};
pub use sym3::{sym3_eigenvalues, sym3_eigenvalues_jacobi, sym3_function};

/// 3-vector of scalars.
pub type Vec3<T> = nalgebra::Vector3<T>;
/// 3×3 matrix of scalars (deformation gradients, stresses).
pub type Mat3<T> = nalgebra::Matrix3<T>;
/// 9×9 matrix: the tangent ∂P/∂F in column-major `vec(F)` ordering.
pub type Mat9<T> = nalgebra::SMatrix<T, 9, 9>;

/// The scalar type of every numeric routine: `f32` or `f64`.
///
/// A thin alias over [`nalgebra::RealField`] with literal conversion, so generic code can
/// write `T::lit(0.5)` instead of `nalgebra::convert(0.5)`.
pub trait Real:
    nalgebra::RealField
    + Copy
    + Default
    + Send
    + Sync
    + std::fmt::Display
    + std::fmt::LowerExp
    + 'static
{
    /// Converts an `f64` literal or parameter to this scalar type (rounding for `f32`).
    fn lit(x: f64) -> Self;
    /// Widens this scalar to `f64`.
    fn to_f64(self) -> f64;
    /// Machine epsilon of this scalar type.
    fn eps() -> Self;
    /// Four lanes of this scalar for the SIMD transfer loops (`wide`'s vectors).
    type L4: Lane4<Self>;
}

impl Real for f32 {
    type L4 = wide::f32x4;
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn eps() -> Self {
        f32::EPSILON
    }
}

impl Real for f64 {
    type L4 = wide::f64x4;
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn eps() -> Self {
        f64::EPSILON
    }
}

/// Converts a matrix between scalar types (through `f64`).
pub fn cast_mat3<A: Real, B: Real>(m: &Mat3<A>) -> Mat3<B> {
    m.map(|x| B::lit(x.to_f64()))
}

/// Double contraction `A : B = Σ A_ij B_ij`.
#[inline(always)]
pub fn ddot<T: Real>(a: &Mat3<T>, b: &Mat3<T>) -> T {
    a.component_mul(b).sum()
}
