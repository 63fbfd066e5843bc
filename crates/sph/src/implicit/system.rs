//! System assembly: the sparse pattern of the two-ring stencil over the free particles,
//! built once with a position map, and the Hessian w M + K_el + K_hg assembled into it
//! as a parallel gather per column block ([`ImplicitState`]).

use faer::dyn_stack::MemBuffer;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymbolicCholesky};
use faer::sparse::SymbolicSparseColMat;
use faer::Side;
use rayon::prelude::*;

use deform_core::math::Mat9;
use deform_core::{Mat3, Vec3};

use super::params::{LinearSolver, NewtonParams, NonlinearMethod};
use super::quasi_newton::{LaplacianFactor, QuasiNewton};
use super::{FAER_PAR, NONE};
use crate::boundary::Kinematic;
use crate::corrected_gradient::quadratic_monomials;
use crate::error::SphError;
use crate::forces::Model;

/// The sparse system's structure and buffers, built once.
pub struct ImplicitState {
    /// Particle → free index (NONE when fixed/prescribed).
    pub(super) dof: Vec<u32>,
    /// Free index → particle.
    pub(super) free: Vec<u32>,
    /// Column block l: ring (sorted free indices of the rows) `ring[ring_start[l]..]`.
    pub(super) ring_start: Vec<usize>,
    pub(super) ring: Vec<u32>,
    /// Column block l: incident particles (i, local index of l in S_i).
    pub(super) inc_start: Vec<usize>,
    pub(super) inc: Vec<(u32, u32)>,
    /// Per incident entry e: positions in ring(l) of the members of S_i (NONE if not free).
    pub(super) pos_start: Vec<usize>,
    pub(super) pos: Vec<u32>,
    /// Ring position of the diagonal block per column.
    pub(super) diag_pos: Vec<u32>,
    /// Hourglass Hessian scalar per ring entry (times I₃).
    pub(super) hg: Vec<f64>,
    pub(super) symbolic: SymbolicSparseColMat<usize>,
    pub(super) values: Vec<f64>,
    pub(super) cholesky: Option<SymbolicCholesky<usize>>,
    pub(super) l_values: Vec<f64>,
    pub(super) mem: Option<MemBuffer>,
    pub(super) tangents: Vec<Mat9<f64>>,
    pub(super) grad: Vec<f64>,
    pub(super) dx: Vec<f64>,
    pub(super) x_n: Vec<Vec3<f64>>,
    pub(super) x_tilde: Vec<Vec3<f64>>,
    pub(super) x_trial: Vec<Vec3<f64>>,
    pub(super) cg: CgScratch,
    /// Mass weight the stored factor was built with, and its age in steps (reuse).
    pub(super) factor_weight: Option<f64>,
    pub(super) factor_age: usize,
    /// The quasi-Newton method's factor and pairs.
    pub(super) quasi_newton: Option<QuasiNewton>,
}

#[derive(Default)]
pub(super) struct CgScratch {
    pub(super) r: Vec<f64>,
    pub(super) z: Vec<f64>,
    pub(super) p: Vec<f64>,
    pub(super) q: Vec<f64>,
    pub(super) precond: Vec<Mat3<f64>>,
}

/// Member t of particle i's stencil S_i = {i} ∪ N(i): (particle, d_it) with
/// d_i0 = −c_i and d_it = b_{i, t−1}.
#[inline]
pub(super) fn member(model: &Model, i: usize, t: usize) -> (usize, Vec3<f64>) {
    if t == 0 {
        (i, -model.cg.c[i])
    } else {
        let p = model.nl.start[i] + t - 1;
        (model.nl.index[p] as usize, model.cg.b[p])
    }
}

impl ImplicitState {
    pub(crate) fn new(
        model: &Model,
        kin: &[Kinematic],
        params: &NewtonParams,
    ) -> Result<Self, SphError> {
        let n = model.len();
        let nl = &model.nl;
        let mut dof = vec![NONE; n];
        let mut free = Vec::new();
        for i in 0..n {
            if kin[i] == Kinematic::Free {
                dof[i] = free.len() as u32;
                free.push(i as u32);
            }
        }
        let nf = free.len();
        let stencil = |i: usize| nl.start[i + 1] - nl.start[i] + 1;
        // Incident entries and rings per free column.
        let mut ring_start = vec![0usize];
        let mut ring = Vec::new();
        let mut inc_start = vec![0usize];
        let mut inc = Vec::new();
        let mut mark = vec![NONE; n];
        let mut total_pos = 0usize;
        for (l, &pl) in free.iter().enumerate() {
            let pl = pl as usize;
            let mut incident = vec![(pl as u32, 0u32)];
            for e in nl.tr_start[pl]..nl.tr_start[pl + 1] {
                let i = nl.tr_owner[e] as usize;
                let q = nl.tr_pair[e] as usize;
                incident.push((i as u32, (q - nl.start[i] + 1) as u32));
            }
            let start = ring.len();
            for &(i, _) in &incident {
                let i = i as usize;
                total_pos += stencil(i);
                for t in 0..stencil(i) {
                    let (k, _) = member(model, i, t);
                    if dof[k] != NONE && mark[k] != l as u32 {
                        mark[k] = l as u32;
                        ring.push(dof[k]);
                    }
                }
            }
            ring[start..].sort_unstable();
            ring_start.push(ring.len());
            inc.extend_from_slice(&incident);
            inc_start.push(inc.len());
        }
        if total_pos > 400_000_000 {
            return Err(SphError::Invalid {
                name: "support".into(),
                problem: format!("the implicit assembly map would hold {total_pos} entries; use a smaller support"),
            });
        }
        // Position map.
        let mut pos_start = Vec::with_capacity(inc.len() + 1);
        pos_start.push(0);
        let mut pos = Vec::with_capacity(total_pos);
        let mut diag_pos = vec![0u32; nf];
        let mut where_ = vec![NONE; nf];
        for l in 0..nf {
            let r = &ring[ring_start[l]..ring_start[l + 1]];
            for (a, &k) in r.iter().enumerate() {
                where_[k as usize] = a as u32;
            }
            diag_pos[l] = where_[l];
            for &(i, _) in &inc[inc_start[l]..inc_start[l + 1]] {
                let i = i as usize;
                for t in 0..stencil(i) {
                    let (k, _) = member(model, i, t);
                    pos.push(if dof[k] == NONE {
                        NONE
                    } else {
                        where_[dof[k] as usize]
                    });
                }
                pos_start.push(pos.len());
            }
        }
        // Hourglass Hessian per ring entry: Σ_m w_im s_im,k s_im,l over incident i.
        let mut hg = vec![0.0; ring.len()];
        if model.hg_on {
            let mut e = 0usize;
            let mut s_l = Vec::new();
            for l in 0..nf {
                let base = ring_start[l];
                for &(i, ll) in &inc[inc_start[l]..inc_start[l + 1]] {
                    let i = i as usize;
                    let ll = ll as usize;
                    let pairs = nl.pairs(i);
                    let coef = |m: usize, t: usize| -> f64 {
                        // coefficient of x_{member t} in ε_im (pair index m).
                        let xr = model.cg.xr[m];
                        let (_, d) = member(model, i, t);
                        let mut s = d.dot(&xr);
                        if model.cg.quadratic() {
                            // ε_im also holds H_i p₂(X_im) (second-order residual).
                            let e = if t == 0 {
                                -model.cg.ce[i]
                            } else {
                                model.cg.e[nl.start[i] + t - 1]
                            };
                            s += e.dot(&quadratic_monomials(&xr));
                        }
                        if t == 0 {
                            s += 1.0;
                        }
                        if t >= 1 && nl.start[i] + t - 1 == m {
                            s -= 1.0;
                        }
                        s
                    };
                    s_l.clear();
                    s_l.extend(pairs.clone().map(|m| model.hg[m] * coef(m, ll)));
                    for t in 0..stencil(i) {
                        let p = pos[pos_start[e] + t];
                        if p != NONE {
                            let v: f64 = pairs.clone().zip(&s_l).map(|(m, w)| w * coef(m, t)).sum();
                            hg[base + p as usize] += v;
                        }
                    }
                    e += 1;
                }
            }
        }
        // Scalar CSC (full symmetric storage): column 3l + a holds rows 3k + a' for k in ring(l).
        let mut col_ptr = Vec::with_capacity(3 * nf + 1);
        col_ptr.push(0usize);
        let mut row_idx = Vec::with_capacity(9 * ring.len());
        for l in 0..nf {
            let r = &ring[ring_start[l]..ring_start[l + 1]];
            for _a in 0..3 {
                for &k in r {
                    for a2 in 0..3 {
                        row_idx.push(3 * k as usize + a2);
                    }
                }
                col_ptr.push(row_idx.len());
            }
        }
        let nnz = row_idx.len();
        let symbolic = SymbolicSparseColMat::new_checked(3 * nf, 3 * nf, col_ptr, None, row_idx);
        let quasi = params.method == NonlinearMethod::QuasiNewton;
        let want_cholesky = !quasi
            && match params.linear {
                LinearSolver::Cg => false,
                LinearSolver::Cholesky => true,
                LinearSolver::Auto => 3 * nf <= params.cholesky_max_dofs,
            };
        let mut cholesky = None;
        let mut l_values = Vec::new();
        let mut mem = None;
        if want_cholesky && nf > 0 {
            let sym = factorize_symbolic_cholesky(
                symbolic.as_ref(),
                Side::Lower,
                Default::default(),
                Default::default(),
            )
            .map_err(|e| SphError::Linear(format!("{e:?}")))?;
            let too_big = params.linear == LinearSolver::Auto && sym.len_val() > 150_000_000;
            if !too_big {
                l_values = vec![0.0; sym.len_val()];
                let par = FAER_PAR;
                let req = sym
                    .factorize_numeric_llt_scratch::<f64>(par, Default::default())
                    .or(sym.solve_in_place_scratch::<f64>(1, par));
                mem = Some(MemBuffer::new(req));
                cholesky = Some(sym);
            }
        }
        let mut st = Self {
            dof,
            free,
            ring_start,
            ring,
            inc_start,
            inc,
            pos_start,
            pos,
            diag_pos,
            hg,
            symbolic,
            // The quasi-Newton method never assembles the block Hessian.
            values: vec![0.0; if quasi { 0 } else { nnz }],
            cholesky,
            l_values,
            mem,
            tangents: vec![Mat9::zeros(); if quasi { 0 } else { n }],
            grad: vec![0.0; 3 * nf],
            dx: vec![0.0; 3 * nf],
            x_n: vec![Vec3::zeros(); n],
            x_tilde: vec![Vec3::zeros(); n],
            x_trial: vec![Vec3::zeros(); n],
            cg: CgScratch::default(),
            factor_weight: None,
            factor_age: 0,
            quasi_newton: None,
        };
        if quasi && nf > 0 {
            st.quasi_newton = Some(QuasiNewton::new(LaplacianFactor::new(&st, model)?));
        }
        Ok(st)
    }

    /// Number of scalar unknowns.
    pub fn unknowns(&self) -> usize {
        3 * self.free.len()
    }

    /// Stored non-zeros of the system matrix (both triangles).
    pub fn nonzeros(&self) -> usize {
        self.symbolic.row_idx().len()
    }

    /// Non-zeros of the Cholesky factor, if factorising (the scalar Laplacian's with
    /// the quasi-Newton method).
    pub fn factor_nonzeros(&self) -> Option<usize> {
        match &self.quasi_newton {
            Some(q) => Some(q.factor.factor_nonzeros()),
            None => self.cholesky.as_ref().map(|c| c.len_val()),
        }
    }

    /// Fills `values` with w_m M + K_el + K_hg at the tangents in `self.tangents`.
    pub(super) fn assemble(
        &mut self,
        model: &Model,
        fp_inv: Option<&[Mat3<f64>]>,
        mass_weight: f64,
    ) {
        let nf = self.free.len();
        let col_ptr = self.symbolic.col_ptr();
        // Split values into per-column-block slices.
        let mut slices: Vec<&mut [f64]> = Vec::with_capacity(nf);
        let mut rest: &mut [f64] = &mut self.values;
        for l in 0..nf {
            let len = col_ptr[3 * l + 3] - col_ptr[3 * l];
            let (a, b) = rest.split_at_mut(len);
            slices.push(a);
            rest = b;
        }
        let (ring_start, inc_start, inc, pos_start, pos, hg, diag_pos, free, tangents) = (
            &self.ring_start,
            &self.inc_start,
            &self.inc,
            &self.pos_start,
            &self.pos,
            &self.hg,
            &self.diag_pos,
            &self.free,
            &self.tangents,
        );
        let nl = &model.nl;
        slices.into_par_iter().enumerate().for_each(|(l, vals)| {
            let len = ring_start[l + 1] - ring_start[l];
            // vals layout: column a (0..3) at a*3*len, row block p at 3p + a'.
            vals.iter_mut().for_each(|v| *v = 0.0);
            let mut add = |p: usize, a2: usize, a: usize, v: f64| {
                vals[a * 3 * len + 3 * p + a2] += v;
            };
            for p in 0..len {
                let h = hg[ring_start[l] + p];
                if h != 0.0 {
                    for a in 0..3 {
                        add(p, a, a, h);
                    }
                }
            }
            let pl = free[l] as usize;
            let dm = mass_weight * model.mass[pl];
            for a in 0..3 {
                add(diag_pos[l] as usize, a, a, dm);
            }
            for (e, &(i, ll)) in inc
                .iter()
                .enumerate()
                .take(inc_start[l + 1])
                .skip(inc_start[l])
            {
                let i = i as usize;
                let c = &tangents[i];
                let vi = model.quad[i];
                let fpt = fp_inv.map(|f| f[i].transpose());
                let eff = |d: Vec3<f64>| match fpt {
                    Some(m) => m * d,
                    None => d,
                };
                let (_, dl) = member(model, i, ll as usize);
                let dl = eff(dl);
                // G[:, a] = Σ_c C[:, 3c + a] d_l[c]   (9×3)
                let mut g = nalgebra::SMatrix::<f64, 9, 3>::zeros();
                for a in 0..3 {
                    let col =
                        c.column(a) * dl[0] + c.column(3 + a) * dl[1] + c.column(6 + a) * dl[2];
                    g.set_column(a, &col);
                }
                let m = nl.start[i + 1] - nl.start[i] + 1;
                for t in 0..m {
                    let p = pos[pos_start[e] + t];
                    if p == NONE {
                        continue;
                    }
                    let (_, dk) = member(model, i, t);
                    let dk = eff(dk) * vi;
                    for a in 0..3 {
                        for a2 in 0..3 {
                            let v = dk[0] * g[(a2, a)]
                                + dk[1] * g[(3 + a2, a)]
                                + dk[2] * g[(6 + a2, a)];
                            add(p as usize, a2, a, v);
                        }
                    }
                }
            }
        });
    }

    /// y = A x with the assembled matrix.
    pub(super) fn matvec(&self, x: &[f64], y: &mut [f64]) {
        let col_ptr = self.symbolic.col_ptr();
        let rows = self.symbolic.row_idx();
        let vals = &self.values;
        y.par_iter_mut()
            .enumerate()
            .with_min_len(256)
            .for_each(|(c, out)| {
                let mut s = 0.0;
                for e in col_ptr[c]..col_ptr[c + 1] {
                    s += vals[e] * x[rows[e]];
                }
                *out = s;
            });
    }
}

/// Projects a symmetric 9×9 matrix to its positive semi-definite part.
pub fn project_psd(c: &Mat9<f64>) -> Mat9<f64> {
    let sym = (c + c.transpose()) * 0.5;
    if sym.cholesky().is_some() {
        return sym;
    }
    let eig = sym.symmetric_eigen();
    let mut d = eig.eigenvalues;
    d.iter_mut().for_each(|v| *v = v.max(0.0));
    eig.eigenvectors * Mat9::from_diagonal(&d) * eig.eigenvectors.transpose()
}

#[cfg(test)]
#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Integrator;
    use crate::particles::{Centering, ParticleSet};
    use crate::solver::{BodySpec, Boundary, SphParams, SphSolver};
    use deform_core::material::Params;

    /// The assembled Hessian (mass weight 0) times a vector equals the finite
    /// difference of the internal forces along it.
    #[test]
    fn assembled_hessian_matches_force_differences() {
        let mat = deform_materials::registry()
            .create::<f64>(
                "neo-hookean",
                Params::new()
                    .with("youngs_modulus", 1000.0)
                    .with("poisson_ratio", 0.3),
            )
            .unwrap();
        let set = ParticleSet::lattice([0.0; 3], [0.3, 0.2, 0.2], 0.1, Centering::Node).unwrap();
        use crate::corrected_gradient::GradientOrder::{Linear, Quadratic};
        use crate::solver::Support;
        for (hg, gradient, sup) in [
            (0.0, Linear, 2.0),
            (0.7, Linear, 2.0),
            (0.0, Quadratic, 2.5),
            (0.7, Quadratic, 2.5),
        ] {
            let params = SphParams {
                integrator: Integrator::BackwardEuler,
                hourglass: hg,
                gradient,
                support: Support::Spacings(sup),
                ..Default::default()
            };
            let body = BodySpec {
                particles: set.clone(),
                material: mat.clone(),
                material_name: "nh".into(),
                material_id: 0,
                density: 10.0,
                velocity: [0.0; 3],
                angular_velocity: None,
                initial_deformation: None,
            };
            let mut s = SphSolver::new(vec![body], params, Boundary::default()).unwrap();
            let mut seed = 3u64;
            let mut rnd = || {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            };
            let x: Vec<Vec3<f64>> = s
                .rest_positions()
                .iter()
                .map(|p| {
                    Vec3::new(1.05 * p.x, p.y, 0.98 * p.z) + Vec3::new(rnd(), rnd(), rnd()) * 1e-3
                })
                .collect();
            s.set_positions(&x).unwrap();
            let (st, model, fields) = s.implicit_parts().unwrap();
            for i in 0..x.len() {
                // The exact tangent (not the SPD projection Newton uses): the assembly is
                // linear in the tangents, and the second-order gradient's noisier surface
                // F can leave a particle where the projection clips an eigenvalue.
                let t = model.groups[0].material.tangent(&fields.fe[i]);
                st.tangents[i] = (t + t.transpose()) * 0.5;
            }
            st.assemble(model, None, 0.0);
            let n = 3 * x.len();
            let dir: Vec<f64> = (0..n).map(|_| rnd()).collect();
            let mut hv = vec![0.0; n];
            st.matvec(&dir, &mut hv);
            let eps = 1e-6;
            let shifted = |sign: f64| {
                let xs: Vec<Vec3<f64>> = (0..x.len())
                    .map(|i| {
                        x[i] + Vec3::new(dir[3 * i], dir[3 * i + 1], dir[3 * i + 2]) * (sign * eps)
                    })
                    .collect();
                let mut s2 = SphSolver::new(
                    vec![BodySpec {
                        particles: set.clone(),
                        material: mat.clone(),
                        material_name: "nh".into(),
                        material_id: 0,
                        density: 10.0,
                        velocity: [0.0; 3],
                        angular_velocity: None,
                        initial_deformation: None,
                    }],
                    SphParams {
                        hourglass: hg,
                        gradient,
                        support: Support::Spacings(sup),
                        ..Default::default()
                    },
                    Boundary::default(),
                )
                .unwrap();
                s2.set_positions(&xs).unwrap();
                s2.internal_forces().to_vec()
            };
            let (fp, fm) = (shifted(1.0), shifted(-1.0));
            let scale = hv.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for i in 0..x.len() {
                for d in 0..3 {
                    let fd = -(fp[i][d] - fm[i][d]) / (2.0 * eps);
                    assert!(
                        (fd - hv[3 * i + d]).abs() < 1e-5 * scale,
                        "hg {hg} particle {i}.{d}: {fd} vs {}",
                        hv[3 * i + d]
                    );
                }
            }
        }
    }
}
