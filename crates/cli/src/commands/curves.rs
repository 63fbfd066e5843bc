//! `deform curves`: homogeneous stress–stretch curves of one or more materials.
//!
//! ```text
//! deform curves --material neo-hookean --param mu=100 --param lambda=27.78 \
//!               [--label NH] [--material stvk --param mu=100 --param lambda=27.78 …] \
//!               [--mode uniaxial|equibiaxial|planar|principal] [--stretch 0.3:3.0:0.05] \
//!               [--stress nominal|cauchy] [--out FILE.csv] [--plot FILE.svg]
//! ```
//!
//! Each `--param NAME=VALUE` and `--label` applies to the `--material` before it. The
//! physics (lateral solves) is `deform_materials::curves`; this file parses, prints
//! the CSV (`stretch,<label>,…`, stdout without `--out`) and draws the SVG plot. Points
//! without a solution are left out (an empty cell, or no row when every material
//! failed there) and named on stderr. Files are written atomically (temporary file in
//! the same directory, then rename).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use clap::{Arg, ArgAction, ArgMatches, Args, Command, FromArgMatches};
use deform_core::material::{Material, MaterialRegistry, Params};
use deform_materials::curves::{curve, Mode, PointFailure, StressMeasure, StretchRange};

use crate::CliError;
use deform_scene::plugin::LoadPlugins;

/// One `--material` with the `--param`s and `--label` that follow it.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialArg {
    /// Model name.
    pub name: String,
    /// `NAME=VALUE` assignments, in order.
    pub params: Vec<String>,
    /// Column label (default: the model name).
    pub label: Option<String>,
}

/// Arguments of `deform curves`.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvesArgs {
    /// The materials, in order.
    pub materials: Vec<MaterialArg>,
    /// `--param`/`--label` given before any `--material` (an error).
    pub orphans: Vec<String>,
    /// Deformation mode.
    pub mode: String,
    /// Stretch range `start:stop:step`.
    pub stretch: String,
    /// `nominal` or `cauchy`.
    pub stress: String,
    /// CSV output file (stdout if absent).
    pub out: Option<PathBuf>,
    /// SVG plot file.
    pub plot: Option<PathBuf>,
    /// Plugin libraries to load before resolving the material names.
    pub plugins: Vec<PathBuf>,
}

impl FromArgMatches for CurvesArgs {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let with_index = |id: &str| -> Vec<(usize, String)> {
            match (m.indices_of(id), m.get_many::<String>(id)) {
                (Some(i), Some(v)) => i.zip(v.cloned()).collect(),
                _ => Vec::new(),
            }
        };
        let mats = with_index("material");
        let mut materials: Vec<MaterialArg> = mats
            .iter()
            .map(|(_, n)| MaterialArg {
                name: n.clone(),
                params: Vec::new(),
                label: None,
            })
            .collect();
        let owner = |idx: usize| mats.iter().rposition(|(mi, _)| *mi < idx);
        let mut orphans = Vec::new();
        for (idx, p) in with_index("param") {
            match owner(idx) {
                Some(k) => materials[k].params.push(p),
                None => orphans.push(format!("--param {p}")),
            }
        }
        for (idx, l) in with_index("label") {
            match owner(idx) {
                Some(k) if materials[k].label.is_none() => materials[k].label = Some(l),
                Some(k) => orphans.push(format!(
                    "--label {l} (material {} already has a label)",
                    k + 1
                )),
                None => orphans.push(format!("--label {l}")),
            }
        }
        let get = |id: &str| m.get_one::<String>(id).cloned();
        Ok(CurvesArgs {
            materials,
            orphans,
            mode: get("mode").unwrap_or_else(|| "uniaxial".into()),
            stretch: get("stretch").unwrap_or_else(|| "0.3:3.0:0.05".into()),
            stress: get("stress").unwrap_or_else(|| "nominal".into()),
            out: m.get_one::<PathBuf>("out").cloned(),
            plot: m.get_one::<PathBuf>("plot").cloned(),
            plugins: m
                .get_many::<PathBuf>("plugin")
                .map(|v| v.cloned().collect())
                .unwrap_or_default(),
        })
    }

    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

impl Args for CurvesArgs {
    fn augment_args(cmd: Command) -> Command {
        let text = |id: &'static str| Arg::new(id).long(id).num_args(1).allow_hyphen_values(true);
        cmd.arg(
            text("material")
                .action(ArgAction::Append)
                .value_name("NAME")
                .help("A material model (repeat for several curves); see `deform materials`"),
        )
        .arg(
            text("param")
                .action(ArgAction::Append)
                .value_name("NAME=VALUE")
                .help("A parameter of the preceding --material, e.g. mu=100 (Pa) or plasticity=von-mises"),
        )
        .arg(
            text("label")
                .action(ArgAction::Append)
                .value_name("TEXT")
                .help("Column label of the preceding --material (default: its name)"),
        )
        .arg(
            text("mode")
                .value_name("MODE")
                .help("uniaxial (default), equibiaxial, planar or principal (F = diag(s, 1, 1))"),
        )
        .arg(
            text("stretch")
                .value_name("START:STOP:STEP")
                .help("Stretches, both ends included (default 0.3:3.0:0.05)"),
        )
        .arg(
            text("stress")
                .value_name("MEASURE")
                .help("nominal (P11, default) or cauchy (σ11), Pa"),
        )
        .arg(
            Arg::new("out")
                .long("out")
                .num_args(1)
                .value_name("FILE.csv")
                .value_parser(clap::value_parser!(PathBuf))
                .help("Write the CSV here instead of stdout"),
        )
        .arg(
            Arg::new("plot")
                .long("plot")
                .num_args(1)
                .value_name("FILE.svg")
                .value_parser(clap::value_parser!(PathBuf))
                .help("Also draw the curves as an SVG plot"),
        )
        .arg(
            Arg::new("plugin")
                .long("plugin")
                .num_args(1)
                .action(ArgAction::Append)
                .value_name("LIB")
                .value_parser(clap::value_parser!(PathBuf))
                .help("Load a material plugin library (repeatable); names not built in are also looked up on DEFORM_PLUGIN_PATH"),
        )
    }

    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}

/// The `f64` law of the `k`-th (0-based) `--material`; errors name it as
/// `material k+1 (`name`): …`.
pub fn create_law(
    registry: &mut MaterialRegistry,
    k: usize,
    mat: &MaterialArg,
) -> Result<Arc<dyn Material<f64>>, CliError> {
    let culprit = |e: &dyn std::fmt::Display| format!("material {} (`{}`): {e}", k + 1, mat.name);
    let mut params = Params::new();
    for a in &mat.params {
        let (name, value) = Params::parse_assignment(a)
            .map_err(|e| CliError::input(culprit(&format!("--param: {e}"))))?;
        params.insert(&name, value);
    }
    registry
        .resolve(&mat.name)
        .and_then(|factory| factory.create_f64(params))
        .map_err(|e| CliError::input(culprit(&e)))
}

/// One computed column.
struct Column {
    label: String,
    values: Vec<Result<f64, PointFailure>>,
}

/// Parses, computes, prints. Bad input is one line with exit code 2.
pub fn run(args: CurvesArgs) -> Result<(), CliError> {
    if let Some(o) = args.orphans.first() {
        return Err(CliError::input(format!(
            "`{o}` must follow the --material it belongs to"
        )));
    }
    if args.materials.is_empty() {
        return Err(CliError::input(
            "`deform curves` needs at least one --material NAME (see `deform materials`)",
        ));
    }
    let mode: Mode = args.mode.parse().map_err(CliError::input)?;
    let measure: StressMeasure = args.stress.parse().map_err(CliError::input)?;
    let range: StretchRange = args.stretch.parse().map_err(CliError::input)?;
    let stretches = range.values();
    let mut registry = deform_materials::registry();
    for lib in &args.plugins {
        registry.load_plugin(lib).map_err(CliError::input)?;
    }

    let mut columns = Vec::new();
    for (k, mat) in args.materials.iter().enumerate() {
        let law = create_law(&mut registry, k, mat)?;
        let label = mat.label.clone().unwrap_or_else(|| mat.name.clone());
        let values = curve(law.as_ref(), mode, measure, &stretches);
        for (s, v) in stretches.iter().zip(&values) {
            if let Err(e) = v {
                eprintln!("warning: {label}: stretch {s} omitted: {e}");
            }
        }
        columns.push(Column { label, values });
    }

    let csv = render_csv(&stretches, &columns);
    match &args.out {
        Some(path) => write_atomic(path, csv.as_bytes())?,
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(csv.as_bytes())
                .map_err(|e| CliError::run(format!("writing to stdout: {e}")))?;
        }
    }
    if let Some(path) = &args.plot {
        let svg = render_svg(&stretches, &columns, mode, measure)?;
        write_atomic(path, svg.as_bytes())?;
    }
    Ok(())
}

/// A CSV field, quoted when it holds a comma, quote or newline (RFC 4180).
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `stretch,<label>,…`, then one row per stretch with at least one value; a failed
/// point is an empty cell. Numbers are printed in shortest round-trip form.
fn render_csv(stretches: &[f64], columns: &[Column]) -> String {
    let mut s = String::from("stretch");
    for c in columns {
        s.push(',');
        s.push_str(&csv_field(&c.label));
    }
    s.push('\n');
    for (i, x) in stretches.iter().enumerate() {
        if columns.iter().all(|c| c.values[i].is_err()) {
            continue;
        }
        s.push_str(&x.to_string());
        for c in columns {
            s.push(',');
            if let Ok(v) = c.values[i] {
                s.push_str(&v.to_string());
            }
        }
        s.push('\n');
    }
    s
}

/// Writes `bytes` to a temporary file beside `path`, then renames it over `path`.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| CliError::input(format!("`{}` is not a file path", path.display())))?;
    let tmp = dir.join(format!(
        ".{}.tmp{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        })
        .and_then(|_| std::fs::rename(&tmp, path));
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        CliError::run(format!("writing `{}`: {e}", path.display()))
    })
}

/// The overlaid curves as an SVG document (plotters), with axes, units and a legend.
fn render_svg(
    stretches: &[f64],
    columns: &[Column],
    mode: Mode,
    measure: StressMeasure,
) -> Result<String, CliError> {
    use plotters::prelude::*;

    let mut svg = String::new();
    let (ymin, ymax) = columns
        .iter()
        .flat_map(|c| c.values.iter().filter_map(|v| v.as_ref().ok().copied()))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let (ymin, ymax) = if ymin.is_finite() {
        (ymin, ymax)
    } else {
        (-1.0, 1.0)
    };
    let pad = ((ymax - ymin) * 0.05).max(1e-12);
    let xmin = stretches.first().copied().unwrap_or(0.0);
    let xmax = stretches.last().copied().unwrap_or(1.0).max(xmin + 1e-9);
    let ylabel = match measure {
        StressMeasure::Nominal => "nominal stress P11 (Pa)",
        StressMeasure::Cauchy => "Cauchy stress σ11 (Pa)",
    };
    let draw = |svg: &mut String| -> Result<(), Box<dyn std::error::Error>> {
        let root = SVGBackend::with_string(svg, (800, 560)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{} curves", mode.name()), ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(xmin..xmax, (ymin - pad)..(ymax + pad))?;
        chart
            .configure_mesh()
            .x_desc("stretch λ (dimensionless)")
            .y_desc(ylabel)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()?;
        for (k, c) in columns.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            // Contiguous runs of solved points; a failed point breaks the line.
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for (x, v) in stretches.iter().zip(&c.values) {
                match v {
                    Ok(y) => runs.last_mut().expect("non-empty").push((*x, *y)),
                    Err(_) => runs.push(Vec::new()),
                }
            }
            let mut first = true;
            for run in runs.into_iter().filter(|r| !r.is_empty()) {
                let series = chart.draw_series(LineSeries::new(run, color.stroke_width(2)))?;
                if first {
                    series.label(c.label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                    first = false;
                }
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
        root.present()?;
        Ok(())
    };
    draw(&mut svg).map_err(|e| CliError::run(format!("drawing the plot: {e}")))?;
    Ok(svg)
}
