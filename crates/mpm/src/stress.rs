//! Kirchhoff stress τ = P Fᵀ for a batch of particles of one material, through the
//! law's batched method (one dynamic call per batch).

use deform_core::{Mat3, Material, Real};

/// τ = P(F) Fᵀ for each F of the batch, Pa.
#[inline]
pub(crate) fn kirchhoff_batch<T: Real>(law: &dyn Material<T>, f: &[Mat3<T>], out: &mut [Mat3<T>]) {
    law.first_piola_batch(f, out);
    for (o, fi) in out.iter_mut().zip(f) {
        *o *= fi.transpose();
    }
}
