//! Shared helpers of the SPH tests.
#![allow(dead_code)]

use std::sync::Arc;

use deform_core::material::Params;
use deform_core::{Mat3, Material};
use deform_sph::*;

/// Neo-Hookean (log J), Ψ = μ/2 (I1 − 3) − μ ln J + λ/2 (ln J)², a local copy for tests
/// (P = μ (F − F⁻ᵀ) + λ ln J F⁻ᵀ).
pub struct NeoHookean {
    pub mu: f64,
    pub lambda: f64,
}

impl Material<f64> for NeoHookean {
    fn energy_density(&self, f: &Mat3<f64>) -> f64 {
        let j = f.determinant();
        if j <= 0.0 {
            return f64::INFINITY;
        }
        let lj = j.ln();
        0.5 * self.mu * ((f.transpose() * f).trace() - 3.0) - self.mu * lj
            + 0.5 * self.lambda * lj * lj
    }
    fn first_piola(&self, f: &Mat3<f64>) -> Mat3<f64> {
        let j = f.determinant();
        let fit = f
            .try_inverse()
            .map(|m| m.transpose())
            .unwrap_or(Mat3::repeat(f64::NAN));
        (f - fit) * self.mu + fit * (self.lambda * j.ln())
    }
    fn first_piola_differential(&self, f: &Mat3<f64>, df: &Mat3<f64>) -> Mat3<f64> {
        let j = f.determinant();
        let fi = f.try_inverse().unwrap_or(Mat3::repeat(f64::NAN));
        let fit = fi.transpose();
        let tr = (fi * df).trace();
        df * self.mu
            + (fit * df.transpose() * fit) * (self.mu - self.lambda * j.ln())
            + fit * (self.lambda * tr)
    }
    fn p_wave_modulus(&self) -> f64 {
        self.lambda + 2.0 * self.mu
    }
}

pub fn lame(e: f64, nu: f64) -> (f64, f64) {
    (
        e / (2.0 * (1.0 + nu)),
        e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
    )
}

/// The registry's `neo-hookean` (log J form).
pub fn neo_hookean(e: f64, nu: f64) -> Arc<dyn Material<f64>> {
    registry_law("neo-hookean", e, nu)
}

/// The test-local Neo-Hookean (checks the registry's against an independent copy).
pub fn local_neo_hookean(e: f64, nu: f64) -> Arc<dyn Material<f64>> {
    let (mu, lambda) = lame(e, nu);
    Arc::new(NeoHookean { mu, lambda })
}

pub fn registry_law(name: &str, e: f64, nu: f64) -> Arc<dyn Material<f64>> {
    deform_materials::registry()
        .create::<f64>(
            name,
            Params::new()
                .with("youngs_modulus", e)
                .with("poisson_ratio", nu),
        )
        .unwrap()
}

pub fn fixed_corotated(e: f64, nu: f64) -> Arc<dyn Material<f64>> {
    deform_materials::registry()
        .create::<f64>(
            "fixed-corotated",
            Params::new()
                .with("youngs_modulus", e)
                .with("poisson_ratio", nu),
        )
        .unwrap()
}

pub fn body(particles: ParticleSet, material: Arc<dyn Material<f64>>, density: f64) -> BodySpec {
    BodySpec {
        particles,
        material,
        material_name: "m".into(),
        material_id: 0,
        density,
        velocity: [0.0; 3],
        angular_velocity: None,
        initial_deformation: None,
    }
}

/// The 8-node bar (`deform_sph::cases::eight_node_bar`).
pub fn bar8(material: Arc<dyn Material<f64>>, stretch: f64, params: SphParams) -> SphSolver {
    deform_sph::cases::eight_node_bar(material, stretch, params).unwrap()
}

/// Times of successive upward zero crossings of s(t) (linear interpolation).
pub fn crossings(t: &[f64], s: &[f64], mean: f64) -> Vec<f64> {
    let mut out = Vec::new();
    for k in 1..s.len() {
        let (a, b) = (s[k - 1] - mean, s[k] - mean);
        if a < 0.0 && b >= 0.0 {
            out.push(t[k - 1] + (t[k] - t[k - 1]) * (-a / (b - a)));
        }
    }
    out
}
