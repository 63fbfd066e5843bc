//! `deform run [SCENE] [--out DIR] [--threads N] [--quiet]`: simulate a scene and
//! write its ParaView frames, `series.csv` and `summary.json`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use deform_core::output::{RunOutput, StopReason};
use deform_core::scene::{Device, Precision, Scene};

use crate::progress::Progress;
use crate::{build, driver, CliError};

/// The scene `deform run` runs without a file: a jelly cube dropped on the ground.
pub const DEFAULT_SCENE: &str = include_str!("../../../../scenes/jelly_drop.toml");
/// The name the default scene goes by in messages (and its output directory).
pub const DEFAULT_SCENE_NAME: &str = "jelly_drop.toml";

/// Arguments of `deform run`.
#[derive(clap::Args, Debug)]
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
    /// Write a checkpoint (`checkpoint_<t>s.bin` in the output directory, t the
    /// simulated time with 6 decimals) every this many simulated seconds.
    #[arg(long, value_name = "SECONDS")]
    pub checkpoint_every: Option<f64>,
    /// Restore this checkpoint (written by a run of the same scene) and continue from it,
    /// bit-identically to a run that never stopped.
    #[arg(long, value_name = "FILE")]
    pub resume: Option<PathBuf>,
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
    let (mut scene, name) = load_scene(args.scene.as_deref())?;
    select_device(&mut scene, args.device);
    let threads = match args.threads.or(scene.simulation.threads) {
        Some(0) => return Err(CliError::input("--threads must be at least 1")),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::run(format!("cannot start {threads} worker threads: {e}")))?;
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
    }
    if let Some(path) = &args.resume {
        let bytes =
            std::fs::read(path).map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
        driver::restore_checkpoint(solver.as_mut(), &scene, &bytes)
            .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
    }
    let dir = args.out.clone().unwrap_or_else(|| scene.output.dir.clone());
    let mut out = RunOutput::create(&dir, &scene.output.fields, &scene.extra_series_columns())
        .map_err(CliError::run)?;

    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupted.clone();
        // A second Ctrl-C ends the process at once.
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    }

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
    };
    let outcome = pool
        .install(|| {
            driver::run(
                solver.as_mut(),
                &scene,
                &mut out,
                &info,
                &mut progress,
                &interrupted,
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
    if s.stop_reason == StopReason::Interrupted {
        return Err(CliError::run(format!(
            "interrupted at step {} (t = {:.6} s); last frame and summary written to {}",
            s.steps,
            s.simulated_time,
            dir.display()
        )));
    }
    Ok(())
}
