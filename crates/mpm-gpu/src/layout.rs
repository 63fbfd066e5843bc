//! The host mirrors of the shaders' uniform and storage structs (`shaders/common.wgsl`),
//! byte for byte, and the buffer sizes a scene needs.

use bytemuck::{Pod, Zeroable};

/// Colliders per scene the per-step input has room for.
pub const MAX_COLLIDERS: usize = 4;
/// Steps recorded per queue submission (per-step inputs are slots of one uniform buffer).
pub const STEPS_PER_SUBMIT: usize = 64;
/// Threads per workgroup of the particle and node passes.
pub const WG: u32 = 128;
/// Threads per workgroup of the scan and wrench passes.
pub const WG_SCAN: u32 = 256;

/// `Params` of common.wgsl: constant for a run.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Params {
    pub origin: [f32; 3],
    pub dx: f32,
    pub gravity: [f32; 3],
    pub inv_dx: f32,
    pub lo: [f32; 3],
    pub d_inv: f32,
    pub hi: [f32; 3],
    pub wall_friction: f32,
    pub cells: [i32; 3],
    pub wall_t: i32,
    pub side: u32,
    pub n_particles: u32,
    pub n_bins: u32,
    pub wall_kind: u32,
    pub n_materials: u32,
    pub n_colliders: u32,
    pub row: u32,
    /// 0: grid tool contact; 1: the particle tool contact (`shaders/contact.wgsl`).
    pub tool_contact: u32,
}

/// `Collider` of common.wgsl: one collider's pose and motion at the end of a step.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuCollider {
    pub kind: u32,
    pub boundary: u32,
    pub friction: f32,
    pub moving: u32,
    pub size: [f32; 4],
    pub position: [f32; 4],
    pub rot: [[f32; 4]; 3],
    pub lin: [f32; 4],
    pub ang: [f32; 4],
    pub axis: [f32; 4],
}

/// `StepIn` of common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct StepIn {
    pub dt: f32,
    pub pad: [f32; 3],
    pub colliders: [GpuCollider; MAX_COLLIDERS],
}

/// `Mat` of common.wgsl: a law with a GPU kernel and its constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuMaterial {
    pub kind: u32,
    pub invertible: u32,
    pub plastic: u32,
    pub pad: u32,
    pub mu: f32,
    pub lambda: f32,
    pub rho: f32,
    pub c0: f32,
    pub yield_stress: f32,
    pub hardening: f32,
    /// κ M of the particle tool contact (Pa), `MpmSolver::contact_stiffness`.
    pub contact_k: f32,
    pub pad2: f32,
    /// A plugin law's parameters in schema order (`k` of its WGSL).
    pub k: [[f32; 4]; 2],
}

/// Bytes of GPU storage per particle: x+m, v+V⁰, C, F, material, key, sorted index,
/// P2G record.
pub const BYTES_PER_PARTICLE: u64 = 16 + 16 + 48 + 48 + 4 + 4 + 4 + 64;
/// Bytes per grid node (= bin): count, start, velocity+mass, plus 16 per collider.
pub const BYTES_PER_NODE: u64 = 4 + 4 + 16;
/// Bytes per particle of the particle tool contact's record (`shaders/contact.wgsl`).
pub const BYTES_PER_TOUCH: u64 = 32;

/// The sizes of a scene on the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Footprint {
    /// Particles.
    pub particles: u64,
    /// Nodes (= bins): side³.
    pub nodes: u64,
    /// Colliders.
    pub colliders: u64,
    /// Whether the particle tool contact runs (one touch record per particle).
    pub particle_contact: bool,
}

impl Footprint {
    /// Total bytes of the solver's buffers.
    pub fn total_bytes(&self) -> u64 {
        self.particles * (BYTES_PER_PARTICLE + 32 * self.colliders + self.touch_bytes())
            + self.nodes * (BYTES_PER_NODE + 16 * self.colliders)
            + 4096
    }

    /// Bytes per particle of the touch records.
    fn touch_bytes(&self) -> u64 {
        if self.particle_contact {
            BYTES_PER_TOUCH
        } else {
            0
        }
    }

    /// The `impulse` buffer: per node and collider m Δv, per particle and collider the
    /// particle impulses and their moments, then the touch records.
    pub(crate) fn impulse_bytes(&self) -> u64 {
        (self.nodes * 16 + self.particles * 32) * self.colliders
            + self.particles * self.touch_bytes()
    }

    /// The largest single buffer, bytes (what `maxStorageBufferBindingSize` bounds).
    pub fn largest_buffer(&self) -> u64 {
        (self.particles * 64)
            .max(self.impulse_bytes())
            .max(self.nodes * 16)
    }
}

/// Workgroup counts (x, y) for `groups` workgroups within the 65 535 per-dimension limit.
pub fn grid_of(groups: u32) -> (u32, u32) {
    if groups <= 65_535 {
        (groups.max(1), 1)
    } else {
        (65_535, groups.div_ceil(65_535))
    }
}
