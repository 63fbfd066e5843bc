//! `deform bench [--out DIR]`: error against wall time on the bar wave (resolution ×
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
    let t0 = Instant::now();
    let mut sweep = Vec::new();
    let mut cells = vec![20usize];
    while cells[cells.len() - 1] * 2 <= args.max_cells {
        let n = cells[cells.len() - 1] * 2;
        cells.push(n);
    }
    for &f32 in &[false, true] {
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
    let cheapest = sorted.iter().find(|p| p.error <= 0.01);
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
            best
        ),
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
    let mut variants: Vec<String> = sweep.iter().map(|p| p.variant.clone()).collect();
    variants.dedup();
    for v in &variants {
        curves.push((
            format!("mpm {v}"),
            sweep
                .iter()
                .filter(|p| &p.variant == v)
                .map(|p| (p.wall_s, p.error))
                .collect(),
            true,
        ));
    }
    curves.push(("Pareto front".into(), front, true));
    let pareto = Plot {
        file: "pareto.svg".into(),
        title: "bar wave: error vs wall time (MPM)".into(),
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
        "deform bench --out {} --max-side {} --max-cells {}",
        args.out.display(),
        args.max_side,
        args.max_cells
    );
    let doc = format!(
        "# deform bench\n\nCommand: `{command}`; total wall time {total:.1} s (shared, loaded machine).\n\n## Bar wave: error vs wall time\n\n{md}\n{cheapest_text}.\n\n![Pareto](pareto.svg)\n\n## Scaling\n\n{smd}\n![scaling](scaling.svg)\n"
    );
    std::fs::write(args.out.join("benchmarks.md"), doc).map_err(CliError::run)?;
    let json = serde_json::json!({
        "command": command,
        "total_wall_s": total,
        "bar_wave": sweep,
        "cheapest_1_percent": cheapest_text,
        "scaling": scal,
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
