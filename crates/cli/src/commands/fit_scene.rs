//! `deform fit --scene`: material identification through the simulator
//! (`docs/fitting.md`, "Fitting through the simulator").
//!
//! ```text
//! deform fit --scene S.toml --target SERIES.csv --column NAME
//!            --param <material>.<key>=START:MIN:MAX … [--residual absolute|relative]
//!            [--max-runs N] [--tolerance X] [--threads N] [--quiet] --out DIR
//! ```
//!
//! Each evaluation builds the scene with the trial parameter values and runs it in
//! process to its end time (the step loop of `deform run`, without files), takes the
//! column of its series, interpolates it linearly onto the target's times and forms the
//! RMS difference; Nelder–Mead (`deform_fit::simulator`) minimises it. Writes
//! `DIR/fit.json`; bad input is one line with exit code 2.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use deform_core::material::{MaterialRegistry, ParamSpec, ParamValue};
use deform_core::solver::{ProbeReading, Wrench};
use deform_fit::simulator::{
    nelder_mead, parse_scene_param, read_target, residual, Evaluation, SceneParam, SearchOptions,
    SeriesResidual,
};
use deform_fit::FitError;
use deform_scene::output::{SeriesRow, SERIES_COLUMNS};
use deform_scene::{Device, Scene, SolverKind, TimeStep};

use super::fit::FitArgs;
use crate::{build, driver, CliError};

fn input(e: FitError) -> CliError {
    if e.is_input() {
        CliError::input(e)
    } else {
        CliError::run(e)
    }
}

/// Where a fitted value goes in the scene.
#[derive(Clone, Debug)]
enum Slot {
    /// A key of the material's parameter table.
    Param(String),
    /// The material's `density` (a field of its own in the scene).
    Density,
}

/// A `--param` resolved against the scene: the material's index and the slot.
#[derive(Clone, Debug)]
struct Resolved {
    material: usize,
    slot: Slot,
}

/// Finds `<material>` (a name, else a 1-based position) and checks `<key>` against the
/// material's model.
fn resolve(
    scene: &Scene,
    registry: &MaterialRegistry,
    p: &mut SceneParam,
) -> Result<Resolved, CliError> {
    let names: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
    let material = match names.iter().position(|n| *n == p.material) {
        Some(i) => i,
        None => match p.material.parse::<usize>() {
            Ok(k) if (1..=names.len()).contains(&k) => k - 1,
            _ => {
                return Err(CliError::input(format!(
                "`{}`: the scene has no material `{}` (its materials: {}; or 1 to {} by position)",
                p.arg,
                p.material,
                names.join(", "),
                names.len()
            )))
            }
        },
    };
    let spec = &scene.materials[material];
    if p.key == "density" {
        return Ok(Resolved {
            material,
            slot: Slot::Density,
        });
    }
    let model = spec.model_name();
    let factory = registry.get(&model).map_err(CliError::input)?;
    // The model's own parameters, and those of the plastic law its table selects.
    let mut schemas: Vec<ParamSpec> = factory.info().params.clone();
    let plasticity = spec.params.iter().find_map(|(k, v)| match v {
        ParamValue::Text(t) if k == deform_materials::plastic::PLASTICITY => Some(t.clone()),
        _ => None,
    });
    if let Some(kind) = &plasticity {
        if let Some(info) = deform_materials::plastic::infos()
            .into_iter()
            .find(|i| i.name == kind.as_str())
        {
            schemas.extend(info.params);
        }
    }
    let Some(schema) = schemas.iter().find(|s| s.name == p.key) else {
        let mut accepted: Vec<&str> = schemas.iter().map(|s| s.name).collect();
        accepted.push("density");
        accepted.sort_unstable();
        accepted.dedup();
        return Err(CliError::input(format!(
            "`{}`: material `{}` (model `{model}`) has no parameter `{}` (its parameters: {})",
            p.arg,
            spec.name,
            p.key,
            accepted.join(", ")
        )));
    };
    let below = p.min < schema.min || (p.min == schema.min && !schema.min_inclusive);
    let above = p.max > schema.max || (p.max == schema.max && !schema.max_inclusive);
    if below || above {
        return Err(CliError::input(format!(
            "`{}`: MIN:MAX must lie within the range of `{}`, {}",
            p.arg,
            p.key,
            schema.range_text()
        )));
    }
    if let Some((_, ParamValue::Text(t))) = spec.params.iter().find(|(k, _)| *k == p.key) {
        return Err(CliError::input(format!(
            "`{}`: `{}` of material `{}` is the text \"{t}\", not a number",
            p.arg, p.key, spec.name
        )));
    }
    Ok(Resolved {
        material,
        slot: Slot::Param(p.key.clone()),
    })
}

/// The scene with the trial values in place.
fn apply(scene: &mut Scene, slots: &[Resolved], values: &[f64]) {
    for (r, &v) in slots.iter().zip(values) {
        let m = &mut scene.materials[r.material];
        match &r.slot {
            Slot::Param(key) => m.params.insert(key, v),
            Slot::Density => m.density = v,
        }
    }
}

/// Column `col` of a series row (the header of `series.csv`: [`SERIES_COLUMNS`], then
/// the scene's extra columns).
fn row_value(row: &SeriesRow, col: usize) -> f64 {
    match col {
        0 => row.step as f64,
        1 => row.time,
        2 => row.dt,
        3 => row.kinetic_energy,
        4 => row.elastic_energy,
        5..=7 => row.momentum[col - 5],
        8..=10 => row.com[col - 8],
        _ => row.extra.get(col - 11).copied().unwrap_or(0.0),
    }
}

/// Runs `scene` in process to its end time and returns the `(time, value)` series of
/// column `col`: the rows `deform run` writes to `series.csv` (the same steps, the
/// same `series_every`), preceded by the initial state at the start time (tool and
/// probe forces zero there).
fn simulate(
    scene: &Scene,
    registry: &MaterialRegistry,
    col: usize,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let mut solver = build::solver(scene, registry).map_err(|e| e.to_string())?;
    let sim = &scene.simulation;
    let end_time = sim.end_time;
    let series_every = scene.output.series_every.max(1) as u64;
    let torques = sim.solver == SolverKind::Mpm;
    let mut wrenches: Vec<Wrench> = Vec::new();
    let mut probes: Vec<ProbeReading> = Vec::new();
    let mut row = SeriesRow::default();
    driver::fill_row(
        solver.as_ref(),
        torques,
        &mut wrenches,
        &mut probes,
        &mut row,
    );
    let mut time = vec![solver.time()];
    let mut value = vec![row_value(&row, col)];
    let fixed_steps = match sim.dt {
        TimeStep::Fixed(_) if sim.realtime => None,
        TimeStep::Fixed(dt) => Some(((end_time / dt) - 1e-9).ceil().max(1.0) as u64),
        TimeStep::Auto => None,
    };
    let mut steps: u64 = 0;
    loop {
        let t = solver.time();
        let done = match fixed_steps {
            Some(n) => steps >= n,
            None => t >= end_time * (1.0 - 1e-12),
        };
        if done {
            break;
        }
        let dt = match sim.dt {
            TimeStep::Fixed(dt) if !sim.realtime => dt,
            _ => solver.stable_dt().min(end_time - t),
        };
        solver
            .step(dt)
            .map_err(|e| format!("step {} at t = {t:.6} s failed: {e}", steps + 1))?;
        steps += 1;
        if steps % series_every == 0 {
            driver::fill_row(
                solver.as_ref(),
                torques,
                &mut wrenches,
                &mut probes,
                &mut row,
            );
            row.step = steps;
            row.dt = dt;
            time.push(row.time);
            value.push(row_value(&row, col));
        }
    }
    Ok((time, value))
}

/// `fit.json` of a fit through the simulator.
#[derive(serde::Serialize)]
struct SceneFitReport {
    scene: String,
    target: String,
    column: String,
    residual_kind: &'static str,
    /// `<material>.<key>` → fitted value.
    params: BTreeMap<String, f64>,
    start: BTreeMap<String, f64>,
    bounds: BTreeMap<String, [f64; 2]>,
    /// At the fitted values (the column's unit, or relative).
    residual: f64,
    start_residual: f64,
    runs: usize,
    starts: usize,
    threads: usize,
    wall_time_s: f64,
    termination: String,
}

/// Runs the fit through the simulator.
pub fn run(args: &FitArgs, scene_path: &Path) -> Result<(), CliError> {
    let clock = Instant::now();
    let target_path: &Path = args
        .target
        .as_deref()
        .ok_or_else(|| CliError::input("`deform fit --scene` needs --target SERIES.csv"))?;
    let column = args
        .column
        .as_deref()
        .ok_or_else(|| CliError::input("`deform fit --scene` needs --column NAME"))?;
    let out: &Path = args
        .out
        .as_deref()
        .ok_or_else(|| CliError::input("`deform fit` needs --out DIR"))?;
    let kind = match args.residual.as_str() {
        "absolute" => SeriesResidual::Absolute,
        "relative" => SeriesResidual::Relative,
        other => {
            return Err(CliError::input(format!(
                "--residual `{other}`: expected absolute or relative"
            )))
        }
    };
    let tolerance = args.tolerance.unwrap_or(1e-4);
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(CliError::input(format!(
            "--tolerance must be a number ≥ 0, got {tolerance}"
        )));
    }
    let max_runs = args.max_runs.unwrap_or(200);
    if max_runs == 0 {
        return Err(CliError::input("--max-runs must be at least 1"));
    }
    let scene = Scene::load(scene_path).map_err(CliError::input)?;
    if scene.simulation.device == Device::Gpu {
        return Err(CliError::input(format!(
            "{}: `deform fit --scene` runs the CPU solvers; set [simulation] device = \"cpu\"",
            scene_path.display()
        )));
    }
    super::check::check_size(&scene)?;
    let registry = build::registry(&scene)?;

    let mut columns: Vec<String> = SERIES_COLUMNS.iter().map(|c| c.to_string()).collect();
    columns.extend(scene.extra_series_columns());
    let col = columns
        .iter()
        .position(|c| c == column)
        .filter(|&c| c >= 2)
        .ok_or_else(|| {
            CliError::input(format!(
                "--column `{column}`: not a column of {}'s series.csv to fit (its columns: {})",
                scene_path.display(),
                columns[2..].join(", ")
            ))
        })?;
    let target = read_target(target_path, column).map_err(input)?;
    let end = scene.simulation.end_time;
    if let Some(i) = target
        .time
        .iter()
        .position(|&t| t < 0.0 || t > end * (1.0 + 1e-9))
    {
        return Err(CliError::input(format!(
            "{}: time {} s is outside the scene's simulated time, 0 to {end} s (its end_time)",
            target.at[i], target.time[i]
        )));
    }

    let mut params = args
        .params
        .iter()
        .map(|a| parse_scene_param(a))
        .collect::<Result<Vec<_>, _>>()
        .map_err(input)?;
    if params.is_empty() {
        return Err(CliError::input(
            "`deform fit --scene` needs at least one --param <material>.<key>=START:MIN:MAX",
        ));
    }
    let mut slots = Vec::new();
    for k in 0..params.len() {
        let r = resolve(&scene, &registry, &mut params[k])?;
        if slots.iter().any(|s: &Resolved| {
            s.material == r.material
                && match (&s.slot, &r.slot) {
                    (Slot::Density, Slot::Density) => true,
                    (Slot::Param(a), Slot::Param(b)) => a == b,
                    _ => false,
                }
        }) {
            return Err(CliError::input(format!(
                "`{}`: this parameter is given twice",
                params[k].arg
            )));
        }
        slots.push(r);
    }
    // The start values must make a valid scene: the law's own checks, located.
    let start: Vec<f64> = params.iter().map(|p| p.start).collect();
    let mut first = scene.clone();
    apply(&mut first, &slots, &start);
    for r in &slots {
        first.materials[r.material]
            .create::<f64>(&registry)
            .map_err(CliError::input)?;
    }

    let (threads, pool) = super::worker_pool(args.threads)?;

    let scale = match kind {
        SeriesResidual::Absolute => {
            (target.value.iter().map(|y| y * y).sum::<f64>() / target.value.len() as f64).sqrt()
        }
        SeriesResidual::Relative => 1.0,
    };
    let options = SearchOptions {
        max_runs,
        sd_tolerance: tolerance * scale,
        ..SearchOptions::default()
    };
    let names: Vec<String> = params.iter().map(SceneParam::name).collect();
    let eval = |x: &[f64]| -> Result<f64, String> {
        let mut s = scene.clone();
        apply(&mut s, &slots, x);
        let (t, v) = simulate(&s, &registry, col)?;
        residual(&target, &t, &v, kind)
    };
    let quiet = args.quiet;
    let mut progress = |e: &Evaluation| {
        if quiet {
            return;
        }
        let values: Vec<String> = names
            .iter()
            .zip(&e.values)
            .map(|(n, v)| format!("{n} = {v:.6e}"))
            .collect();
        let what = match (&e.residual, &e.failure) {
            (Some(r), _) => format!("residual {r:.6e}"),
            (None, Some(f)) => format!("failed: {f}"),
            (None, None) => "failed".into(),
        };
        eprintln!(
            "run {:>4}: {} → {what} (best {:.6e})",
            e.run,
            values.join(", "),
            e.best
        );
    };
    if !quiet {
        eprintln!(
            "fitting {} to `{column}` of {} ({} points) through {} ({threads} threads, at most {max_runs} runs)",
            names.join(", "),
            target_path.display(),
            target.time.len(),
            scene_path.display()
        );
    }
    let result = pool
        .install(|| nelder_mead(&params, &eval, &options, &mut progress))
        .map_err(input)?;
    let wall = clock.elapsed().as_secs_f64();

    let report = SceneFitReport {
        scene: scene_path.display().to_string(),
        target: target_path.display().to_string(),
        column: column.to_string(),
        residual_kind: kind.name(),
        params: names
            .iter()
            .cloned()
            .zip(result.values.iter().copied())
            .collect(),
        start: names.iter().cloned().zip(start.iter().copied()).collect(),
        bounds: names
            .iter()
            .cloned()
            .zip(params.iter().map(|p| [p.min, p.max]))
            .collect(),
        residual: result.residual,
        start_residual: result.start_residual,
        runs: result.runs,
        starts: result.starts,
        threads,
        wall_time_s: wall,
        termination: result.termination.clone(),
    };
    std::fs::create_dir_all(out)
        .map_err(|e| CliError::run(format!("creating `{}`: {e}", out.display())))?;
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| CliError::run(format!("encoding fit.json: {e}")))?;
    let path: PathBuf = out.join("fit.json");
    std::fs::write(&path, json.as_bytes())
        .map_err(|e| CliError::run(format!("writing `{}`: {e}", path.display())))?;
    println!(
        "fit through {} ({} runs, {} starts, {:.3} s): {}",
        scene_path.display(),
        report.runs,
        report.starts,
        wall,
        report.termination
    );
    println!("  {:<32} {:>14} {:>14}", "parameter", "start", "fitted");
    for (k, n) in names.iter().enumerate() {
        println!("  {n:<32} {:>14.6e} {:>14.6e}", start[k], result.values[k]);
    }
    println!(
        "  residual ({} RMS of `{column}`): {:.6e} (start {:.6e})",
        kind.name(),
        result.residual,
        result.start_residual
    );
    println!("wrote {}", path.display());
    Ok(())
}
