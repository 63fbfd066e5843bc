//! The CFL time-step limit dt ≤ c_cfl dx / (c_wave + |v|max), with c_wave the fastest
//! wave speed of the material **in its current deformation**.
//!
//! At rest a law's fastest wave is the P wave, c₀ = sqrt(M / ρ₀), M = λ + 2μ. A
//! deformed particle is faster for two reasons:
//!
//! 1. *Geometry.* The momentum balance ρ₀ ü = Div P is a wave equation in reference
//!    coordinates, with speed sqrt(A / ρ₀) per unit of reference length, A the
//!    acoustic stiffness (a ⊗ n) : ∂P/∂F : (a ⊗ n) for polarisation a and direction
//!    n. The grid measures current length: a reference segment along n has current
//!    length |F n|, so the wave crosses a grid cell faster by up to the largest
//!    principal stretch σ_max(F). A spinning body of the small-strain `linear` law
//!    drifts along its zero-energy set F = I + W (W skew, σ = sqrt(1 + |w|²)) and
//!    inflates, so its wave speed grows without bound although its tangent is constant.
//! 2. *Stiffening.* ∂P/∂F itself grows for some laws (St. Venant–Kirchhoff in
//!    tension, A ≈ 1.5 σ² M; the λ (J − 1) cof F terms of corotated laws).
//!
//! The estimate, every step, over the data of the particles (one read of F):
//!
//! * a max-reduction per material of a cheap upper bound of σ_max²: the largest
//!   Gershgorin row sum of C = FᵀF, which is exact at rest, for rotations and for
//!   F = I + W, and within O(γ²) of σ_max² for a shear γ. With it
//!   c_geo = sqrt(bound) · c₀ covers every law whose acoustic stiffness never exceeds
//!   its rest value M (the linear law exactly: (a⊗n):C:(a⊗n) = λ (a·n)² + μ (1 + (a·n)²) ≤ M);
//! * at the particle of that maximum, and at the particle of the smallest J of the
//!   material, the law's own tangent probed in the principal frame F = U Σ Vᵀ:
//!   c² = max_ij σ_j² (u_i ⊗ v_j) : ∂P/∂F : (u_i ⊗ v_j) / ρ₀ (nine directional
//!   derivatives of P; at rest it is exactly M / ρ₀), which catches stiffening.
//!
//! For a law with a history (`history.rs`) the probe is skipped: F is the total
//! gradient there and the law's point-wise tangent is that of its virgin state, not of
//! the particle's; c_geo from the total F bounds the geometric effect from above.
//!
//! c_wave = max over materials of max(c₀, c_geo, c_probe): the limit is never looser than
//! the rest-state limit. The same c_wave enters the limit a fixed dt is checked
//! against (`Solver::step` refuses dt > dx / (c_wave + |v|max)).

use deform_core::math::svd3;
use deform_core::{Mat3, Real};
use rayon::prelude::*;

use crate::params::MaterialGroup;
use crate::particles::Particles;

/// The stable time step, s.
pub(crate) fn stable_dt(cfl: f64, dx: f64, c_wave: f64, vmax: f64) -> f64 {
    cfl * dx / (c_wave + vmax).max(f64::MIN_POSITIVE)
}

/// Particles per chunk of the reduction.
const CHUNK: usize = 4096;

/// Extremes of one material over a chunk of particles.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Extremes {
    /// Largest Gershgorin bound of σ_max² and the slot where it is.
    g: f64,
    g_slot: u32,
    /// Smallest det F and the slot where it is.
    j: f64,
    j_slot: u32,
}

impl Default for Extremes {
    fn default() -> Self {
        Self {
            g: f64::NEG_INFINITY,
            g_slot: u32::MAX,
            j: f64::INFINITY,
            j_slot: u32::MAX,
        }
    }
}

/// Gershgorin upper bound of the largest eigenvalue of C = FᵀF, i.e. of σ_max(F)².
#[inline(always)]
fn stretch_bound<T: Real>(f: &Mat3<T>) -> (T, T) {
    let col = |j: usize| [f[(0, j)], f[(1, j)], f[(2, j)]];
    let (a, b, c) = (col(0), col(1), col(2));
    let dot = |x: &[T; 3], y: &[T; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let (c00, c11, c22) = (dot(&a, &a), dot(&b, &b), dot(&c, &c));
    let (c01, c02, c12) = (dot(&a, &b).abs(), dot(&a, &c).abs(), dot(&b, &c).abs());
    let r0 = c00 + c01 + c02;
    let r1 = c11 + c01 + c12;
    let r2 = c22 + c02 + c12;
    let g = if r0 > r1 { r0 } else { r1 };
    let g = if g > r2 { g } else { r2 };
    (g, f.determinant())
}

/// The squared acoustic wave speed (current configuration) of `law` at `f`, probed in
/// the principal frame, m²/s².
fn probe_speed2<T: Real>(group: &MaterialGroup<T>, f: &Mat3<T>) -> f64 {
    if !f.iter().all(|q| q.is_finite()) {
        return 0.0;
    }
    let s = svd3(f);
    let mut best = 0.0f64;
    for i in 0..3 {
        let u = s.u.column(i).into_owned();
        for j in 0..3 {
            let v = s.v.column(j).into_owned();
            let df = u * v.transpose();
            let dp = group.law.first_piola_differential(f, &df);
            let a = (u.transpose() * dp * v)[(0, 0)].to_f64();
            let sj = s.sigma[j].to_f64();
            let c2 = sj * sj * a / group.density;
            if c2.is_finite() {
                best = best.max(c2);
            }
        }
    }
    best
}

/// The fastest wave speed of the particles in their current state, m/s (module docs).
///
/// `rest[m]` is material m's rest wave speed c₀ (0 for materials no particle uses);
/// `scratch` is reused between calls (no allocation once warm).
pub(crate) fn current_wave_speed<T: Real>(
    parts: &Particles<T>,
    materials: &[MaterialGroup<T>],
    rest: &[f64],
    scratch: &mut Vec<Extremes>,
) -> f64 {
    let nm = materials.len();
    let n = parts.f.len();
    let c_rest = rest.iter().cloned().fold(0.0, f64::max);
    if n == 0 || nm == 0 {
        return c_rest;
    }
    let chunks = n.div_ceil(CHUNK);
    scratch.clear();
    scratch.resize(chunks * nm, Extremes::default());
    parts
        .f
        .par_chunks(CHUNK)
        .zip(parts.material.par_chunks(CHUNK))
        .zip(scratch.par_chunks_mut(nm))
        .enumerate()
        .for_each(|(c, ((fs, ms), ex))| {
            let base = (c * CHUNK) as u32;
            for (k, (f, &m)) in fs.iter().zip(ms).enumerate() {
                let (g, j) = stretch_bound(f);
                let (g, j) = (g.to_f64(), j.to_f64());
                let e = &mut ex[m as usize];
                if g > e.g {
                    e.g = g;
                    e.g_slot = base + k as u32;
                }
                if j < e.j {
                    e.j = j;
                    e.j_slot = base + k as u32;
                }
            }
        });
    let mut c2 = c_rest * c_rest;
    for (m, group) in materials.iter().enumerate() {
        let mut e = Extremes::default();
        for part in scratch.chunks_exact(nm) {
            let p = part[m];
            if p.g > e.g {
                e.g = p.g;
                e.g_slot = p.g_slot;
            }
            if p.j < e.j {
                e.j = p.j;
                e.j_slot = p.j_slot;
            }
        }
        if e.g_slot == u32::MAX {
            continue; // no particle of this material
        }
        if e.g.is_finite() {
            c2 = c2.max(e.g * rest[m] * rest[m]);
        }
        // A law with a history has no tangent of its current state to probe (its
        // point-wise methods answer from its virgin state): c₀ and c_geo only.
        let probe = group.law.history().is_none();
        for slot in [e.g_slot, e.j_slot].into_iter().filter(|_| probe) {
            if let Some(f) = parts.f.get(slot as usize) {
                c2 = c2.max(probe_speed2(group, f));
            }
        }
    }
    c2.sqrt()
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use deform_core::{Mat3, Material};

    use super::*;

    #[test]
    fn bench_cube_limit() {
        // E = 1e5, ν = 0.3, ρ = 1000: M = λ + 2μ = 134 615 Pa, c = 11.60 m/s.
        let (mu, la) = (1e5 / 2.6, 1e5 * 0.3 / (1.3 * 0.4));
        let c = ((la + 2.0 * mu) / 1000.0f64).sqrt();
        let dt = super::stable_dt(0.5, 1.0 / 64.0, c, 1.0);
        assert!((dt - 0.5 / 64.0 / (c + 1.0)).abs() < 1e-18 && dt > 1e-4);
    }

    /// The small-strain law: P = λ tr(ε) I + 2μ ε, ε = sym(F) − I; constant tangent.
    struct Linear {
        mu: f64,
        la: f64,
    }

    impl Material<f64> for Linear {
        fn energy_density(&self, f: &Mat3<f64>) -> f64 {
            let e = (f + f.transpose()) * 0.5 - Mat3::identity();
            self.mu * e.norm_squared() + 0.5 * self.la * e.trace().powi(2)
        }
        fn first_piola(&self, f: &Mat3<f64>) -> Mat3<f64> {
            let e = (f + f.transpose()) * 0.5 - Mat3::identity();
            e * (2.0 * self.mu) + Mat3::identity() * (self.la * e.trace())
        }
        fn first_piola_differential(&self, _f: &Mat3<f64>, df: &Mat3<f64>) -> Mat3<f64> {
            let e = (df + df.transpose()) * 0.5;
            e * (2.0 * self.mu) + Mat3::identity() * (self.la * e.trace())
        }
        fn p_wave_modulus(&self) -> f64 {
            self.la + 2.0 * self.mu
        }
    }

    fn one_particle(f: Mat3<f64>) -> (Particles<f64>, Vec<MaterialGroup<f64>>, f64) {
        let law = Arc::new(Linear {
            mu: 1000.0,
            la: 2000.0,
        });
        let c0 = (law.p_wave_modulus() / 1000.0).sqrt();
        let mut p = Particles::default();
        for k in 0..3 {
            let fk = if k == 1 { f } else { Mat3::identity() };
            p.push(
                deform_core::Vec3::zeros(),
                deform_core::Vec3::zeros(),
                Mat3::zeros(),
                fk,
                1.0,
                1000.0,
                0,
            );
        }
        let g = vec![MaterialGroup {
            name: "linear".into(),
            law,
            density: 1000.0,
        }];
        (p, g, c0)
    }

    #[test]
    fn rest_state_gives_the_p_wave_speed() {
        let (p, g, c0) = one_particle(Mat3::identity());
        let c = current_wave_speed(&p, &g, &[c0], &mut Vec::new());
        assert!((c - c0).abs() <= 1e-12 * c0, "{c} vs {c0}");
        // The tangent probe alone is exactly M / ρ at rest.
        let c2 = probe_speed2(&g[0], &Mat3::identity());
        assert!((c2 - c0 * c0).abs() <= 1e-12 * c0 * c0, "{c2}");
    }

    #[test]
    fn stretched_linear_particle_scales_with_the_largest_stretch() {
        // F = I + W, W = skew(0, 0, w): σ = (sqrt(1 + w²), sqrt(1 + w²), 1), the
        // linear law's zero-energy set; current speed σ_max · c₀ exactly.
        let w = 0.75;
        let f = Mat3::new(1.0, -w, 0.0, w, 1.0, 0.0, 0.0, 0.0, 1.0);
        let (p, g, c0) = one_particle(f);
        let c = current_wave_speed(&p, &g, &[c0], &mut Vec::new());
        let expect = (1.0f64 + w * w).sqrt() * c0;
        assert!((c - expect).abs() <= 1e-12 * expect, "{c} vs {expect}");
        // A rotation is not a stretch: c stays c₀.
        let (s, co) = (0.6f64, 0.8f64);
        let r = Mat3::new(co, -s, 0.0, s, co, 0.0, 0.0, 0.0, 1.0);
        let (p, g, c0) = one_particle(r);
        let c = current_wave_speed(&p, &g, &[c0], &mut Vec::new());
        assert!((c - c0).abs() <= 1e-12 * c0, "{c} vs {c0}");
    }

    #[test]
    fn bound_is_never_below_the_exact_largest_stretch() {
        let mut rng = deform_core::material::conformance::Rng::new(7);
        for _ in 0..2000 {
            let f = Mat3::from_fn(|_, _| rng.uniform(-2.0, 2.0));
            let (g, j) = stretch_bound(&f);
            let s = svd3(&f);
            assert!(
                g >= s.sigma[0] * s.sigma[0] * (1.0 - 1e-12),
                "{g} {}",
                s.sigma[0]
            );
            assert!((j - f.determinant()).abs() < 1e-12);
        }
    }

    /// A law with a history whose point-wise tangent must not be probed (it panics).
    struct Historic;

    impl Material<f64> for Historic {
        fn energy_density(&self, _f: &Mat3<f64>) -> f64 {
            0.0
        }
        fn first_piola(&self, _f: &Mat3<f64>) -> Mat3<f64> {
            Mat3::zeros()
        }
        fn first_piola_differential(&self, _f: &Mat3<f64>, _df: &Mat3<f64>) -> Mat3<f64> {
            panic!("the CFL estimate probed the tangent of a law with a history")
        }
        fn p_wave_modulus(&self) -> f64 {
            3000.0
        }
        fn history(&self) -> Option<&dyn deform_core::material::HistoryLaw<f64>> {
            Some(self)
        }
    }

    impl deform_core::material::HistoryLaw<f64> for Historic {
        fn len(&self) -> usize {
            1
        }
        fn init(&self, _f: &Mat3<f64>, _id: u32, _h: &mut [f64]) {}
        fn advance_batch(
            &self,
            _f: &[Mat3<f64>],
            _h: &mut [f64],
            _ids: &[u32],
            _inc: &deform_core::material::Increment,
        ) {
        }
        fn kirchhoff_batch(&self, _f: &[Mat3<f64>], _h: &[f64], out: &mut [Mat3<f64>]) {
            out.fill(Mat3::zeros());
        }
        fn energy_density_batch(&self, _f: &[Mat3<f64>], _h: &[f64], out: &mut [f64]) {
            out.fill(0.0);
        }
        fn state_variables<'a>(&self, h: &'a [f64]) -> &'a [f64] {
            h
        }
    }

    /// For a law with a history the estimate is max(c₀, c_geo) of the total F, without
    /// the tangent probe (its point-wise tangent is that of the virgin state).
    #[test]
    fn a_law_with_a_history_is_not_probed() {
        let (mut p, _, _) =
            one_particle(Mat3::from_diagonal(&deform_core::Vec3::new(1.5, 1.0, 1.0)));
        let g = vec![MaterialGroup {
            name: "historic".into(),
            law: Arc::new(Historic) as Arc<dyn Material<f64>>,
            density: 1000.0,
        }];
        let c0 = (3000.0f64 / 1000.0).sqrt();
        let c = current_wave_speed(&p, &g, &[c0], &mut Vec::new());
        assert!((c - 1.5 * c0).abs() <= 1e-12 * c0, "{c} vs {}", 1.5 * c0);
        p.f[1] = Mat3::identity();
        let c = current_wave_speed(&p, &g, &[c0], &mut Vec::new());
        assert!((c - c0).abs() <= 1e-12 * c0, "{c} vs {c0}");
    }
}
