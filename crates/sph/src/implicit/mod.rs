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
//! * Linearised (the source document's eq. 12): backward Euler with one Newton solve.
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

//!
//! Layers, each a file: [`params`] (settings and statistics), [`system`] (pattern and
//! assembly), [`linear`] (Cholesky and CG solves), [`newton`] and [`quasi_newton`] (the
//! minimisers), [`integrator`] (the time integrators' prediction and velocity update).
//! They work on a [`Problem`]: the state a step needs, borrowed from the solver, never
//! the solver itself.

use deform_core::solver::StepError;
use deform_core::Vec3;

use crate::forces::{Fields, Model, Plastic};
use crate::params::Integrator;
use crate::penalty::PenaltyContact;

pub mod integrator;
mod linear;
mod newton;
pub mod params;
mod quasi_newton;
mod supernodal;
pub mod system;

pub use params::{LinearSolver, NewtonParams, NewtonStats, NonlinearMethod};
pub use system::{project_psd, ImplicitState};

const NONE: u32 = u32::MAX;

/// What an implicit step minimises over, borrowed from the solver for one step: the
/// incremental potential Φ(x) (see the module docs) at the positions `x`.
pub(crate) struct Problem<'a> {
    /// The discretisation and its laws.
    pub model: &'a Model,
    /// The nonlinear solve's settings.
    pub newton: &'a NewtonParams,
    /// The time integrator.
    pub integrator: Integrator,
    /// The positions, m: the unknowns of the free particles, the others placed.
    pub x: &'a mut [Vec3<f64>],
    /// F, Fe, stresses and forces at `x`.
    pub fields: &'a mut Fields,
    /// Fp⁻¹ and plastic states (None without a plastic law).
    pub plastic: Option<&'a Plastic>,
    /// External forces at the end of the step, N.
    pub f_ext: &'a [Vec3<f64>],
    /// Penalty contact at the end of the step.
    pub contact: PenaltyContact<'a>,
}

impl Problem<'_> {
    /// Gradient of Φ over free dofs into `st.grad` (negated: rhs = −∇Φ) and Φ itself.
    pub(crate) fn potential(
        &mut self,
        st: &mut ImplicitState,
        w: f64,
        cd: f64,
        with_grad: bool,
    ) -> f64 {
        self.potential_parts(st, w, cd, with_grad, true)
    }

    /// [`Self::potential`], the energy optional (NaN without it: the elastic energy is a
    /// batch of its own, which a gradient-only line search does without).
    pub(crate) fn potential_parts(
        &mut self,
        st: &mut ImplicitState,
        w: f64,
        cd: f64,
        with_grad: bool,
        with_energy: bool,
    ) -> f64 {
        self.model.deformation(self.x, self.plastic, self.fields);
        // No history rows: `SphSolver::new` refuses laws with a history here.
        if with_grad {
            self.model.forces(self.x, self.plastic, None, self.fields);
        }
        let (e_el, e_hg) = if with_energy {
            self.model.energy(self.x, None, self.fields)
        } else {
            (f64::NAN, 0.0)
        };
        let mut phi = e_el + e_hg;
        let pens = self.contact.terms(self.x);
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
    pub(crate) fn load_norm(&self, st: &ImplicitState) -> f64 {
        st.free
            .iter()
            .map(|&p| self.f_ext[p as usize].norm_squared())
            .sum::<f64>()
            .sqrt()
    }
}

/// Minimises Φ (mass weight `w`, damping weight `cd`) from the positions in `problem`
/// (the integrator's initial guess): by Newton or, with
/// [`NonlinearMethod::QuasiNewton`], by L-BFGS.
pub(crate) fn solve(
    problem: &mut Problem,
    st: &mut ImplicitState,
    w: f64,
    cd: f64,
) -> Result<NewtonStats, StepError> {
    if integrator::quasi_newton(problem.newton, problem.integrator) {
        problem.potential_parts(st, w, cd, true, false);
        quasi_newton::solve(problem, st, w, cd)
    } else {
        let phi = problem.potential(st, w, cd, true);
        newton::solve(problem, st, w, cd, phi)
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
