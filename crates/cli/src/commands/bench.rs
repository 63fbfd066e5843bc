//! `deform bench --scene SCENE`: the run-time-vs-error front of a scene
//! (`bench_scene`). `deform bench [--out DIR]`: error against wall time on the bar wave (resolution ×
//! kernel × transfer × precision) with its Pareto front, the cheapest configuration
//! reaching 1 % error, scaling (ns per particle-step against particle count on 1 and 2
//! threads) and peak memory. Writes `benchmarks.md`, `bench.json`, `pareto.svg`,
//! `scaling.svg` in DIR.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use deform_mpm::{Kernel, Transfer};

use crate::validate::bar_wave::{self, BarConfig};
use crate::validate::scaling::{self, ScalingPoint};
use crate::validate::sph_bench;
use crate::validate::{plot, Plot};
use crate::CliError;

/// Arguments of `deform bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Output folder.
    #[arg(long, default_value = "bench")]
    pub out: PathBuf,
    /// Largest cube side (particles = side³) of the scaling study (default 100: 10⁶).
    #[arg(long, default_value_t = 100)]
    pub max_side: usize,
    /// Finest bar resolution (cells along L) of the sweep.
    #[arg(long, default_value_t = 320)]
    pub max_cells: usize,
    /// Which solver to benchmark: `all`, `mpm` or `sph`.
    #[arg(long, default_value = "all", value_parser = ["all", "mpm", "sph"])]
    pub solver: String,
    /// Finest SPH bar resolution (particles along L) of the sweep.
    #[arg(long, default_value_t = 160)]
    pub sph_max_particles: usize,
    /// `gpu`: the GPU benchmark instead (`docs/gpu.md`): bench cube big, the 128³ cube
    /// and the gripper pinch on the GPU beside the CPU f32 solver.
    #[arg(long, value_enum, value_name = "DEVICE")]
    pub device: Option<crate::commands::run::DeviceArg>,
    /// With `--device gpu`: timed steps per cube on the GPU (after 50 warm-up steps).
    #[arg(long, default_value_t = 1000)]
    pub gpu_steps: usize,
    /// With `--device gpu`: timed steps per cube on the CPU f32 solver.
    #[arg(long, default_value_t = 100)]
    pub cpu_steps: usize,
    /// Sweep this MPM scene instead (docs/benchmarks.md, "Robot scenes"): resolution ×
    /// CFL × precision × transfer, each point's error against a reference run against
    /// its real-time factor; writes front.md, front.csv, front.json, front.svg and
    /// runs/ in --out.
    #[arg(long, value_name = "SCENE")]
    pub scene: Option<PathBuf>,
    /// With --scene: grid spacings dx, m, comma-separated (default: the scene's dx ×
    /// 1, 4/3, 5/3, 2, 8/3).
    #[arg(long, value_name = "M", value_delimiter = ',', num_args = 1.., allow_negative_numbers = true)]
    pub dx: Vec<f64>,
    /// With --scene: CFL numbers, comma-separated, each in (0, 1] (default 0.5,0.9).
    #[arg(long, value_name = "CFL", value_delimiter = ',', num_args = 1.., allow_negative_numbers = true)]
    pub cfl: Vec<f64>,
    /// With --scene: precisions, comma-separated (default f64,f32).
    #[arg(long, value_enum, value_delimiter = ',', num_args = 1..)]
    pub precision: Vec<crate::commands::bench_scene::PrecisionArg>,
    /// With --scene: transfers, comma-separated (default apic,flip).
    #[arg(long, value_enum, value_delimiter = ',', num_args = 1..)]
    pub transfer: Vec<crate::commands::bench_scene::TransferArg>,
    /// With --scene: particles per cell and axis of every body (default: the scene's).
    #[arg(long, value_name = "N")]
    pub ppc: Option<u32>,
    /// With --scene: the reference run's dx, m (default 2/3 of the finest swept dx).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub reference_dx: Option<f64>,
    /// With --scene: the reference run's CFL number (it runs in f64).
    #[arg(long, value_name = "CFL", default_value_t = 0.25)]
    pub reference_cfl: f64,
    /// With --scene: reuse this reference instead of running one: the --out folder of
    /// an earlier sweep (its reference/), or any `deform run` output folder of the
    /// scene (series.csv and summary.json).
    #[arg(long, value_name = "DIR")]
    pub reference: Option<PathBuf>,
    /// With --scene: run every point (and the reference) to this time, s, instead of
    /// the scene's end_time.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub end_time: Option<f64>,
    /// With --scene: simulated seconds between frames of every run (default: the
    /// scene's `[output] frame_every`); the frames' writing is part of the wall time.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub frame_every: Option<f64>,
    /// With --scene: the error measure (docs/benchmarks.md, "Robot scenes").
    #[arg(long, value_enum, default_value = "auto")]
    pub measure: crate::commands::bench_scene::MeasureArg,
    /// With --scene: the colliders whose force is compared, comma-separated (default:
    /// every moving collider).
    #[arg(long, value_name = "NAMES", value_delimiter = ',', num_args = 1..)]
    pub tools: Vec<String>,
    /// With --scene: worker threads of each run.
    #[arg(long, value_name = "N", default_value_t = 2)]
    pub threads: usize,
    /// With --scene: the error the best point must not exceed.
    #[arg(long, value_name = "E", default_value_t = 0.1)]
    pub target_error: f64,
    /// With --scene: also score the reference's own centred moving average over this
    /// many seconds against the reference (the error of a trace with every mean right
    /// but none of the reference's oscillations faster than that), in front.md.
    #[arg(long, value_name = "S")]
    pub floor_window: Option<f64>,
    /// With --scene: keep every run's frames (deleted after the run by default; the
    /// timing includes writing them either way).
    #[arg(long)]
    pub keep_frames: bool,
    /// With --scene: replace an earlier sweep in --out.
    #[arg(long)]
    pub force: bool,
}

impl BenchArgs {
    /// The flags of `--scene` that were given without it.
    fn scene_flags_without_scene(&self) -> Option<&'static str> {
        let given = [
            (!self.dx.is_empty(), "--dx"),
            (!self.cfl.is_empty(), "--cfl"),
            (!self.precision.is_empty(), "--precision"),
            (!self.transfer.is_empty(), "--transfer"),
            (self.ppc.is_some(), "--ppc"),
            (self.reference_dx.is_some(), "--reference-dx"),
            (self.reference_cfl != 0.25, "--reference-cfl"),
            (self.reference.is_some(), "--reference"),
            (self.end_time.is_some(), "--end-time"),
            (self.frame_every.is_some(), "--frame-every"),
            (!self.tools.is_empty(), "--tools"),
            (self.threads != 2, "--threads"),
            (self.target_error != 0.1, "--target-error"),
            (self.floor_window.is_some(), "--floor-window"),
            (self.keep_frames, "--keep-frames"),
            (self.force, "--force"),
        ];
        given.iter().find(|g| g.0).map(|g| g.1)
    }
}

/// One sweep point.
#[derive(Clone, Debug, serde::Serialize)]
struct SweepPoint {
    solver: String,
    variant: String,
    cells: usize,
    particles: usize,
    steps: usize,
    error: f64,
    wall_s: f64,
}

/// Runs the sweep and the scaling study, prints tables, writes the files.
pub fn run(args: BenchArgs) -> Result<(), CliError> {
    if let Some(scene) = &args.scene {
        return crate::commands::bench_scene::run(&args, scene);
    }
    if let Some(flag) = args.scene_flags_without_scene() {
        return Err(CliError::input(format!(
            "{flag} belongs to the scene sweep: give --scene SCENE too"
        )));
    }
    if args.device == Some(crate::commands::run::DeviceArg::Gpu) {
        return crate::validate::gpu_bench::run(&args.out, args.gpu_steps, args.cpu_steps);
    }
    let t0 = Instant::now();
    let mut sweep = Vec::new();
    let mut cells = vec![20usize];
    while cells[cells.len() - 1] * 2 <= args.max_cells {
        let n = cells[cells.len() - 1] * 2;
        cells.push(n);
    }
    let do_mpm = args.solver != "sph";
    let do_sph = args.solver != "mpm";
    for &f32 in if do_mpm { &[false, true][..] } else { &[][..] } {
        for kernel in [Kernel::Quadratic, Kernel::Cubic] {
            for transfer in [Transfer::Apic, Transfer::PicFlip] {
                for &n in &cells {
                    let cfg = BarConfig {
                        cells: n,
                        kernel,
                        transfer,
                        f32,
                        threads: None,
                    };
                    let r = bar_wave::run(&cfg);
                    eprintln!(
                        "[{:7.1} s] bar {} {n:4} cells: error {:.3e}, {:.2} s",
                        t0.elapsed().as_secs_f64(),
                        cfg.variant(),
                        r.error,
                        r.wall_s
                    );
                    sweep.push(SweepPoint {
                        solver: "mpm".into(),
                        variant: cfg.variant(),
                        cells: n,
                        particles: r.particles,
                        steps: r.steps,
                        error: r.error,
                        wall_s: r.wall_s,
                    });
                }
            }
        }
    }
    // SPH: the same bar and error measure (validate::sph_bench).
    let mut sph_md = String::new();
    let mut sph_json = serde_json::Value::Null;
    if do_sph {
        for cfg in sph_bench::sweep_configs(args.sph_max_particles) {
            match sph_bench::run_config(&cfg) {
                Ok((error, wall_s, particles, steps)) => {
                    eprintln!(
                        "[{:7.1} s] sph bar {} {:4} particles along L: error {error:.3e}, {wall_s:.2} s",
                        t0.elapsed().as_secs_f64(),
                        cfg.variant(),
                        cfg.n
                    );
                    sweep.push(SweepPoint {
                        solver: "sph".into(),
                        variant: cfg.variant(),
                        cells: cfg.n,
                        particles,
                        steps,
                        error,
                        wall_s,
                    });
                }
                Err(e) => eprintln!("sph bar {} {}: {e}", cfg.variant(), cfg.n),
            }
        }
        let mut progress = |m: &str| eprintln!("[{:7.1} s] {m}", t0.elapsed().as_secs_f64());
        let (cant_md, cant_json) = sph_bench::cantilever_table(&mut progress);
        let (bar_md, bar_json) = sph_bench::bar4000_table(&mut progress);
        let _ = write!(
            sph_md,
            "## SPH: cantilever of docs/reference-cases.md (first order 7800 particles, second order 6900; 2 threads)\n\n{cant_md}\n## SPH: implicit vs explicit on the 4000-particle bar (0.2 N, 20 s)\n\n{bar_md}\n"
        );
        println!("{sph_md}");
        sph_json = serde_json::json!({ "cantilever": cant_json, "bar4000_20s": bar_json });
    }
    // Pareto front: no other point is both faster and more accurate.
    let mut sorted: Vec<&SweepPoint> = sweep.iter().filter(|p| p.error.is_finite()).collect();
    sorted.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for p in &sorted {
        if p.error < best {
            best = p.error;
            front.push((p.wall_s, p.error));
        }
    }
    let cheapest = sorted.iter().find(|p| p.solver == "mpm" && p.error <= 0.01);
    let cheapest_sph = sorted.iter().find(|p| p.solver == "sph" && p.error <= 0.01);
    let best_sph = sorted
        .iter()
        .filter(|p| p.solver == "sph")
        .fold(f64::INFINITY, |m, p| m.min(p.error));
    let mut md = String::new();
    let _ = writeln!(md, "| solver | variant | cells along L | particles | steps | error (RMS / ε₀L) | wall time (s) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for p in &sweep {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.3e} | {:.3} |",
            p.solver, p.variant, p.cells, p.particles, p.steps, p.error, p.wall_s
        );
    }
    let cheapest_text = match cheapest {
        Some(p) => format!(
            "cheapest MPM configuration reaching 1 % error on the bar wave: {} at {} cells along L ({} particles), error {:.3e}, {:.3} s",
            p.variant, p.cells, p.particles, p.error, p.wall_s
        ),
        None => format!(
            "no MPM configuration of the sweep reached 1 % error on the bar wave (best {:.3e}); finer grids are needed",
            sorted
                .iter()
                .filter(|p| p.solver == "mpm")
                .fold(f64::INFINITY, |m, p| m.min(p.error))
        ),
    };
    let cheapest_sph_text = match cheapest_sph {
        Some(p) => format!(
            "cheapest SPH configuration reaching 1 % error on the bar wave: {} at {} particles along L ({} particles), error {:.3e}, {:.3} s",
            p.variant, p.cells, p.particles, p.error, p.wall_s
        ),
        None => format!(
            "no SPH configuration of the sweep reached 1 % error on the bar wave (best {best_sph:.3e})"
        ),
    };
    let cheapest_text = match (do_mpm, do_sph) {
        (true, true) => format!("{cheapest_text}; {cheapest_sph_text}"),
        (false, true) => cheapest_sph_text,
        _ => cheapest_text,
    };
    println!("{md}\n{cheapest_text}\n");
    // Scaling.
    let mut sides = vec![10usize, 22, 46];
    if args.max_side >= 100 {
        sides.push(100);
    } else if args.max_side > 46 {
        sides.push(args.max_side);
    }
    let mut scal: Vec<ScalingPoint> = Vec::new();
    if !do_mpm {
        sides.clear();
    }
    for &m in &sides {
        for threads in [1usize, 2] {
            let steps = (2_000_000 / (m * m * m)).clamp(10, 400);
            match scaling::cube(m, threads, steps) {
                Ok(p) => {
                    eprintln!(
                        "[{:7.1} s] scaling {} particles, {threads} thread(s): {:.1} ns/particle-step, peak {:.0} MiB",
                        t0.elapsed().as_secs_f64(),
                        p.particles,
                        p.ns_per_particle_step,
                        p.peak_mib
                    );
                    scal.push(p);
                }
                Err(e) => eprintln!("scaling {m}³: {e}"),
            }
        }
    }
    let mut smd = String::new();
    let _ = writeln!(
        smd,
        "| particles | threads | timed steps | ns per particle-step | peak RSS so far (MiB) |"
    );
    let _ = writeln!(smd, "|---|---|---|---|---|");
    for p in &scal {
        let _ = writeln!(
            smd,
            "| {} | {} | {} | {:.1} | {:.0} |",
            p.particles, p.threads, p.steps, p.ns_per_particle_step, p.peak_mib
        );
    }
    println!("{smd}");
    let total = t0.elapsed().as_secs_f64();
    std::fs::create_dir_all(&args.out).map_err(CliError::run)?;
    let mut curves = Vec::new();
    let mut variants: Vec<(String, String)> = sweep
        .iter()
        .map(|p| (p.solver.clone(), p.variant.clone()))
        .collect();
    variants.dedup();
    for (solver, v) in &variants {
        curves.push((
            format!("{solver} {v}"),
            sweep
                .iter()
                .filter(|p| &p.variant == v && &p.solver == solver)
                .map(|p| (p.wall_s, p.error))
                .collect(),
            true,
        ));
    }
    curves.push(("Pareto front".into(), front, true));
    let pareto = Plot {
        file: "pareto.svg".into(),
        title: if do_sph && do_mpm {
            "bar wave: error vs wall time (MPM and SPH)".into()
        } else if do_sph {
            "bar wave: error vs wall time (SPH)".into()
        } else {
            "bar wave: error vs wall time (MPM)".into()
        },
        x_label: "wall time (s)".into(),
        y_label: "RMS error / (ε₀ L)".into(),
        log: true,
        curves,
    };
    let scaling_plot = Plot {
        file: "scaling.svg".into(),
        title: "MPM step cost vs particle count (f32, fixed corotated)".into(),
        x_label: "particles".into(),
        y_label: "ns per particle-step".into(),
        log: true,
        curves: [1usize, 2]
            .iter()
            .map(|&t| {
                (
                    format!("{t} thread(s)"),
                    scal.iter()
                        .filter(|p| p.threads == t)
                        .map(|p| (p.particles as f64, p.ns_per_particle_step))
                        .collect(),
                    true,
                )
            })
            .collect(),
    };
    for p in [&pareto, &scaling_plot] {
        plot::write_svg(p, &args.out.join(&p.file)).map_err(CliError::run)?;
    }
    let command = format!(
        "deform bench --out {} --max-side {} --max-cells {} --solver {} --sph-max-particles {}",
        args.out.display(),
        args.max_side,
        args.max_cells,
        args.solver,
        args.sph_max_particles
    );
    // What else ran matters for every timing here: record the 1-minute load average.
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_owned))
        .unwrap_or_else(|| "unknown".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let doc = format!(
        "# deform bench\n\nCommand: `{command}`; total wall time {total:.1} s; load average (1 min) at the end {load} on {cores} cores (this run's own threads count).\n\n## Bar wave: error vs wall time\n\n{md}\n{cheapest_text}.\n\n![Pareto](pareto.svg)\n\n{sph_md}## Scaling\n\n{smd}\n![scaling](scaling.svg)\n"
    );
    std::fs::write(args.out.join("benchmarks.md"), doc).map_err(CliError::run)?;
    let json = serde_json::json!({
        "command": command,
        "total_wall_s": total,
        "bar_wave": sweep,
        "cheapest_1_percent": cheapest_text,
        "scaling": scal,
        "sph": sph_json,
    });
    std::fs::write(
        args.out.join("bench.json"),
        serde_json::to_string_pretty(&json).map_err(CliError::run)?,
    )
    .map_err(CliError::run)?;
    println!(
        "{cheapest_text}\nwrote {}",
        args.out.join("benchmarks.md").display()
    );
    Ok(())
}
