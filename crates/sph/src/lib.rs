//! # deform-sph: total-Lagrangian meshless SPH for solids
//!
//! Particles carry rest positions X, rest volumes V and masses; neighbours, kernel
//! gradients and their first-order correction are computed once in the rest
//! configuration ([`neighbours`], [`kernel`], [`corrected_gradient`]). The deformation
//! gradient of particle i is F_i = Σ_j (x_j − x_i) ⊗ V_j L_i ∇W_ij, the elastic energy
//! E = Σ_i V_i Ψ(F_i) for any [`deform_core::Material`], and the internal forces are its
//! exact negative gradient ([`forces`]). Zero-energy modes are controlled by an energy
//! ([`kugelstadt2021_hourglass`]) so the implicit Newton solve sees it too.
//!
//! The step loop (explicit symplectic Euler, `dt` below [`deform_core::solver::Solver::stable_dt`]):
//!
//! ```text
//! f_ext ← gravity + loads (until release) + penalty contact
//! v ← (v + dt (f_int + f_ext)/m) / (1 + c dt)        free particles
//! x ← x + dt v
//! fixed: x = X, v = 0;  prescribed: x += dt v_prescribed
//! plane colliders (projection)
//! F_i ← Σ_j (x_j − x_i) ⊗ b_ij;  Fe_i ← F_i Fp_i⁻¹;  plastic return → Fe, Fp
//! P_i ← P(Fe_i) per material group;  f_int ← −∂E/∂x (two gathers)
//! ```
//!
//! Implicit integrators (backward Euler, Newmark average acceleration, the
//! linearised scheme: backward Euler with one Newton solve) minimise the incremental potential by Newton ([`implicit`]).
//! See `docs/sph.md` for the method, its sources and the validation results.

// `!(x > 0)` is deliberate: NaN input must take the "invalid" branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod boundary;
pub mod cases;
pub mod corrected_gradient;
pub mod error;
pub mod forces;
pub mod history;
pub mod implicit;
pub mod kernel;
pub mod kugelstadt2021_hourglass;
pub mod neighbours;
pub mod params;
pub mod particles;
mod penalty;
pub mod scene;
pub mod solver;

pub use boundary::{Contact, Load, Prescribed, Probe, Region};
pub use error::SphError;
pub use implicit::{LinearSolver, NewtonParams, NewtonStats, NonlinearMethod};
pub use kernel::KernelKind;
pub use particles::{Centering, ParticleSet};
pub use solver::checkpoint;
pub use solver::{BodySpec, Boundary, Integrator, SphParams, SphSolver, StepStats, Support};
