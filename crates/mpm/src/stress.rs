//! Kirchhoff stress τ = P Fᵀ for a batch of particles of one material, through the
//! law's batched method (one dynamic call per batch).

use deform_core::{Mat3, Material, Real};

/// τ = P(F) Fᵀ for each F of the batch, Pa.
#[inline]
pub(crate) fn kirchhoff_batch<T: Real>(law: &dyn Material<T>, f: &[Mat3<T>], out: &mut [Mat3<T>]) {
    law.kirchhoff_batch(f, out);
}

#[cfg(test)]
mod tests {
    use deform_core::{Mat3, Material};
    use deform_materials::elastic::fixed_corotated::FixedCorotated;

    /// The fast fixed-corotated τ agrees with P Fᵀ from the SVD-based P, inverted F too.
    #[test]
    fn fixed_corotated_kirchhoff_matches_p_ft() {
        let law = FixedCorotated::<f64>::new(3.0e4, 5.0e4);
        let mut seed = 9u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let fs: Vec<Mat3<f64>> = (0..500)
            .map(|k| {
                Mat3::identity() * if k % 7 == 0 { -0.3 } else { 1.0 }
                    + Mat3::from_fn(|_, _| rnd() * 0.8)
            })
            .collect();
        let mut tau = vec![Mat3::zeros(); fs.len()];
        law.kirchhoff_batch(&fs, &mut tau);
        for (f, t) in fs.iter().zip(&tau) {
            let want = law.first_piola(f) * f.transpose();
            assert!(
                (t - want).norm() < 1e-9 * want.norm().max(1.0),
                "{f}: {t} vs {want}"
            );
        }
    }
}
