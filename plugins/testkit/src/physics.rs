//! Physics checks of a law through the `Material<f64>` trait (any law: built-in, static
//! plugin, or a plugin through the C ABI).

use deform_core::math::{Mat3, Vec3};
use deform_core::Material;

/// A deterministic pseudo-random generator (64-bit LCG), so failures reproduce.
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A rotation from a random unit quaternion.
    pub fn rotation(&mut self) -> Mat3<f64> {
        let q = unit_quaternion(
            self.uniform() - 0.5,
            self.uniform() - 0.5,
            self.uniform() - 0.5,
            self.uniform() - 0.5,
        );
        let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
        Mat3::new(
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        )
    }

    /// F = R1 diag(s) R2 with stretches in [lo, hi] (J > 0).
    pub fn deformation(&mut self, lo: f64, hi: f64) -> Mat3<f64> {
        let s = Vec3::new(
            lo + (hi - lo) * self.uniform(),
            lo + (hi - lo) * self.uniform(),
            lo + (hi - lo) * self.uniform(),
        );
        self.rotation() * Mat3::from_diagonal(&s) * self.rotation()
    }

    /// A direction with entries in [−1, 1).
    pub fn direction(&mut self) -> Mat3<f64> {
        Mat3::from_fn(|_, _| 2.0 * self.uniform() - 1.0)
    }
}

fn unit_quaternion(a: f64, b: f64, c: f64, d: f64) -> [f64; 4] {
    let n = (a * a + b * b + c * c + d * d).sqrt().max(1e-12);
    [a / n, b / n, c / n, d / n]
}

/// Relative size of `x` against a scale.
fn rel(err: f64, scale: f64) -> f64 {
    err / scale.max(1e-300)
}

/// Checks, for `samples` random F with stretches in [0.6, 1.6] (and the reference state):
/// * rest state: Ψ(I) = 0 and P(I) = 0 (relative to the P-wave modulus);
/// * P = ∂Ψ/∂F: P : dF against the central difference of Ψ (relative 1e−6);
/// * dP = ∂P/∂F: against the central difference of P (relative 1e−6);
/// * the full tangent agrees with the directional derivative;
/// * frame indifference: Ψ(QF) = Ψ(F), P(QF) = Q P(F) (relative 1e−10);
/// * isotropy: Ψ(FQ) = Ψ(F), P(FQ) = P(F) Q (relative 1e−10);
/// * batched entry points equal the point-wise ones bit for bit.
///
/// Returns the first failure as text.
pub fn check_law(law: &dyn Material<f64>, samples: usize) -> Result<(), String> {
    let m = law.p_wave_modulus();
    if !(m.is_finite() && m > 0.0) {
        return Err(format!("p_wave_modulus = {m}"));
    }
    let id = Mat3::identity();
    let psi0 = law.energy_density(&id);
    let p0 = law.first_piola(&id);
    if psi0.abs() > 1e-12 * m || p0.norm() > 1e-12 * m {
        return Err(format!(
            "rest state: Ψ(I) = {psi0:e}, |P(I)| = {:e}",
            p0.norm()
        ));
    }
    let mut rng = Lcg(0x5eed);
    let mut fs = Vec::new();
    for k in 0..samples {
        let f = if k == 0 {
            id
        } else {
            rng.deformation(0.6, 1.6)
        };
        fs.push(f);
        let p = law.first_piola(&f);
        let scale = p.norm().max(m * 1e-3);
        let df = rng.direction();
        let h = 1e-6;
        let fd_psi =
            (law.energy_density(&(f + df * h)) - law.energy_density(&(f - df * h))) / (2.0 * h);
        let an = p.component_mul(&df).sum();
        if rel((fd_psi - an).abs(), scale * df.norm()) > 1e-6 {
            return Err(format!(
                "P ≠ ∂Ψ/∂F at F = {f}: P:dF = {an:e}, FD = {fd_psi:e}"
            ));
        }
        let dp = law.first_piola_differential(&f, &df);
        let fd_p = (law.first_piola(&(f + df * h)) - law.first_piola(&(f - df * h))) / (2.0 * h);
        if rel((dp - fd_p).norm(), fd_p.norm().max(m * 1e-3)) > 1e-6 {
            return Err(format!("dP ≠ ∂P/∂F at F = {f}: {dp} vs FD {fd_p}"));
        }
        let kv = law.tangent(&f) * nalgebra::SVector::<f64, 9>::from_column_slice(df.as_slice());
        let dp9 = Mat3::from_column_slice(kv.as_slice());
        if rel((dp9 - dp).norm(), dp.norm().max(m * 1e-3)) > 1e-10 {
            return Err(format!("tangent ≠ differential at F = {f}"));
        }
        let q = rng.rotation();
        let psi = law.energy_density(&f);
        let e_scale = psi.abs().max(m * 1e-6);
        if rel((law.energy_density(&(q * f)) - psi).abs(), e_scale) > 1e-10 {
            return Err(format!("not frame indifferent: Ψ(QF) ≠ Ψ(F) at F = {f}"));
        }
        if rel((law.first_piola(&(q * f)) - q * p).norm(), scale) > 1e-10 {
            return Err(format!("not frame indifferent: P(QF) ≠ Q P(F) at F = {f}"));
        }
        if rel((law.energy_density(&(f * q)) - psi).abs(), e_scale) > 1e-10 {
            return Err(format!("not isotropic: Ψ(FQ) ≠ Ψ(F) at F = {f}"));
        }
        if rel((law.first_piola(&(f * q)) - p * q).norm(), scale) > 1e-10 {
            return Err(format!("not isotropic: P(FQ) ≠ P(F) Q at F = {f}"));
        }
    }
    let mut pb = vec![Mat3::zeros(); fs.len()];
    law.first_piola_batch(&fs, &mut pb);
    let mut eb = vec![0.0; fs.len()];
    law.energy_density_batch(&fs, &mut eb);
    for (i, f) in fs.iter().enumerate() {
        if pb[i] != law.first_piola(f) || eb[i].to_bits() != law.energy_density(f).to_bits() {
            return Err(format!("batched ≠ point-wise at F = {f}"));
        }
    }
    Ok(())
}
