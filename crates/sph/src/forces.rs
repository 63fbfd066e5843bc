//! The elastic energy E = Σ_i V_i Ψ(Fe_i) + E_hg and its exact negative gradient, the
//! internal forces, in two parallel gathers (no atomics, deterministic).
//!
//! Pass 1 (per particle i): F_i from the corrected gradients, Fe_i = F_i Fp_i⁻¹, the
//! hourglass moment Q_i; then per material group one batched call P_i = P(Fe_i); then the
//! stress term S_i = V_i P_i Fp_i⁻ᵀ + Q_i.
//! Pass 2 (per particle k): with E depending on x through the F_i only,
//!
//! −f_k = ∂E/∂x_k = −S_k c_k + Σ_{i: k ∈ N(i)} S_i b_ik + Σ_j h_kj − Σ_{i: k ∈ N(i)} h_ik,
//!
//! (h_ij = w_ij ε_ij the hourglass pair terms, see [`crate::kugelstadt2021_hourglass`]),
//! which is the chain rule of ∂(V_i Ψ(F_i Fp_i⁻¹))/∂x = V_i P Fp⁻ᵀ : ∂F_i/∂x.

use std::ops::Range;
use std::sync::Arc;

use deform_core::{Mat3, Material, PlasticState, Vec3};
use rayon::prelude::*;

use nalgebra::SMatrix;

use wide::f64x4;

use crate::corrected_gradient::{pair_monomials, CorrectedGradients};
use crate::history::History;
use crate::kugelstadt2021_hourglass::{error_vector, error_vector_quadratic};
use crate::neighbours::NeighbourLists;

const CHUNK: usize = 256;

/// Particles that share one material (contiguous).
#[derive(Clone)]
pub struct Group {
    /// Particle range.
    pub range: Range<usize>,
    /// The law.
    pub material: Arc<dyn Material<f64>>,
    /// Material name (for errors).
    pub name: String,
    /// Index of the material in the scene's list.
    pub material_id: u32,
    /// Whether the law has a plastic return (cached).
    pub plastic: bool,
}

/// The constant part of the model: rest state, neighbours, gradients, weights.
#[derive(Clone)]
pub struct Model {
    /// Rest positions, m.
    pub x0: Vec<Vec3<f64>>,
    /// Rest volumes, m³ (mass lumping, gradient weights, load shares).
    pub vol: Vec<f64>,
    /// Quadrature weights of the elastic energy E = Σ_i quad_i Ψ(F_i), m³ (the volumes
    /// unless [`crate::solver::SphParams::quadrature`] corrects them or fixed particles
    /// are left out of the energy).
    pub quad: Vec<f64>,
    /// Masses, kg.
    pub mass: Vec<f64>,
    /// Neighbour lists.
    pub nl: NeighbourLists,
    /// Corrected gradients.
    pub cg: CorrectedGradients,
    /// Hourglass pair weights w_ij, N/m (all zero when the control is off).
    pub hg: Vec<f64>,
    /// Second-order gradient only: the per-particle factor c_i of the hourglass
    /// weights w_ij = c_i ω_ij, N/m³ (see
    /// [`crate::kugelstadt2021_hourglass::pair_weights`]); empty for the first order.
    pub hg_scale: Vec<f64>,
    /// Whether any hourglass weight is non-zero.
    pub hg_on: bool,
    /// Material groups.
    pub groups: Vec<Group>,
    /// b_ij in the order of the transposed graph (`b_tr[e] = b[tr_pair[e]]`), so the
    /// force gather streams it; filled by [`Model::prepare`].
    pub b_tr: Vec<Vec3<f64>>,
    /// First-order hourglass control in moment form (filled by [`Model::prepare`]).
    pub hg_moments: HourglassMoments,
    /// Second-order gradient: the fit weights ω_ij in the order of the transposed
    /// graph (filled by [`Model::prepare`]).
    pub om_tr: Vec<f64>,
}

/// The first-order hourglass terms rewritten with constant moments, so no pair loop
/// needs ε_ij itself: with g_ij = w_ij X_ij, M_i = Σ_j w_ij X_ij ⊗ X_ij,
/// m_i = Σ_j g_ij, and per step A_i = Σ_j x_ij ⊗ g_ij, s_i = Σ_j w_ij x_ij (summed in
/// the same pair loop as F_i),
///
/// Q_i = Σ_j h_ij ⊗ X_ij = F_i M_i − A_i,  Σ_j h_ij = F_i m_i − s_i,
/// −h_ik = −F_i g_ik + w_ik (x_k − x_i)   (the gather's transposed term).
#[derive(Clone, Debug, Default)]
pub struct HourglassMoments {
    /// g_ij = w_ij X_ij per pair (owner order), N.
    pub g: Vec<Vec3<f64>>,
    /// g in transposed order, N.
    pub g_tr: Vec<Vec3<f64>>,
    /// w_ij in transposed order, N/m.
    pub w_tr: Vec<f64>,
    /// M_i, N m.
    pub m2: Vec<Mat3<f64>>,
    /// m_i, N.
    pub m1: Vec<Vec3<f64>>,
}

/// Per-particle fields of one evaluation, reused between steps.
#[derive(Clone, Debug, Default)]
pub struct Fields {
    /// Total deformation gradient F_i.
    pub f: Vec<Mat3<f64>>,
    /// Elastic part Fe_i = F_i Fp_i⁻¹.
    pub fe: Vec<Mat3<f64>>,
    /// First Piola stress P(Fe_i), Pa.
    pub p: Vec<Mat3<f64>>,
    /// Stress term S_i = V_i P_i Fp⁻ᵀ + Q_i, N m.
    pub s: Vec<Mat3<f64>>,
    /// Internal force, N.
    pub force: Vec<Vec3<f64>>,
    /// Second-order gradient: the quadratic Taylor coefficients of the motion,
    /// H_i = Σ_j (x_j − x_i) ⊗ e_ij (1/m).
    pub hq: Vec<SMatrix<f64, 3, 6>>,
    /// Second-order gradient with hourglass control: the columns of
    /// U_i = S_i Kb_i − c_i [F_i H_i] (3 × 9, one four-lane column per monomial), the
    /// owner's part of every pair term of the gather.
    pub ucol: Vec<[f64x4; 9]>,
    /// Second-order gradient with hourglass control: the gather's own term of
    /// particle i, Σ_j h_ij − S_i c_i, N.
    pub own: Vec<Vec3<f64>>,
    /// First-order hourglass control: A_i = Σ_j x_ij ⊗ g_ij, N m.
    pub hg_a: Vec<Mat3<f64>>,
    /// First-order hourglass control: s_i = Σ_j w_ij x_ij, N; then Σ_j h_ij.
    /// Second-order gradient: Σ_j ω_ij x_ij, m.
    pub hg_s: Vec<Vec3<f64>>,
}

impl Fields {
    /// Sized for `n` particles.
    pub fn new(n: usize) -> Self {
        Self {
            f: vec![Mat3::identity(); n],
            fe: vec![Mat3::identity(); n],
            p: vec![Mat3::zeros(); n],
            s: vec![Mat3::zeros(); n],
            force: vec![Vec3::zeros(); n],
            hq: Vec::new(),
            ucol: Vec::new(),
            own: Vec::new(),
            hg_a: Vec::new(),
            hg_s: Vec::new(),
        }
    }
}

/// Plastic data per particle: Fp⁻¹ and the material's state.
#[derive(Clone, Debug, Default)]
pub struct Plastic {
    /// Fp⁻¹ per particle (identity for elastic particles).
    pub fp_inv: Vec<Mat3<f64>>,
    /// Plastic state per particle.
    pub state: Vec<PlasticState<f64>>,
}

impl Model {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x0.len()
    }

    /// Whether the model has no particle.
    pub fn is_empty(&self) -> bool {
        self.x0.is_empty()
    }

    /// Fills the derived per-pair data ([`Model::b_tr`]); call after the gradients and
    /// weights are final.
    pub fn prepare(&mut self) {
        let nl = &self.nl;
        self.b_tr = nl.tr_pair.iter().map(|&q| self.cg.b[q as usize]).collect();
        self.hg_moments = HourglassMoments::default();
        self.om_tr = if self.cg.quadratic() {
            nl.tr_pair.iter().map(|&q| self.cg.om[q as usize]).collect()
        } else {
            Vec::new()
        };
        if self.hg_on && !self.cg.quadratic() {
            let n = self.x0.len();
            let hm = &mut self.hg_moments;
            hm.g = self
                .cg
                .xr
                .iter()
                .zip(&self.hg)
                .map(|(x, w)| x * *w)
                .collect();
            hm.g_tr = nl.tr_pair.iter().map(|&q| hm.g[q as usize]).collect();
            hm.w_tr = nl.tr_pair.iter().map(|&q| self.hg[q as usize]).collect();
            hm.m2 = (0..n)
                .map(|i| {
                    nl.pairs(i)
                        .map(|q| self.cg.xr[q] * hm.g[q].transpose())
                        .sum()
                })
                .collect();
            hm.m1 = (0..n).map(|i| nl.pairs(i).map(|q| hm.g[q]).sum()).collect();
        }
    }

    /// Whether the hourglass residual includes the quadratic Taylor term.
    #[inline]
    fn hg_quadratic(&self) -> bool {
        self.hg_on && self.cg.quadratic()
    }

    /// Pass 1: F, Fe (and H for the quadratic hourglass residual).
    pub fn deformation(&self, x: &[Vec3<f64>], plastic: Option<&Plastic>, fields: &mut Fields) {
        let nl = &self.nl;
        let cg = &self.cg;
        if cg.quadratic() {
            self.deformation_quadratic(x, plastic, fields);
            return;
        }
        if self.hg_on {
            let n = self.len();
            fields.hg_a.resize(n, Mat3::zeros());
            fields.hg_s.resize(n, Vec3::zeros());
            let hm = &self.hg_moments;
            fields
                .f
                .par_iter_mut()
                .zip(fields.fe.par_iter_mut())
                .zip(fields.hg_a.par_iter_mut())
                .zip(fields.hg_s.par_iter_mut())
                .enumerate()
                .with_min_len(CHUNK)
                .for_each(|(i, (((f, fe), a), sx))| {
                    let xi = x[i];
                    let r = nl.pairs(i);
                    let mut fa = [0.0f64; 9];
                    let mut aa = [0.0f64; 9];
                    let mut ss = Vec3::zeros();
                    for (((&j, b), g), &w) in nl.index[r.clone()]
                        .iter()
                        .zip(&cg.b[r.clone()])
                        .zip(&hm.g[r.clone()])
                        .zip(&self.hg[r])
                    {
                        let d = x[j as usize] - xi;
                        for c in 0..3 {
                            fa[3 * c] += d[c] * b.x;
                            fa[3 * c + 1] += d[c] * b.y;
                            fa[3 * c + 2] += d[c] * b.z;
                            aa[3 * c] += d[c] * g.x;
                            aa[3 * c + 1] += d[c] * g.y;
                            aa[3 * c + 2] += d[c] * g.z;
                        }
                        ss += d * w;
                    }
                    *f = Mat3::new(
                        fa[0], fa[1], fa[2], fa[3], fa[4], fa[5], fa[6], fa[7], fa[8],
                    );
                    *a = Mat3::new(
                        aa[0], aa[1], aa[2], aa[3], aa[4], aa[5], aa[6], aa[7], aa[8],
                    );
                    *sx = ss;
                    *fe = match plastic {
                        Some(pl) => *f * pl.fp_inv[i],
                        None => *f,
                    };
                });
            return;
        }
        fields
            .f
            .par_iter_mut()
            .zip(fields.fe.par_iter_mut())
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, (f, fe))| {
                *f = cg.deformation_gradient(nl, x, i);
                *fe = match plastic {
                    Some(pl) => *f * pl.fp_inv[i],
                    None => *f,
                };
            });
    }

    /// [`Model::deformation`] for the second-order gradient, in one pair loop per
    /// particle: D_i = Σ_j ω_ij (x_j − x_i) ⊗ (z_ij, 1) (z_ij the rest monomials, from
    /// the rest positions: no per-pair vector is read), then F_i = D_i Kb_iᵀ and
    /// H_i = D_i Ke_iᵀ; the last column, Σ_j ω_ij x_ij, is kept for the hourglass term.
    fn deformation_quadratic(
        &self,
        x: &[Vec3<f64>],
        plastic: Option<&Plastic>,
        fields: &mut Fields,
    ) {
        let nl = &self.nl;
        let cg = &self.cg;
        let x0 = &self.x0;
        let n = self.len();
        fields.hq.resize(n, SMatrix::zeros());
        fields.hg_s.resize(n, Vec3::zeros());
        fields
            .f
            .par_iter_mut()
            .zip(fields.fe.par_iter_mut())
            .zip(fields.hq.par_iter_mut())
            .zip(fields.hg_s.par_iter_mut())
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, (((f, fe), hq), sw))| {
                let (xi, x0i) = (x[i], x0[i]);
                let r = nl.pairs(i);
                let mut d = [f64x4::ZERO; 10];
                for (&j, &om) in nl.index[r.clone()].iter().zip(&cg.om[r]) {
                    let j = j as usize;
                    let z = pair_monomials(&(x0[j] - x0i));
                    let dj = x[j] - xi;
                    let wd = f64x4::new([dj.x * om, dj.y * om, dj.z * om, 0.0]);
                    for (dc, zc) in d.iter_mut().zip(z) {
                        *dc += wd * f64x4::splat(zc);
                    }
                    d[9] += wd;
                }
                // Column b of F (of H) is Σ_c D[:, c] Kb[b][c] (Ke[m][c]): four-lane columns.
                let column = |k: &[f64; 9]| {
                    let mut v = f64x4::ZERO;
                    for (dc, kc) in d.iter().zip(k) {
                        v += *dc * f64x4::splat(*kc);
                    }
                    v.to_array()
                };
                let (kb, ke) = (&cg.kb[i], &cg.ke[i]);
                let fc = kb.map(|k| column(&k));
                *f = Mat3::from_fn(|a, b| fc[b][a]);
                let hc = ke.map(|k| column(&k));
                *hq = SMatrix::<f64, 3, 6>::from_fn(|a, m| hc[m][a]);
                let last = d[9].to_array();
                *sw = Vec3::new(last[0], last[1], last[2]);
                *fe = match plastic {
                    Some(pl) => *f * pl.fp_inv[i],
                    None => *f,
                };
            });
    }

    /// The plastic return on every plastic group, updating Fe and Fp⁻¹ = F⁻¹ Fe.
    /// Returns the number of particles that flowed.
    pub fn plastic_return(&self, fields: &mut Fields, plastic: &mut Plastic) -> usize {
        let mut flowed = 0;
        for g in self.groups.iter().filter(|g| g.plastic) {
            let r = g.range.clone();
            let mat = &g.material;
            flowed += fields.fe[r.clone()]
                .par_chunks_mut(CHUNK)
                .zip(plastic.state[r.clone()].par_chunks_mut(CHUNK))
                .map(|(fe, st)| mat.plastic_return_batch(fe, st))
                .sum::<usize>();
            fields.f[r.clone()]
                .par_iter()
                .zip(fields.fe[r.clone()].par_iter())
                .zip(plastic.fp_inv[r].par_iter_mut())
                .for_each(|((f, fe), fpi)| {
                    if let Some(finv) = f.try_inverse() {
                        let cand = finv * fe;
                        if cand.iter().all(|v| v.is_finite()) {
                            *fpi = cand;
                        }
                    }
                });
        }
        flowed
    }

    /// Pass 1 (stress) and pass 2 (gather): internal forces into `fields.force` from the
    /// F, Fe already in `fields` (see [`Model::deformation`]).
    ///
    /// The stress of a law with a history comes from its rows in `history`
    /// ([`History::first_piola`]).
    pub fn forces(
        &self,
        x: &[Vec3<f64>],
        plastic: Option<&Plastic>,
        history: Option<&History>,
        fields: &mut Fields,
    ) {
        for g in &self.groups {
            let r = g.range.clone();
            let mat = &g.material;
            match (mat.history(), history) {
                (Some(law), Some(h)) => fields.f[r.clone()]
                    .par_chunks(CHUNK)
                    .zip(fields.p[r.clone()].par_chunks_mut(CHUNK))
                    .enumerate()
                    .for_each(|(c, (f, p))| h.first_piola(law, r.start + c * CHUNK, f, p)),
                _ => fields.fe[r.clone()]
                    .par_chunks(CHUNK)
                    .zip(fields.p[r].par_chunks_mut(CHUNK))
                    .for_each(|(fe, p)| mat.first_piola_batch(fe, p)),
            }
        }
        if self.hg_quadratic() {
            self.forces_quadratic_hourglass(x, plastic, fields);
            return;
        }
        if self.hg_on {
            self.forces_hourglass(x, plastic, fields);
            return;
        }
        let nl = &self.nl;
        let cg = &self.cg;
        let b_tr = &self.b_tr;
        let vol = &self.quad;
        let p = &fields.p;
        fields
            .s
            .par_iter_mut()
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, s)| {
                let si = stress_term(p[i], vol[i], plastic, i);
                *s = si;
            });
        let s = &fields.s;
        fields
            .force
            .par_iter_mut()
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(k, out)| {
                let mut grad = -(s[k] * cg.c[k]);
                let r = nl.tr_start[k]..nl.tr_start[k + 1];
                for (&i, b) in nl.tr_owner[r.clone()].iter().zip(&b_tr[r]) {
                    grad += s[i as usize] * b;
                }
                *out = -grad;
            });
    }

    /// [`Model::forces`] after the stress batch, with the first-order hourglass term in
    /// moment form ([`HourglassMoments`]): S_i = V_i P_i + F_i M_i − A_i and
    /// −f_k = −S_k c_k + (F_k m_k − s_k) + Σ_{i: k ∈ N(i)} (S_i b_ik − F_i g_ik + w_ik (x_k − x_i)).
    fn forces_hourglass(&self, x: &[Vec3<f64>], plastic: Option<&Plastic>, fields: &mut Fields) {
        let nl = &self.nl;
        let cg = &self.cg;
        let hm = &self.hg_moments;
        let b_tr = &self.b_tr;
        let vol = &self.quad;
        let f = &fields.f;
        let p = &fields.p;
        let a = &fields.hg_a;
        fields
            .s
            .par_iter_mut()
            .zip(fields.hg_s.par_iter_mut())
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, (s, sx))| {
                let si = stress_term(p[i], vol[i], plastic, i);
                *s = si + f[i] * hm.m2[i] - a[i];
                *sx = f[i] * hm.m1[i] - *sx;
            });
        let s = &fields.s;
        let h_sum = &fields.hg_s;
        fields
            .force
            .par_iter_mut()
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(k, out)| {
                let mut grad = h_sum[k] - s[k] * cg.c[k];
                let xk = x[k];
                let r = nl.tr_start[k]..nl.tr_start[k + 1];
                for (((&i, b), g), &w) in nl.tr_owner[r.clone()]
                    .iter()
                    .zip(&b_tr[r.clone()])
                    .zip(&hm.g_tr[r.clone()])
                    .zip(&hm.w_tr[r])
                {
                    let i = i as usize;
                    grad += s[i] * b - f[i] * g + (xk - x[i]) * w;
                }
                *out = -grad;
            });
    }

    /// [`Model::forces`] after the stress batch, for the second-order gradient with the
    /// hourglass residual ε_ij = F_i X_ij + H_i p₂(X_ij) − x_ij (it vanishes on every
    /// quadratic motion the stencil resolves, so real bending is not penalised).
    ///
    /// With G_i = [F_i H_i] the weighted least-squares fit of i's stencil and the
    /// hourglass weights the fit's own (w_ij = c_i ω_ij), the residual is ω-orthogonal to
    /// the fitted monomials, so Q_i = Σ_j h_ij ⊗ z_ij vanishes and the energy's gradient
    /// is, with T_i = S_i Kb_i (so S_i b_ij = ω_ij T_i z_ij) and U_i = T_i − c_i G_i,
    ///
    /// −f_k = (Σ_j h_kj − T_k Σ_j ω_kj z_kj) + Σ_{i: k ∈ N(i)} ω_ik (U_i z_ik + c_i (x_k − x_i)),
    ///
    /// one 3 × 9 product per pair from the owner's U_i and the rest positions.
    fn forces_quadratic_hourglass(
        &self,
        x: &[Vec3<f64>],
        plastic: Option<&Plastic>,
        fields: &mut Fields,
    ) {
        let nl = &self.nl;
        let cg = &self.cg;
        let vol = &self.quad;
        let scale = &self.hg_scale;
        let x0 = &self.x0;
        let n = self.len();
        fields.ucol.resize(n, [f64x4::ZERO; 9]);
        fields.own.resize(n, Vec3::zeros());
        let f = &fields.f;
        let hq = &fields.hq;
        let p = &fields.p;
        let sw = &fields.hg_s;
        fields
            .s
            .par_iter_mut()
            .zip(fields.ucol.par_iter_mut())
            .zip(fields.own.par_iter_mut())
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, ((s, u), own))| {
                let si = stress_term(p[i], vol[i], plastic, i);
                *s = si;
                let (kb, mz, c) = (&cg.kb[i], &cg.mz[i], scale[i]);
                // Four-lane columns of S_i and of G_i = [F_i H_i].
                let scol = |b: usize| f64x4::new([si[(0, b)], si[(1, b)], si[(2, b)], 0.0]);
                let s_cols = [scol(0), scol(1), scol(2)];
                let (fi, hi) = (&f[i], &hq[i]);
                let g_col = |m: usize| {
                    if m < 3 {
                        f64x4::new([fi[(0, m)], fi[(1, m)], fi[(2, m)], 0.0])
                    } else {
                        let m = m - 3;
                        f64x4::new([hi[(0, m)], hi[(1, m)], hi[(2, m)], 0.0])
                    }
                };
                let cs = f64x4::splat(c);
                // Σ_j h_ij − S_i c_i = Σ_m (c_i G_i − T_i)[:, m] mz_m − c_i Σ_j ω_ij x_ij.
                let mut own_t = f64x4::ZERO;
                for (m, col) in u.iter_mut().enumerate() {
                    let t = s_cols[0] * f64x4::splat(kb[0][m])
                        + s_cols[1] * f64x4::splat(kb[1][m])
                        + s_cols[2] * f64x4::splat(kb[2][m]);
                    let cg_m = cs * g_col(m);
                    own_t += (cg_m - t) * f64x4::splat(mz[m]);
                    *col = t - cg_m;
                }
                let o = own_t.to_array();
                *own = Vec3::new(o[0], o[1], o[2]) - sw[i] * c;
            });
        let ucol = &fields.ucol;
        let own = &fields.own;
        let om_tr = &self.om_tr;
        fields
            .force
            .par_iter_mut()
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(k, out)| {
                let (xk, x0k) = (x[k], x0[k]);
                let o = own[k];
                let mut grad = f64x4::new([o.x, o.y, o.z, 0.0]);
                let r = nl.tr_start[k]..nl.tr_start[k + 1];
                for (&i, &om) in nl.tr_owner[r.clone()].iter().zip(&om_tr[r]) {
                    let i = i as usize;
                    let z = pair_monomials(&(x0k - x0[i]));
                    let d = xk - x[i];
                    let mut v = f64x4::new([d.x, d.y, d.z, 0.0]) * f64x4::splat(scale[i]);
                    for (uc, zc) in ucol[i].iter().zip(z) {
                        v += *uc * f64x4::splat(zc);
                    }
                    grad += v * f64x4::splat(om);
                }
                let g = grad.to_array();
                *out = -Vec3::new(g[0], g[1], g[2]);
            });
    }

    /// Elastic energy Σ V_i Ψ(Fe_i) and hourglass energy, J, from the F, Fe in `fields`
    /// (and, for a law with a history, its rows in `history`).
    pub fn energy(
        &self,
        x: &[Vec3<f64>],
        history: Option<&History>,
        fields: &Fields,
    ) -> (f64, f64) {
        let mut elastic = 0.0;
        let mut psi = Vec::new();
        for g in &self.groups {
            let r = g.range.clone();
            psi.clear();
            psi.resize(r.len(), 0.0);
            match (g.material.history(), history) {
                (Some(law), Some(h)) => {
                    h.energy_density(law, r.start, &fields.f[r.clone()], &mut psi)
                }
                _ => g
                    .material
                    .energy_density_batch(&fields.fe[r.clone()], &mut psi),
            }
            elastic += psi
                .iter()
                .zip(&self.quad[r])
                .map(|(a, v)| a * v)
                .sum::<f64>();
        }
        let hourglass = if self.hg_on {
            // Per-particle terms in parallel, summed in a fixed order (fixed chunks, then
            // the chunk sums in turn): a rayon `sum` splits by the thread count, and this
            // energy feeds the line search and the series, which must not depend on it.
            const CHUNK: usize = 256;
            let n = self.len();
            let partial: Vec<f64> = (0..n.div_ceil(CHUNK))
                .into_par_iter()
                .map(|c| {
                    (c * CHUNK..((c + 1) * CHUNK).min(n))
                        .map(|i| self.hourglass_energy_of(i, x, fields))
                        .sum::<f64>()
                })
                .collect();
            partial.iter().sum()
        } else {
            0.0
        };
        (elastic, hourglass)
    }

    /// The hourglass energy of particle `i`'s pairs, J.
    fn hourglass_energy_of(&self, i: usize, x: &[Vec3<f64>], fields: &Fields) -> f64 {
        let mut e = 0.0;
        for q in self.nl.pairs(i) {
            let j = self.nl.index[q] as usize;
            let eps = if self.cg.quadratic() {
                error_vector_quadratic(&fields.f[i], &fields.hq[i], &self.cg.xr[q], &x[i], &x[j])
            } else {
                error_vector(&fields.f[i], &self.cg.xr[q], &x[i], &x[j])
            };
            e += 0.5 * self.hg[q] * eps.norm_squared();
        }
        e
    }
}

/// The elastic stress term of particle `i`, V_i P_i Fp_i⁻ᵀ (N m): what the corrected
/// gradients contract into forces.
#[inline(always)]
fn stress_term(p: Mat3<f64>, vol: f64, plastic: Option<&Plastic>, i: usize) -> Mat3<f64> {
    let si = p * vol;
    match plastic {
        Some(pl) => si * pl.fp_inv[i].transpose(),
        None => si,
    }
}
