//! `deform run [SCENE] [--out DIR] [--threads N] [--quiet]`: simulate a scene and
//! write its ParaView frames, `series.csv` and `summary.json`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use deform_scene::output::{RunOutput, StopReason, Summary, ToolSurfaces};
use deform_scene::{Device, Precision, Scene};

use crate::progress::Progress;
use crate::{build, driver, CliError};

/// The scene `deform run` runs without a file: a jelly cube dropped on the ground.
pub const DEFAULT_SCENE: &str = include_str!("../../../../scenes/jelly_drop.toml");
/// The name the default scene goes by in messages (and its output directory).
pub const DEFAULT_SCENE_NAME: &str = "jelly_drop.toml";

/// Arguments of `deform run`.
#[derive(clap::Args, Debug, Default)]
pub struct RunArgs {
    /// Scene file (TOML). Without one, the built-in default scene (a jelly cube dropped
    /// on the ground, `scenes/jelly_drop.toml`) runs.
    pub scene: Option<PathBuf>,
    /// Output directory (default: the scene's `[output] dir`, else `output/<scene name>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads (default: the scene's `threads`, else all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
    /// Write a checkpoint (`checkpoint_<step>_<t>s.bin` in the output directory, the
    /// step number with 9 digits, t the simulated time with 6 decimals) every this many
    /// simulated seconds, and one when the run is interrupted.
    #[arg(long, value_name = "SECONDS")]
    pub checkpoint_every: Option<f64>,
    /// Restore this checkpoint (written by a run of the same scene) and continue from it,
    /// bit-identically to a run that never stopped. The output directory's earlier
    /// output is continued: frames and series rows up to the checkpoint are kept, later
    /// ones replaced.
    #[arg(long, value_name = "FILE")]
    pub resume: Option<PathBuf>,
    /// Replace the output of an earlier run in the output directory (without it, a run
    /// into a directory holding frames, series.csv or summary.json refuses to start).
    #[arg(long)]
    pub force: bool,
    /// Keep simulated time in step with the wall clock, for a robot in the loop: each
    /// step waits until its simulated time has passed since the start, so the run never
    /// runs ahead; a run that falls behind says so once and records its largest lag in
    /// summary.json `pace`.
    #[arg(long)]
    pub pace: bool,
    /// Where to run, overriding the scene's `[simulation] device`: `cpu`, or `gpu` (the
    /// MPM solver in f32 on a Vulkan/Metal/DX12 adapter, `docs/gpu.md`).
    #[arg(long, value_enum, value_name = "DEVICE")]
    pub device: Option<DeviceArg>,
}

/// `--device`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeviceArg {
    /// The CPU solvers.
    Cpu,
    /// The GPU backend of the MPM solver.
    Gpu,
}

impl DeviceArg {
    /// The scene's value.
    pub fn device(self) -> Device {
        match self {
            DeviceArg::Cpu => Device::Cpu,
            DeviceArg::Gpu => Device::Gpu,
        }
    }
}

/// Applies `--device` to the scene; on the GPU the run is f32 (`summary.json` says so).
pub fn select_device(scene: &mut Scene, device: Option<DeviceArg>) {
    if let Some(d) = device {
        scene.simulation.device = d.device();
    }
}

/// Loads the scene file, or the built-in default: (scene, name for messages).
pub fn load_scene(path: Option<&Path>) -> Result<(Scene, String), CliError> {
    match path {
        Some(p) => Ok((
            Scene::load(p).map_err(CliError::input)?,
            p.display().to_string(),
        )),
        None => Ok((
            Scene::parse(DEFAULT_SCENE, DEFAULT_SCENE_NAME).map_err(CliError::input)?,
            format!("{DEFAULT_SCENE_NAME} (built-in)"),
        )),
    }
}

/// Runs a scene to its end time (or until Ctrl-C or a failed step).
pub fn run(args: RunArgs) -> Result<(), CliError> {
    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupted.clone();
        // Ctrl-C, SIGTERM and SIGHUP (the `termination` feature) stop the run after the
        // step in progress. A second one ends the process at once, but between two file
        // writes: no temporary file or half a series line is left.
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                deform_scene::output::exit_between_writes(130);
            }
        });
    }
    run_scene(args, &interrupted).map(|_| ())
}

/// `deform run` without the Ctrl-C handler: the run stops at the next step once
/// `interrupted` is set (a caller that is not the command line sets it, e.g. the Python
/// package on KeyboardInterrupt). Returns the summary written to `summary.json`; errors
/// carry the command line's messages.
pub fn run_scene(args: RunArgs, interrupted: &AtomicBool) -> Result<Summary, CliError> {
    let (mut scene, name) = load_scene(args.scene.as_deref())?;
    select_device(&mut scene, args.device);
    let (threads, pool) = super::worker_pool(args.threads.or(scene.simulation.threads))?;
    // Count before allocating: a scene too big for the ids or the memory is refused
    // with its numbers instead of aborting on out-of-memory.
    super::check::check_size(&scene)?;
    let registry = build::registry(&scene)?;
    let mut solver = pool.install(|| build::solver(&scene, &registry))?;
    if scene.simulation.device == Device::Gpu {
        // The GPU refused an explicit f64 above; it computes in f32.
        scene.simulation.precision = Precision::F32;
    }
    if let Some(every) = args.checkpoint_every {
        if !(every.is_finite() && every > 0.0) {
            return Err(CliError::input(format!(
                "--checkpoint-every must be > 0 s, got {every}"
            )));
        }
        // Refused before the run, not found out at the first checkpoint.
        if !solver.save_state(&mut Vec::new()) {
            return Err(CliError::input(format!(
                "--checkpoint-every: this solver cannot write checkpoints ({}; the MPM \
                 solver on the CPU and the explicit SPH integrator can)",
                match scene.simulation.solver {
                    deform_scene::SolverKind::Sph => "an implicit SPH integrator",
                    deform_scene::SolverKind::Mpm => "the MPM solver on the GPU",
                }
            )));
        }
    }
    if let Some(path) = &args.resume {
        let bytes =
            std::fs::read(path).map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
        driver::restore_checkpoint(solver.as_mut(), &scene, &bytes)
            .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
    }
    let dir = args.out.clone().unwrap_or_else(|| scene.output.dir.clone());
    let columns = scene.extra_series_columns();
    let mut out = if args.resume.is_some() && !args.force {
        RunOutput::resume(
            &dir,
            &scene.output.fields,
            &columns,
            driver::first_step(solver.as_ref(), &scene),
            solver.time(),
        )
        .map_err(|e| {
            CliError::input(format!(
                "{e}; pass --out DIR to write the resumed run elsewhere, or --force to replace it"
            ))
        })?
    } else {
        let earlier = RunOutput::existing(&dir);
        if !earlier.is_empty() && !args.force {
            return Err(CliError::input(format!(
                "{} holds the output of an earlier run ({}{}); pass --force to replace it, --out DIR to write elsewhere, or --resume CHECKPOINT to continue it",
                dir.display(),
                earlier[..earlier.len().min(3)].join(", "),
                if earlier.len() > 3 {
                    format!(" and {} more", earlier.len() - 3)
                } else {
                    String::new()
                }
            )));
        }
        RunOutput::create(&dir, &scene.output.fields, &columns).map_err(CliError::run)?
    }
    .with_tools(ToolSurfaces::from_scene(&scene));

    let mut progress = Progress::new(args.quiet);
    progress.println(&format!(
        "deform run {name}: {} particles, {} thread{}, until t = {} s, writing to {}",
        solver.particle_count(),
        threads,
        if threads == 1 { "" } else { "s" },
        scene.simulation.end_time,
        dir.display()
    ));
    let info = driver::RunInfo {
        scene_name: name,
        threads,
        checkpoint_every: args.checkpoint_every,
        checkpoint_dir: dir.clone(),
        pace: args.pace,
        fracture_watch: driver::fracture_watch(
            &scene,
            &scene
                .resolve_materials::<f64>(&registry)
                .map_err(CliError::input)?,
        ),
    };
    let outcome = pool
        .install(|| {
            driver::run(
                solver.as_mut(),
                &scene,
                &mut out,
                &info,
                &mut progress,
                interrupted,
            )
        })
        .map_err(CliError::run)?;
    let s = &outcome.summary;
    progress.println(&format!(
        "{} steps to t = {:.6} s in {:.2} s ({:.0} ns per particle-step, {:.3}× real time); {} frames in {}",
        s.steps,
        s.simulated_time,
        s.wall_seconds,
        s.ns_per_particle_step,
        s.real_time_factor,
        s.frames,
        dir.display()
    ));
    if let Some(e) = outcome.error {
        return Err(CliError::run(format!(
            "run stopped at step {} (from t = {:.6} s): {e}; the frames written so far are kept in {} (the last good one at t = {:.6} s)",
            outcome.failed_step,
            s.simulated_time,
            dir.display(),
            outcome.last_frame_time
        )));
    }
    if s.stop_reason == StopReason::NumericalFracture {
        return Err(CliError::run(format!(
            "run stopped at t = {:.6} s: {}; the frames written so far are kept in {}",
            s.simulated_time,
            s.message,
            dir.display()
        )));
    }
    if s.stop_reason == StopReason::Interrupted {
        return Err(CliError::run(format!(
            "interrupted at step {} (t = {:.6} s); last frame and summary written to {}",
            s.steps,
            s.simulated_time,
            dir.display()
        )));
    }
    Ok(outcome.summary)
}
