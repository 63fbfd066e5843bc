//! Linear solves of the assembled system: faer's sparse Cholesky (the symbolic analysis
//! once, the numeric factor per Newton iteration into a reused buffer, or kept across
//! iterations and steps), and block-Jacobi preconditioned conjugate gradients as the
//! fallback.

use faer::dyn_stack::MemStack;
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Side};

use deform_core::{Mat3, Vec3};

use super::params::NewtonParams;
use super::system::ImplicitState;
use super::{dot, FAER_PAR};

impl ImplicitState {
    /// Solves A dx = rhs (dx overwritten). Returns CG iterations (0: Cholesky).
    pub(super) fn solve(&mut self, params: &NewtonParams) -> Result<(usize, bool), String> {
        let n = self.grad.len();
        if let (Some(sym), Some(mem)) = (self.cholesky.as_ref(), self.mem.as_mut()) {
            let par = FAER_PAR;
            let a = SparseColMatRef::new(self.symbolic.as_ref(), &self.values);
            let res = sym.factorize_numeric_llt::<f64>(
                &mut self.l_values,
                a,
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(mem),
                Default::default(),
            );
            if let Ok(llt) = res {
                self.dx.copy_from_slice(&self.grad);
                llt.solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(&mut self.dx, n, 1),
                    par,
                    MemStack::new(mem),
                );
                if self.dx.iter().all(|v| v.is_finite()) {
                    return Ok((0, false));
                }
            }
        }
        self.factor_weight = None;
        self.cg_solve(params).map(|k| (k, true))
    }

    /// Solves with the stored factor (no assembly); false when there is none.
    pub(super) fn solve_reused(&mut self) -> bool {
        let n = self.grad.len();
        let (Some(sym), Some(mem)) = (self.cholesky.as_ref(), self.mem.as_mut()) else {
            return false;
        };
        let par = FAER_PAR;
        let llt =
            faer::sparse::linalg::cholesky::LltRef::<'_, usize, f64>::new(sym, &self.l_values);
        self.dx.copy_from_slice(&self.grad);
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut self.dx, n, 1),
            par,
            MemStack::new(mem),
        );
        self.dx.iter().all(|v| v.is_finite())
    }

    pub(super) fn cg_solve(&mut self, params: &NewtonParams) -> Result<usize, String> {
        let n = self.grad.len();
        let nf = self.free.len();
        let mut cg = std::mem::take(&mut self.cg);
        cg.r.resize(n, 0.0);
        cg.z.resize(n, 0.0);
        cg.p.resize(n, 0.0);
        cg.q.resize(n, 0.0);
        cg.precond.resize(nf, Mat3::identity());
        let col_ptr = self.symbolic.col_ptr();
        for l in 0..nf {
            let len = self.ring_start[l + 1] - self.ring_start[l];
            let base = col_ptr[3 * l];
            let p = self.diag_pos[l] as usize;
            let d = Mat3::from_fn(|a2, a| self.values[base + a * 3 * len + 3 * p + a2]);
            cg.precond[l] = d
                .try_inverse()
                .unwrap_or_else(|| Mat3::from_diagonal(&d.diagonal().map(|v| 1.0 / v.max(1e-300))));
        }
        let precond = |r: &[f64], z: &mut [f64], pc: &[Mat3<f64>]| {
            for l in 0..nf {
                let v = pc[l] * Vec3::new(r[3 * l], r[3 * l + 1], r[3 * l + 2]);
                z[3 * l..3 * l + 3].copy_from_slice(v.as_slice());
            }
        };
        self.dx.iter_mut().for_each(|v| *v = 0.0);
        cg.r.copy_from_slice(&self.grad);
        let bnorm = dot(&cg.r, &cg.r).sqrt();
        if bnorm == 0.0 {
            self.cg = cg;
            return Ok(0);
        }
        precond(&cg.r, &mut cg.z, &cg.precond);
        cg.p.copy_from_slice(&cg.z);
        let mut rz = dot(&cg.r, &cg.z);
        let mut k = 0;
        let result = loop {
            if dot(&cg.r, &cg.r).sqrt() <= params.cg_tolerance * bnorm {
                break Ok(k);
            }
            if k >= params.cg_max_iterations {
                break Err(format!(
                    "CG did not reach {:.1e} in {} iterations (residual {:.3e})",
                    params.cg_tolerance,
                    k,
                    dot(&cg.r, &cg.r).sqrt() / bnorm
                ));
            }
            self.matvec(&cg.p, &mut cg.q);
            let pq = dot(&cg.p, &cg.q);
            if !(pq > 0.0) {
                break Err(format!("CG met a non-positive curvature {pq:.3e}"));
            }
            let alpha = rz / pq;
            for i in 0..n {
                self.dx[i] += alpha * cg.p[i];
                cg.r[i] -= alpha * cg.q[i];
            }
            precond(&cg.r, &mut cg.z, &cg.precond);
            let rz_new = dot(&cg.r, &cg.z);
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..n {
                cg.p[i] = cg.z[i] + beta * cg.p[i];
            }
            k += 1;
        };
        self.cg = cg;
        result
    }
}
