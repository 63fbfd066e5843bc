//! Quasi-Newton minimisation of the incremental potential: L-BFGS whose initial inverse
//! Hessian is a constant, prefactorised, rotation-invariant scalar matrix (Liu, Bouaziz
//! & Kavan 2017, "Quasi-Newton methods for real-time simulation of hyperelastic
//! materials", ACM TOG 36(3); the constant one-matrix idea for SPH solids is Kugelstadt
//! et al. 2021).
//!
//! The scalar matrix over the free particles is
//!
//! P = (w + c/dt) M + Σ_i κ_i V_i Dᵢᵀ D_i + K_hg,
//!
//! with D_i the scalar corrected-gradient operator of particle i (the one Newton's
//! Hessian uses), κ_i the P-wave modulus of particle i's law (λ + 2μ for isotropic
//! laws; 0.5–1.5 × gave the same iteration counts on the cantilever ±1) and K_hg the hourglass Hessian, which is already a scalar times
//! I₃. P ⊗ I₃ is the exact Hessian of an isotropic "Laplacian" material, so it does not
//! change when the body rotates: factorised once (faer sparse Cholesky), it stays a good
//! model of the true Hessian however far the body turns, and each iteration costs one
//! gradient and one scalar solve with three right-hand sides. The curvature the scalar
//! model misses (Poisson coupling, the material's nonlinearity, the geometric stiffness)
//! is learnt by the L-BFGS pairs (s, y), kept across steps because the Hessian changes
//! little from one step to the next.
//!
//! Convergence: ‖∇Φ‖ ≤ tolerance × max(‖∇Φ(x⁰)‖, ‖f_ext‖) over the free particles, x⁰
//! the predictor; the load term keeps a body coming to rest under a load from chasing
//! round-off.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Side};

use deform_core::solver::StepError;

use super::params::NewtonStats;
use super::supernodal;
use super::system::{member, ImplicitState};
use super::{dot, place, Problem, NONE};
use crate::error::SphError;
use crate::forces::Model;

/// The factorised scalar matrix P (see the module text), in single precision: P is
/// only the model Hessian H₀, so f32's 1e−7 relative round-off is far below what
/// L-BFGS corrects anyway, and reading a factor half the size halves the solve
/// (3.9 → 2.0 ms on the cantilever).
pub(crate) struct LaplacianFactor {
    symbolic: SymbolicSparseColMat<usize>,
    /// κ-weighted Laplacian plus hourglass part, without the mass term (assembled in
    /// f64, rounded once to f32 with the mass term added).
    stiffness: Vec<f64>,
    /// Ring position of each column's diagonal entry.
    diag: Vec<usize>,
    values: Vec<f32>,
    cholesky: SymbolicCholesky<usize>,
    l_values: Vec<f32>,
    mem: MemBuffer,
    /// Scratch of the supernodal solves (one per thread).
    local: (Vec<f32>, Vec<f32>),
    /// Mass weight w + c/dt the numeric factor holds (None: not factorised).
    weight: Option<f64>,
    /// Right-hand sides, column-major nf × 3.
    rhs: Vec<f32>,
}

impl LaplacianFactor {
    /// Assembles the stiffness part over `st`'s ring pattern and analyses it.
    pub(crate) fn new(st: &ImplicitState, model: &Model) -> Result<Self, SphError> {
        let nf = st.free.len();
        let n = model.len();
        // κ_i: the P-wave modulus of particle i's law (λ + 2μ for isotropic laws).
        let mut kappa = vec![0.0; n];
        for g in &model.groups {
            let m = g.material.p_wave_modulus();
            kappa[g.range.clone()].iter_mut().for_each(|k| *k = m);
        }
        let mut stiffness = st.hg.clone();
        let stencil = |i: usize| model.nl.start[i + 1] - model.nl.start[i] + 1;
        for l in 0..nf {
            let base = st.ring_start[l];
            for (e, &(i, ll)) in st
                .inc
                .iter()
                .enumerate()
                .take(st.inc_start[l + 1])
                .skip(st.inc_start[l])
            {
                let i = i as usize;
                let (_, dl) = member(model, i, ll as usize);
                let wi = kappa[i] * model.quad[i];
                for t in 0..stencil(i) {
                    let p = st.pos[st.pos_start[e] + t];
                    if p != NONE {
                        let (_, dk) = member(model, i, t);
                        stiffness[base + p as usize] += wi * dl.dot(&dk);
                    }
                }
            }
        }
        let mut col_ptr = Vec::with_capacity(nf + 1);
        col_ptr.push(0usize);
        let mut row_idx = Vec::with_capacity(stiffness.len());
        for l in 0..nf {
            let ring = &st.ring[st.ring_start[l]..st.ring_start[l + 1]];
            row_idx.extend(ring.iter().map(|&k| k as usize));
            col_ptr.push(row_idx.len());
        }
        let diag = (0..nf)
            .map(|l| st.ring_start[l] + st.diag_pos[l] as usize)
            .collect();
        let symbolic = SymbolicSparseColMat::new_checked(nf, nf, col_ptr, None, row_idx);
        // The smaller factor of AMD and a banded ordering along the longest extent
        // (AMD: 2.2 M non-zeros on the cantilever, banded: 1.8 M).
        let (fwd, inv) = banded_ordering(st, model);
        let analyse = |ordering| {
            factorize_symbolic_cholesky(
                symbolic.as_ref(),
                Side::Lower,
                ordering,
                Default::default(),
            )
        };
        let amd = analyse(SymmetricOrdering::Amd);
        let banded = analyse(SymmetricOrdering::Custom(PermRef::new_checked(
            &fwd, &inv, nf,
        )));
        let cholesky = match (amd, banded) {
            (Ok(a), Ok(b)) => Ok(if b.len_val() < a.len_val() { b } else { a }),
            (Ok(a), Err(_)) => Ok(a),
            (Err(_), b) => b,
        }
        .map_err(|e| SphError::Linear(format!("{e:?}")))?;
        let par = crate::implicit::FAER_PAR;
        let req = cholesky
            .factorize_numeric_llt_scratch::<f32>(par, Default::default())
            .or(cholesky.solve_in_place_scratch::<f32>(3, par));
        Ok(Self {
            values: vec![0.0; stiffness.len()],
            l_values: vec![0.0; cholesky.len_val()],
            mem: MemBuffer::new(req),
            local: (Vec::new(), Vec::new()),
            symbolic,
            stiffness,
            diag,
            cholesky,
            weight: None,
            rhs: vec![0.0; 3 * nf],
        })
    }

    /// Non-zeros of the scalar factor.
    pub(crate) fn factor_nonzeros(&self) -> usize {
        self.cholesky.len_val()
    }

    /// Factorises P for mass weight `weight` unless the factor already holds it.
    fn ensure(&mut self, model: &Model, free: &[u32], weight: f64) -> Result<(), String> {
        if self.weight == Some(weight) {
            return Ok(());
        }
        self.values
            .iter_mut()
            .zip(&self.stiffness)
            .for_each(|(o, v)| *o = *v as f32);
        for (l, &p) in free.iter().enumerate() {
            let d = self.diag[l];
            self.values[d] = (self.stiffness[d] + weight * model.mass[p as usize]) as f32;
        }
        let par = crate::implicit::FAER_PAR;
        let a = SparseColMatRef::new(self.symbolic.as_ref(), &self.values);
        self.cholesky
            .factorize_numeric_llt::<f32>(
                &mut self.l_values,
                a,
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut self.mem),
                Default::default(),
            )
            .map_err(|e| format!("the Laplacian preconditioner is not positive definite: {e:?}"))?;
        self.weight = Some(weight);
        Ok(())
    }

    /// v ← (P ⊗ I₃)⁻¹ v for v interleaved (3 per free particle).
    fn apply(&mut self, v: &mut [f64]) {
        let nf = v.len() / 3;
        if let (SymbolicCholeskyRaw::Supernodal(sn), Some(perm)) =
            (self.cholesky.raw(), self.cholesky.perm())
        {
            // The factor's own substitution (module `supernodal`), x on one thread and
            // y, z on the other. One thread solving all three is as fast alone, but
            // the idle one then wakes late for the gradient that follows: the split
            // made the cantilever's gradient 2.6 instead of 3.1 ms (measured with
            // faer's solve, sequential against split).
            let (fwd, inv) = perm.arrays();
            for (i, &f) in fwd.iter().enumerate() {
                for a in 0..3 {
                    self.rhs[a * nf + i] = v[3 * f + a] as f32;
                }
            }
            let (x, yz) = self.rhs.split_at_mut(nf);
            let (y, z) = yz.split_at_mut(nf);
            let values = &self.l_values;
            let (l1, l2) = (&mut self.local.0, &mut self.local.1);
            rayon::join(
                || supernodal::solve_llt(sn, values, &mut [x], l1),
                || supernodal::solve_llt(sn, values, &mut [y, z], l2),
            );
            for (l, &p) in inv.iter().enumerate() {
                for a in 0..3 {
                    v[3 * l + a] = self.rhs[a * nf + p] as f64;
                }
            }
            return;
        }
        // A small or unpermuted factor: faer's solve.
        for l in 0..nf {
            for a in 0..3 {
                self.rhs[a * nf + l] = v[3 * l + a] as f32;
            }
        }
        let llt = LltRef::<'_, usize, f32>::new(&self.cholesky, &self.l_values);
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut self.rhs, nf, 3),
            faer::Par::Seq,
            MemStack::new(&mut self.mem),
        );
        for l in 0..nf {
            for a in 0..3 {
                v[3 * l + a] = self.rhs[a * nf + l] as f64;
            }
        }
    }
}

/// The free particles sorted along the longest extent of their rest positions (then the
/// others): a banded ordering for long bodies. (forward, inverse).
fn banded_ordering(st: &ImplicitState, model: &Model) -> (Vec<usize>, Vec<usize>) {
    let x = |l: usize| model.x0[st.free[l] as usize];
    let nf = st.free.len();
    let (mut lo, mut hi) = (x(0), x(0));
    for l in 0..nf {
        lo = lo.inf(&x(l));
        hi = hi.sup(&x(l));
    }
    let ext = hi - lo;
    let mut axes = [0usize, 1, 2];
    axes.sort_by(|&a, &b| ext[b].total_cmp(&ext[a]));
    let mut fwd: Vec<usize> = (0..nf).collect();
    fwd.sort_by(|&a, &b| {
        let (pa, pb) = (x(a), x(b));
        axes.iter()
            .map(|&k| pa[k].total_cmp(&pb[k]))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut inv = vec![0; nf];
    for (k, &l) in fwd.iter().enumerate() {
        inv[l] = k;
    }
    (fwd, inv)
}

/// The L-BFGS pairs s = Δx, y = Δ∇Φ (newest last), kept across steps.
#[derive(Default)]
pub(crate) struct History {
    s: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    rho: Vec<f64>,
    alpha: Vec<f64>,
}

impl History {
    /// Forgets every pair (the mass weight changed, or a direction was not downhill).
    pub(crate) fn clear(&mut self) {
        self.s.clear();
        self.y.clear();
        self.rho.clear();
    }

    /// Adds a pair when its curvature sᵀy is positive; drops the oldest beyond `m`.
    fn push(&mut self, s: &[f64], y: &[f64], m: usize) {
        let sy = dot(s, y);
        if !(sy > 1e-12 * dot(s, s).sqrt() * dot(y, y).sqrt()) || m == 0 {
            return;
        }
        let (mut sv, mut yv) = if self.s.len() >= m {
            self.rho.remove(0);
            (self.s.remove(0), self.y.remove(0))
        } else {
            (Vec::new(), Vec::new())
        };
        sv.clear();
        sv.extend_from_slice(s);
        yv.clear();
        yv.extend_from_slice(y);
        self.s.push(sv);
        self.y.push(yv);
        self.rho.push(1.0 / sy);
    }

    /// d ← H g by the two-loop recursion with H₀ = P⁻¹ (Nocedal & Wright, Alg. 7.4).
    fn apply(&mut self, d: &mut [f64], factor: &mut LaplacianFactor) {
        let k = self.s.len();
        self.alpha.resize(k, 0.0);
        for j in (0..k).rev() {
            let a = self.rho[j] * dot(&self.s[j], d);
            self.alpha[j] = a;
            axpy(-a, &self.y[j], d);
        }
        factor.apply(d);
        for j in 0..k {
            let b = self.rho[j] * dot(&self.y[j], d);
            axpy(self.alpha[j] - b, &self.s[j], d);
        }
    }
}

fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    y.iter_mut().zip(x).for_each(|(y, x)| *y += a * x);
}

/// Minimises Φ (mass weight `w`, damping weight `cd`) from the current positions by
/// L-BFGS; `st.grad` holds −∇Φ on entry and on exit.
pub(super) fn solve(
    p: &mut Problem,
    st: &mut ImplicitState,
    w: f64,
    cd: f64,
) -> Result<NewtonStats, StepError> {
    let newton = p.newton.clone();
    let mut qn = st
        .quasi_newton
        .take()
        .ok_or_else(|| StepError::NoConvergence("quasi-Newton state missing".into()))?;
    let result = (|| {
        if qn.factor.weight != Some(w + cd) {
            qn.history.clear();
        }
        qn.factor
            .ensure(p.model, &st.free, w + cd)
            .map_err(StepError::NoConvergence)?;
        let n = st.grad.len();
        let mut stats = NewtonStats::default();
        let r0 = dot(&st.grad, &st.grad)
            .sqrt()
            .max(p.load_norm(st))
            .max(f64::MIN_POSITIVE);
        let (g_old, step) = (&mut qn.g_old, &mut qn.step);
        g_old.resize(n, 0.0);
        step.resize(n, 0.0);
        loop {
            let r = dot(&st.grad, &st.grad).sqrt();
            stats.relative_residual = r / r0;
            if r == 0.0 || (stats.iterations > 0 && r <= newton.tolerance * r0) {
                stats.converged = true;
                break;
            }
            if stats.iterations >= newton.max_iterations {
                break;
            }
            // Direction dx = H (−∇Φ); downhill unless the pairs went stale.
            st.dx.copy_from_slice(&st.grad);
            qn.history.apply(&mut st.dx, &mut qn.factor);
            let mut slope = -dot(&st.dx, &st.grad);
            if !(slope < 0.0) {
                qn.history.clear();
                st.dx.copy_from_slice(&st.grad);
                qn.factor.apply(&mut st.dx);
                slope = -dot(&st.dx, &st.grad);
            }
            g_old.copy_from_slice(&st.grad);
            st.x_trial.copy_from_slice(p.x);
            // Gradient-first line search: the step is taken, without evaluating Φ,
            // when the approximate Armijo condition of Hager & Zhang (2005, SIAM J.
            // Optim. 16(1)) holds, ∇Φ(x + s dx)ᵀdx ≤ (1 − 2δ) |∇Φ(x)ᵀdx| with
            // δ = 0.1: the quadratic model of Φ along dx then predicts a decrease of
            // at least δ s |slope| (a step that stopped short, with the derivative
            // still negative, always passes); else Armijo on Φ decides, and s
            // halves when both fail.
            let mut s = 1.0;
            // Φ at the start of the search, evaluated only if the gradient test fails.
            let mut start = None;
            loop {
                place(p.x, &st.x_trial, &st.dx, &st.free, s);
                p.potential_parts(st, w, cd, true, false);
                if !newton.line_search || s < 1e-4 {
                    break;
                }
                let finite = st.grad.iter().all(|v| v.is_finite());
                // st.grad is −∇Φ.
                if finite && -dot(&st.grad, &st.dx) <= 0.8 * slope.abs() {
                    break;
                }
                let start = *start.get_or_insert_with(|| {
                    place(p.x, &st.x_trial, &st.dx, &st.free, 0.0);
                    p.potential_parts(st, w, cd, false, true)
                });
                place(p.x, &st.x_trial, &st.dx, &st.free, s);
                let phi = p.potential_parts(st, w, cd, true, true);
                if finite && phi.is_finite() && phi <= start + 1e-4 * s * slope {
                    break;
                }
                s *= 0.5;
            }
            stats.iterations += 1;
            // s = Δx, y = Δ∇Φ = −(Δ grad).
            for (k, v) in step.iter_mut().enumerate() {
                *v = st.dx[k] * s;
            }
            g_old.iter_mut().zip(&st.grad).for_each(|(o, g)| *o -= g);
            qn.history.push(step, g_old, newton.lbfgs_history);
        }
        Ok(stats)
    })();
    st.quasi_newton = Some(qn);
    result
}

/// Everything the quasi-Newton method keeps between steps.
pub(crate) struct QuasiNewton {
    pub(crate) factor: LaplacianFactor,
    pub(crate) history: History,
    /// Scratch of an iteration: the previous −∇Φ, then y; the step s.
    g_old: Vec<f64>,
    step: Vec<f64>,
}

impl QuasiNewton {
    pub(crate) fn new(factor: LaplacianFactor) -> Self {
        Self {
            factor,
            history: History::default(),
            g_old: Vec::new(),
            step: Vec::new(),
        }
    }
}
