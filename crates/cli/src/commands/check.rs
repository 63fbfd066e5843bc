//! `deform check SCENE`: validate a scene and print what a run would involve
//! (particle count, grid, wave speeds, stable dt, memory), warning where a run would be
//! unstable or huge.

use std::path::PathBuf;

use deform_core::material::wave_speed;
use deform_scene::sampling::count_lattice_points;
use deform_scene::{Motion, Precision, Scene, TimeStep};

use crate::{build, CliError};

/// Arguments of `deform check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Check for this device instead of the scene's `[simulation] device` (`gpu` names
    /// the adapter, its limits and whether the scene fits).
    #[arg(long, value_enum, value_name = "DEVICE")]
    pub device: Option<crate::commands::run::DeviceArg>,
}

/// Bytes of solver state per particle (position, velocity, affine C, F, mass, rest
/// volume, material, id, plastic state, stress scratch), f64.
const PARTICLE_BYTES_F64: f64 = 330.0;
/// Bytes per active grid node (mass, momentum, velocity, block bookkeeping), f64.
const NODE_BYTES_F64: f64 = 72.0;

/// The most particles a run takes: particle ids are `u32` (`docs/scenes.md`).
pub const MAX_PARTICLES: u64 = u32::MAX as u64;

/// An MPM scene's particle count and memory estimate (bytes), as `deform check`
/// prints them, from the bodies' lattices without sampling them; `None` for SPH.
pub fn mpm_size(scene: &Scene) -> Option<(u64, f64)> {
    let m = scene.mpm.as_ref()?;
    let mut particles = 0u64;
    let mut nodes = 0.0;
    for b in &scene.bodies {
        particles = particles.saturating_add(count_lattice_points(
            &b.shape,
            m.domain_min,
            m.dx,
            b.particles_per_cell,
        ));
        let (lo, hi) = b.shape.bounding_box().unwrap_or(([0.0; 3], [0.0; 3]));
        // Active 4³-node blocks around the body's box (one block of margin).
        nodes += (0..3)
            .map(|d| (hi[d] - lo[d]) / m.dx + 8.0)
            .product::<f64>();
    }
    let scale = if scene.simulation.precision == Precision::F64 {
        1.0
    } else {
        0.5
    };
    Some((
        particles,
        scale * (particles as f64 * PARTICLE_BYTES_F64 + nodes * NODE_BYTES_F64),
    ))
}

/// Memory the system can still give (Linux `MemAvailable`), bytes.
pub fn available_memory() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// Refuses a scene beyond [`MAX_PARTICLES`] or the memory available, before anything
/// is allocated, with the count and the estimate.
pub fn check_size(scene: &Scene) -> Result<(), CliError> {
    let Some((particles, bytes)) = mpm_size(scene) else {
        return Ok(());
    };
    if particles > MAX_PARTICLES {
        return Err(CliError::input(format!(
            "the scene has {particles} particles, more than the limit of {MAX_PARTICLES} (particle ids are 32-bit); memory estimate {}: raise dx or lower particles_per_cell",
            human_bytes(bytes)
        )));
    }
    if let Some(avail) = available_memory() {
        if bytes > avail {
            return Err(CliError::input(format!(
                "the scene has {particles} particles, memory estimate {}, more than the {} this machine has available: raise dx or lower particles_per_cell",
                human_bytes(bytes),
                human_bytes(avail)
            )));
        }
    }
    Ok(())
}

pub(crate) fn human_bytes(b: f64) -> String {
    if b < 1024.0 * 1024.0 {
        format!("{:.0} KiB", b / 1024.0)
    } else if b < 1024.0 * 1024.0 * 1024.0 {
        format!("{:.1} MiB", b / (1024.0 * 1024.0))
    } else {
        format!("{:.2} GiB", b / (1024.0 * 1024.0 * 1024.0))
    }
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Validates and reports.
pub fn run(args: CheckArgs) -> Result<(), CliError> {
    let mut scene = Scene::load(&args.scene).map_err(CliError::input)?;
    crate::commands::run::select_device(&mut scene, args.device);
    let registry = build::registry(&scene)?;
    let laws = scene
        .resolve_materials::<f64>(&registry)
        .map_err(CliError::input)?;
    let sim = &scene.simulation;
    let mut warnings: Vec<String> = Vec::new();

    println!(
        "scene {} (sha256 {})",
        args.scene.display(),
        &scene.hash[..16]
    );
    println!(
        "  solver {:?}, precision {}, end_time {} s, gravity {:?} m/s²",
        sim.solver,
        if sim.precision == Precision::F64 {
            "f64"
        } else {
            "f32"
        },
        sim.end_time,
        sim.gravity
    );

    println!("materials:");
    let mut c_max: f64 = 0.0;
    for (m, law) in scene.materials.iter().zip(&laws) {
        let c = wave_speed(law.as_ref(), m.density);
        c_max = c_max.max(c);
        println!(
            "  {:<12} {:<20} density {} kg/m³, P-wave modulus {:.4e} Pa, wave speed {:.4} m/s{}{}",
            m.name,
            m.model_name(),
            m.density,
            law.p_wave_modulus(),
            c,
            if law.has_plasticity() {
                ", plastic"
            } else {
                ""
            },
            if law.invertible() { ", invertible" } else { "" },
        );
    }

    let (origin, dx) = match &scene.mpm {
        Some(m) => (m.domain_min, m.dx),
        None => ([0.0; 3], f64::NAN),
    };
    println!("bodies:");
    let mut particles: u64 = 0;
    let mut v_max: f64 = 0.0;
    let mut grid_nodes_est = 0.0;
    for (i, b) in scene.bodies.iter().enumerate() {
        let n = if dx.is_finite() {
            count_lattice_points(&b.shape, origin, dx, b.particles_per_cell)
        } else {
            0
        };
        particles += n;
        let (lo, hi) = b.shape.bounding_box().unwrap_or(([0.0; 3], [0.0; 3]));
        let radius = 0.5 * norm(std::array::from_fn(|d| hi[d] - lo[d]));
        v_max = v_max.max(norm(b.velocity) + b.angular_velocity.map_or(0.0, |w| norm(w) * radius));
        if dx.is_finite() {
            // Active 4³-node blocks around the body's box (one block of margin).
            grid_nodes_est += (0..3).map(|d| (hi[d] - lo[d]) / dx + 8.0).product::<f64>();
        }
        println!(
            "  {:<3} {:<9} material {:<12} {:>10} particles ({}×{}×{} per cell), velocity {:?} m/s",
            i + 1,
            b.shape.kind_name(),
            scene.materials[b.material].name,
            n,
            b.particles_per_cell[0],
            b.particles_per_cell[1],
            b.particles_per_cell[2],
            b.velocity
        );
        if let (Some(thin), true) = (b.shape.thinnest(), dx.is_finite()) {
            if !laws[b.material].has_plasticity() {
                let cells = thin / dx;
                let ppc = b.particles_per_cell.iter().copied().min().unwrap_or(1);
                let holds = deform_mpm::resolution::stretch_limit(ppc);
                println!(
                    "      {cells:.1} cells across its thinnest part ({thin} m), {ppc} particles per cell: holds stretches below {holds} in one piece (docs/mpm.md, \"Resolution rule\"){}",
                    b.expected_stretch
                        .map_or(String::new(), |l| format!("; expected stretch {l}"))
                );
                if let Some(l) = b.expected_stretch.filter(|&l| l >= holds) {
                    warnings.push(format!(
                        "body {} (material `{}`) is expected to stretch to {l}, but with {ppc} particles per cell MPM holds it in one piece only below {holds}: it would tear numerically; use particles_per_cell >= {}, or solver = \"sph\" (its particles keep their neighbours)",
                        i + 1,
                        scene.materials[b.material].name,
                        deform_mpm::resolution::particles_per_cell_needed(l)
                    ));
                }
            }
        }
        if n == 0 && dx.is_finite() {
            warnings.push(format!(
                "body {} has no particles (smaller than the particle spacing)",
                i + 1
            ));
        }
        if let Some(m) = &scene.mpm {
            let t = m.wall_nodes() as f64 * m.dx;
            let in_wall =
                (0..3).any(|d| lo[d] < m.domain_min[d] + t || hi[d] > m.domain_max[d] - t);
            if in_wall {
                warnings.push(format!(
                    "body {} reaches into the {} m thick domain walls: those particles start stuck",
                    i + 1,
                    t
                ));
            }
        }
    }
    for c in &scene.colliders {
        if let Motion::Kinematic {
            velocity,
            angular_velocity,
        } = c.motion
        {
            let (lo, hi) = c.shape.bounding_box().unwrap_or(([0.0; 3], [0.0; 3]));
            let radius = 0.5 * norm(std::array::from_fn(|d| hi[d] - lo[d]));
            v_max = v_max.max(norm(velocity) + norm(angular_velocity) * radius);
        }
    }
    if dx.is_finite() {
        println!("particles: {particles}");
    } else {
        println!(
            "particles: sampled by the {:?} solver (no [mpm] grid)",
            sim.solver
        );
    }

    let precision_scale = if sim.precision == Precision::F64 {
        1.0
    } else {
        0.5
    };
    if let Some(m) = &scene.mpm {
        let n = m.grid_nodes();
        println!(
            "grid: {} × {} × {} nodes (dx = {} m) over {:?}..{:?} m, {:?} kernel, {:?} transfer, walls {:?} {} m thick",
            n[0], n[1], n[2], m.dx, m.domain_min, m.domain_max, m.kernel, m.transfer, m.wall, m.wall_thickness
        );
        let dt_limit = m.dx / (c_max + v_max);
        println!(
            "stable dt: dx / (c + |v|max) = {} / ({:.4} + {:.4}) = {:.4e} s",
            m.dx, c_max, v_max, dt_limit
        );
        let dt = match sim.dt {
            TimeStep::Fixed(dt) => {
                println!("dt: fixed {dt:e} s = {:.3} × the stable dt", dt / dt_limit);
                if dt > dt_limit {
                    warnings.push(format!(
                        "fixed dt = {dt:e} s is above the CFL limit {dt_limit:.3e} s: the run would be unstable; use dt <= {:.3e} or dt = \"auto\"",
                        sim.cfl * dt_limit
                    ));
                }
                dt
            }
            TimeStep::Auto => {
                let dt = sim.cfl * dt_limit;
                println!(
                    "dt: auto, about cfl × stable dt = {} × {:.4e} = {:.4e} s at the start",
                    sim.cfl, dt_limit, dt
                );
                dt
            }
        };
        let steps = (sim.end_time / dt).ceil();
        println!("steps: about {steps:.0}");
        if steps > 1e7 {
            warnings.push(format!("about {steps:.0} steps: a very long run"));
        }
        let mem = precision_scale
            * (particles as f64 * PARTICLE_BYTES_F64 + grid_nodes_est * NODE_BYTES_F64);
        println!(
            "memory estimate: {} ({} particles, about {:.0} active grid nodes)",
            human_bytes(mem),
            particles,
            grid_nodes_est
        );
        if mem > 8.0 * 1024f64.powi(3) {
            warnings.push(format!("the run needs about {}: huge", human_bytes(mem)));
        }
        let work = particles as f64 * steps;
        if work > 1e12 {
            warnings.push(format!(
                "{work:.2e} particle-steps: at ~200 ns each this takes about {:.1} hours",
                work * 200e-9 / 3600.0
            ));
        }
    }
    let frames = (sim.end_time / scene.output.frame_every).floor() + 1.0;
    let frame_bytes = particles as f64 * (24.0 + 24.0 + 8.0 * 3.0 + 4.0 + 17.0) * 4.0 / 3.0;
    println!(
        "output: {} frames every {} s ({} each, {} in all), series row every {} step(s), to {}",
        frames,
        scene.output.frame_every,
        human_bytes(frame_bytes),
        human_bytes(frame_bytes * frames),
        scene.output.series_every,
        scene.output.dir.display()
    );
    if frame_bytes * frames > 20.0 * 1024f64.powi(3) {
        warnings.push("the frames would take more than 20 GiB of disk: raise frame_every".into());
    }
    for c in &scene.colliders {
        let mesh = match &c.shape {
            deform_scene::Shape::Mesh {
                file, mesh, sdf, ..
            } => {
                let d = sdf.dims();
                format!(
                    " ({}: {} triangles; signed distance field {} × {} × {} nodes every {} m)",
                    file.display(),
                    mesh.triangles.len(),
                    d[0],
                    d[1],
                    d[2],
                    sdf.spacing()
                )
            }
            _ => String::new(),
        };
        println!(
            "collider {}: {}{mesh} {:?}, {}",
            c.name,
            c.shape.kind_name(),
            c.boundary,
            match &c.motion {
                Motion::Static => "static".to_string(),
                Motion::Kinematic {
                    velocity,
                    angular_velocity,
                } => format!("kinematic v = {velocity:?} m/s, ω = {angular_velocity:?} rad/s"),
                Motion::Keyframes(k) => format!("{} keyframes", k.len()),
            }
        );
    }
    for p in &scene.probes {
        println!(
            "probe {}: {:?}",
            p.name,
            p.region.bounding_box().unwrap_or_default()
        );
    }
    if scene.simulation.device == deform_scene::Device::Gpu {
        gpu_report(&scene, particles)?;
    }
    if warnings.is_empty() {
        println!("ok");
    } else {
        for w in &warnings {
            println!("warning: {w}");
        }
    }
    Ok(())
}

/// The GPU section: the scene's refusals, the adapter, its limits and the footprint.
fn gpu_report(scene: &Scene, particles: u64) -> Result<(), CliError> {
    deform_mpm_gpu::scene::check_scene(scene).map_err(CliError::input)?;
    let a = deform_mpm_gpu::probe_adapter().map_err(CliError::input)?;
    println!(
        "gpu: adapter `{}` ({}, {}, driver {})",
        a.name, a.backend, a.device_type, a.driver
    );
    println!(
        "  limits: maxStorageBufferBindingSize {}, maxBufferSize {}, maxStorageBuffersPerShaderStage {}, maxComputeInvocationsPerWorkgroup {}, maxComputeWorkgroupsPerDimension {}",
        human_bytes(a.max_storage_buffer_binding_size as f64),
        human_bytes(a.max_buffer_size as f64),
        a.max_storage_buffers_per_shader_stage,
        a.max_compute_invocations_per_workgroup,
        a.max_compute_workgroups_per_dimension
    );
    let f = deform_mpm_gpu::scene::footprint(scene, particles).map_err(CliError::input)?;
    println!(
        "  footprint: {} particles, {} grid nodes, {} in all, largest buffer {}",
        f.particles,
        f.nodes,
        human_bytes(f.total_bytes() as f64),
        human_bytes(f.largest_buffer() as f64)
    );
    match a.does_not_fit(&f) {
        None => {
            println!("  fits: yes (wgpu reports no memory size; the device's allocation is checked when the run starts)");
            Ok(())
        }
        Some(why) => Err(CliError::input(format!(
            "{}: `mpm.dx`: the scene does not fit on `{}`: {why}",
            scene.origin, a.name
        ))),
    }
}
