//! Fits through the simulator: the engine of `deform fit --scene` (`docs/fitting.md`).
//!
//! A scene's material parameters are adjusted until one column of the simulated
//! `series.csv` (a tool's force, a probe's position, …) matches a measured series. The
//! simulation is a black box here: the caller passes a function from parameter values
//! to the simulated `(time, value)` series, and this module
//!
//! * parses `<material>.<key>=START:MIN:MAX` ([`parse_scene_param`]),
//! * reads the target series ([`read_target`]: a CSV with a `time` column and the
//!   column to match),
//! * interpolates the simulated series linearly onto the target's times and forms the
//!   RMS difference ([`residual`]),
//! * and minimises it with Nelder–Mead ([`nelder_mead`], argmin's implementation) on the
//!   parameters scaled to their bounds, the initial simplex of each start evaluated in
//!   parallel (rayon). The points evaluated, and so the result, do not depend on the
//!   number of threads.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;

use crate::data::Location;
use crate::FitError;

/// A scene parameter to fit: `<material>.<key>=START:MIN:MAX`.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneParam {
    /// The material: its `name` in the scene, or its 1-based position among the
    /// `[[material]]` tables.
    pub material: String,
    /// The key in the material's table (`youngs_modulus`, `yield_stress`, …).
    pub key: String,
    /// Start value.
    pub start: f64,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
    /// The argument as given, for messages.
    pub arg: String,
}

impl SceneParam {
    /// `<material>.<key>`, the name in `fit.json`.
    pub fn name(&self) -> String {
        format!("{}.{}", self.material, self.key)
    }
}

/// Parses `<material>.<key>=START:MIN:MAX` (both bounds required and finite: the
/// search runs on the parameters scaled to their bounds).
pub fn parse_scene_param(arg: &str) -> Result<SceneParam, FitError> {
    let bad = |why: &str| FitError::Argument {
        arg: arg.to_string(),
        why: why.to_string(),
    };
    let (lhs, rhs) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected <material>.<key>=START:MIN:MAX"))?;
    let (material, key) = lhs
        .trim()
        .rsplit_once('.')
        .ok_or_else(|| bad("expected <material>.<key>=START:MIN:MAX (no `.` before `=`)"))?;
    let (material, key) = (material.trim(), key.trim());
    if material.is_empty() || key.is_empty() {
        return Err(bad("empty material or key before `=`"));
    }
    let parts: Vec<&str> = rhs.split(':').collect();
    if parts.len() != 3 {
        return Err(bad(
            "expected START:MIN:MAX after `=` (a fit through the simulator needs both bounds)",
        ));
    }
    let num = |s: &str, what: &str| -> Result<f64, FitError> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| bad(&format!("{what} `{}` is not a finite number", s.trim())))
    };
    let (start, min, max) = (
        num(parts[0], "START")?,
        num(parts[1], "MIN")?,
        num(parts[2], "MAX")?,
    );
    if !(min < max) {
        return Err(bad("MIN must be below MAX"));
    }
    if !(start >= min && start <= max) {
        return Err(bad(&format!("START {start} is outside [{min}, {max}]")));
    }
    Ok(SceneParam {
        material: material.to_string(),
        key: key.to_string(),
        start,
        min,
        max,
        arg: arg.to_string(),
    })
}

/// A measured series: the target of a fit.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// The file.
    pub file: PathBuf,
    /// The column matched.
    pub column: String,
    /// Times, s (strictly increasing).
    pub time: Vec<f64>,
    /// The column's values.
    pub value: Vec<f64>,
    /// Where each row was read.
    pub at: Vec<Location>,
}

/// Reads `column` and `time` from a CSV file with a header line (other columns are
/// ignored; `series.csv` of `deform run` is such a file). Errors are located by file,
/// line and column.
pub fn read_target(path: &Path, column: &str) -> Result<Target, FitError> {
    let text = std::fs::read_to_string(path).map_err(|e| FitError::Io {
        file: path.to_path_buf(),
        why: e.to_string(),
    })?;
    let at = |line: usize| Location {
        file: path.to_path_buf(),
        line,
    };
    let data = |line: usize, col: Option<usize>, why: String| FitError::Data {
        at: at(line),
        column: col,
        why,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, head) = lines
        .next()
        .ok_or_else(|| data(1, None, "empty file (expected a header line)".into()))?;
    let names: Vec<&str> = head.split(',').map(str::trim).collect();
    let find = |name: &str| names.iter().position(|n| *n == name);
    let tcol = find("time").ok_or_else(|| {
        data(
            1,
            None,
            format!("no `time` column (the header has: {})", names.join(", ")),
        )
    })?;
    let vcol = find(column).ok_or_else(|| {
        data(
            1,
            None,
            format!(
                "no column `{column}` (the header has: {})",
                names.join(", ")
            ),
        )
    })?;
    let mut t = Target {
        file: path.to_path_buf(),
        column: column.to_string(),
        time: Vec::new(),
        value: Vec::new(),
        at: Vec::new(),
    };
    for (i, line) in lines {
        let n = i + 1;
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let cell = |c: usize, what: &str| -> Result<f64, FitError> {
            let s = cells.get(c).copied().unwrap_or("");
            s.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    data(
                        n,
                        Some(c + 1),
                        format!("{what} `{s}` is not a finite number"),
                    )
                })
        };
        let time = cell(tcol, "time")?;
        let value = cell(vcol, column)?;
        if let Some(&last) = t.time.last() {
            if !(time > last) {
                return Err(data(
                    n,
                    Some(tcol + 1),
                    format!("time {time} does not increase (the row before has {last})"),
                ));
            }
        }
        t.time.push(time);
        t.value.push(value);
        t.at.push(at(n));
    }
    if t.time.is_empty() {
        return Err(data(1, None, "no data rows after the header".into()));
    }
    Ok(t)
}

/// The simulated series at time `t`: linear interpolation between the rows around it
/// (`time` strictly increasing); `None` outside `[time[0], time[last]]`.
pub fn interpolate(time: &[f64], value: &[f64], t: f64) -> Option<f64> {
    let (&first, &last) = (time.first()?, time.last()?);
    if !(t >= first && t <= last) {
        return None;
    }
    let k = time.partition_point(|&x| x < t);
    if time[k] == t || k == 0 {
        return Some(value[k]);
    }
    let (t0, t1) = (time[k - 1], time[k]);
    let w = (t - t0) / (t1 - t0);
    Some(value[k - 1] + w * (value[k] - value[k - 1]))
}

/// How the simulated and measured series are compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeriesResidual {
    /// RMS of (simulated − measured), in the column's unit.
    Absolute,
    /// The absolute RMS divided by the RMS of the measured values (dimensionless; a
    /// series that starts at zero, like a force, is fine).
    Relative,
}

impl SeriesResidual {
    /// `absolute` or `relative`.
    pub fn name(self) -> &'static str {
        match self {
            SeriesResidual::Absolute => "absolute",
            SeriesResidual::Relative => "relative",
        }
    }
}

/// The residual of a simulated series `(time, value)` against `target`; an error when
/// the simulated series does not cover a target time or is not finite there.
pub fn residual(
    target: &Target,
    time: &[f64],
    value: &[f64],
    kind: SeriesResidual,
) -> Result<f64, String> {
    let mut sum = 0.0;
    for (&t, &y) in target.time.iter().zip(&target.value) {
        let s = interpolate(time, value, t).ok_or_else(|| {
            format!(
                "the simulated series ({} to {} s) does not reach t = {t} s",
                time.first().copied().unwrap_or(0.0),
                time.last().copied().unwrap_or(0.0)
            )
        })?;
        if !s.is_finite() {
            return Err(format!("the simulated value at t = {t} s is not finite"));
        }
        sum += (s - y) * (s - y);
    }
    let rms = (sum / target.time.len() as f64).sqrt();
    Ok(match kind {
        SeriesResidual::Absolute => rms,
        SeriesResidual::Relative => {
            let scale = (target.value.iter().map(|y| y * y).sum::<f64>()
                / target.value.len() as f64)
                .sqrt();
            if scale > 0.0 {
                rms / scale
            } else {
                rms
            }
        }
    })
}

/// Settings of the search.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchOptions {
    /// The most simulations to run.
    pub max_runs: usize,
    /// The initial simplex's step along each parameter, as a fraction of its range
    /// (MAX − MIN).
    pub step: f64,
    /// Starts after the first: each restarts Nelder–Mead at the best point so far
    /// with a simplex a quarter the size of the one before.
    pub restarts: usize,
    /// A start ends when the standard deviation of the residuals at the simplex's
    /// vertices is below this (in the residual's unit).
    pub sd_tolerance: f64,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            max_runs: 200,
            step: 0.1,
            restarts: 2,
            sd_tolerance: 0.0,
        }
    }
}

/// One evaluation, reported to the progress callback in a deterministic order.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// 1-based number of the run.
    pub run: usize,
    /// The parameter values.
    pub values: Vec<f64>,
    /// The residual (`None` when the run failed).
    pub residual: Option<f64>,
    /// Why the run failed.
    pub failure: Option<String>,
    /// The best residual so far.
    pub best: f64,
}

/// The outcome of [`nelder_mead`].
#[derive(Clone, Debug, PartialEq)]
pub struct SearchResult {
    /// The best parameter values found.
    pub values: Vec<f64>,
    /// Their residual.
    pub residual: f64,
    /// The residual at the start values.
    pub start_residual: f64,
    /// Simulations run.
    pub runs: usize,
    /// Nelder–Mead starts made.
    pub starts: usize,
    /// Why the search ended.
    pub termination: String,
}

/// The cost function argmin sees: the parameters scaled to [0, 1] by their bounds.
/// Points outside the box are not simulated (cost +∞). Every run goes through
/// `Memo::record`, which counts it, keeps the best and reports it.
struct Memo<'a, E> {
    params: &'a [SceneParam],
    eval: &'a E,
    max_runs: usize,
    state: Mutex<MemoState<'a>>,
}

struct MemoState<'a> {
    cache: HashMap<Vec<u64>, f64>,
    runs: usize,
    /// The best point: scaled coordinates, values, residual.
    best: Option<(Vec<f64>, Vec<f64>, f64)>,
    first_failure: Option<String>,
    progress: &'a mut (dyn FnMut(&Evaluation) + Send),
}

fn key(u: &[f64]) -> Vec<u64> {
    u.iter().map(|x| x.to_bits()).collect()
}

impl<E> Memo<'_, E>
where
    E: Fn(&[f64]) -> Result<f64, String> + Sync,
{
    fn physical(&self, u: &[f64]) -> Option<Vec<f64>> {
        u.iter()
            .zip(self.params)
            .map(|(&u, p)| {
                (0.0..=1.0)
                    .contains(&u)
                    .then_some(p.min + u * (p.max - p.min))
            })
            .collect()
    }

    /// Records the results of runs in the order given (the order of the points, not of
    /// their completion).
    fn record(
        &self,
        st: &mut MemoState<'_>,
        u: &[f64],
        x: Vec<f64>,
        r: Result<f64, String>,
    ) -> f64 {
        st.runs += 1;
        let cost = match &r {
            Ok(c) if c.is_finite() => *c,
            _ => f64::INFINITY,
        };
        if let Err(e) = &r {
            st.first_failure.get_or_insert_with(|| e.clone());
        }
        st.cache.insert(key(u), cost);
        if st.best.as_ref().is_none_or(|b| cost < b.2) {
            st.best = Some((u.to_vec(), x.clone(), cost));
        }
        let best = st.best.as_ref().map_or(f64::INFINITY, |b| b.2);
        let ev = Evaluation {
            run: st.runs,
            values: x,
            residual: r.as_ref().ok().copied(),
            failure: r.err(),
            best,
        };
        (st.progress)(&ev);
        cost
    }

    /// Evaluates the points not yet known in parallel (at most the remaining budget),
    /// then records them in order.
    fn eval_batch(&self, points: &[Vec<f64>]) {
        let todo: Vec<(Vec<f64>, Vec<f64>)> = {
            let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
            let mut seen = std::collections::HashSet::new();
            points
                .iter()
                .filter(|u| !st.cache.contains_key(&key(u)) && seen.insert(key(u)))
                .filter_map(|u| self.physical(u).map(|x| (u.clone(), x)))
                .take(self.max_runs.saturating_sub(st.runs))
                .collect()
        };
        let results: Vec<Result<f64, String>> =
            todo.par_iter().map(|(_, x)| (self.eval)(x)).collect();
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        for ((u, x), r) in todo.into_iter().zip(results) {
            self.record(&mut st, &u, x, r);
        }
    }
}

/// The budget ran out inside argmin's iteration.
#[derive(Debug)]
struct Budget;

impl std::fmt::Display for Budget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the run budget is spent")
    }
}

impl std::error::Error for Budget {}

/// What argmin owns: a reference to the memo.
struct Cost<'m, 'a, E>(&'m Memo<'a, E>);

impl<E> CostFunction for Cost<'_, '_, E>
where
    E: Fn(&[f64]) -> Result<f64, String> + Sync,
{
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        let m = self.0;
        let Some(x) = m.physical(u) else {
            return Ok(f64::INFINITY);
        };
        {
            let st = m.state.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(&c) = st.cache.get(&key(u)) {
                return Ok(c);
            }
            if st.runs >= m.max_runs {
                return Err(Budget.into());
            }
        }
        let r = (m.eval)(&x);
        let mut st = m.state.lock().unwrap_or_else(|e| e.into_inner());
        Ok(m.record(&mut st, u, x, r))
    }
}

/// The initial simplex around `u0` (scaled coordinates): `u0` and one vertex per
/// parameter, `step` along it (towards the inside of [0, 1] when `u0 + step` is
/// outside).
fn simplex(u0: &[f64], step: f64) -> Vec<Vec<f64>> {
    let mut s = vec![u0.to_vec()];
    for i in 0..u0.len() {
        let mut v = u0.to_vec();
        v[i] = if u0[i] + step <= 1.0 {
            u0[i] + step
        } else {
            u0[i] - step
        };
        s.push(v);
    }
    s
}

/// Minimises `eval` (parameter values → residual, or why the run failed) over the
/// box of `params`' bounds from their start values: Nelder–Mead (argmin) on the
/// parameters scaled to [0, 1], with `options.restarts` restarts at the best point, each
/// initial simplex evaluated in parallel. A failed run counts as an infinitely bad
/// point. `progress` sees every run, in an order that does not depend on the threads.
pub fn nelder_mead<E>(
    params: &[SceneParam],
    eval: &E,
    options: &SearchOptions,
    progress: &mut (dyn FnMut(&Evaluation) + Send),
) -> Result<SearchResult, FitError>
where
    E: Fn(&[f64]) -> Result<f64, String> + Sync,
{
    if params.is_empty() {
        return Err(FitError::Argument {
            arg: "--param".into(),
            why: "give at least one parameter to fit (<material>.<key>=START:MIN:MAX)".into(),
        });
    }
    let memo = Memo {
        params,
        eval,
        max_runs: options.max_runs.max(1),
        state: Mutex::new(MemoState {
            cache: HashMap::new(),
            runs: 0,
            best: None,
            first_failure: None,
            progress,
        }),
    };
    let scaled = |x: &[f64]| -> Vec<f64> {
        x.iter()
            .zip(params)
            .map(|(x, p)| ((x - p.min) / (p.max - p.min)).clamp(0.0, 1.0))
            .collect()
    };
    let start: Vec<f64> = params.iter().map(|p| p.start).collect();
    let mut u0 = scaled(&start);
    let mut step = options.step;
    let mut starts = 0;
    let mut termination = String::from("converged");
    let mut start_residual = None;
    for pass in 0..=options.restarts {
        let vertices = simplex(&u0, step);
        memo.eval_batch(&vertices);
        let best_before = {
            let st = memo.state.lock().unwrap_or_else(|e| e.into_inner());
            if start_residual.is_none() {
                start_residual = st.cache.get(&key(&vertices[0])).copied();
            }
            st.best.as_ref().map_or(f64::INFINITY, |b| b.2)
        };
        if vertices.iter().any(|v| {
            let st = memo.state.lock().unwrap_or_else(|e| e.into_inner());
            !st.cache.contains_key(&key(v))
        }) {
            // The budget ended inside this simplex.
            termination = format!("the run budget ({}) is spent", memo.max_runs);
            break;
        }
        if !best_before.is_finite() && pass == 0 {
            let st = memo.state.lock().unwrap_or_else(|e| e.into_inner());
            return Err(FitError::Solver(format!(
                "no run of the initial simplex succeeded: {}",
                st.first_failure.clone().unwrap_or_default()
            )));
        }
        starts += 1;
        let solver = NelderMead::new(vertices)
            .with_sd_tolerance(options.sd_tolerance.max(0.0))
            .map_err(|e| FitError::Solver(e.to_string()))?;
        let result = Executor::new(Cost(&memo), solver)
            .configure(|s| s.max_iters(memo.max_runs as u64))
            .run();
        match result {
            Ok(r) => {
                let reason = r.state.get_termination_reason();
                termination = reason.map_or("stopped".into(), |r| r.text().to_string());
            }
            Err(e) if e.is::<Budget>() => {
                termination = format!("the run budget ({}) is spent", memo.max_runs);
                break;
            }
            Err(e) => return Err(FitError::Solver(e.to_string())),
        }
        let st = memo.state.lock().unwrap_or_else(|e| e.into_inner());
        // The next start is at the best point as Nelder–Mead saw it (its scaled
        // coordinates: no run is repeated for a rounding of the values).
        let Some((best, _, _)) = st.best.clone() else {
            break;
        };
        u0 = best;
        step *= 0.25;
    }
    let st = memo.state.into_inner().unwrap_or_else(|e| e.into_inner());
    let (_, values, residual) = st
        .best
        .ok_or_else(|| FitError::Solver("no run finished within the budget".into()))?;
    if !residual.is_finite() {
        return Err(FitError::Solver(format!(
            "no run succeeded: {}",
            st.first_failure.unwrap_or_default()
        )));
    }
    Ok(SearchResult {
        values,
        residual,
        start_residual: start_residual.unwrap_or(f64::NAN),
        runs: st.runs,
        starts,
        termination,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(arg: &str) -> SceneParam {
        parse_scene_param(arg).unwrap()
    }

    #[test]
    fn parses_material_key_and_bounds() {
        let q = p("dough.youngs_modulus=2.6e5:1e5:4e5");
        assert_eq!(
            (q.material.as_str(), q.key.as_str()),
            ("dough", "youngs_modulus")
        );
        assert_eq!((q.start, q.min, q.max), (2.6e5, 1e5, 4e5));
        assert_eq!(q.name(), "dough.youngs_modulus");
        for bad in [
            "youngs_modulus=1:0:2",
            "dough.E=1",
            "dough.E=1:0",
            "dough.E=3:0:2",
            "dough.E=1:2:0",
            "dough.E=x:0:2",
            ".E=1:0:2",
        ] {
            assert!(parse_scene_param(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn interpolation_is_linear_and_refuses_outside() {
        let t = [0.0, 1.0, 3.0];
        let v = [0.0, 2.0, 6.0];
        assert_eq!(interpolate(&t, &v, 0.5), Some(1.0));
        assert_eq!(interpolate(&t, &v, 2.0), Some(4.0));
        assert_eq!(interpolate(&t, &v, 3.0), Some(6.0));
        assert_eq!(interpolate(&t, &v, 0.0), Some(0.0));
        assert_eq!(interpolate(&t, &v, 3.5), None);
        assert_eq!(interpolate(&t, &v, -0.1), None);
    }

    /// A smooth stand-in for a simulation: a force trace with an elastic slope `a` up
    /// to a plateau `b`. Nelder–Mead recovers both from 30 % off.
    #[test]
    fn recovers_a_slope_and_a_plateau_and_is_deterministic() {
        let times: Vec<f64> = (1..=60).map(|k| k as f64 * 0.005).collect();
        let trace =
            |a: f64, b: f64| -> Vec<f64> { times.iter().map(|&t| (a * t).min(b)).collect() };
        let target = Target {
            file: "t.csv".into(),
            column: "f".into(),
            time: times.clone(),
            value: trace(100.0, 10.0),
            at: vec![],
        };
        let params = [p("x.a=130:50:200"), p("x.b=7:1:20")];
        let eval = |x: &[f64]| {
            residual(
                &target,
                &times,
                &trace(x[0], x[1]),
                SeriesResidual::Absolute,
            )
        };
        let mut seen = Vec::new();
        let mut progress = |e: &Evaluation| seen.push(e.values.clone());
        let opts = SearchOptions {
            sd_tolerance: 1e-9,
            max_runs: 400,
            ..SearchOptions::default()
        };
        let r = nelder_mead(&params, &eval, &opts, &mut progress).unwrap();
        assert!((r.values[0] / 100.0 - 1.0).abs() < 1e-3, "{r:?}");
        assert!((r.values[1] / 10.0 - 1.0).abs() < 1e-3, "{r:?}");
        assert_eq!(seen.len(), r.runs);
        // No point is simulated twice (the restarts begin at the best point's own
        // coordinates).
        let mut bits: Vec<Vec<u64>> = seen
            .iter()
            .map(|v| v.iter().map(|x| x.to_bits()).collect())
            .collect();
        bits.sort();
        bits.dedup();
        assert_eq!(bits.len(), seen.len(), "a point was run twice");
        assert!(r.residual < r.start_residual);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let mut seen1 = Vec::new();
        let mut progress1 = |e: &Evaluation| seen1.push(e.values.clone());
        let r1 = pool.install(|| nelder_mead(&params, &eval, &opts, &mut progress1).unwrap());
        assert_eq!(r1, r);
        assert_eq!(seen1, seen);
    }

    #[test]
    fn a_budget_stops_the_search_with_the_best_so_far() {
        let params = [p("x.a=3:0:10")];
        let eval = |x: &[f64]| Ok((x[0] - 5.0).abs());
        let opts = SearchOptions {
            max_runs: 5,
            ..SearchOptions::default()
        };
        let r = nelder_mead(&params, &eval, &opts, &mut |_| {}).unwrap();
        assert_eq!(r.runs, 5);
        assert!(r.termination.contains("budget"), "{r:?}");
        assert!(r.residual < 2.0);
    }

    #[test]
    fn reads_a_target_and_locates_its_errors() {
        let dir = std::env::temp_dir().join(format!("deform-fit-target-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("s.csv");
        std::fs::write(&f, "step,time,plate_fy\n1,0.1,2\n2,0.2,4\n").unwrap();
        let t = read_target(&f, "plate_fy").unwrap();
        assert_eq!(
            (t.time.clone(), t.value.clone()),
            (vec![0.1, 0.2], vec![2.0, 4.0])
        );
        let e = read_target(&f, "plate_fz").unwrap_err().to_string();
        assert!(
            e.contains("s.csv:1") && e.contains("no column `plate_fz`"),
            "{e}"
        );
        std::fs::write(&f, "step,t,plate_fy\n1,0.1,2\n").unwrap();
        let e = read_target(&f, "plate_fy").unwrap_err().to_string();
        assert!(e.contains("no `time` column"), "{e}");
        std::fs::write(&f, "time,f\n0.1,2\n0.1,3\n").unwrap();
        let e = read_target(&f, "f").unwrap_err().to_string();
        assert!(
            e.contains("s.csv:3:1") && e.contains("does not increase"),
            "{e}"
        );
        std::fs::write(&f, "time,f\n0.1,x\n").unwrap();
        let e = read_target(&f, "f").unwrap_err().to_string();
        assert!(e.contains("s.csv:2:2"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
