//! # deform-mpm: the Material Point Method
//!
//! MLS-MPM (Hu et al. 2018) with APIC (Jiang et al. 2015, the default) or a PIC/FLIP
//! blend, quadratic or cubic B-splines, explicit symplectic Euler, on a sparse grid of
//! 4×4×4-node blocks allocated only where the particles are (`docs/mpm.md`).
//!
//! New here? Read [`reference`] first: the whole step as plain loops on a dense grid
//! (≈ 100 lines, `f64`, the test oracle). `step.rs` is the same step for the optimised
//! solver, its phase calls on one screen in the reference's order, one file per phase
//! (`p2g.rs`, `grid_update.rs`, `g2p.rs`, `plastic.rs`, …).
//!
//! One step (`docs/mpm.md` has the details):
//!
//! ```text
//! bin particles by block (counting sort; every `sort_every` steps also re-order them)
//! P2G    for each colour c of 8, for each particle block of colour c in parallel:
//!          τ_p = P(F_p) F_pᵀ              (the material's batched call per run)
//!          A_p = m_p C_p − dt V⁰_p D⁻¹ τ_p
//!          for node i of p's stencil: m_i += w m_p, (mv)_i += w (m_p v_p + A_p (x_i − x_p))
//! grid   v_i = (mv)_i / m_i + dt g; domain walls; colliders (force = Σ m Δv / dt)
//! G2P    for each particle: v_p = Σ w v_i, C_p = D⁻¹ Σ w v_i (x_i − x_p)ᵀ,
//!          F_p ← (I + dt C_p) F_p, x_p ← x_p + dt v_p
//! plastic return for the materials that have one
//! history update for the laws with a history (an Abaqus UMAT with state variables):
//!          row_p ← law(F_n, F_{n+1}, dt, row_p); the next P2G scatters τ_p of the row
//! ```
//!
//! Results are bit-identical for any number of threads: the scatter is coloured (no
//! atomics, a fixed accumulation order per node), and all reductions run in a fixed
//! order. Nothing allocates inside a step once the grid has reached its size.
//!
//! ```
//! use std::sync::Arc;
//! use deform_core::solver::Solver;
//! use deform_materials::elastic::fixed_corotated::FixedCorotated;
//! use deform_mpm::{Body, MaterialGroup, MpmParams, MpmSolver, Volume};
//!
//! let params = MpmParams::new([0.0; 3], [1.0; 3], 1.0 / 32.0);
//! let law = Arc::new(FixedCorotated::<f64>::new(3.8e4, 5.8e4));
//! let materials = vec![MaterialGroup { name: "jelly".into(), law, density: 1000.0 }];
//! let h = 1.0 / 64.0;
//! let positions: Vec<[f64; 3]> = (0..8 * 8 * 8)
//!     .map(|i| [0.45 + h * (i % 8) as f64, 0.45 + h * (i / 8 % 8) as f64, 0.45 + h * (i / 64) as f64])
//!     .collect();
//! let body = Body::new(0, positions, Volume::Uniform(h * h * h));
//! let mut solver = MpmSolver::new(params, materials, vec![body], vec![], vec![]).unwrap();
//! let dt = solver.stable_dt();
//! solver.step(dt).unwrap();
//! assert!(solver.diagnostics().momentum[1] < 0.0);
//! ```

mod cfl;
pub mod checkpoint;
mod energy;
mod error;
mod g2p;
mod grid;
mod grid_update;
mod history;
mod kernel;
mod p2g;
mod parallel;
mod params;
mod particle_contact;
mod particles;
mod plastic;
mod pushout;
pub mod reference;
pub mod resolution;
pub mod scene;
mod solver;
mod step;
mod stress;
mod tools;

pub use checkpoint::CheckpointError;
pub use deform_core::collider::{Boundary, Collider, Keyframe, Motion, Pose, Shape};
pub use error::MpmError;
pub use params::{
    Body, Kernel, MaterialGroup, MpmParams, Probe, ToolContact, Transfer, Volume, Wall,
};
pub use particles::Particles;
pub use solver::{MpmSolver, PhaseTimes};
