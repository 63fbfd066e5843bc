//! The solver's knobs: [`SphParams`], the time [`Integrator`] and the neighbour
//! [`Support`].

use crate::boundary::Contact;
use crate::corrected_gradient::GradientOrder;
use crate::implicit::NewtonParams;
use crate::kernel::KernelKind;

/// Time integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Integrator {
    /// Explicit symplectic Euler: v ← v + dt M⁻¹ f(x), x ← x + dt v (CFL-limited dt).
    #[default]
    SymplecticEuler,
    /// Implicit backward Euler by Newton on the incremental potential (damps).
    BackwardEuler,
    /// Implicit Newmark average acceleration (β = ¼, γ = ½) by Newton on the same
    /// potential with weight 1/(β dt²) (no numerical damping).
    Newmark,
    /// The source document's linearised implicit scheme (its eq. 12): backward Euler with
    /// exactly one Newton solve per step and no line search.
    Linearised,
}

impl Integrator {
    /// Scene name: `symplectic-euler`, `backward-euler`, `newmark`, `linearised`.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::SymplecticEuler => "symplectic-euler",
            Integrator::BackwardEuler => "backward-euler",
            Integrator::Newmark => "newmark",
            Integrator::Linearised => "linearised",
        }
    }

    /// Parses a scene name (`explicit` is an alias of `symplectic-euler`).
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "symplectic-euler" | "explicit" => Some(Integrator::SymplecticEuler),
            "backward-euler" => Some(Integrator::BackwardEuler),
            "newmark" => Some(Integrator::Newmark),
            "linearised" | "linearized" => Some(Integrator::Linearised),
            _ => None,
        }
    }

    /// Whether the integrator solves a nonlinear system per step.
    pub fn is_implicit(self) -> bool {
        self != Integrator::SymplecticEuler
    }
}

/// How the support of each particle is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Support {
    /// A fixed radius, m.
    Radius(f64),
    /// A fixed radius of `k` × the median closest-neighbour distance.
    Spacings(f64),
    /// The source document's adaptive rule (τ = `factor` × closest distance, h = `h_factor` × farthest
    /// neighbour), per particle.
    Adaptive {
        /// 4.5 in the source document.
        factor: f64,
        /// 1.01 in the source document.
        h_factor: f64,
    },
}

impl Default for Support {
    fn default() -> Self {
        Support::Spacings(2.0)
    }
}

/// Solver knobs.
#[derive(Clone, Debug, PartialEq)]
pub struct SphParams {
    /// Smoothing kernel (default cubic spline).
    pub kernel: KernelKind,
    /// Support rule (default 2 spacings).
    pub support: Support,
    /// Hourglass weight α (dimensionless; 0 turns the control off). Default 0.1.
    pub hourglass: f64,
    /// Integrator.
    pub integrator: Integrator,
    /// Gravity, m/s².
    pub gravity: [f64; 3],
    /// Mass-proportional damping coefficient c (force −c m v), 1/s.
    pub damping: f64,
    /// CFL number of the explicit stable step: dt ≤ cfl × spacing / (c + |v|max).
    pub cfl: f64,
    /// Newton settings of the implicit integrators.
    pub newton: NewtonParams,
    /// How colliders act (default projection).
    pub contact: Contact,
    /// Penalty stiffness per particle, N/m (0: 10 × P-wave modulus × spacing).
    pub penalty_stiffness: f64,
    /// Consistency of the corrected gradient (default linear; quadratic needs a support
    /// above two spacings, 2.5 recommended, see [`crate::corrected_gradient`]).
    pub gradient: GradientOrder,
    /// Whether fixed particles carry elastic energy (default true). False: the fixed
    /// particles only impose the displacement through the free particles' stencils and
    /// the energy integrates over the free material alone, so the clamp plane is where
    /// the free lattice cells begin (a clamp layer behind x = 0 then clamps at x = 0).
    pub fixed_energy: bool,
}

impl Default for SphParams {
    fn default() -> Self {
        Self {
            kernel: KernelKind::CubicSpline,
            support: Support::default(),
            hourglass: 0.1,
            integrator: Integrator::SymplecticEuler,
            gravity: [0.0; 3],
            damping: 0.0,
            cfl: 0.4,
            newton: NewtonParams::default(),
            contact: Contact::Projection,
            penalty_stiffness: 0.0,
            gradient: GradientOrder::Linear,
            fixed_energy: true,
        }
    }
}
