//! `deform fit`: material identification (`docs/fitting.md`).
//!
//! ```text
//! deform fit --model M --data FILE.csv [--data FILE.csv …] --param NAME=START[:MIN:MAX] …
//!            [--fix NAME=VALUE …] [--residual absolute|relative] [--weight MODE=W …]
//!            --out DIR
//! ```
//!
//! Fits a registered law to homogeneous test data (`deform_fit`), prints a table, and
//! writes `DIR/fit.json` and one SVG per mode of the data (`DIR/<mode>.svg`: data
//! against the fitted curve). Bad input is one located line with exit code 2.
//!
//! With `--scene S.toml --target SERIES.csv --column NAME` instead of `--model`/`--data`,
//! the parameters are those of the scene's materials (`<material>.<key>=START:MIN:MAX`)
//! and the fit runs through the simulator (`fit_scene`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use deform_fit::data::{read_csv, TestMode};
use deform_fit::param::{parse_fixed, parse_free};
use deform_fit::{FitError, FitReport, Problem, Residual};
use deform_materials::curves::{curve, StressMeasure};

use crate::CliError;
use deform_scene::plugin::LoadPlugins;

/// Arguments of `deform fit`.
#[derive(clap::Args, Debug)]
pub struct FitArgs {
    /// The law to fit (a name of `deform materials`).
    #[arg(long, value_name = "M")]
    pub model: Option<String>,
    /// Fit through the simulator instead: the scene whose materials' parameters are
    /// adjusted (`--param <material>.<key>=START:MIN:MAX`), with --target and --column.
    #[arg(
        long,
        value_name = "S.toml",
        conflicts_with_all = ["model", "data", "fix", "weights", "plugins"]
    )]
    pub scene: Option<PathBuf>,
    /// With --scene: the measured series, a CSV file with a header holding `time` (s)
    /// and the --column (the `series.csv` of `deform run` is one).
    #[arg(long, value_name = "SERIES.csv", requires = "scene")]
    pub target: Option<PathBuf>,
    /// With --scene: the column to match, a column of the scene's `series.csv` (e.g.
    /// `plate_fy`, a tool's force) and of the target.
    #[arg(long, value_name = "NAME", requires = "scene")]
    pub column: Option<String>,
    /// With --scene: the most simulations to run (default 200).
    #[arg(long, value_name = "N", requires = "scene")]
    pub max_runs: Option<usize>,
    /// With --scene: a Nelder–Mead start ends when the residuals at its simplex's
    /// vertices spread less than this fraction of the target's RMS (absolute) or than
    /// this (relative); default 1e-4.
    #[arg(long, value_name = "X", requires = "scene")]
    pub tolerance: Option<f64>,
    /// With --scene: worker threads (default: all cores); the result is the same for
    /// any count.
    #[arg(long, value_name = "N", requires = "scene")]
    pub threads: Option<usize>,
    /// With --scene: no progress lines on stderr.
    #[arg(long, requires = "scene")]
    pub quiet: bool,
    /// A data file with the header `mode,stretch,nominal_stress` (repeatable).
    #[arg(long = "data", value_name = "FILE.csv")]
    pub data: Vec<PathBuf>,
    /// A parameter to fit, its start value and optional bounds (repeatable); with
    /// --scene `<material>.<key>=START:MIN:MAX` (the material's name or 1-based position
    /// in the scene, a key of its table; both bounds required).
    #[arg(
        long = "param",
        value_name = "NAME=START[:MIN:MAX]",
        allow_hyphen_values = true
    )]
    pub params: Vec<String>,
    /// A parameter held at a value (repeatable).
    #[arg(long = "fix", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub fix: Vec<String>,
    /// `absolute` (Pa, default) or `relative` residuals.
    #[arg(long, value_name = "KIND", default_value = "absolute")]
    pub residual: String,
    /// Weight of a mode's residuals, e.g. `planar=2` (repeatable; default 1).
    #[arg(long = "weight", value_name = "MODE=W")]
    pub weights: Vec<String>,
    /// Output directory (created).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Load a material plugin library (repeatable).
    #[arg(long = "plugin", value_name = "LIB")]
    pub plugins: Vec<PathBuf>,
}

fn input(e: FitError) -> CliError {
    if e.is_input() {
        CliError::input(e)
    } else {
        CliError::run(e)
    }
}

/// Parses `MODE=W`.
fn parse_weight(arg: &str) -> Result<(TestMode, f64), CliError> {
    let bad = |why: &str| CliError::input(format!("--weight `{arg}`: {why}"));
    let (m, w) = arg.split_once('=').ok_or_else(|| bad("expected MODE=W"))?;
    let mode =
        TestMode::parse(m.trim()).ok_or_else(|| bad("MODE must be uniaxial, biaxial or planar"))?;
    let w: f64 = w
        .trim()
        .parse()
        .ok()
        .filter(|w: &f64| w.is_finite() && *w > 0.0)
        .ok_or_else(|| bad("W must be a positive number"))?;
    Ok((mode, w))
}

/// Runs the fit, prints the table, writes the files.
pub fn run(args: FitArgs) -> Result<(), CliError> {
    if let Some(scene) = args.scene.clone() {
        return super::fit_scene::run(&args, &scene);
    }
    let model = args.model.as_deref().ok_or_else(|| {
        CliError::input(
            "`deform fit` needs --model M (or --scene S.toml for a fit through the simulator)",
        )
    })?;
    if args.data.is_empty() {
        return Err(CliError::input(
            "`deform fit --model` needs at least one --data FILE.csv",
        ));
    }
    let out = args
        .out
        .as_deref()
        .ok_or_else(|| CliError::input("`deform fit` needs --out DIR"))?;
    let residual = match args.residual.as_str() {
        "absolute" => Residual::Absolute,
        "relative" => Residual::Relative,
        other => {
            return Err(CliError::input(format!(
                "--residual `{other}`: expected absolute or relative"
            )))
        }
    };
    let mut weights = BTreeMap::new();
    for w in &args.weights {
        let (m, v) = parse_weight(w)?;
        weights.insert(m, v);
    }
    let free = args
        .params
        .iter()
        .map(|a| parse_free(a))
        .collect::<Result<Vec<_>, _>>()
        .map_err(input)?;
    let fixed = args
        .fix
        .iter()
        .map(|a| parse_fixed(a))
        .collect::<Result<Vec<_>, _>>()
        .map_err(input)?;
    let mut points = Vec::new();
    for f in &args.data {
        points.extend(read_csv(f).map_err(input)?);
    }
    let mut registry = deform_materials::registry();
    for lib in &args.plugins {
        registry.load_plugin(lib).map_err(CliError::input)?;
    }
    let factory = registry.get(model).map_err(CliError::input)?.clone();
    let problem = Problem::new(factory, free, fixed, points, residual, &weights).map_err(input)?;
    let report = deform_fit::run(&problem, &weights).map_err(input)?;

    std::fs::create_dir_all(out)
        .map_err(|e| CliError::run(format!("creating `{}`: {e}", out.display())))?;
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| CliError::run(format!("encoding fit.json: {e}")))?;
    write(&out.join("fit.json"), json.as_bytes())?;
    let law = problem
        .law(
            &problem
                .free
                .iter()
                .map(|p| report.params[&p.name])
                .collect::<Vec<_>>(),
        )
        .map_err(|_| CliError::run("the fitted law could not be built"))?;
    for mode in TestMode::ALL {
        let data: Vec<(f64, f64)> = problem
            .points
            .iter()
            .filter(|p| p.mode == mode)
            .map(|p| (p.stretch, p.stress))
            .collect();
        if data.is_empty() {
            continue;
        }
        let top = data.iter().map(|d| d.0).fold(1.0, f64::max) * 1.05;
        let s: Vec<f64> = (0..=200)
            .map(|k| 1.0 + (top - 1.0) * k as f64 / 200.0)
            .collect();
        let fit: Vec<Option<f64>> =
            curve(law.as_ref(), mode.curve_mode(), StressMeasure::Nominal, &s)
                .into_iter()
                .map(|r| r.ok())
                .collect();
        let svg = render_svg(model, mode, &data, &s, &fit)?;
        write(&out.join(format!("{}.svg", mode.name())), svg.as_bytes())?;
    }
    print_table(&report);
    println!("wrote {}", out.join("fit.json").display());
    Ok(())
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    std::fs::write(path, bytes)
        .map_err(|e| CliError::run(format!("writing `{}`: {e}", path.display())))
}

/// The terminal table: parameters with standard errors, per-mode errors, stability.
pub fn print_table(r: &FitReport) {
    println!(
        "{} fit ({} residuals, {} Jacobian, {} evaluations, {:.3} s): {}",
        r.model, r.residual, r.jacobian, r.evaluations, r.wall_time_s, r.termination
    );
    println!("  {:<12} {:>16} {:>14}", "parameter", "value", "std error");
    for (name, v) in &r.params {
        let se = match r.std_errors.get(name) {
            Some(Some(e)) => format!("{e:.4e}"),
            Some(None) => "—".into(),
            None => "(fixed)".into(),
        };
        println!("  {name:<12} {v:>16.6e} {se:>14}");
    }
    println!(
        "  {:<10} {:>6} {:>14} {:>10}",
        "mode", "points", "RMS (Pa)", "mean rel"
    );
    for (mode, e) in &r.errors {
        println!(
            "  {mode:<10} {:>6} {:>14.4e} {:>9.2}%",
            e.points,
            e.rms,
            100.0 * e.mean_rel
        );
    }
    for s in &r.stability {
        let verdict = if s.stable {
            "stable".to_string()
        } else {
            format!(
                "UNSTABLE from λ = {}",
                s.fails_at
                    .iter()
                    .map(|x| format!("{x:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let undefined = if s.undefined_beyond.is_empty() {
            String::new()
        } else {
            format!(
                " (undefined beyond λ = {})",
                s.undefined_beyond
                    .iter()
                    .map(|x| format!("{x:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        println!(
            "  Drucker {:<10} λ ∈ [{:.3}, {:.3}]: {verdict}{undefined}",
            s.mode, s.from, s.to
        );
    }
    println!("  stable: {}", r.stable);
}

/// Data points against the fitted curve.
fn render_svg(
    model: &str,
    mode: TestMode,
    data: &[(f64, f64)],
    s: &[f64],
    fit: &[Option<f64>],
) -> Result<String, CliError> {
    use plotters::prelude::*;
    let mut svg = String::new();
    let ys = data
        .iter()
        .map(|d| d.1)
        .chain(fit.iter().flatten().copied())
        .map(|y| y / 1e6);
    let (ymin, ymax) = ys.fold((0.0f64, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
    let pad = ((ymax - ymin) * 0.05).max(1e-9);
    let xmax = s.last().copied().unwrap_or(2.0);
    let draw = |svg: &mut String| -> Result<(), Box<dyn std::error::Error>> {
        let root = SVGBackend::with_string(svg, (720, 500)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{model}: {}", mode.name()), ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(1.0..xmax, (ymin - pad)..(ymax + pad))?;
        chart
            .configure_mesh()
            .x_desc("stretch λ")
            .y_desc("nominal stress (MPa)")
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        let line: Vec<(f64, f64)> = s
            .iter()
            .zip(fit)
            .filter_map(|(x, y)| y.map(|y| (*x, y / 1e6)))
            .collect();
        chart
            .draw_series(LineSeries::new(line, BLUE.stroke_width(2)))?
            .label("fit")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
        chart
            .draw_series(
                data.iter()
                    .map(|(x, y)| Circle::new((*x, y / 1e6), 4, RED.filled())),
            )?
            .label("data")
            .legend(|(x, y)| Circle::new((x + 10, y), 4, RED.filled()));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
        root.present()?;
        Ok(())
    };
    draw(&mut svg).map_err(|e| CliError::run(format!("drawing the plot: {e}")))?;
    Ok(svg)
}
