//! # deform-core
//!
//! The shared vocabulary of deform: the scalar and matrix aliases ([`math`]), the
//! constitutive-law interface ([`material`]) that every solver consumes and every
//! material (built-in or plugin) implements, and the material registry that turns a
//! model name plus a parameter table into a ready law.
//!
//! Data flows one way: scene → registry → solver → output. Nothing here knows a
//! particular solver or a particular constitutive law.

pub mod collider;
pub mod material;
pub mod math;
pub mod output;
pub mod plugin;
pub mod sampling;
pub mod scene;
pub mod solver;
pub mod stability;

pub use material::{Material, PlasticState};
pub use math::{Lane4, Mat3, Real, Vec3};
