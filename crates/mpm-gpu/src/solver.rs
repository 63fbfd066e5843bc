//! [`GpuMpmSolver`]: the buffers, the step driver and the observers of the
//! [`deform_core::solver::Solver`] trait.
//!
//! `step` does not touch the GPU: it appends the step's inputs (dt, collider poses at
//! the step's end) to a pending list. The pending steps are recorded into one compute
//! pass and submitted together when [`STEPS_PER_SUBMIT`] have accumulated or when
//! something is observed (diagnostics, a frame, wrenches, the stable dt); after each
//! submission a 64-byte status block comes back (|v|max, c², a failure). Particle data
//! comes back only for a frame, a series row's diagnostics, or a failure report.

use std::cell::RefCell;
use std::num::NonZeroU64;

use deform_core::collider::{Collider, ColliderState, Shape};
use deform_core::solver::{Diagnostics, FrameData, ProbeReading, Solver, StepError, Wrench};
use deform_core::Mat3;
use deform_mpm::{MaterialGroup, MpmParams, MpmSolver, ToolContact, Wall};

use crate::adapter::GpuContext;
use crate::error::GpuError;
use crate::layout::{
    grid_of, Footprint, GpuCollider, GpuMaterial, Params, StepIn, MAX_COLLIDERS, STEPS_PER_SUBMIT,
    WG, WG_SCAN,
};
use crate::pipelines::Pipelines;

const NONE: u32 = u32::MAX;
/// Words of the status block (`shaders/control.wgsl`).
const RED_WORDS: usize = 32;

/// The GPU's buffers.
struct Buffers {
    step: wgpu::Buffer,
    pos: wgpu::Buffer,
    vel: wgpu::Buffer,
    cmat: wgpu::Buffer,
    fmat: wgpu::Buffer,
    red: wgpu::Buffer,
    partials: wgpu::Buffer,
    readback: wgpu::Buffer,
}

/// Host copies of the particle columns at one step.
#[derive(Default)]
struct Snapshot {
    steps: Option<u64>,
    pos: Vec<[f32; 4]>,
    vel: Vec<[f32; 4]>,
    cmat: Vec<[f32; 4]>,
    fmat: Vec<[f32; 4]>,
}

/// What changes between steps on the host side.
struct HostState {
    pending: Vec<StepIn>,
    pending_time: Vec<f64>,
    staging: Vec<u8>,
    last_slot: u32,
    /// Time and step count at the start of the pending list.
    flushed_time: f64,
    flushed_steps: u64,
    vmax: f64,
    c2: f64,
    failed: Option<StepError>,
    snapshot: Snapshot,
    bytes: Vec<u8>,
    wrenches: Vec<Wrench>,
    wrench_steps: Option<u64>,
    /// The colliders' torque reference points (`ColliderState::reference`: the pose
    /// position plus the rotated `reference_point`) at the end of the last step, m.
    references: Vec<[f64; 3]>,
    /// dt of the last step, s.
    last_dt: f64,
    /// Whether `failed` has been applied to the solver's clock.
    applied: bool,
}

/// The MPM solver on a GPU (quadratic APIC, f32): same scene, same outputs as
/// [`MpmSolver`], state on the device.
pub struct GpuMpmSolver {
    ctx: GpuContext,
    pipes: Pipelines,
    bind: wgpu::BindGroup,
    bufs: Buffers,
    n: u32,
    n_bins: u32,
    n_colliders: usize,
    /// `tool_contact = "particle"`: the normal pass of `shaders/contact.wgsl` runs.
    particle_contact: bool,
    stride: u32,
    params: MpmParams,
    materials: Vec<MaterialGroup<f32>>,
    material_of: Vec<u32>,
    mass: Vec<f32>,
    vol0: Vec<f32>,
    colliders: Vec<Collider>,
    time: f64,
    steps: u64,
    host: RefCell<HostState>,
}

/// A built-in elastic law with a GPU kernel (`Mat.kind` of `shaders/common.wgsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GpuElastic {
    /// Fixed corotated (`stress.wgsl`).
    FixedCorotated,
    /// Neo-Hookean with the ln J volume term (`neo_hookean.wgsl`).
    NeoHookean,
    /// St. Venant–Kirchhoff (`stvk.wgsl`).
    StVenantKirchhoff,
}

impl GpuElastic {
    /// The law's name in scenes.
    pub fn name(self) -> &'static str {
        match self {
            Self::FixedCorotated => "fixed-corotated",
            Self::NeoHookean => "neo-hookean",
            Self::StVenantKirchhoff => "stvk",
        }
    }

    fn kind(self) -> u32 {
        match self {
            Self::FixedCorotated => 0,
            Self::NeoHookean => 1,
            Self::StVenantKirchhoff => 2,
        }
    }
}

/// A law with a GPU kernel: which one and its constants.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuLaw {
    /// The elastic law (ignored when `plugin` is set).
    pub elastic: GpuElastic,
    /// A plugin law: the WGSL its plugin ships (`plugin_first_piola`, plugin ABI 1.1,
    /// `docs/plugins.md`) and its parameters in schema order (at most
    /// [`PLUGIN_CONSTANTS`]).
    pub plugin: Option<(std::sync::Arc<str>, Vec<f64>)>,
    /// μ, Pa.
    pub mu: f64,
    /// λ, Pa.
    pub lambda: f64,
    /// The plastic return (the same for every elastic law).
    pub plastic: GpuPlastic,
}

/// The most parameters a plugin law passes to its WGSL (`k: array<f32, 8>`).
pub const PLUGIN_CONSTANTS: usize = 8;

/// A plastic return with a GPU kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GpuPlastic {
    /// Elastic only.
    None,
    /// Von Mises on the Hencky stress with the law's μ (`von_mises.wgsl`).
    VonMises {
        /// σ_y, Pa.
        yield_stress: f64,
        /// H, Pa.
        hardening: f64,
    },
    /// Singular-value clamping to [1 − θc, 1 + θs] (`snow.wgsl`).
    Snow {
        /// θc.
        critical_compression: f64,
        /// θs.
        critical_stretch: f64,
    },
}

fn rows_of(m: &Mat3<f32>) -> [[f32; 4]; 3] {
    std::array::from_fn(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)], 0.0])
}

fn mat_of(rows: &[[f32; 4]]) -> Mat3<f32> {
    Mat3::from_fn(|r, c| rows[r][c])
}

impl GpuMpmSolver {
    /// Moves a freshly built CPU solver's particles and setup onto the GPU.
    ///
    /// `laws[m]` is material m's GPU kernel. The CPU solver must not have stepped.
    pub fn from_cpu(cpu: &MpmSolver<f32>, laws: &[GpuLaw], origin: &str) -> Result<Self, GpuError> {
        let p = cpu.params().clone();
        let parts = cpu.particles();
        let n = parts.len();
        let cells = p.cells();
        let side = (cells.iter().copied().max().unwrap_or(1) + 3) as u32;
        let side3 = [side; 3];
        let n_bins = side3.iter().map(|&s| s as u64).product::<u64>();
        let colliders = cpu.colliders().to_vec();
        let particle_contact = p.tool_contact == ToolContact::Particle;
        let footprint = Footprint {
            particles: n as u64,
            nodes: n_bins,
            colliders: colliders.len() as u64,
            particle_contact,
        };
        if n_bins > u32::MAX as u64 / 2 || n > u32::MAX as usize / 8 {
            return Err(GpuError::TooLarge {
                origin: origin.into(),
                key: "mpm.dx".into(),
                what: format!("{n_bins} grid nodes and {n} particles exceed the 32-bit indices of the GPU solver"),
            });
        }
        let ctx = GpuContext::open()?;
        if let Some(why) = ctx.report.does_not_fit(&footprint) {
            return Err(GpuError::TooLarge {
                origin: origin.into(),
                key: "mpm.dx".into(),
                what: format!(
                    "the scene ({n} particles, {side}³ grid nodes) does not fit on `{}`: {why}",
                    ctx.report.name
                ),
            });
        }
        // The distinct plugin sources, in order of first use: plugin i is kind 16 + i.
        let mut plugin_sources: Vec<std::sync::Arc<str>> = Vec::new();
        for law in laws {
            if let Some((src, _)) = &law.plugin {
                if !plugin_sources.iter().any(|s| s == src) {
                    plugin_sources.push(src.clone());
                }
            }
        }
        let pipes =
            Pipelines::new(&ctx.device, &plugin_sources).map_err(|why| GpuError::Unsupported {
                location: origin.into(),
                key: "material".into(),
                what: why,
            })?;
        let device = &ctx.device;
        let materials = cpu.materials().to_vec();
        // Per-particle columns in id order.
        let mut pos = vec![[0f32; 4]; n];
        let mut vel = vec![[0f32; 4]; n];
        let mut cmat = vec![[0f32; 4]; 3 * n];
        let mut fmat = vec![[0f32; 4]; 3 * n];
        let mut pmat = vec![0u32; n];
        let mut mass = vec![0f32; n];
        let mut vol0 = vec![0f32; n];
        for s in 0..n {
            let id = parts.ids()[s] as usize;
            let x = parts.positions()[s];
            let v = parts.velocities()[s];
            pos[id] = [x.x, x.y, x.z, parts.masses()[s]];
            vel[id] = [v.x, v.y, v.z, parts.rest_volumes()[s]];
            let mut c = rows_of(&parts.affine()[s]);
            let (alpha, volume_ratio) = parts
                .plastic_states()
                .get(s)
                .map_or((0.0, 1.0), |q| (q.plastic_strain, q.volume_ratio));
            c[0][3] = alpha;
            c[1][3] = volume_ratio;
            let f = rows_of(&parts.deformation_gradients()[s]);
            cmat[3 * id..3 * id + 3].copy_from_slice(&c);
            fmat[3 * id..3 * id + 3].copy_from_slice(&f);
            pmat[id] = parts.materials()[s];
            mass[id] = parts.masses()[s];
            vol0[id] = parts.rest_volumes()[s];
        }
        let gpu_mats: Vec<GpuMaterial> = materials
            .iter()
            .zip(laws)
            .zip(cpu.contact_stiffness())
            .map(|((g, law), &contact_k)| {
                let GpuLaw {
                    elastic,
                    ref plugin,
                    mu,
                    lambda,
                    plastic,
                } = *law;
                let mut k = [[0f32; 4]; 2];
                let (kind, c0) = match plugin {
                    Some((src, constants)) => {
                        for (i, c) in constants.iter().take(PLUGIN_CONSTANTS).enumerate() {
                            k[i / 4][i % 4] = *c as f32;
                        }
                        let index = plugin_sources.iter().position(|s| s == src).unwrap_or(0);
                        let m = g.law.p_wave_modulus() as f64;
                        (16 + index as u32, (m / g.density).sqrt() as f32)
                    }
                    None => (
                        elastic.kind(),
                        ((lambda + 2.0 * mu) / g.density).sqrt() as f32,
                    ),
                };
                let (code, a, b) = match plastic {
                    GpuPlastic::None => (0, 0.0, 0.0),
                    GpuPlastic::VonMises {
                        yield_stress,
                        hardening,
                    } => (1, yield_stress, hardening),
                    GpuPlastic::Snow {
                        critical_compression,
                        critical_stretch,
                    } => (2, critical_compression, critical_stretch),
                };
                GpuMaterial {
                    kind,
                    invertible: g.law.invertible() as u32,
                    plastic: code,
                    pad: 0,
                    mu: mu as f32,
                    lambda: lambda as f32,
                    rho: g.density as f32,
                    c0,
                    yield_stress: a as f32,
                    hardening: b as f32,
                    contact_k: contact_k as f32,
                    pad2: 0.0,
                    k,
                }
            })
            .collect();
        let wall_kind = match p.wall {
            Wall::None => 0,
            Wall::Sticky => 1,
            Wall::Slip => 2,
            Wall::Separate => 3,
        };
        let d_inv = 4.0 / (p.dx * p.dx);
        let params = Params {
            origin: p.domain_min.map(|q| q as f32),
            dx: p.dx as f32,
            gravity: p.gravity.map(|q| q as f32),
            inv_dx: (1.0 / p.dx) as f32,
            lo: p.domain_min.map(|q| q as f32),
            d_inv: d_inv as f32,
            hi: p.domain_max.map(|q| q as f32),
            wall_friction: p.wall_friction as f32,
            cells,
            wall_t: p.wall_nodes(),
            side,
            n_particles: n as u32,
            n_bins: n_bins as u32,
            wall_kind,
            n_materials: materials.len() as u32,
            n_colliders: colliders.len() as u32,
            row: 0,
            tool_contact: particle_contact as u32,
        };
        let stride = (std::mem::size_of::<StepIn>() as u32).next_multiple_of(ctx.uniform_align);
        use wgpu::util::DeviceExt;
        let usage_rw = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let init = |label: &str, bytes: &[u8], usage: wgpu::BufferUsages| {
            // A zero-length binding is not allowed: pad empty columns.
            let pad = [0u8; 16];
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: if bytes.is_empty() { &pad } else { bytes },
                usage,
            })
        };
        let zeroed = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16).next_multiple_of(16),
                usage,
                mapped_at_creation: false,
            })
        };
        let scope = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let params_buf = init(
            "params",
            bytemuck::bytes_of(&params),
            wgpu::BufferUsages::UNIFORM,
        );
        let step = zeroed(
            "step",
            stride as u64 * STEPS_PER_SUBMIT as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let mats = init(
            "mats",
            bytemuck::cast_slice(&gpu_mats),
            wgpu::BufferUsages::STORAGE,
        );
        let pos_b = init("pos", bytemuck::cast_slice(&pos), usage_rw);
        let vel_b = init("vel", bytemuck::cast_slice(&vel), usage_rw);
        let cmat_b = init("cmat", bytemuck::cast_slice(&cmat), usage_rw);
        let fmat_b = init("fmat", bytemuck::cast_slice(&fmat), usage_rw);
        let pmat_b = init(
            "pmat",
            bytemuck::cast_slice(&pmat),
            wgpu::BufferUsages::STORAGE,
        );
        let keys = zeroed("keys", 4 * n as u64, wgpu::BufferUsages::STORAGE);
        let counts = zeroed("counts", 4 * n_bins, wgpu::BufferUsages::STORAGE);
        let starts = zeroed("starts", 4 * (n_bins + 1), wgpu::BufferUsages::STORAGE);
        let sorted = zeroed("sorted", 4 * n as u64, wgpu::BufferUsages::STORAGE);
        let rec = zeroed("rec", 64 * n as u64, wgpu::BufferUsages::STORAGE);
        let grid = zeroed("grid", 16 * n_bins, wgpu::BufferUsages::STORAGE);
        let c0max = gpu_mats
            .iter()
            .enumerate()
            .filter(|(m, _)| pmat.contains(&(*m as u32)))
            .map(|(_, g)| g.c0 * g.c0)
            .fold(0f32, f32::max);
        let vmax0 = vel
            .iter()
            .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
            .fold(0f32, f32::max);
        let mut red0 = [0u32; RED_WORDS];
        red0[2] = NONE;
        red0[4] = vmax0.to_bits();
        red0[5] = c0max.max(cpu.current_wave_speed().powi(2) as f32).to_bits();
        red0[8] = NONE;
        let red = init("red", bytemuck::cast_slice(&red0), usage_rw);
        let n_blocks = (n_bins as u32).div_ceil(WG_SCAN);
        let blocks = zeroed("blocks", 4 * n_blocks as u64, wgpu::BufferUsages::STORAGE);
        let nc = colliders.len() as u64;
        let impulse = zeroed(
            "impulse",
            footprint.impulse_bytes(),
            wgpu::BufferUsages::STORAGE,
        );
        let n_wrench_blocks = (n_bins as u32).max(n as u32).div_ceil(WG_SCAN);
        let partials = zeroed(
            "partials",
            32 * n_wrench_blocks as u64 * nc,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        );
        let readback_size = (128 * n as u64)
            .max(32 * n_wrench_blocks as u64 * nc)
            .max(4 * RED_WORDS as u64);
        let readback = zeroed(
            "readback",
            readback_size,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let oom = pollster::block_on(scope.pop());
        if let Some(e) = oom {
            return Err(GpuError::TooLarge {
                origin: origin.into(),
                key: "mpm.dx".into(),
                what: format!(
                    "the GPU `{}` has too little memory for {} MiB of buffers: {e}",
                    ctx.report.name,
                    footprint.total_bytes() >> 20
                ),
            });
        }
        fn whole(b: &wgpu::Buffer) -> wgpu::BindingResource<'_> {
            b.as_entire_binding()
        }
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mpm-gpu"),
            layout: &pipes.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: whole(&params_buf),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &step,
                        offset: 0,
                        size: NonZeroU64::new(std::mem::size_of::<StepIn>() as u64),
                    }),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: whole(&mats),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: whole(&pos_b),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: whole(&vel_b),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: whole(&cmat_b),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: whole(&fmat_b),
                },
                wgpu::BindGroupEntry {
                    binding: 7,
                    resource: whole(&pmat_b),
                },
                wgpu::BindGroupEntry {
                    binding: 8,
                    resource: whole(&keys),
                },
                wgpu::BindGroupEntry {
                    binding: 9,
                    resource: whole(&counts),
                },
                wgpu::BindGroupEntry {
                    binding: 10,
                    resource: whole(&starts),
                },
                wgpu::BindGroupEntry {
                    binding: 11,
                    resource: whole(&sorted),
                },
                wgpu::BindGroupEntry {
                    binding: 12,
                    resource: whole(&rec),
                },
                wgpu::BindGroupEntry {
                    binding: 13,
                    resource: whole(&grid),
                },
                wgpu::BindGroupEntry {
                    binding: 14,
                    resource: whole(&red),
                },
                wgpu::BindGroupEntry {
                    binding: 15,
                    resource: whole(&blocks),
                },
                wgpu::BindGroupEntry {
                    binding: 16,
                    resource: whole(&impulse),
                },
                wgpu::BindGroupEntry {
                    binding: 17,
                    resource: whole(&partials),
                },
            ],
        });
        let nc = colliders.len();
        let host = HostState {
            pending: Vec::with_capacity(STEPS_PER_SUBMIT),
            pending_time: Vec::with_capacity(STEPS_PER_SUBMIT),
            staging: vec![0u8; stride as usize * STEPS_PER_SUBMIT],
            last_slot: 0,
            flushed_time: 0.0,
            flushed_steps: 0,
            vmax: vmax0 as f64,
            c2: f32::from_bits(red0[5]) as f64,
            failed: None,
            snapshot: Snapshot::default(),
            bytes: Vec::with_capacity(readback_size as usize),
            wrenches: vec![Wrench::default(); nc],
            wrench_steps: Some(0),
            references: vec![[0.0; 3]; nc],
            last_dt: 0.0,
            applied: false,
        };
        // Keep the buffers that only the bind group references alive through it.
        drop((
            params_buf, mats, pmat_b, keys, counts, starts, sorted, rec, grid,
        ));
        drop((blocks, impulse));
        Ok(Self {
            bufs: Buffers {
                step,
                pos: pos_b,
                vel: vel_b,
                cmat: cmat_b,
                fmat: fmat_b,
                red,
                partials,
                readback,
            },
            ctx,
            pipes,
            bind,
            n: n as u32,
            n_bins: n_bins as u32,
            n_colliders: nc,
            particle_contact,
            stride,
            params: p,
            materials,
            material_of: pmat,
            mass,
            vol0,
            colliders,
            time: 0.0,
            steps: 0,
            host: RefCell::new(host),
        })
    }

    /// The adapter it runs on.
    pub fn adapter_name(&self) -> &str {
        &self.ctx.report.name
    }

    /// The solver parameters.
    pub fn params(&self) -> &MpmParams {
        &self.params
    }

    /// The fastest wave speed of the particles after the last submitted step, m/s.
    pub fn current_wave_speed(&self) -> f64 {
        self.sync();
        self.host.borrow().c2.sqrt()
    }

    fn collider_in(&self, c: &Collider, s: &ColliderState) -> GpuCollider {
        let r = s.pose.orientation.to_rotation_matrix();
        let r = r.matrix();
        let v4 = |v: [f64; 3]| [v[0] as f32, v[1] as f32, v[2] as f32, 0.0];
        let unit = |d: [f64; 3]| {
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if n > 0.0 {
                d.map(|q| q / n)
            } else {
                d
            }
        };
        let (kind, size, axis) = match &c.shape {
            Shape::Box { half_extents } => (0, *half_extents, [0.0; 3]),
            Shape::Sphere { radius } => (1, [*radius, 0.0, 0.0], [0.0; 3]),
            Shape::Cylinder {
                radius,
                half_height,
                axis,
            } => (2, [*radius, *half_height, 0.0], unit(*axis)),
            Shape::HalfSpace { normal } => (3, unit(*normal), [0.0; 3]),
            // Refused when the solver is built (scene.rs).
            Shape::Mesh { .. } => (4, [0.0; 3], [0.0; 3]),
        };
        GpuCollider {
            kind,
            boundary: match s.boundary {
                deform_core::collider::Boundary::Sticky => 0,
                deform_core::collider::Boundary::Slip => 1,
                deform_core::collider::Boundary::Separate => 2,
            },
            friction: s.friction as f32,
            moving: (self.params.particle_pushout
                && !matches!(c.motion, deform_core::collider::Motion::Static { .. }))
                as u32,
            size: v4(size),
            position: v4(s.pose.position.into()),
            rot: std::array::from_fn(|i| {
                [r[(i, 0)] as f32, r[(i, 1)] as f32, r[(i, 2)] as f32, 0.0]
            }),
            lin: v4(s.linear_velocity.into()),
            ang: v4(s.angular_velocity.into()),
            axis: v4(axis),
        }
    }

    /// Records the pending steps into one compute pass, submits them and reads the
    /// status block back.
    fn flush(&self) {
        let mut h = self.host.borrow_mut();
        if h.pending.is_empty() {
            return;
        }
        let h = &mut *h;
        let stride = self.stride as usize;
        let size = std::mem::size_of::<StepIn>();
        for (i, s) in h.pending.iter().enumerate() {
            h.staging[i * stride..i * stride + size].copy_from_slice(bytemuck::bytes_of(s));
        }
        let k = h.pending.len();
        self.ctx
            .queue
            .write_buffer(&self.bufs.step, 0, &h.staging[..k * stride]);
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
            let pg = grid_of(self.n.div_ceil(WG));
            let ng = grid_of(self.n_bins.div_ceil(WG));
            let sg = grid_of(self.n_bins.div_ceil(WG_SCAN));
            let pp = &self.pipes;
            for i in 0..k {
                pass.set_bind_group(0, &self.bind, &[(i * stride) as u32]);
                let mut run = |p: &wgpu::ComputePipeline, g: (u32, u32)| {
                    pass.set_pipeline(p);
                    pass.dispatch_workgroups(g.0, g.1, 1);
                };
                run(&pp.begin, (1, 1));
                run(&pp.bounds, pg);
                run(&pp.plan, (1, 1));
                run(&pp.clear_bins, ng);
                run(&pp.count, pg);
                run(&pp.scan_local, sg);
                run(&pp.scan_blocks, (1, 1));
                run(&pp.scan_add, sg);
                run(&pp.place, pg);
                run(&pp.sort_bins, ng);
                if self.particle_contact {
                    run(&pp.contact, pg);
                }
                run(&pp.stress, pg);
                run(&pp.p2g_grid, ng);
                run(&pp.g2p, pg);
                run(&pp.finish, (1, 1));
            }
        }
        enc.copy_buffer_to_buffer(
            &self.bufs.red,
            0,
            &self.bufs.readback,
            0,
            4 * RED_WORDS as u64,
        );
        self.ctx.queue.submit([enc.finish()]);
        h.last_slot = (k - 1) as u32;
        let mut red = [0u32; RED_WORDS];
        read_into(
            &self.ctx,
            &self.bufs.readback,
            4 * RED_WORDS as u64,
            &mut h.bytes,
        );
        red.copy_from_slice(bytemuck::cast_slice(&h.bytes[..4 * RED_WORDS]));
        let completed = red[6] as u64;
        let before = h.flushed_steps;
        h.vmax = f32::from_bits(red[4]) as f64;
        h.c2 = f32::from_bits(red[5]) as f64;
        let t_end = *h.pending_time.last().unwrap_or(&h.flushed_time);
        if red[8] != NONE && h.failed.is_none() {
            let at = red[8] as u64;
            let idx = (at - before) as usize;
            let dt = |i: usize| h.pending[i].dt as f64;
            let error = if red[9] == 2 {
                StepError::Unstable {
                    dt: dt(idx),
                    limit: f32::from_bits(red[11]) as f64,
                    why: "CFL: dt > dx / (c_wave + |v|max)".into(),
                }
            } else {
                StepError::NonFinite {
                    particle: red[10] as usize,
                    material: String::new(),
                    position: [0.0; 3],
                }
            };
            h.failed = Some(error);
            // The failed step counts when it changed the state (a bad particle), not
            // when it was refused (dt above the limit).
            let counted = if red[9] == 2 { idx } else { idx + 1 };
            h.flushed_steps = before + counted as u64;
            h.flushed_time = if counted == 0 {
                h.flushed_time
            } else {
                h.pending_time[counted - 1]
            };
        } else {
            debug_assert_eq!(completed, before + k as u64);
            h.flushed_steps = before + k as u64;
            h.flushed_time = t_end;
        }
        h.pending.clear();
        h.pending_time.clear();
    }

    /// Flushes and, after a failure, fixes the host's clock and classifies the error.
    fn sync(&self) {
        self.flush();
    }

    /// Flushes; after a failure, sets the clock to the failed step and classifies the
    /// bad particle as the CPU solver does (once).
    fn sync_mut(&mut self) {
        self.flush();
        let (steps, time, failed, applied) = {
            let h = self.host.borrow();
            (h.flushed_steps, h.flushed_time, h.failed.clone(), h.applied)
        };
        let Some(failed) = failed else { return };
        if applied {
            return;
        }
        self.steps = steps;
        self.time = time;
        let e = match failed {
            StepError::NonFinite { particle, .. } => self.classify(particle),
            e => e,
        };
        let mut h = self.host.borrow_mut();
        h.failed = Some(e);
        h.applied = true;
    }

    fn classify(&self, p: usize) -> StepError {
        self.snapshot();
        let h = self.host.borrow();
        let s = &h.snapshot;
        let mat = self.material_of[p] as usize;
        let material = self.materials[mat].name.clone();
        let position: [f64; 3] = std::array::from_fn(|d| s.pos[p][d] as f64);
        let f = mat_of(&s.fmat[3 * p..3 * p + 3]);
        let finite = s.pos[p][..3]
            .iter()
            .chain(&s.vel[p][..3])
            .chain(f.iter())
            .all(|q| q.is_finite());
        if !finite {
            if let Some(why) = self.materials[mat].law.take_error() {
                return StepError::MaterialFailed {
                    particle: p,
                    material,
                    why: why.to_string(),
                };
            }
            return StepError::NonFinite {
                particle: p,
                material,
                position,
            };
        }
        let j = f.determinant();
        if !self.materials[mat].law.invertible() && j <= 0.0 {
            return StepError::Inverted {
                particle: p,
                material,
                jacobian: j as f64,
                position,
            };
        }
        let inside = (0..3).all(|d| {
            position[d] >= self.params.domain_min[d] && position[d] <= self.params.domain_max[d]
        });
        if inside {
            return StepError::NonFinite {
                particle: p,
                material,
                position,
            };
        }
        StepError::LeftDomain {
            particle: p,
            material,
            position,
        }
    }

    /// Brings the particle columns back (once per step count).
    fn snapshot(&self) {
        self.flush();
        let mut h = self.host.borrow_mut();
        let h = &mut *h;
        if h.snapshot.steps == Some(h.flushed_steps) {
            return;
        }
        let n = self.n as u64;
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        let rb = &self.bufs.readback;
        enc.copy_buffer_to_buffer(&self.bufs.pos, 0, rb, 0, 16 * n);
        enc.copy_buffer_to_buffer(&self.bufs.vel, 0, rb, 16 * n, 16 * n);
        enc.copy_buffer_to_buffer(&self.bufs.cmat, 0, rb, 32 * n, 48 * n);
        enc.copy_buffer_to_buffer(&self.bufs.fmat, 0, rb, 80 * n, 48 * n);
        self.ctx.queue.submit([enc.finish()]);
        read_into(&self.ctx, rb, 128 * n, &mut h.bytes);
        let b = &h.bytes;
        let n = n as usize;
        let s = &mut h.snapshot;
        let col = |out: &mut Vec<[f32; 4]>, bytes: &[u8]| {
            out.clear();
            out.extend_from_slice(bytemuck::cast_slice(bytes));
        };
        col(&mut s.pos, &b[..16 * n]);
        col(&mut s.vel, &b[16 * n..32 * n]);
        col(&mut s.cmat, &b[32 * n..80 * n]);
        col(&mut s.fmat, &b[80 * n..128 * n]);
        s.steps = Some(h.flushed_steps);
    }

    fn update_wrenches(&self) {
        self.flush();
        let mut h = self.host.borrow_mut();
        let h = &mut *h;
        if self.n_colliders == 0 || h.wrench_steps == Some(h.flushed_steps) {
            return;
        }
        let n_blocks = self.n_bins.max(self.n).div_ceil(WG_SCAN);
        let nc = self.n_colliders;
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
            pass.set_bind_group(0, &self.bind, &[h.last_slot * self.stride]);
            pass.set_pipeline(&self.pipes.wrench);
            let g = grid_of(n_blocks);
            pass.dispatch_workgroups(g.0, g.1, 1);
        }
        let size = 32 * n_blocks as u64 * nc as u64;
        enc.copy_buffer_to_buffer(&self.bufs.partials, 0, &self.bufs.readback, 0, size);
        self.ctx.queue.submit([enc.finish()]);
        read_into(&self.ctx, &self.bufs.readback, size, &mut h.bytes);
        let parts: &[[f32; 4]] = bytemuck::cast_slice(&h.bytes[..size as usize]);
        let dt = h.last_dt;
        for ci in 0..nc {
            let (mut f, mut t) = ([0f64; 3], [0f64; 3]);
            for b in 0..n_blocks as usize {
                let k = 2 * (b * nc + ci);
                for d in 0..3 {
                    f[d] += parts[k][d] as f64;
                    t[d] += parts[k + 1][d] as f64;
                }
            }
            let f = f.map(|q| q / dt);
            let t = t.map(|q| q / dt);
            // About the collider's reference point: T − r × F.
            let r = h.references[ci];
            let rf = [
                r[1] * f[2] - r[2] * f[1],
                r[2] * f[0] - r[0] * f[2],
                r[0] * f[1] - r[1] * f[0],
            ];
            h.wrenches[ci] = Wrench {
                force: f,
                torque: std::array::from_fn(|d| t[d] - rf[d]),
            };
        }
        h.wrench_steps = Some(h.flushed_steps);
    }
}

/// Waits for the queue, maps the first `size` bytes of `buf` and copies them out.
fn read_into(ctx: &GpuContext, buf: &wgpu::Buffer, size: u64, out: &mut Vec<u8>) {
    let slice = buf.slice(..size);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    let _ = ctx.device.poll(wgpu::PollType::Wait {
        submission_index: None,
        timeout: None,
    });
    out.clear();
    if let Ok(view) = slice.get_mapped_range() {
        out.extend_from_slice(&view);
    }
    buf.unmap();
}

impl Solver for GpuMpmSolver {
    fn particle_count(&self) -> usize {
        self.n as usize
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn step_count(&self) -> Option<u64> {
        Some(self.steps)
    }

    fn stable_dt(&self) -> f64 {
        self.sync();
        let h = self.host.borrow();
        self.params.cfl * self.params.dx / (h.c2.sqrt() + h.vmax).max(f64::MIN_POSITIVE)
    }

    fn step(&mut self, dt: f64) -> Result<(), StepError> {
        if self.host.borrow().failed.is_some() {
            self.sync_mut();
            return Err(self.host.borrow().failed.clone().expect("failed"));
        }
        if !(dt.is_finite() && dt > 0.0) {
            let h = self.host.borrow();
            return Err(StepError::Unstable {
                dt,
                limit: self.params.dx / (h.c2.sqrt() + h.vmax).max(f64::MIN_POSITIVE),
                why: "dt must be finite and > 0".into(),
            });
        }
        let t_end = self.time + dt;
        let mut s = StepIn {
            dt: dt as f32,
            ..StepIn::default()
        };
        let full = {
            let mut h = self.host.borrow_mut();
            for (ci, c) in self.colliders.iter().enumerate().take(MAX_COLLIDERS) {
                let state = c.state(t_end);
                s.colliders[ci] = self.collider_in(c, &state);
                h.references[ci] = state.reference.into();
            }
            h.pending.push(s);
            h.pending_time.push(t_end);
            h.last_dt = dt;
            h.pending.len() == STEPS_PER_SUBMIT
        };
        self.time = t_end;
        self.steps += 1;
        if full {
            self.sync_mut();
        }
        match self.host.borrow().failed.clone() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn diagnostics(&self) -> Diagnostics {
        self.snapshot();
        let h = self.host.borrow();
        let s = &h.snapshot;
        let dd = self.params.dx * self.params.dx / 4.0;
        let g = self.params.gravity;
        let n = self.n as usize;
        let (mut ke, mut pe, mut psi, mut m_tot) = (0.0, 0.0, 0.0, 0.0);
        let (mut p, mut l, mut mx) = ([0.0f64; 3], [0.0f64; 3], [0.0f64; 3]);
        let mut jmin = f64::INFINITY;
        let mut fs = [Mat3::<f32>::zeros(); 64];
        let mut out = [0f32; 64];
        let mut k = 0;
        while k < n {
            let mat = self.material_of[k];
            let mut e = k + 1;
            while e < n && e - k < 64 && self.material_of[e] == mat {
                e += 1;
            }
            for i in k..e {
                fs[i - k] = mat_of(&s.fmat[3 * i..3 * i + 3]);
            }
            self.materials[mat as usize]
                .law
                .energy_density_batch(&fs[..e - k], &mut out[..e - k]);
            for i in k..e {
                psi += (self.vol0[i] * out[i - k]) as f64;
                // det F = det Fe det Fp (`volume_ratio`), as the CPU.
                let vr = s.cmat[3 * i + 1][3] as f64;
                jmin = jmin.min(fs[i - k].determinant() as f64 * vr);
            }
            k = e;
        }
        for i in 0..n {
            let m = self.mass[i] as f64;
            let x: [f64; 3] = std::array::from_fn(|d| s.pos[i][d] as f64);
            let v: [f64; 3] = std::array::from_fn(|d| s.vel[i][d] as f64);
            let c = mat_of(&s.cmat[3 * i..3 * i + 3]).map(|q| q as f64);
            ke += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            pe -= m * (g[0] * x[0] + g[1] * x[1] + g[2] * x[2]);
            let aff = [
                c[(2, 1)] - c[(1, 2)],
                c[(0, 2)] - c[(2, 0)],
                c[(1, 0)] - c[(0, 1)],
            ];
            let lx = [
                x[1] * v[2] - x[2] * v[1],
                x[2] * v[0] - x[0] * v[2],
                x[0] * v[1] - x[1] * v[0],
            ];
            for d in 0..3 {
                p[d] += m * v[d];
                l[d] += m * (lx[d] + dd * aff[d]);
                mx[d] += m * x[d];
            }
            m_tot += m;
        }
        Diagnostics {
            kinetic_energy: ke,
            elastic_energy: psi,
            potential_energy: pe,
            momentum: p,
            angular_momentum: l,
            center_of_mass: if m_tot > 0.0 {
                mx.map(|q| q / m_tot)
            } else {
                [0.0; 3]
            },
            min_jacobian: if n > 0 { jmin } else { 1.0 },
        }
    }

    fn collider_wrenches(&self, out: &mut Vec<Wrench>) {
        self.update_wrenches();
        out.clear();
        out.extend_from_slice(&self.host.borrow().wrenches);
    }

    fn probe_readings(&self, out: &mut Vec<ProbeReading>) {
        // Scenes with probes are refused on the GPU (scene.rs).
        out.clear();
    }

    fn frame(&self, frame: &mut FrameData) {
        self.snapshot();
        let h = self.host.borrow();
        let s = &h.snapshot;
        let n = self.n as usize;
        frame.clear();
        frame.position.resize(n, [0.0; 3]);
        frame.velocity.resize(n, [0.0; 3]);
        frame.jacobian.resize(n, 0.0);
        frame.von_mises.resize(n, 0.0);
        frame.plastic_strain.resize(n, 0.0);
        frame.material_id.resize(n, 0);
        let mut fs = [Mat3::<f32>::zeros(); 64];
        let mut pk = [Mat3::<f32>::zeros(); 64];
        let mut k = 0;
        while k < n {
            let mat = self.material_of[k];
            let mut e = k + 1;
            while e < n && e - k < 64 && self.material_of[e] == mat {
                e += 1;
            }
            for i in k..e {
                fs[i - k] = mat_of(&s.fmat[3 * i..3 * i + 3]);
            }
            self.materials[mat as usize]
                .law
                .first_piola_batch(&fs[..e - k], &mut pk[..e - k]);
            for i in k..e {
                let f = fs[i - k].map(|q| q as f64);
                let je = f.determinant();
                let tau = pk[i - k].map(|q| q as f64) * f.transpose();
                let sigma = if je != 0.0 { tau / je } else { tau };
                let dev = sigma - Mat3::identity() * (sigma.trace() / 3.0);
                frame.position[i] = std::array::from_fn(|d| s.pos[i][d] as f64);
                frame.velocity[i] = std::array::from_fn(|d| s.vel[i][d] as f64);
                frame.jacobian[i] = je * s.cmat[3 * i + 1][3] as f64;
                frame.plastic_strain[i] = s.cmat[3 * i][3] as f64;
                frame.von_mises[i] = (1.5 * dev.norm_squared()).sqrt();
                frame.material_id[i] = mat;
            }
            k = e;
        }
    }
}

impl std::fmt::Debug for GpuMpmSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuMpmSolver")
            .field("adapter", &self.ctx.report.name)
            .field("particles", &self.n)
            .field("time", &self.time)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}
