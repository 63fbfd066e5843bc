//! The implicit solve's settings ([`NewtonParams`], [`NonlinearMethod`],
//! [`LinearSolver`]) and what a step reports ([`NewtonStats`]).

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
