//! # deform-mpm-gpu: the MPM solver on a GPU
//!
//! The MLS-MPM step of `deform-mpm` (quadratic B-spline, APIC, explicit symplectic
//! Euler) in WGSL compute shaders through `wgpu` (Vulkan, Metal, DX12), single
//! precision. Scenes, parameters and outputs are `deform-mpm`'s; none of its CPU
//! kernels run here. One step, one dispatch per line (`shaders/`, one file per phase):
//!
//! ```text
//! begin      refuse dt > dx / (c + |v|max) of the state before       control.wgsl
//! bin        count particles per stencil base (integer atomics), scan,   bin.wgsl
//!            place, sort each bin's list by particle index
//! contact    tool_contact = "particle": per particle, the normal       contact.wgsl
//!            impulse of each collider it touches and its touch record
//! stress     τ = P Fᵀ per particle (fixed corotated, Neo-Hookean,       stress.wgsl
//!            StVK, or a plugin's own WGSL); A = m C − dt V⁰ D⁻¹ τ
//! p2g+grid   per node: gather the 27 bins in a fixed order → m, m v;  p2g_grid.wgsl
//!            v = m v / m + dt g; walls; colliders (m Δv kept per node)  colliders.wgsl
//!            or, with the particle contact, the gathered normal impulses'
//!            Coulomb friction
//! g2p        per particle: v, C, F ← (I + dt C) F, x; checks; push-out;  g2p.wgsl
//!            von Mises or snow return; |v|max
//!            and the wave speed c² under integer atomicMax
//! finish     record a failure or the step's maxima                       control.wgsl
//! ```
//!
//! **Deterministic**: there is no floating-point atomic. P2G is a gather: each node sums
//! its particles bin by bin in a fixed order, and each bin's list is sorted by particle
//! index after the (order-varying) atomic placement, so the sums are formed in the same
//! order on every run. Maxima go through `atomicMax` on the bits of non-negative floats
//! (ordered like the values); the wrench is a fixed tree per workgroup and a host sum in
//! order. The same scene on the same adapter gives the same bytes; the rounding is that
//! of f32 sums, as on the CPU (no fixed-point quantisation).
//!
//! Steps are recorded many to a submission (`layout::STEPS_PER_SUBMIT`) with their
//! inputs (dt, collider poses) in slots of one uniform buffer; nothing is allocated per
//! step.

mod adapter;
pub mod bench;
mod error;
mod layout;
mod pipelines;
pub mod scene;
mod solver;

pub use adapter::{probe_adapter, AdapterReport, GpuContext};
pub use error::GpuError;
pub use layout::{Footprint, MAX_COLLIDERS, STEPS_PER_SUBMIT};
pub use solver::{GpuElastic, GpuLaw, GpuMpmSolver, GpuPlastic, PLUGIN_CONSTANTS};
