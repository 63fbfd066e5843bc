//! `deform bench --scene SCENE`: the run-time-vs-error front of an MPM scene. Each
//! point is the scene with its resolution `dx`, CFL number, precision and transfer
//! replaced, run like `deform run` (its frames and series written, then the frames
//! deleted unless `--keep-frames`), and compared with a reference run of the same
//! scene (finer dx, CFL 0.25, f64) by the scene's error measure
//! (`crate::front_error`). Writes in the output folder: `front.md`, `front.csv`,
//! `front.json`, `front.svg` (error against real-time factor, the Pareto-optimal
//! points joined), and per point `runs/<label>/` with its `scene.toml` (the command
//! that reproduces it is in the table), `series.csv` and `summary.json`; the reference
//! in `reference/`. The files are rewritten after every point, so a sweep stopped
//! half way keeps what it measured.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use deform_scene::{Motion, Scene, SolverKind};

use crate::commands::bench::BenchArgs;
use crate::front_error::{self, ErrorReport, Measure, Series};
use crate::validate::{plot, Plot};
use crate::CliError;

/// `--precision` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum PrecisionArg {
    /// 64-bit.
    F64,
    /// 32-bit.
    F32,
}

impl PrecisionArg {
    fn name(self) -> &'static str {
        match self {
            PrecisionArg::F64 => "f64",
            PrecisionArg::F32 => "f32",
        }
    }
}

/// `--transfer` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum TransferArg {
    /// Affine particle-in-cell.
    Apic,
    /// PIC/FLIP blend (the scene's `flip_ratio`, else 0.95).
    Flip,
}

impl TransferArg {
    fn name(self) -> &'static str {
        match self {
            TransferArg::Apic => "apic",
            TransferArg::Flip => "flip",
        }
    }
}

/// `--measure` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeasureArg {
    /// `grip` if the scene has exactly two moving colliders named `…finger…`, else
    /// `tool-force` over the moving colliders.
    Auto,
    /// Grip force of two fingers over closing and lifting, and the lift height.
    Grip,
    /// Force vectors of the tools over the whole run.
    ToolForce,
}

/// One configuration of the sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Variant {
    dx: f64,
    cfl: f64,
    precision: PrecisionArg,
    transfer: TransferArg,
}

impl Variant {
    fn label(&self) -> String {
        format!(
            "dx{:.2}mm_cfl{:.2}_{}_{}",
            self.dx * 1e3,
            self.cfl,
            self.precision.name(),
            self.transfer.name()
        )
    }
}

/// One measured point.
#[derive(Clone, Debug, serde::Serialize)]
struct Point {
    label: String,
    dx_m: f64,
    cfl: f64,
    precision: &'static str,
    transfer: &'static str,
    particles: u64,
    steps: u64,
    simulated_s: f64,
    wall_s: f64,
    step_s: f64,
    /// simulated time / wall time (`summary.json` `real_time_factor`).
    real_time_factor: f64,
    /// simulated time / time in the solver's steps.
    step_real_time_factor: f64,
    error: Option<ErrorReport>,
    /// Why there is no error, when there is none.
    failure: Option<String>,
    pieces: Option<u64>,
    first_split_time: Option<f64>,
    stop_reason: String,
    load_before: String,
    load_after: String,
    pareto: bool,
    /// Does its job: completed, whole (if watched), and for a grip lifts at least half
    /// the reference's lift.
    does_job: bool,
    command: String,
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_owned))
        .unwrap_or_else(|| "unknown".into())
}

fn set(table: &mut toml::Table, section: &str, key: &str, value: toml::Value) {
    let t = table
        .entry(section.to_owned())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(t) = t {
        t.insert(key.to_owned(), value);
    }
}

/// The scene text of `v` from the base scene's TOML.
fn variant_text(
    base: &toml::Table,
    v: &Variant,
    args: &BenchArgs,
    origin: &str,
    wall_thickness: f64,
) -> String {
    let (end_time, ppc) = (args.end_time, args.ppc);
    let mut t = base.clone();
    set(&mut t, "mpm", "dx", toml::Value::Float(v.dx));
    // The domain walls keep the scene's thickness in metres (its default is 3 dx of the
    // scene's dx): 3 dx of a coarser grid would reach into bodies near a wall.
    set(
        &mut t,
        "mpm",
        "wall_thickness",
        toml::Value::Float(wall_thickness),
    );
    set(&mut t, "simulation", "cfl", toml::Value::Float(v.cfl));
    set(
        &mut t,
        "simulation",
        "precision",
        toml::Value::String(v.precision.name().into()),
    );
    set(
        &mut t,
        "mpm",
        "transfer",
        toml::Value::String(v.transfer.name().into()),
    );
    if v.transfer == TransferArg::Apic {
        if let Some(toml::Value::Table(m)) = t.get_mut("mpm") {
            m.remove("flip_ratio");
        }
    }
    if let Some(e) = end_time {
        set(&mut t, "simulation", "end_time", toml::Value::Float(e));
    }
    if let Some(toml::Value::Table(s)) = t.get_mut("simulation") {
        // dt = "auto" so that the CFL number chooses the step; the thread count is the
        // bench's.
        s.insert("dt".into(), toml::Value::String("auto".into()));
        s.remove("threads");
    }
    if let Some(toml::Value::Table(o)) = t.get_mut("output") {
        o.remove("dir");
    }
    if let Some(f) = args.frame_every {
        set(&mut t, "output", "frame_every", toml::Value::Float(f));
    }
    if let Some(n) = ppc {
        if let Some(toml::Value::Array(bodies)) = t.get_mut("body") {
            for b in bodies {
                if let toml::Value::Table(b) = b {
                    b.insert("particles_per_cell".into(), toml::Value::Integer(n as i64));
                }
            }
        }
    }
    format!(
        "# {} with dx = {} m, cfl = {}, {}, {} (written by deform bench --scene)\n{}",
        origin,
        v.dx,
        v.cfl,
        v.precision.name(),
        v.transfer.name(),
        toml::to_string(&t).unwrap_or_default()
    )
}

/// Parses and checks a variant's text the way `deform run` would, before any run.
fn check_variant(text: &str, origin: &str) -> Result<Scene, String> {
    let scene = Scene::parse(text, origin).map_err(|e| e.to_string())?;
    super::check::check_size(&scene).map_err(|e| e.report())?;
    let registry = crate::build::registry(&scene).map_err(|e| e.report())?;
    scene
        .resolve_materials::<f64>(&registry)
        .map_err(|e| e.to_string())?;
    Ok(scene)
}

/// The scene's error measure (`--measure`, `--tools`).
fn measure(scene: &Scene, args: &BenchArgs) -> Result<Measure, CliError> {
    let end = scene.simulation.end_time;
    let moving: Vec<&deform_scene::ColliderSpec> = scene
        .colliders
        .iter()
        .filter(|c| c.motion != Motion::Static)
        .collect();
    let tools: Vec<&deform_scene::ColliderSpec> = if args.tools.is_empty() {
        moving.clone()
    } else {
        args.tools
            .iter()
            .map(|n| {
                scene
                    .colliders
                    .iter()
                    .find(|c| &c.name == n)
                    .ok_or_else(|| {
                        CliError::input(format!(
                            "--tools {n}: the scene has no collider `{n}` (it has: {})",
                            scene
                                .colliders
                                .iter()
                                .map(|c| c.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ))
                    })
            })
            .collect::<Result<_, _>>()?
    };
    let kind = match args.measure {
        MeasureArg::Auto => {
            if tools.len() == 2 && tools.iter().all(|c| c.name.contains("finger")) {
                MeasureArg::Grip
            } else {
                MeasureArg::ToolForce
            }
        }
        k => k,
    };
    if tools.is_empty() {
        return Err(CliError::input(
            "--measure: the scene has no moving collider to measure the force on; name the tools with --tools",
        ));
    }
    Ok(match kind {
        MeasureArg::Grip => {
            if tools.len() != 2 {
                return Err(CliError::input(format!(
                    "--measure grip needs two fingers, got {} tool(s) ({}); name them with --tools LEFT,RIGHT",
                    tools.len(),
                    tools
                        .iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
            let p: Vec<[f64; 3]> = tools.iter().map(|c| c.shape.reference_point()).collect();
            let unit = |a: [f64; 3], b: [f64; 3]| {
                let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                [d[0] / n, d[1] / n, d[2] / n]
            };
            // The window: until the last keyframe of either finger (closing and
            // lifting), or the whole run for fingers that do not follow keyframes.
            let last = tools
                .iter()
                .map(|c| match &c.motion {
                    Motion::Keyframes(k) => k.last().map_or(end, |k| k.time),
                    _ => end,
                })
                .fold(0.0f64, f64::max)
                .min(end);
            let g = scene.simulation.gravity;
            let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            let up = if gn > 0.0 {
                [-g[0] / gn, -g[1] / gn, -g[2] / gn]
            } else {
                [0.0, 1.0, 0.0]
            };
            Measure::Grip {
                fingers: vec![
                    (tools[0].name.clone(), unit(p[0], p[1])),
                    (tools[1].name.clone(), unit(p[1], p[0])),
                ],
                window: (0.0, last),
                up,
            }
        }
        _ => Measure::ToolForce {
            tools: tools.iter().map(|c| c.name.clone()).collect(),
            window: (0.0, end),
        },
    })
}

fn measure_text(m: &Measure) -> String {
    match m {
        Measure::Grip {
            fingers, window, ..
        } => format!(
            "grip-force error: RMS over the reference's series rows in t ∈ [{}, {}] s (closing and lifting) and over both fingers ({}) of the run's grip (each finger's force on the material along its closing direction, interpolated onto the reference's times) minus the reference's, divided by the reference's peak grip; the lift height (centre of mass, last series row minus first) beside it",
            window.0,
            window.1,
            fingers
                .iter()
                .map(|f| f.0.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Measure::ToolForce { tools, window } => format!(
            "tool-force error: RMS over the reference's series rows in t ∈ [{}, {}] s and over the tools ({}) of |F_run − F_ref| (the run's force vector interpolated onto the reference's times), divided by the reference's peak |F|",
            window.0,
            window.1,
            tools.join(", ")
        ),
    }
}

/// What a finished run left in `dir`: its summary (as JSON) and series.
fn read_run(dir: &Path) -> Result<(serde_json::Value, Series), String> {
    let s = std::fs::read_to_string(dir.join("summary.json"))
        .map_err(|e| format!("{}: {e}", dir.join("summary.json").display()))?;
    let summary: serde_json::Value = serde_json::from_str(&s)
        .map_err(|e| format!("{}: {e}", dir.join("summary.json").display()))?;
    let series = Series::read(&dir.join("series.csv"))?;
    Ok((summary, series))
}

fn remove_frames(dir: &Path) {
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            if ((n.starts_with("frame_") || n.starts_with("tools_")) && n.ends_with(".vtu"))
                || n == "frames.pvd"
                || n == "tools.pvd"
            {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// Runs the scene file `scene` into `dir` like `deform run SCENE --out DIR --threads N
/// --quiet --force`; the run's own error (an unstable point) is returned as text.
fn run_one(
    scene: &Path,
    dir: &Path,
    threads: usize,
    interrupted: &AtomicBool,
) -> Result<(), String> {
    let args = super::run::RunArgs {
        scene: Some(scene.to_path_buf()),
        out: Some(dir.to_path_buf()),
        threads: Some(threads),
        quiet: true,
        force: true,
        ..Default::default()
    };
    super::run::run_scene(args, interrupted)
        .map(|_| ())
        .map_err(|e| e.report())
}

fn num(v: &serde_json::Value, k: &str) -> f64 {
    v.get(k).and_then(|x| x.as_f64()).unwrap_or(f64::NAN)
}

fn dedup(v: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &x in v {
        if !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

/// `deform bench --scene`.
pub fn run(args: &BenchArgs, scene_path: &Path) -> Result<(), CliError> {
    let text = std::fs::read_to_string(scene_path)
        .map_err(|e| CliError::input(format!("--scene {}: {e}", scene_path.display())))?;
    let origin = scene_path.display().to_string();
    let scene = Scene::parse(&text, &origin).map_err(CliError::input)?;
    let Some(mpm) = scene.mpm.as_ref() else {
        return Err(CliError::input(format!(
            "--scene {origin}: the sweep changes the MPM grid spacing; this scene has solver = \"sph\" (needs an MPM scene)"
        )));
    };
    debug_assert_eq!(scene.simulation.solver, SolverKind::Mpm);
    if args.device.is_some() {
        return Err(CliError::input(
            "--device: the scene sweep runs on the CPU; leave out --device with --scene",
        ));
    }
    if args.threads == 0 {
        return Err(CliError::input("--threads must be at least 1"));
    }
    if let Some(e) = args.end_time {
        if !(e.is_finite() && e > 0.0) {
            return Err(CliError::input(format!(
                "--end-time must be > 0 s, got {e}"
            )));
        }
    }
    if let Some(f) = args.frame_every {
        if !(f.is_finite() && f > 0.0) {
            return Err(CliError::input(format!(
                "--frame-every must be > 0 s, got {f}"
            )));
        }
    }
    if args.ppc == Some(0) {
        return Err(CliError::input("--ppc must be at least 1"));
    }
    if !(args.target_error.is_finite() && args.target_error > 0.0) {
        return Err(CliError::input(format!(
            "--target-error must be > 0, got {}",
            args.target_error
        )));
    }
    // The sweep's values (defaults: docs/benchmarks.md).
    let round = |x: f64| (x * 1e5).round() / 1e5;
    let dxs = if args.dx.is_empty() {
        dedup(&[1.0, 4.0 / 3.0, 5.0 / 3.0, 2.0, 8.0 / 3.0].map(|f| round(mpm.dx * f)))
    } else {
        dedup(&args.dx)
    };
    for &d in &dxs {
        if !(d.is_finite() && d > 0.0) {
            return Err(CliError::input(format!(
                "--dx: each value must be > 0 m, got {d}"
            )));
        }
    }
    let cfls = if args.cfl.is_empty() {
        vec![0.5, 0.9]
    } else {
        dedup(&args.cfl)
    };
    for &c in cfls.iter().chain([&args.reference_cfl]) {
        if !(c.is_finite() && c > 0.0 && c <= 1.0) {
            return Err(CliError::input(format!(
                "--cfl / --reference-cfl: each value must be in (0, 1], got {c}"
            )));
        }
    }
    let precisions = if args.precision.is_empty() {
        vec![PrecisionArg::F64, PrecisionArg::F32]
    } else {
        args.precision.clone()
    };
    let transfers = if args.transfer.is_empty() {
        vec![TransferArg::Apic, TransferArg::Flip]
    } else {
        args.transfer.clone()
    };
    let min_dx = dxs.iter().cloned().fold(f64::INFINITY, f64::min);
    let ref_dx = args.reference_dx.unwrap_or(round(min_dx * 2.0 / 3.0));
    if !(ref_dx.is_finite() && ref_dx > 0.0) {
        return Err(CliError::input(format!(
            "--reference-dx must be > 0 m, got {ref_dx}"
        )));
    }
    let base: toml::Table =
        toml::from_str(&text).map_err(|e| CliError::input(format!("--scene {origin}: {e}")))?;
    let scene_transfer = match mpm.transfer {
        deform_scene::Transfer::Apic => TransferArg::Apic,
        deform_scene::Transfer::Flip => TransferArg::Flip,
    };
    let reference_variant = Variant {
        dx: ref_dx,
        cfl: args.reference_cfl,
        precision: PrecisionArg::F64,
        transfer: scene_transfer,
    };
    let mut variants = Vec::new();
    for &precision in &precisions {
        for &transfer in &transfers {
            for &cfl in &cfls {
                for &dx in &dxs {
                    variants.push(Variant {
                        dx,
                        cfl,
                        precision,
                        transfer,
                    });
                }
            }
        }
    }
    // Every variant is parsed and checked before anything runs: a flag value that
    // makes the scene invalid is an input error, located at the flag.
    let mut texts = Vec::new();
    for v in &variants {
        let t = variant_text(&base, v, args, &origin, mpm.wall_thickness);
        let vname = format!("{origin} [{}]", v.label());
        check_variant(&t, &vname).map_err(|e| {
            CliError::input(format!(
                "--dx {} --cfl {} --precision {} --transfer {}: {e}",
                v.dx,
                v.cfl,
                v.precision.name(),
                v.transfer.name()
            ))
        })?;
        texts.push(t);
    }
    let ref_text = variant_text(&base, &reference_variant, args, &origin, mpm.wall_thickness);
    let ref_scene = check_variant(&ref_text, &format!("{origin} [reference]")).map_err(|e| {
        CliError::input(format!(
            "--reference-dx {ref_dx} --reference-cfl {}: {e}",
            args.reference_cfl
        ))
    })?;
    let measure = measure(&ref_scene, args)?;
    let end_time = ref_scene.simulation.end_time;

    // The output folder: refuse to mix with an earlier sweep unless --force.
    let out = &args.out;
    if out.join("front.json").exists() && !args.force {
        return Err(CliError::input(format!(
            "--out {}: holds an earlier sweep (front.json); pass --force to replace it or --out DIR to write elsewhere (--reference {} reuses its reference)",
            out.display(),
            out.display()
        )));
    }
    // A reused reference: a folder with series.csv and summary.json (`reference/` of
    // an earlier sweep, or any `deform run` output of the scene).
    let ref_dir: PathBuf = match &args.reference {
        Some(d) => {
            let d = if d.join("reference").join("series.csv").exists() {
                d.join("reference")
            } else {
                d.clone()
            };
            if !d.join("series.csv").exists() || !d.join("summary.json").exists() {
                return Err(CliError::input(format!(
                    "--reference {}: no series.csv and summary.json there (nor in its reference/): give the output folder of an earlier deform bench --scene or deform run",
                    d.display()
                )));
            }
            d
        }
        None => out.join("reference"),
    };
    std::fs::create_dir_all(out.join("runs")).map_err(CliError::run)?;

    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupted.clone();
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                deform_scene::output::exit_between_writes(130);
            }
        });
    }
    let threads = args.threads;
    let cmd = |scene: &Path, dir: &Path| {
        format!(
            "deform run {} --out {} --threads {threads} --quiet --force",
            scene.display(),
            dir.display()
        )
    };
    let t0 = std::time::Instant::now();
    let reference_command;
    let reference_load;
    if args.reference.is_none() {
        std::fs::create_dir_all(&ref_dir).map_err(CliError::run)?;
        let path = ref_dir.join("scene.toml");
        std::fs::write(&path, &ref_text).map_err(CliError::run)?;
        reference_command = cmd(&path, &ref_dir);
        eprintln!(
            "[{:7.1} s] reference {} (load {}) …",
            t0.elapsed().as_secs_f64(),
            reference_variant.label(),
            load_average()
        );
        let before = load_average();
        run_one(&path, &ref_dir, threads, &interrupted)
            .map_err(|e| CliError::run(format!("the reference run failed: {e}")))?;
        reference_load = format!("{before} → {}", load_average());
        if !args.keep_frames {
            remove_frames(&ref_dir);
        }
    } else {
        reference_command = format!("(reused from {})", ref_dir.display());
        reference_load = "n/a (reused)".into();
    }
    let (ref_summary, ref_series) =
        read_run(&ref_dir).map_err(|e| CliError::input(format!("--reference: {e}")))?;
    let ref_time = num(&ref_summary, "simulated_time");
    if ref_time.is_nan() || ref_time < end_time * (1.0 - 1e-9) {
        return Err(CliError::input(format!(
            "--reference {}: the reference reaches t = {ref_time} s, the sweep runs to {end_time} s",
            ref_dir.display()
        )));
    }
    // What the reference is (its scene.toml if it has one).
    let ref_desc = match std::fs::read_to_string(ref_dir.join("scene.toml"))
        .ok()
        .and_then(|t| Scene::parse(&t, "reference").ok())
    {
        Some(s) => format!(
            "dx = {} m, cfl = {}, {}, {} particles, {} steps, wall {:.1} s (real-time factor {:.4})",
            s.mpm.as_ref().map_or(f64::NAN, |m| m.dx),
            s.simulation.cfl,
            match s.simulation.precision {
                deform_scene::Precision::F64 => "f64",
                deform_scene::Precision::F32 => "f32",
            },
            num(&ref_summary, "particles"),
            num(&ref_summary, "steps"),
            num(&ref_summary, "wall_seconds"),
            num(&ref_summary, "real_time_factor")
        ),
        None => format!(
            "{} particles, {} steps (no scene.toml beside it)",
            num(&ref_summary, "particles"),
            num(&ref_summary, "steps")
        ),
    };
    let ref_self = front_error::error(&measure, &ref_series, &ref_series)
        .map_err(|e| CliError::input(format!("--reference {}: {e}", ref_dir.display())))?;
    let mtext = measure_text(&measure);
    let floor = match args.floor_window {
        Some(w) => {
            let smooth = front_error::smoothed(&ref_series, w)
                .and_then(|m| front_error::error(&measure, &ref_series, &m))
                .map_err(|e| CliError::input(format!("--floor-window: {e}")))?;
            Some((w, smooth.error))
        }
        None => None,
    };
    let floor_text = floor.map_or(String::new(), |(w, e)| {
        format!(
            "; its own {:.1} ms centred moving average scores {e:.4} against it (the floor of a run without the reference's faster oscillations)",
            w * 1e3
        )
    });
    eprintln!(
        "[{:7.1} s] reference: {ref_desc}; peak {:.4} N{}{floor_text}",
        t0.elapsed().as_secs_f64(),
        ref_self.peak,
        ref_self
            .lift
            .map_or(String::new(), |l| format!(", lift {:.2} mm", l * 1e3))
    );

    let mut points: Vec<Point> = Vec::new();
    let header = Header {
        scene: origin.clone(),
        measure: mtext,
        reference: ref_desc,
        reference_dir: ref_dir.display().to_string(),
        reference_command,
        reference_load,
        reference_peak: ref_self.peak,
        reference_lift: ref_self.lift,
        floor_text,
        threads,
        target_error: args.target_error,
        command: bench_command(args, scene_path),
    };
    for (v, t) in variants.iter().zip(&texts) {
        if interrupted.load(Ordering::SeqCst) {
            break;
        }
        let label = v.label();
        let dir = out.join("runs").join(&label);
        std::fs::create_dir_all(&dir).map_err(CliError::run)?;
        let path = dir.join("scene.toml");
        std::fs::write(&path, t).map_err(CliError::run)?;
        let load_before = load_average();
        let ran = run_one(&path, &dir, threads, &interrupted);
        let load_after = load_average();
        if !args.keep_frames {
            remove_frames(&dir);
        }
        let (summary, err, failure) = match read_run(&dir) {
            Ok((summary, series)) => {
                let completed =
                    summary.get("stop_reason").and_then(|s| s.as_str()) == Some("completed");
                match (&ran, completed) {
                    (Ok(()), true) => match front_error::error(&measure, &ref_series, &series) {
                        Ok(e) => (summary, Some(e), None),
                        Err(e) => (summary, None, Some(e)),
                    },
                    (Err(e), _) => (summary, None, Some(e.clone())),
                    (Ok(()), false) => (summary, None, Some("did not complete".into())),
                }
            }
            Err(e) => (serde_json::Value::Null, None, Some(ran.err().unwrap_or(e))),
        };
        let pieces = summary.get("pieces").and_then(|x| x.as_u64());
        let first_split_time = summary.get("first_split_time").and_then(|x| x.as_f64());
        let lifts = match (&err, ref_self.lift) {
            (Some(e), Some(lr)) => e.lift.is_some_and(|l| l >= 0.5 * lr),
            _ => true,
        };
        let simulated = num(&summary, "simulated_time");
        let step_s = num(&summary, "step_seconds");
        let p = Point {
            label: label.clone(),
            dx_m: v.dx,
            cfl: v.cfl,
            precision: v.precision.name(),
            transfer: v.transfer.name(),
            particles: summary
                .get("particles")
                .and_then(|x| x.as_u64())
                .unwrap_or(0),
            steps: summary.get("steps").and_then(|x| x.as_u64()).unwrap_or(0),
            simulated_s: simulated,
            wall_s: num(&summary, "wall_seconds"),
            step_s,
            real_time_factor: num(&summary, "real_time_factor"),
            step_real_time_factor: simulated / step_s,
            does_job: err.is_some() && first_split_time.is_none() && lifts,
            error: err,
            failure,
            pieces,
            first_split_time,
            stop_reason: summary
                .get("stop_reason")
                .and_then(|s| s.as_str())
                .unwrap_or("none")
                .to_owned(),
            load_before,
            load_after,
            pareto: false,
            command: cmd(&path, &dir),
        };
        eprintln!(
            "[{:7.1} s] {label}: {} particles, {} steps, wall {:.2} s, real-time factor {:.3}, {} (load {} → {})",
            t0.elapsed().as_secs_f64(),
            p.particles,
            p.steps,
            p.wall_s,
            p.real_time_factor,
            match (&p.error, &p.failure) {
                (Some(e), _) => format!(
                    "error {:.4}{}",
                    e.error,
                    e.lift.map_or(String::new(), |l| format!(", lift {:.2} mm", l * 1e3))
                ),
                (None, Some(f)) => format!("failed: {f}"),
                _ => "no error".into(),
            },
            p.load_before,
            p.load_after
        );
        points.push(p);
        write_outputs(out, &header, &mut points, false)?;
    }
    write_outputs(out, &header, &mut points, true)?;
    if interrupted.load(Ordering::SeqCst) {
        return Err(CliError::run(format!(
            "interrupted after {} of {} points; what was measured is in {}",
            points.len(),
            variants.len(),
            out.display()
        )));
    }
    Ok(())
}

/// What every output file says above the points.
struct Header {
    scene: String,
    measure: String,
    reference: String,
    reference_dir: String,
    reference_command: String,
    reference_load: String,
    reference_peak: f64,
    reference_lift: Option<f64>,
    /// `--floor-window`'s sentence (empty without it).
    floor_text: String,
    threads: usize,
    target_error: f64,
    command: String,
}

fn bench_command(args: &BenchArgs, scene: &Path) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut c = format!(
        "deform bench --scene {} --out {}",
        scene.display(),
        args.out.display()
    );
    if !args.dx.is_empty() {
        let _ = write!(c, " --dx {}", list(&args.dx));
    }
    if !args.cfl.is_empty() {
        let _ = write!(c, " --cfl {}", list(&args.cfl));
    }
    if !args.precision.is_empty() {
        let p: Vec<&str> = args.precision.iter().map(|p| p.name()).collect();
        let _ = write!(c, " --precision {}", p.join(","));
    }
    if !args.transfer.is_empty() {
        let p: Vec<&str> = args.transfer.iter().map(|p| p.name()).collect();
        let _ = write!(c, " --transfer {}", p.join(","));
    }
    if let Some(n) = args.ppc {
        let _ = write!(c, " --ppc {n}");
    }
    if let Some(d) = args.reference_dx {
        let _ = write!(c, " --reference-dx {d}");
    }
    if args.reference_cfl != 0.25 {
        let _ = write!(c, " --reference-cfl {}", args.reference_cfl);
    }
    if let Some(r) = &args.reference {
        let _ = write!(c, " --reference {}", r.display());
    }
    if let Some(e) = args.end_time {
        let _ = write!(c, " --end-time {e}");
    }
    if let Some(f) = args.frame_every {
        let _ = write!(c, " --frame-every {f}");
    }
    if !args.tools.is_empty() {
        let _ = write!(c, " --tools {}", args.tools.join(","));
    }
    if args.measure != MeasureArg::Auto {
        let _ = write!(
            c,
            " --measure {}",
            if args.measure == MeasureArg::Grip {
                "grip"
            } else {
                "tool-force"
            }
        );
    }
    if let Some(w) = args.floor_window {
        let _ = write!(c, " --floor-window {w}");
    }
    let _ = write!(c, " --threads {}", args.threads);
    c
}

fn fmt_opt(x: Option<f64>, scale: f64, digits: usize) -> String {
    x.map_or("–".into(), |v| format!("{:.*}", digits, v * scale))
}

/// Marks the Pareto-optimal points and writes front.md / .csv / .json / .svg; with
/// `last`, prints the table and the best point.
fn write_outputs(out: &Path, h: &Header, points: &mut [Point], last: bool) -> Result<(), CliError> {
    let coords: Vec<(f64, f64)> = points
        .iter()
        .map(|p| match &p.error {
            Some(e) if p.does_job => (p.real_time_factor, e.error),
            _ => (f64::NAN, f64::NAN),
        })
        .collect();
    for (p, o) in points.iter_mut().zip(front_error::pareto(&coords)) {
        p.pareto = o;
    }
    let best = points
        .iter()
        .filter(|p| p.does_job && p.error.as_ref().is_some_and(|e| e.error <= h.target_error))
        .max_by(|a, b| a.real_time_factor.total_cmp(&b.real_time_factor));
    let grip = h.reference_lift.is_some();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "| point | dx (mm) | cfl | precision | transfer | particles | steps | wall (s) | real-time factor | error{} | pieces | load (1 min) | Pareto |",
        if grip { " | lift (mm)" } else { "" }
    );
    let _ = writeln!(
        md,
        "|---|---|---|---|---|---|---|---|---|---|{}---|---|---|",
        if grip { "---|" } else { "" }
    );
    for p in points.iter() {
        let err = match (&p.error, &p.failure) {
            (Some(e), _) => format!("{:.4}", e.error),
            (None, Some(f)) => format!("failed ({})", f.replace('|', "/")),
            _ => "–".into(),
        };
        let _ = writeln!(
            md,
            "| {} | {:.2} | {} | {} | {} | {} | {} | {:.2} | {:.3} | {}{} | {} | {} → {} | {} |",
            p.label,
            p.dx_m * 1e3,
            p.cfl,
            p.precision,
            p.transfer,
            p.particles,
            p.steps,
            p.wall_s,
            p.real_time_factor,
            err,
            if grip {
                format!(
                    " | {}",
                    fmt_opt(p.error.as_ref().and_then(|e| e.lift), 1e3, 2)
                )
            } else {
                String::new()
            },
            p.pieces.map_or("–".into(), |n| n.to_string()),
            p.load_before,
            p.load_after,
            if p.pareto { "**yes**" } else { "" }
        );
    }
    let best_text = match best {
        Some(p) => format!(
            "fastest point with error ≤ {} that does its job: {} (error {:.4}, real-time factor {:.3})",
            h.target_error,
            p.label,
            p.error.as_ref().map_or(f64::NAN, |e| e.error),
            p.real_time_factor
        ),
        None => format!(
            "no point reached error ≤ {} while doing its job",
            h.target_error
        ),
    };
    let doc = format!(
        "# deform bench --scene {}\n\nCommand: `{}`\n\nError: {}.\n\nReference: {} (`{}`, load {}); peak {:.4} N{}{}.\n\nEach point ran with {} thread(s); the real-time factor is simulated time / wall time with the series and frames written (`summary.json` `real_time_factor`); \"does its job\" = completed, whole{}.\n\n{md}\n{best_text}.\n\n![front](front.svg)\n\nCommands:\n\n{}",
        h.scene,
        h.command,
        h.measure,
        h.reference,
        h.reference_command,
        h.reference_load,
        h.reference_peak,
        h.reference_lift
            .map_or(String::new(), |l| format!(", lift {:.2} mm", l * 1e3)),
        h.floor_text,
        h.threads,
        if grip {
            ", and lifts at least half the reference's lift"
        } else {
            ""
        },
        points
            .iter()
            .map(|p| format!("* {}: `{}`\n", p.label, p.command))
            .collect::<String>()
    );
    std::fs::write(out.join("front.md"), &doc).map_err(CliError::run)?;
    let mut csv = String::from(
        "label,dx_m,cfl,precision,transfer,particles,steps,simulated_s,wall_s,step_s,real_time_factor,step_real_time_factor,error,rms_n,peak_n,lift_m,lift_reference_m,pieces,stop_reason,does_job,pareto,load_before,load_after,command\n",
    );
    for p in points.iter() {
        let e = p.error.as_ref();
        let f = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:e}"));
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"",
            p.label,
            p.dx_m,
            p.cfl,
            p.precision,
            p.transfer,
            p.particles,
            p.steps,
            p.simulated_s,
            p.wall_s,
            p.step_s,
            p.real_time_factor,
            p.step_real_time_factor,
            f(e.map(|e| e.error)),
            f(e.map(|e| e.rms)),
            f(e.map(|e| e.peak)),
            f(e.and_then(|e| e.lift)),
            f(e.and_then(|e| e.lift_reference)),
            p.pieces.map_or(String::new(), |n| n.to_string()),
            p.stop_reason,
            p.does_job,
            p.pareto,
            p.load_before,
            p.load_after,
            p.command
        );
    }
    std::fs::write(out.join("front.csv"), csv).map_err(CliError::run)?;
    let json = serde_json::json!({
        "command": h.command,
        "scene": h.scene,
        "error_measure": h.measure,
        "reference": {
            "description": h.reference,
            "dir": h.reference_dir,
            "command": h.reference_command,
            "load": h.reference_load,
            "peak_n": h.reference_peak,
            "lift_m": h.reference_lift,
        },
        "threads": h.threads,
        "target_error": h.target_error,
        "best": best.map(|p| p.label.clone()),
        "points": points,
    });
    std::fs::write(
        out.join("front.json"),
        serde_json::to_string_pretty(&json).map_err(CliError::run)?,
    )
    .map_err(CliError::run)?;
    // The front: error against real-time factor per precision and transfer, the
    // Pareto-optimal points joined.
    let mut curves = Vec::new();
    for prec in ["f64", "f32"] {
        for tr in ["apic", "flip"] {
            let pts: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.precision == prec && p.transfer == tr && p.does_job)
                .filter_map(|p| p.error.as_ref().map(|e| (p.real_time_factor, e.error)))
                .collect();
            if !pts.is_empty() {
                curves.push((
                    format!("{prec} {}", if tr == "apic" { "APIC" } else { "PIC/FLIP" }),
                    pts,
                    false,
                ));
            }
        }
    }
    let mut front: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.pareto)
        .filter_map(|p| p.error.as_ref().map(|e| (p.real_time_factor, e.error)))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    curves.push(("Pareto-optimal".into(), front, true));
    let plot_ = Plot {
        file: "front.svg".into(),
        title: format!(
            "{}: error vs real-time factor",
            Path::new(&h.scene)
                .file_stem()
                .map_or(h.scene.clone(), |s| s.to_string_lossy().into_owned())
        ),
        x_label: "real-time factor (simulated / wall time, series written)".into(),
        y_label: if grip {
            "grip-force error (RMS / peak)".into()
        } else {
            "tool-force error (RMS / peak)".into()
        },
        log: true,
        curves,
    };
    plot::write_svg(&plot_, &out.join("front.svg")).map_err(CliError::run)?;
    if last {
        println!(
            "{}: {}\n\nreference: {}\n\n{md}\n{best_text}\nwrote {}",
            h.scene,
            h.measure,
            h.reference,
            out.join("front.md").display()
        );
    }
    Ok(())
}
