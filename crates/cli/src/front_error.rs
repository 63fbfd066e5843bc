//! The error measure of `deform bench --scene`: how far a run's `series.csv` is from a
//! reference run's, per scene kind. A pure function of two series tables
//! ([`Series`]); `docs/benchmarks.md` ("Robot scenes") states the definitions.
//!
//! * [`Measure::Grip`] (a two-finger pinch): each finger's grip is the force it exerts
//!   on the material along its closing direction (the unit vector from the finger
//!   toward the other one at t = 0). The error is the RMS, over the reference's
//!   series rows inside the window (closing and lifting) and over both fingers, of the
//!   run's grip (linearly interpolated onto the reference's times) minus the
//!   reference's, divided by the reference's peak grip in the window. The lift height
//!   (centre of mass along `up`, last series row minus first) of both runs is
//!   reported beside it.
//! * [`Measure::ToolForce`] (tools that press or pull): the RMS over the reference's
//!   rows in the window and over the tools of |F_run − F_ref| (the force vectors, the
//!   run's interpolated onto the reference's times), divided by the reference's peak
//!   |F| over the tools and the window.
//!
//! Interpolation is linear between the run's rows and clamps to the run's first row
//! before it (the first row is written after the first step, at t = dt). A run that
//! ends before the window does is an error: there is nothing to compare.

/// A `series.csv`: column names and rows of numbers (empty cells are NaN).
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Column names, in file order.
    pub columns: Vec<String>,
    /// Rows, each as wide as `columns`.
    pub rows: Vec<Vec<f64>>,
}

impl Series {
    /// Parses the text of a `series.csv`.
    pub fn parse(text: &str) -> Result<Series, String> {
        let mut lines = text.lines().enumerate();
        let (_, header) = lines.next().ok_or("empty series (no header line)")?;
        let columns: Vec<String> = header.split(',').map(|s| s.trim().to_owned()).collect();
        let mut rows = Vec::new();
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let row: Vec<f64> = line
                .split(',')
                .map(|c| {
                    let c = c.trim();
                    if c.is_empty() {
                        Ok(f64::NAN)
                    } else {
                        c.parse::<f64>()
                    }
                })
                .collect::<Result<_, _>>()
                .map_err(|e| format!("line {}: {e}", i + 1))?;
            if row.len() != columns.len() {
                return Err(format!(
                    "line {}: {} values, the header has {} columns",
                    i + 1,
                    row.len(),
                    columns.len()
                ));
            }
            rows.push(row);
        }
        Ok(Series { columns, rows })
    }

    /// Reads and parses a `series.csv` file.
    pub fn read(path: &std::path::Path) -> Result<Series, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Series::parse(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The values of column `name`.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, String> {
        let k = self
            .columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| format!("no column `{name}` in the series"))?;
        Ok(self.rows.iter().map(|r| r[k]).collect())
    }
}

/// What is compared, per scene kind (module documentation).
#[derive(Clone, Debug, PartialEq)]
pub enum Measure {
    /// Grip force of two (or more) fingers, and the lift height.
    Grip {
        /// Each finger: its collider name (prefix of `<name>_fx,_fy,_fz`) and its unit
        /// closing direction.
        fingers: Vec<(String, [f64; 3])>,
        /// The compared time interval [start, end], s.
        window: (f64, f64),
        /// Unit vector "up" for the lift height (against gravity).
        up: [f64; 3],
    },
    /// Force vectors of the named tools.
    ToolForce {
        /// Collider names.
        tools: Vec<String>,
        /// The compared time interval [start, end], s.
        window: (f64, f64),
    },
}

/// The result of [`error`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ErrorReport {
    /// RMS difference / reference peak (the number on the front).
    pub error: f64,
    /// RMS difference, N.
    pub rms: f64,
    /// The reference's peak (grip or |F|) in the window, N.
    pub peak: f64,
    /// Reference rows compared.
    pub samples: usize,
    /// Grip only: the run's lift height, m.
    pub lift: Option<f64>,
    /// Grip only: the reference's lift height, m.
    pub lift_reference: Option<f64>,
}

/// The run's values of `v` (on `times`, increasing) at `t`: linear, clamped at the ends;
/// exact at a sample time.
fn interpolate(times: &[f64], v: &[f64], t: f64) -> f64 {
    let k = times.partition_point(|&s| s <= t);
    if k == 0 {
        return v[0];
    }
    if k == times.len() {
        return v[times.len() - 1];
    }
    let (t0, t1) = (times[k - 1], times[k]);
    let w = (t - t0) / (t1 - t0);
    v[k - 1] + (v[k] - v[k - 1]) * w
}

fn times(s: &Series, what: &str) -> Result<Vec<f64>, String> {
    let t = s.column("time").map_err(|e| format!("{what}: {e}"))?;
    if t.is_empty() {
        return Err(format!("{what}: the series has no rows"));
    }
    if t.windows(2).any(|w| w[1] <= w[0]) || t.iter().any(|x| !x.is_finite()) {
        return Err(format!("{what}: the series' times do not increase"));
    }
    Ok(t)
}

fn force(s: &Series, tool: &str, what: &str) -> Result<[Vec<f64>; 3], String> {
    let c = |a: &str| {
        s.column(&format!("{tool}_{a}"))
            .map_err(|e| format!("{what}: {e}"))
    };
    Ok([c("fx")?, c("fy")?, c("fz")?])
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The lift height along `up`: the centre of mass at the last row minus at the first.
fn lift(s: &Series, up: [f64; 3], what: &str) -> Result<f64, String> {
    let c = |a: &str| s.column(a).map_err(|e| format!("{what}: {e}"));
    let (x, y, z) = (c("com_x")?, c("com_y")?, c("com_z")?);
    let n = x.len() - 1;
    Ok(dot([x[n] - x[0], y[n] - y[0], z[n] - z[0]], up))
}

/// The error of `run` against `reference` (module documentation). Zero, exactly, for
/// a series against itself.
pub fn error(measure: &Measure, reference: &Series, run: &Series) -> Result<ErrorReport, String> {
    let tr = times(reference, "reference")?;
    let tu = times(run, "run")?;
    let window = match measure {
        Measure::Grip { window, .. } | Measure::ToolForce { window, .. } => *window,
    };
    let end = window.1.min(tr[tr.len() - 1]);
    // The run must reach the end of the compared window (to within a part in 10⁹).
    if tu[tu.len() - 1] < end * (1.0 - 1e-9) {
        return Err(format!(
            "the run ends at t = {:.6} s, before the compared window ends (t = {end:.6} s)",
            tu[tu.len() - 1]
        ));
    }
    let rows: Vec<usize> = (0..tr.len())
        .filter(|&i| tr[i] >= window.0 && tr[i] <= window.1)
        .collect();
    if rows.is_empty() {
        return Err(format!(
            "no reference row in the window [{}, {}] s",
            window.0, window.1
        ));
    }
    let mut sum = 0.0;
    let mut count = 0usize;
    let mut peak: f64 = 0.0;
    let (mut lift_run, mut lift_ref) = (None, None);
    match measure {
        Measure::Grip { fingers, up, .. } => {
            for (name, n) in fingers {
                let fr = force(reference, name, "reference")?;
                let fu = force(run, name, "run")?;
                let grip = |f: &[Vec<f64>; 3], i: usize| dot([f[0][i], f[1][i], f[2][i]], *n);
                let gu: Vec<f64> = (0..tu.len()).map(|i| grip(&fu, i)).collect();
                for &i in &rows {
                    let g_ref = grip(&fr, i);
                    let g_run = interpolate(&tu, &gu, tr[i]);
                    sum += (g_run - g_ref).powi(2);
                    count += 1;
                    peak = peak.max(g_ref);
                }
            }
            lift_run = Some(lift(run, *up, "run")?);
            lift_ref = Some(lift(reference, *up, "reference")?);
        }
        Measure::ToolForce { tools, .. } => {
            for name in tools {
                let fr = force(reference, name, "reference")?;
                let fu = force(run, name, "run")?;
                for &i in &rows {
                    let mut d2 = 0.0;
                    let mut m2 = 0.0;
                    for c in 0..3 {
                        let r = fr[c][i];
                        d2 += (interpolate(&tu, &fu[c], tr[i]) - r).powi(2);
                        m2 += r * r;
                    }
                    sum += d2;
                    count += 1;
                    peak = peak.max(m2.sqrt());
                }
            }
        }
    }
    let rms = (sum / count.max(1) as f64).sqrt();
    if peak <= 0.0 || peak.is_nan() {
        return Err("the reference's force is zero in the whole window: nothing to compare".into());
    }
    Ok(ErrorReport {
        error: rms / peak,
        rms,
        peak,
        samples: rows.len(),
        lift: lift_run,
        lift_reference: lift_ref,
    })
}

/// `s` with each force column (`…_fx`, `…_fy`, `…_fz`) replaced by its centred moving
/// average over `width` seconds: the mean of the rows whose time lies within ± width / 2
/// of the row's (fewer rows near the ends). Scored against `s` with [`error`], it gives
/// the error of a trace that has every mean of `s` right but none of its oscillations
/// faster than `width`: the floor of a run that does not carry them (`docs/benchmarks.md`,
/// "What the coarse pinch's error is made of"). `width` ≤ 0 (or NaN) leaves `s` as it is.
pub fn smoothed(s: &Series, width: f64) -> Result<Series, String> {
    let t = times(s, "series")?;
    let mut out = s.clone();
    if width.is_nan() || width <= 0.0 {
        return Ok(out);
    }
    let half = 0.5 * width;
    let force_cols: Vec<usize> = (0..s.columns.len())
        .filter(|&k| {
            ["_fx", "_fy", "_fz"]
                .iter()
                .any(|x| s.columns[k].ends_with(x))
        })
        .collect();
    // Prefix sums per column: each window's mean in O(1).
    for &k in &force_cols {
        let mut prefix = Vec::with_capacity(t.len() + 1);
        prefix.push(0.0);
        for r in &s.rows {
            prefix.push(prefix[prefix.len() - 1] + r[k]);
        }
        for (i, &ti) in t.iter().enumerate() {
            let a = t.partition_point(|&x| x < ti - half);
            let b = t.partition_point(|&x| x <= ti + half);
            out.rows[i][k] = (prefix[b] - prefix[a]) / (b - a) as f64;
        }
    }
    Ok(out)
}

/// Which points (real-time factor, error) are Pareto-optimal: no other point is at
/// least as fast and at least as accurate and better in one of the two. Points with a
/// non-finite coordinate are never optimal and dominate nothing.
pub fn pareto(points: &[(f64, f64)]) -> Vec<bool> {
    let ok = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    points
        .iter()
        .map(|p| {
            ok(p)
                && !points
                    .iter()
                    .any(|q| ok(q) && q.0 >= p.0 && q.1 <= p.1 && (q.0 > p.0 || q.1 < p.1))
        })
        .collect()
}
