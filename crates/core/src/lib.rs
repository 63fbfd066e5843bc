//! # deform-core
//!
//! The shared vocabulary of deform, what a solver or a material plugin needs and nothing
//! more: the scalar and matrix aliases ([`math`]), the constitutive-law interface
//! ([`material`]) that every solver consumes and every material (built-in or plugin)
//! implements, with the registry that turns a model name plus a parameter table into a
//! ready law, the colliders and their geometry ([`collider`]), the [`solver::Solver`]
//! trait, and the plugin ABI with its export macro ([`plugin`]).
//!
//! Nothing here parses a scene, writes an output or loads a library, and nothing knows
//! a particular solver or a particular constitutive law. Scene files, particle sampling,
//! the plugin loader and the outputs are `deform-scene`'s; `ARCHITECTURE.md` has the
//! crates and their allowed dependencies.

pub mod collider;
pub mod material;
pub mod math;
pub mod plugin;
pub mod solver;

pub use material::{Material, PlasticState};
pub use math::{Lane4, Mat3, Real, Vec3};
