//! `deform curves` and `deform materials` end to end: closed forms through the binary,
//! files, and bad input (one stderr line naming the culprit, exit code 2).

use std::process::{Command, Output};

const MU: f64 = 100.0;
const LAMBDA: f64 = 27.78;

fn deform(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_deform"))
        .args(args)
        .output()
        .expect("run deform")
}

fn lame(model: &str) -> Vec<String> {
    [
        "--material",
        model,
        "--param",
        "mu=100",
        "--param",
        "lambda=27.78",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// Parses the CSV: header labels and rows of (stretch, values; None for an empty cell).
/// One CSV row: the stretch and one cell per material (`None` when empty).
type Row = (f64, Vec<Option<f64>>);

fn parse_csv(text: &str) -> (Vec<String>, Vec<Row>) {
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    assert_eq!(header[0], "stretch");
    let rows = lines
        .map(|l| {
            let mut f = l.split(',');
            let s: f64 = f.next().unwrap().parse().unwrap();
            (
                s,
                f.map(|v| {
                    if v.is_empty() {
                        None
                    } else {
                        Some(v.parse().unwrap())
                    }
                })
                .collect(),
            )
        })
        .collect();
    (header[1..].to_vec(), rows)
}

fn bisect(g: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let glo = g(lo);
    assert!(glo * g(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid == lo || mid == hi {
            break;
        }
        if (g(mid) > 0.0) == (glo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Closed forms (derived by hand, see crates/materials/tests/curves.rs for the steps).
fn closed(model: &str, mode: &str, s: f64) -> f64 {
    match (model, mode) {
        ("neo-hookean", "principal") => MU * (s - 1.0 / s) + LAMBDA * s.ln() / s,
        ("stvk", "principal") => s * (LAMBDA + 2.0 * MU) * (s * s - 1.0) / 2.0,
        ("fixed-corotated", "principal") => (2.0 * MU + LAMBDA) * (s - 1.0),
        ("neo-hookean", "uniaxial") => {
            let x = bisect(|x| MU * (x - 1.0) + LAMBDA * (s * x).ln(), 1e-6, 1e3);
            MU * (s - x / s)
        }
        ("stvk", "uniaxial") => {
            let e_young = MU * (3.0 * LAMBDA + 2.0 * MU) / (LAMBDA + MU);
            s * e_young * (s * s - 1.0) / 2.0
        }
        ("fixed-corotated", "uniaxial") => {
            let a = bisect(
                |a| 2.0 * MU * (a - 1.0) + LAMBDA * (s * a * a - 1.0) * s * a,
                1e-9,
                2.0,
            );
            2.0 * MU * (s - 1.0) + LAMBDA * (s * a * a - 1.0) * a * a
        }
        _ => unreachable!(),
    }
}

#[test]
fn uniaxial_and_principal_curves_equal_closed_forms() {
    let models = ["neo-hookean", "stvk", "fixed-corotated"];
    for mode in ["uniaxial", "principal"] {
        let mut args: Vec<String> = vec!["curves".into()];
        args.extend(models.iter().flat_map(|m| lame(m)));
        args.extend(["--mode", mode, "--stretch", "0.3:3.0:0.05"].map(String::from));
        let out = deform(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let (labels, rows) = parse_csv(&String::from_utf8(out.stdout).unwrap());
        assert_eq!(labels, models);
        assert_eq!(rows.len(), 55);
        assert_eq!(rows[0].0, 0.3);
        assert_eq!(rows[54].0, 3.0);
        for (s, values) in &rows {
            for (model, v) in models.iter().zip(values) {
                let v = v.unwrap_or_else(|| panic!("{model} {mode} missing at {s}"));
                let want = closed(model, mode, *s);
                let err = if want == 0.0 {
                    v.abs() / MU
                } else {
                    ((v - want) / want).abs()
                };
                assert!(
                    err < 1e-9,
                    "{model} {mode} at {s}: {v} vs {want} (rel {err:e})"
                );
            }
        }
    }
}

#[test]
fn labels_out_and_plot_files() {
    let dir = std::env::temp_dir().join(format!("deform-curves-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("c.csv");
    let svg = dir.join("c.svg");
    let mut args: Vec<String> = vec!["curves".into()];
    args.extend(lame("neo-hookean"));
    args.extend(["--label", "NH 1"].map(String::from));
    args.extend(lame("stvk"));
    args.extend(
        [
            "--mode",
            "uniaxial",
            "--stretch",
            "0.5:4.0:0.5",
            "--stress",
            "cauchy",
        ]
        .map(String::from),
    );
    args.extend([
        "--out".into(),
        csv.display().to_string(),
        "--plot".into(),
        svg.display().to_string(),
    ]);
    let out = deform(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stdout.is_empty(), "CSV went to the file, not stdout");
    let (labels, rows) = parse_csv(&std::fs::read_to_string(&csv).unwrap());
    assert_eq!(labels, ["NH 1", "stvk"]);
    // StVK in uniaxial tension has no positive lateral stretch past s = √(1 + 1/ν) ≈ 3.2:
    // those cells are empty and the points are named on stderr.
    let stderr = String::from_utf8_lossy(&out.stderr);
    for (s, v) in &rows {
        assert!(v[0].is_some());
        assert_eq!(v[1].is_none(), *s > 3.2, "stvk at {s}");
        if *s > 3.2 {
            assert!(
                stderr.contains(&format!("stvk: stretch {s} omitted")),
                "{stderr}"
            );
        }
    }
    // Cauchy σ11 = P11 / a² for the Neo-Hookean law (a² = lateral stretch squared).
    for (s, v) in &rows {
        let x = bisect(|x| MU * (x - 1.0) + LAMBDA * (s * x).ln(), 1e-6, 1e3);
        let want = MU * (s - x / s) / x;
        let got = v[0].unwrap();
        let err = if want == 0.0 {
            got.abs() / MU
        } else {
            ((got - want) / want).abs()
        };
        assert!(err < 1e-9, "cauchy at {s}: {got} vs {want}");
    }
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    for needle in [
        "NH 1",
        "stvk",
        "stretch λ",
        "Cauchy stress σ11 (Pa)",
        "uniaxial curves",
    ] {
        assert!(text.contains(needle), "plot lacks `{needle}`");
    }
    // No temporary files left behind.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "{left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn assert_bad_input(args: &[&str], culprit: &[&str]) {
    let out = deform(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(
        stderr.lines().count(),
        1,
        "one line expected for {args:?}, got:\n{stderr}"
    );
    for c in culprit {
        assert!(
            stderr.contains(c),
            "stderr for {args:?} does not name `{c}`: {stderr}"
        );
    }
    assert!(out.stdout.is_empty());
}

#[test]
fn bad_input_is_one_line_and_exit_code_2() {
    assert_bad_input(
        &[
            "curves",
            "--material",
            "neo-hookean",
            "--param",
            "youngs_modulus=100",
            "--param",
            "poisson_ratio=0.7",
        ],
        &["poisson_ratio", "0.7", "0.5"],
    );
    assert_bad_input(
        &["curves", "--material", "rubber", "--param", "mu=1"],
        &["rubber", "unknown material model"],
    );
    assert_bad_input(
        &[
            "curves",
            "--material",
            "stvk",
            "--param",
            "mu=1",
            "--param",
            "lambda=1",
            "--param",
            "shear=2",
        ],
        &["shear", "unknown parameter", "stvk"],
    );
    for bad in ["0.3:3.0", "a:3:0.1", "3:1:0.1", "1:2:0", "0:2:0.1"] {
        let args = [
            "curves",
            "--material",
            "stvk",
            "--param",
            "mu=1",
            "--param",
            "lambda=1",
            "--stretch",
            bad,
        ];
        assert_bad_input(&args, &[bad, "stretch"]);
    }
    assert_bad_input(
        &[
            "curves",
            "--material",
            "stvk",
            "--param",
            "mu=1",
            "--param",
            "lambda=1",
            "--mode",
            "shear",
        ],
        &["shear"],
    );
    assert_bad_input(
        &["curves", "--param", "mu=1", "--material", "stvk"],
        &["--param mu=1"],
    );
    assert_bad_input(
        &["curves", "--material", "stvk", "--param", "mu"],
        &["mu", "NAME=VALUE"],
    );
    assert_bad_input(&["curves"], &["--material"]);
    assert_bad_input(
        &[
            "curves",
            "--material",
            "neo-hookean",
            "--param",
            "mu=1",
            "--param",
            "lambda=1",
            "--param",
            "plasticity=rubbery",
        ],
        &["plasticity", "rubbery"],
    );
}

#[test]
fn materials_lists_every_model_and_describes_one() {
    let out = deform(&["materials"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for name in [
        "linear",
        "stvk",
        "neo-hookean",
        "neo-hookean-j",
        "bounded-neo-hookean",
        "fixed-corotated",
    ] {
        assert!(
            text.contains(&format!("{name}  (built-in)")),
            "{name} missing"
        );
    }
    for p in [
        "youngs_modulus",
        "poisson_ratio",
        "density",
        "stress_bound",
        "yield_stress",
        "plastic_flow_rate",
        "critical_compression",
    ] {
        assert!(text.contains(p), "{p} missing");
    }
    let out = deform(&["materials", "bounded-neo-hookean"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("stress_bound") && text.contains("[Pa]") && text.contains("source:"));
    assert!(!text.contains("fixed-corotated  ("));
    let out = deform(&["materials", "rubber"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("rubber"));
}
