//! Implicit integrators as minimisation of the incremental potential (`docs/sph.md`):
//!
//! Φ(x) = Σ_i (w m_i / 2) |x_i − x̃_i|² + (c m_i / (2 dt)) |x_i − x_n,i|² + E(x) − f_extᵀ x
//!        (+ penalty contact energies),
//!
//! over the free particles (fixed and prescribed ones are placed first and stay put).
//! * Backward Euler: w = 1/dt², x̃ = x_n + dt v_n; v_{n+1} = (x − x_n)/dt.
//! * Newmark average acceleration (β = ¼, γ = ½): w = 1/(β dt²),
//!   x̃ = x_n + dt v_n + dt² (½ − β) a_n; a_{n+1} = (x − x̃)/(β dt²),
//!   v_{n+1} = v_n + dt ((1 − γ) a_n + γ a_{n+1}) (Newmark 1959; the minimisation form is
//!   Kane, Marsden, Ortiz & West 2000, "Variational integrators and the Newmark
//!   algorithm").
//! * Linearised (the source report's eq. 12): backward Euler with one Newton solve.
//!
//! c is the mass-proportional damping coefficient (the damping force −c m v_{n+1} with
//! v_{n+1} ≈ (x − x_n)/dt, also used with Newmark).
//!
//! Newton: ∇Φ from the exact internal forces; Hessian w M + c/dt M + K_el + K_hg with
//! K_el = Σ_i V_i Dᵢᵀ C̃_i D_i, C̃_i the material tangent ∂P/∂F at Fe_i projected to its
//! positive semi-definite part (eigenvalues clamped at 0; Teran et al. 2005 project
//! per element in the same spirit), D_i = ∂vec F_i/∂x, and K_hg the constant hourglass
//! Hessian. The 3×3-blocked sparse matrix over the free particles has the pattern of the
//! two-ring stencil, built once with a position map so assembly is a parallel gather
//! per column block. It is solved by faer's sparse Cholesky (symbolic analysis with AMD
//! once, numeric factorisation per Newton iteration into a reused buffer) or by
//! block-Jacobi preconditioned conjugate gradients (the fallback when the factor is too
//! large or a pivot fails). Backtracking (Armijo) line search on Φ.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymbolicCholesky};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Side};
use rayon::prelude::*;

use deform_core::math::Mat9;
use deform_core::solver::StepError;
use deform_core::{Mat3, Vec3};

use crate::boundary::Contact;
use crate::corrected_gradient::quadratic_monomials;
use crate::error::SphError;
use crate::forces::Model;
use crate::solver::{Integrator, Kinematic, SphSolver};

mod quasi_newton;
mod supernodal;

use quasi_newton::{LaplacianFactor, QuasiNewton};

const NONE: u32 = u32::MAX;

/// How the implicit step minimises the incremental potential.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NonlinearMethod {
    /// Newton with the SPD-projected assembled Hessian.
    #[default]
    Newton,
    /// L-BFGS with a constant prefactorised scalar Laplacian as the initial inverse
    /// Hessian (see `implicit/quasi_newton.rs`).
    QuasiNewton,
}

impl NonlinearMethod {
    /// Parses a scene name: `newton`, `quasi-newton`.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "newton" => Some(NonlinearMethod::Newton),
            "quasi-newton" => Some(NonlinearMethod::QuasiNewton),
            _ => None,
        }
    }
}

/// Linear solver of the Newton systems.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LinearSolver {
    /// Cholesky when the factor fits (`cholesky_max_dofs`, factor size), else CG.
    #[default]
    Auto,
    /// Sparse Cholesky (faer), CG when a pivot fails.
    Cholesky,
    /// Block-Jacobi preconditioned conjugate gradients.
    Cg,
}

impl LinearSolver {
    /// Parses a scene name: `auto`, `cholesky`, `cg`.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "auto" => Some(LinearSolver::Auto),
            "cholesky" => Some(LinearSolver::Cholesky),
            "cg" => Some(LinearSolver::Cg),
            _ => None,
        }
    }
}

/// Newton settings.
#[derive(Clone, Debug, PartialEq)]
pub struct NewtonParams {
    /// Convergence when ‖∇Φ‖₂ ≤ tolerance × max(‖∇Φ at the first iterate‖₂, ‖f_ext‖₂
    /// over the free particles) (default 1e−6): the load floor keeps a body at rest
    /// under a load from chasing round-off.
    pub tolerance: f64,
    /// Most Newton iterations per step (default 25); more is a `NoConvergence` error
    /// only when `fail_on_no_convergence` is set, else the step is accepted.
    pub max_iterations: usize,
    /// Whether missing convergence fails the step (default false: accept and count).
    pub fail_on_no_convergence: bool,
    /// Linear solver.
    pub linear: LinearSolver,
    /// Relative residual of CG (default 1e−8).
    pub cg_tolerance: f64,
    /// Most CG iterations per solve (default 2000).
    pub cg_max_iterations: usize,
    /// Backtracking line search on Φ (default true).
    pub line_search: bool,
    /// Largest system (scalar unknowns) `Auto` factorises (default 60 000).
    pub cholesky_max_dofs: usize,
    /// Reuse the last Cholesky factor across Newton iterations and steps (modified
    /// Newton, in the spirit of Kugelstadt et al. 2021's prefactorised solver): the
    /// Hessian is re-assembled and re-factorised only when an iteration reduces ‖∇Φ‖ by
    /// less than half, the step size changed, or at a step's first iteration when the
    /// factor is older than `refactor_steps` steps. Default false (full Newton).
    pub reuse_factor: bool,
    /// Steps a reused factor may age before a step starts with a fresh one (default 10).
    pub refactor_steps: usize,
    /// Newton or quasi-Newton (default Newton).
    pub method: NonlinearMethod,
    /// L-BFGS pairs kept by the quasi-Newton method (default 8).
    pub lbfgs_history: usize,
}

impl Default for NewtonParams {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            max_iterations: 25,
            fail_on_no_convergence: false,
            linear: LinearSolver::Auto,
            cg_tolerance: 1e-8,
            cg_max_iterations: 2000,
            line_search: true,
            cholesky_max_dofs: 60_000,
            reuse_factor: false,
            refactor_steps: 10,
            method: NonlinearMethod::Newton,
            lbfgs_history: 8,
        }
    }
}

/// What the last implicit step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NewtonStats {
    /// Newton iterations (linear solves).
    pub iterations: usize,
    /// CG iterations summed over the solves (0 with Cholesky).
    pub cg_iterations: usize,
    /// Final ‖∇Φ‖₂ / first ‖∇Φ‖₂.
    pub relative_residual: f64,
    /// Whether the tolerance was met.
    pub converged: bool,
    /// Whether CG solved at least one system.
    pub used_cg: bool,
    /// Numeric factorisations (assemblies) in the step (≤ iterations with `reuse_factor`).
    pub factorisations: usize,
}

/// The sparse system's structure and buffers, built once.
pub struct ImplicitState {
    /// Particle → free index (NONE when fixed/prescribed).
    dof: Vec<u32>,
    /// Free index → particle.
    free: Vec<u32>,
    /// Column block l: ring (sorted free indices of the rows) `ring[ring_start[l]..]`.
    ring_start: Vec<usize>,
    ring: Vec<u32>,
    /// Column block l: incident particles (i, local index of l in S_i).
    inc_start: Vec<usize>,
    inc: Vec<(u32, u32)>,
    /// Per incident entry e: positions in ring(l) of the members of S_i (NONE if not free).
    pos_start: Vec<usize>,
    pos: Vec<u32>,
    /// Ring position of the diagonal block per column.
    diag_pos: Vec<u32>,
    /// Hourglass Hessian scalar per ring entry (times I₃).
    hg: Vec<f64>,
    symbolic: SymbolicSparseColMat<usize>,
    values: Vec<f64>,
    cholesky: Option<SymbolicCholesky<usize>>,
    l_values: Vec<f64>,
    mem: Option<MemBuffer>,
    tangents: Vec<Mat9<f64>>,
    grad: Vec<f64>,
    dx: Vec<f64>,
    x_n: Vec<Vec3<f64>>,
    x_tilde: Vec<Vec3<f64>>,
    x_trial: Vec<Vec3<f64>>,
    cg: CgScratch,
    /// Mass weight the stored factor was built with, and its age in steps (reuse).
    factor_weight: Option<f64>,
    factor_age: usize,
    /// The quasi-Newton method's factor and pairs.
    quasi_newton: Option<QuasiNewton>,
}

#[derive(Default)]
struct CgScratch {
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    precond: Vec<Mat3<f64>>,
}

/// Member t of particle i's stencil S_i = {i} ∪ N(i): (particle, d_it) with
/// d_i0 = −c_i and d_it = b_{i, t−1}.
#[inline]
fn member(model: &Model, i: usize, t: usize) -> (usize, Vec3<f64>) {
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
    fn assemble(&mut self, model: &Model, fp_inv: Option<&[Mat3<f64>]>, mass_weight: f64) {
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
    fn matvec(&self, x: &[f64], y: &mut [f64]) {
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

    /// Solves A dx = rhs (dx overwritten). Returns CG iterations (0: Cholesky).
    fn solve(&mut self, params: &NewtonParams) -> Result<(usize, bool), String> {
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
    fn solve_reused(&mut self) -> bool {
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

    fn cg_solve(&mut self, params: &NewtonParams) -> Result<usize, String> {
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

/// x_i = base_i + s dx_i over the free particles (dx interleaved per free index).
fn place(x: &mut [Vec3<f64>], base: &[Vec3<f64>], dx: &[f64], free: &[u32], s: f64) {
    for (fi, &pi) in free.iter().enumerate() {
        let i = pi as usize;
        x[i] = base[i] + Vec3::new(dx[3 * fi], dx[3 * fi + 1], dx[3 * fi + 2]) * s;
    }
}

/// faer's parallelism for the sparse Cholesky factorisation and solves: sequential.
/// With faer's global (rayon) parallelism the cantilever's Newton steps differed in the
/// last bits between 1 and 2 threads; results must not depend on the thread count
/// (`crates/cli/tests/implicit_threads.rs`).
pub(crate) const FAER_PAR: faer::Par = faer::Par::Seq;

/// aᵀb with eight partial sums.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    dot_lanes::<f64, 8>(a, b)
}

/// aᵀb with `L` partial sums: a single running sum is one dependent add per element
/// and does not vectorise.
fn dot_lanes<T, const L: usize>(a: &[T], b: &[T]) -> T
where
    T: Copy + Default + std::ops::Add<Output = T> + std::ops::Mul<Output = T>,
{
    let (ca, cb) = (a.chunks_exact(L), b.chunks_exact(L));
    let tail = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .fold(T::default(), |s, (x, y)| s + *x * *y);
    let mut acc = [T::default(); L];
    for (x, y) in ca.zip(cb) {
        for k in 0..L {
            acc[k] = acc[k] + x[k] * y[k];
        }
    }
    acc.iter().fold(T::default(), |s, v| s + *v) + tail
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

impl SphSolver {
    /// Gradient of Φ over free dofs into `st.grad` (negated: rhs = −∇Φ) and Φ itself.
    fn potential(&mut self, st: &mut ImplicitState, w: f64, cd: f64, with_grad: bool) -> f64 {
        self.potential_parts(st, w, cd, with_grad, true)
    }

    /// [`Self::potential`], the energy optional (NaN without it: the elastic energy is a
    /// batch of its own, which a gradient-only line search does without).
    fn potential_parts(
        &mut self,
        st: &mut ImplicitState,
        w: f64,
        cd: f64,
        with_grad: bool,
        with_energy: bool,
    ) -> f64 {
        self.model
            .deformation(&self.x, self.plastic.as_ref(), &mut self.fields);
        // No history rows: `SphSolver::new` refuses laws with a history here.
        if with_grad {
            self.model
                .forces(&self.x, self.plastic.as_ref(), None, &mut self.fields);
        }
        let (e_el, e_hg) = if with_energy {
            self.model.energy(&self.x, None, &self.fields)
        } else {
            (f64::NAN, 0.0)
        };
        let mut phi = e_el + e_hg;
        let pens = self.penalty_terms();
        for (fi, &pi) in st.free.iter().enumerate() {
            let i = pi as usize;
            let m = self.model.mass[i];
            let dxt = self.x[i] - st.x_tilde[i];
            let dxn = self.x[i] - st.x_n[i];
            // The load term relative to x_n (a constant shift of Φ within the step), so
            // its round-off is the size of the step's change, not of f·x (line search).
            phi += 0.5 * w * m * dxt.norm_squared() + 0.5 * cd * m * dxn.norm_squared()
                - self.f_ext[i].dot(&dxn);
            if with_grad {
                let g = dxt * (w * m) + dxn * (cd * m) - self.fields.force[i] - self.f_ext[i];
                st.grad[3 * fi..3 * fi + 3].copy_from_slice((-g).as_slice());
            }
        }
        // Penalty terms: −∇ of ½ k φ² is the contact force on the particle (one pass
        // over the contacts, not over contacts × particles).
        for (f, i, e, _) in &pens {
            phi += e;
            if with_grad {
                let l = st.dof[*i] as usize;
                for a in 0..3 {
                    st.grad[3 * l + a] += f[a];
                }
            }
        }
        phi
    }

    /// ‖f_ext‖₂ over the free particles: the floor of the convergence reference, so a
    /// body coming to rest under a load, whose first residual vanishes with its
    /// velocity, does not chase round-off (test
    /// `quasi_newton_at_rest_converges_against_the_load`; `contact.rs` for Newton).
    pub(super) fn load_norm(&self, st: &ImplicitState) -> f64 {
        st.free
            .iter()
            .map(|&p| self.f_ext[p as usize].norm_squared())
            .sum::<f64>()
            .sqrt()
    }

    /// Penalty contact at the end-of-step time: (force, particle, energy, collider,
    /// normal) of each penetrating free particle; energy ½ k φ².
    pub(crate) fn penalty_terms(&self) -> Vec<(Vec3<f64>, usize, f64, usize)> {
        let mut out = Vec::new();
        if self.params.contact != Contact::Penalty {
            return out;
        }
        let k = self.penalty_stiffness();
        for (c, col) in self.colliders.iter().enumerate() {
            let state = col.state(self.time_next);
            for i in 0..self.x.len() {
                if self.kin[i] != Kinematic::Free {
                    continue;
                }
                let (d, n) = state.signed_distance(&self.x[i]);
                if d < 0.0 {
                    out.push((n * (-k * d), i, 0.5 * k * d * d, c));
                }
            }
        }
        out
    }

    pub(crate) fn penalty_stiffness(&self) -> f64 {
        if self.params.penalty_stiffness > 0.0 {
            return self.params.penalty_stiffness;
        }
        let m = self
            .model
            .groups
            .iter()
            .map(|g| g.material.p_wave_modulus())
            .fold(0.0, f64::max);
        10.0 * m * self.spacing
    }

    /// One implicit step of `dt`.
    pub(crate) fn step_implicit(&mut self, dt: f64) -> Result<(), StepError> {
        let mut st = self
            .implicit
            .take()
            .ok_or_else(|| StepError::NoConvergence("implicit state missing".into()))?;
        let r = self.step_implicit_with(&mut st, dt);
        self.implicit = Some(st);
        r
    }

    /// Minimises Φ by Newton from the current positions; `st.grad` holds −∇Φ on entry.
    fn newton_solve(
        &mut self,
        st: &mut ImplicitState,
        w: f64,
        cd: f64,
        mut phi: f64,
    ) -> Result<NewtonStats, StepError> {
        let integ = self.params.integrator;
        let newton = self.params.newton.clone();
        let mut stats = NewtonStats::default();
        let mut r0 = 0.0;
        let max_it = if integ == Integrator::Linearised {
            1
        } else {
            newton.max_iterations
        };
        let reuse = newton.reuse_factor && st.cholesky.is_some();
        if reuse {
            st.factor_age += 1;
            if st.factor_weight != Some(w + cd) || st.factor_age > newton.refactor_steps {
                st.factor_weight = None;
            }
        }
        let mut r_prev = f64::INFINITY;
        loop {
            let r = dot(&st.grad, &st.grad).sqrt();
            if stats.iterations == 0 {
                r0 = r.max(self.load_norm(st)).max(f64::MIN_POSITIVE);
            }
            if reuse && r > 0.5 * r_prev {
                // The old factor no longer contracts fast enough: refresh it.
                st.factor_weight = None;
            }
            r_prev = r;
            stats.relative_residual = r / r0;
            if r == 0.0 || (stats.iterations > 0 && r <= newton.tolerance * r0) {
                stats.converged = true;
                break;
            }
            if stats.iterations >= max_it {
                stats.converged = integ == Integrator::Linearised;
                break;
            }
            if reuse && st.factor_weight.is_some() && st.solve_reused() {
                stats.iterations += 1;
            } else {
                stats.factorisations += 1;
                // Tangents at the current Fe.
                let fe = &self.fields.fe;
                let model = &self.model;
                st.tangents
                    .par_iter_mut()
                    .enumerate()
                    .with_min_len(64)
                    .for_each(|(i, c)| {
                        let g = model
                            .groups
                            .iter()
                            .find(|g| g.range.contains(&i))
                            .expect("groups cover all");
                        *c = project_psd(&g.material.tangent(&fe[i]));
                    });
                st.assemble(
                    &self.model,
                    self.plastic.as_ref().map(|p| &p.fp_inv[..]),
                    w + cd,
                );
                // Penalty diagonal blocks.
                let k = self.penalty_stiffness();
                for (f, i, _, _) in self.penalty_terms() {
                    let l = st.dof[i] as usize;
                    let n = f.normalize();
                    let len = st.ring_start[l + 1] - st.ring_start[l];
                    let base = st.symbolic.col_ptr()[3 * l];
                    let p = st.diag_pos[l] as usize;
                    for a in 0..3 {
                        for a2 in 0..3 {
                            st.values[base + a * 3 * len + 3 * p + a2] += k * n[a] * n[a2];
                        }
                    }
                }
                let (k, used_cg) = st.solve(&newton).map_err(|e| {
                    StepError::NoConvergence(format!(
                        "linear solve at t = {:.6} s: {e}",
                        self.time_next
                    ))
                })?;
                stats.cg_iterations += k;
                stats.used_cg |= used_cg;
                stats.iterations += 1;
                if reuse && !used_cg {
                    st.factor_weight = Some(w + cd);
                    st.factor_age = 0;
                }
            }
            // Line search on Φ along dx.
            let slope = -dot(&st.dx, &st.grad);
            st.x_trial.copy_from_slice(&self.x);
            let mut s = 1.0;
            let do_ls = newton.line_search && integ != Integrator::Linearised;
            loop {
                place(&mut self.x, &st.x_trial, &st.dx, &st.free, s);
                if !do_ls {
                    break;
                }
                let trial = self.potential(st, w, cd, false);
                if trial.is_finite() && trial <= phi + 1e-4 * s * slope {
                    break;
                }
                s *= 0.5;
                if s < 1e-4 {
                    break;
                }
            }
            phi = self.potential(st, w, cd, true);
        }
        Ok(stats)
    }

    fn step_implicit_with(&mut self, st: &mut ImplicitState, dt: f64) -> Result<(), StepError> {
        let integ = self.params.integrator;
        let newton = self.params.newton.clone();
        let beta = 0.25;
        let gamma = 0.5;
        let w = match integ {
            Integrator::Newmark => 1.0 / (beta * dt * dt),
            _ => 1.0 / (dt * dt),
        };
        let cd = self.params.damping / dt;
        let t = self.time;
        self.time_next = t + dt;
        st.x_n.copy_from_slice(&self.x);
        for i in 0..self.x.len() {
            st.x_tilde[i] = self.x[i] + self.v[i] * dt;
            if integ == Integrator::Newmark {
                st.x_tilde[i] += self.a[i] * (dt * dt * (0.5 - beta));
            }
        }
        self.apply_kinematics(t, dt);
        self.external_forces(t + dt);
        let quasi =
            newton.method == NonlinearMethod::QuasiNewton && integ != Integrator::Linearised;
        for &pi in &st.free {
            let i = pi as usize;
            // Initial guess: the inertial prediction x_n + dt v_n; the quasi-Newton
            // method, which converges linearly, starts from the constant-acceleration
            // one with Newmark (about 12× smaller residual on the cantilever). Starting
            // it from x_n instead, where the forces are known, saves a force evaluation
            // but was 3–10× less accurate for the same work (tip of the cantilever).
            self.x[i] = st.x_n[i] + self.v[i] * dt;
            if quasi && integ == Integrator::Newmark {
                self.x[i] += self.a[i] * (0.5 * dt * dt);
            }
        }
        let stats = if quasi {
            self.potential_parts(st, w, cd, true, false);
            self.quasi_newton_solve(st, w, cd)?
        } else {
            let phi = self.potential(st, w, cd, true);
            self.newton_solve(st, w, cd, phi)?
        };
        self.stats.newton = stats;
        self.stats.total_newton_iterations += stats.iterations as u64;
        if !stats.converged && newton.fail_on_no_convergence {
            self.x.copy_from_slice(&st.x_n);
            self.refresh_forces();
            return Err(StepError::NoConvergence(format!(
                "Newton: relative residual {:.3e} after {} iterations (tolerance {:.1e})",
                stats.relative_residual, stats.iterations, newton.tolerance
            )));
        }
        // Velocities (and accelerations).
        for &pi in &st.free {
            let i = pi as usize;
            match integ {
                Integrator::Newmark => {
                    let a_new = (self.x[i] - st.x_tilde[i]) * w;
                    self.v[i] += (self.a[i] * (1.0 - gamma) + a_new * gamma) * dt;
                    self.a[i] = a_new;
                }
                _ => self.v[i] = (self.x[i] - st.x_n[i]) / dt,
            }
        }
        if let Some(pl) = self.plastic.as_mut() {
            self.stats.plastic_flowed = self.model.plastic_return(&mut self.fields, pl);
            self.model
                .forces(&self.x, self.plastic.as_ref(), None, &mut self.fields);
        }
        // The colliders' reported forces at the end of the step.
        self.record_penalty_forces();
        // Projection colliders act after the solve too.
        if self.params.contact == Contact::Projection && !self.colliders.is_empty() {
            self.project_colliders(t + dt, dt);
            self.refresh_forces();
        }
        self.forces_valid = true;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{Centering, ParticleSet};
    use crate::solver::{BodySpec, Boundary, SphParams};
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
                .model
                .x0
                .iter()
                .map(|p| {
                    Vec3::new(1.05 * p.x, p.y, 0.98 * p.z) + Vec3::new(rnd(), rnd(), rnd()) * 1e-3
                })
                .collect();
            s.set_positions(&x).unwrap();
            let mut st = s.implicit.take().unwrap();
            for i in 0..x.len() {
                // The exact tangent (not the SPD projection Newton uses): the assembly is
                // linear in the tangents, and the second-order gradient's noisier surface
                // F can leave a particle where the projection clips an eigenvalue.
                let t = s.model.groups[0].material.tangent(&s.fields.fe[i]);
                st.tangents[i] = (t + t.transpose()) * 0.5;
            }
            st.assemble(&s.model, None, 0.0);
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
            s.implicit = Some(st);
        }
    }
}
