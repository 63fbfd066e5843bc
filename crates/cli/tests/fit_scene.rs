//! `deform fit --scene` end to end: fitting through the simulator recovers the Young's
//! modulus and the yield stress of a coarse dough squeeze (`scenes/dough_squeeze_coarse.toml`)
//! from its own simulated plate force, from starts 30 % off; the result does not
//! depend on the thread count; each bad input is one line with exit code 2.

mod common;
use common::*;

use std::path::Path;

const E: f64 = 2.0e5;
const SIGMA_Y: f64 = 5.0e3;

/// The coarse squeeze with `youngs_modulus` and `yield_stress` set, written to `dir/name`.
fn squeeze(dir: &Path, name: &str, e: f64, sigma_y: f64) -> String {
    let text = scene_text("dough_squeeze_coarse.toml");
    let text = replace(
        &text,
        "youngs_modulus = 2.0e5",
        &format!("youngs_modulus = {e:e}"),
    );
    let text = replace(
        &text,
        "yield_stress = 5.0e3",
        &format!("yield_stress = {sigma_y:e}"),
    );
    std::fs::write(dir.join(name), text).unwrap();
    name.to_string()
}

/// Runs the scene into `dir/out` and returns (time, plate_fy).
fn plate_force(dir: &Path, scene: &str, out: &str) -> (Vec<f64>, Vec<f64>) {
    let o = run_in(dir, &["run", scene, "--out", out, "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (head, rows) = read_series(&dir.join(out).join("series.csv"));
    let t = head.iter().position(|c| c == "time").unwrap();
    let f = head.iter().position(|c| c == "plate_fy").unwrap();
    (
        rows.iter().map(|r| r[t]).collect(),
        rows.iter().map(|r| r[f]).collect(),
    )
}

fn mean_between(t: &[f64], f: &[f64], a: f64, b: f64) -> f64 {
    let v: Vec<f64> = t
        .iter()
        .zip(f)
        .filter(|(t, _)| **t >= a && **t <= b)
        .map(|(_, f)| *f)
        .collect();
    assert!(!v.is_empty());
    v.iter().sum::<f64>() / v.len() as f64
}

fn read_json(p: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(p).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn the_squeeze_trace_determines_both_parameters() {
    // The elastic loading (before yield) moves with E and not with σ_y; the plateau
    // moves with σ_y. Without both, the fit below would prove nothing.
    let dir = scratch("fit-scene-ident");
    let base = squeeze(&dir, "base.toml", E, SIGMA_Y);
    let stiff = squeeze(&dir, "stiff.toml", 1.1 * E, SIGMA_Y);
    let strong = squeeze(&dir, "strong.toml", E, 1.1 * SIGMA_Y);
    let (t, f0) = plate_force(&dir, &base, "base");
    let (_, fe) = plate_force(&dir, &stiff, "stiff");
    let (_, fs) = plate_force(&dir, &strong, "strong");
    // The plate pushes down: the force on the material is negative.
    let early = |f: &[f64]| mean_between(&t, f, 0.01, 0.03);
    let late = |f: &[f64]| mean_between(&t, f, 0.22, 0.30);
    let (e0, l0) = (early(&f0), late(&f0));
    eprintln!("early {e0:.4} N, plateau {l0:.4} N; +10 % E: {:.4} N, {:.4} N; +10 % σ_y: {:.4} N, {:.4} N",
        early(&fe), late(&fe), early(&fs), late(&fs));
    assert!(e0 < 0.0 && l0 < 0.0, "the plate presses: {e0} {l0}");
    assert!(
        l0.abs() > 2.0 * e0.abs(),
        "loading, then a plateau: {e0} {l0}"
    );
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(rel(early(&fe), e0) > 0.05, "E moves the elastic loading");
    assert!(
        rel(early(&fs), e0) < 0.01,
        "σ_y does not move the elastic loading"
    );
    assert!(rel(late(&fs), l0) > 0.05, "σ_y moves the plateau");
}

#[test]
fn fitting_through_the_simulator_recovers_e_and_yield_stress() {
    let dir = scratch("fit-scene-recover");
    let truth = squeeze(&dir, "squeeze.toml", E, SIGMA_Y);
    plate_force(&dir, &truth, "truth");
    // The in-process run reproduces `deform run`'s series: at the true values (exact
    // midpoints of the bounds) the residual is exactly 0.
    let out = run_in(
        &dir,
        &[
            "fit",
            "--scene",
            &truth,
            "--target",
            "truth/series.csv",
            "--column",
            "plate_fy",
            "--param",
            "dough.youngs_modulus=2e5:1e5:3e5",
            "--param",
            "dough.yield_stress=5e3:2.5e3:7.5e3",
            "--max-runs",
            "1",
            "--quiet",
            "--out",
            "exact",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let j = read_json(&dir.join("exact/fit.json"));
    assert_eq!(j["runs"].as_u64(), Some(1));
    assert_eq!(j["start_residual"].as_f64(), Some(0.0), "{j}");
    // Both 30 % off, in opposite directions.
    let (e_start, s_start) = (1.3 * E, 0.7 * SIGMA_Y);
    let pe = format!("dough.youngs_modulus={e_start}:1e5:3e5");
    let ps = format!("dough.yield_stress={s_start}:1e3:1e4");
    let out = run_in(
        &dir,
        &[
            "fit",
            "--scene",
            &truth,
            "--target",
            "truth/series.csv",
            "--column",
            "plate_fy",
            "--param",
            &pe,
            "--param",
            &ps,
            "--out",
            "fit",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let progress = stderr(&out);
    assert!(progress.contains("run    1:"), "progress shown: {progress}");
    let j = read_json(&dir.join("fit/fit.json"));
    for key in [
        "params",
        "residual",
        "runs",
        "wall_time_s",
        "target",
        "column",
        "start_residual",
    ] {
        assert!(j.get(key).is_some(), "fit.json has no `{key}`: {j}");
    }
    assert_eq!(j["column"], "plate_fy");
    assert!(j["target"].as_str().unwrap().ends_with("series.csv"));
    let e = j["params"]["dough.youngs_modulus"].as_f64().unwrap();
    let s = j["params"]["dough.yield_stress"].as_f64().unwrap();
    let runs = j["runs"].as_u64().unwrap();
    let (err_e, err_s) = (100.0 * (e / E - 1.0), 100.0 * (s / SIGMA_Y - 1.0));
    eprintln!(
        "true E = {E:e}, σ_y = {SIGMA_Y:e}; start {e_start:e}, {s_start:e}; fitted {e:.6e} ({err_e:+.3} %), {s:.6e} ({err_s:+.3} %); {runs} runs, {:.2} s, residual {:.4e} N (start {:.4e} N)",
        j["wall_time_s"].as_f64().unwrap(),
        j["residual"].as_f64().unwrap(),
        j["start_residual"].as_f64().unwrap()
    );
    assert!(err_e.abs() < 2.0, "E = {e}: {err_e} %");
    assert!(err_s.abs() < 2.0, "σ_y = {s}: {err_s} %");
    assert!((3..=200).contains(&runs), "{runs} runs");
    assert!(j["residual"].as_f64().unwrap() < 0.1 * j["start_residual"].as_f64().unwrap());
}

#[test]
fn the_result_does_not_depend_on_the_thread_count() {
    let dir = scratch("fit-scene-threads");
    let truth = squeeze(&dir, "squeeze.toml", E, SIGMA_Y);
    plate_force(&dir, &truth, "truth");
    let fit = |threads: &str, out: &str| {
        let o = run_in(
            &dir,
            &[
                "fit",
                "--scene",
                &truth,
                "--target",
                "truth/series.csv",
                "--column",
                "plate_fy",
                "--param",
                "dough.youngs_modulus=2.6e5:1e5:3e5",
                "--param",
                "dough.yield_stress=3.5e3:1e3:1e4",
                "--max-runs",
                "10",
                "--threads",
                threads,
                "--quiet",
                "--out",
                out,
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        read_json(&dir.join(out).join("fit.json"))
    };
    let (a, b) = (fit("1", "one"), fit("2", "two"));
    assert_eq!(a["runs"].as_u64(), Some(10));
    for key in [
        "params",
        "residual",
        "start_residual",
        "runs",
        "termination",
    ] {
        assert_eq!(a[key], b[key], "`{key}` differs between 1 and 2 threads");
    }
}

fn fails_with(dir: &Path, args: &[&str], wants: &[&str]) {
    let out = run_in(dir, args);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
    let e = stderr(&out);
    assert_eq!(e.trim().lines().count(), 1, "one line: {e}");
    for w in wants {
        assert!(e.contains(w), "{args:?}: `{w}` not in: {e}");
    }
}

#[test]
fn bad_inputs_are_clear_errors_with_exit_code_2() {
    let dir = scratch("fit-scene-bad");
    let s = squeeze(&dir, "squeeze.toml", E, SIGMA_Y);
    std::fs::write(dir.join("target.csv"), "time,plate_fy\n0.1,-1\n0.2,-2\n").unwrap();
    std::fs::write(dir.join("notime.csv"), "t,plate_fy\n0.1,-1\n").unwrap();
    std::fs::write(dir.join("late.csv"), "time,plate_fy\n0.1,-1\n0.5,-2\n").unwrap();
    let base = |target: &'static str, column: &'static str| -> Vec<&'static str> {
        vec![
            "fit",
            "--scene",
            "squeeze.toml",
            "--target",
            target,
            "--column",
            column,
            "--out",
            "o",
        ]
    };
    let _ = s;
    let with = |mut a: Vec<&'static str>, params: &[&'static str]| {
        for p in params {
            a.extend(["--param", p]);
        }
        a
    };
    let good = "dough.yield_stress=4e3:1e3:1e4";
    fails_with(
        &dir,
        &with(
            base("target.csv", "plate_fy"),
            &["crust.yield_stress=4e3:1e3:1e4"],
        ),
        &[
            "`crust.yield_stress=4e3:1e3:1e4`",
            "no material `crust`",
            "dough",
        ],
    );
    fails_with(
        &dir,
        &with(base("target.csv", "plate_fy"), &["dough.yield=4e3:1e3:1e4"]),
        &["no parameter `yield`", "yield_stress"],
    );
    fails_with(
        &dir,
        &with(
            base("target.csv", "plate_fy"),
            &["dough.yield_stress=2e4:1e3:1e4"],
        ),
        &["START 20000 is outside [1000, 10000]"],
    );
    fails_with(
        &dir,
        &with(base("target.csv", "plate_fz"), &[good]),
        &["target.csv:1", "no column `plate_fz`"],
    );
    fails_with(
        &dir,
        &with(base("target.csv", "gripper_fy"), &[good]),
        &["--column `gripper_fy`", "plate_fy"],
    );
    fails_with(
        &dir,
        &with(base("notime.csv", "plate_fy"), &[good]),
        &["notime.csv:1", "no `time` column"],
    );
    fails_with(
        &dir,
        &with(base("late.csv", "plate_fy"), &[good]),
        &["late.csv:3", "outside the scene's simulated time"],
    );
    fails_with(
        &dir,
        &with(base("missing.csv", "plate_fy"), &[good]),
        &["missing.csv"],
    );
    fails_with(
        &dir,
        &with(
            base("target.csv", "plate_fy"),
            &["9.yield_stress=4e3:1e3:1e4"],
        ),
        &["no material `9`"],
    );
    fails_with(
        &dir,
        &with(base("target.csv", "plate_fy"), &["dough.yield_stress=4e3"]),
        &["START:MIN:MAX"],
    );
    fails_with(
        &dir,
        &[
            "fit",
            "--scene",
            "squeeze.toml",
            "--column",
            "plate_fy",
            "--param",
            good,
            "--out",
            "o",
        ],
        &["needs --target"],
    );
    // The two modes do not mix (clap's usage error, exit code 2).
    let o = run_in(
        &dir,
        &[
            "fit",
            "--scene",
            "squeeze.toml",
            "--model",
            "yeoh",
            "--target",
            "target.csv",
            "--column",
            "plate_fy",
            "--param",
            good,
            "--out",
            "o",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("cannot be used with"), "{}", stderr(&o));
}
