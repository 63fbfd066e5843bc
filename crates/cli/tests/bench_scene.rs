//! `deform bench --scene`: the run-time-vs-error front of a scene, end to end on a
//! short, coarse pinch (the shipped `gripper_pinch_dough.toml` with `--end-time` and
//! coarse `--dx`), its bad flags, and the realtime scenes it produced.

mod common;
use common::*;

use deform_cli::front_error::{error, Measure, Series};

fn front_points(out: &std::path::Path) -> Vec<serde_json::Value> {
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("front.json")).unwrap()).unwrap();
    j["points"].as_array().unwrap().clone()
}

/// The short coarse pinch: 0.06 s (closing, hold, the start of the lift), dx 6, 8 and
/// 12 mm at CFL 0.5 in f64 APIC against a 4 mm reference at CFL 0.25. A few seconds.
fn coarse_pinch(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let scene = scenes_dir().join("gripper_pinch_dough.toml");
    let mut args = vec![
        "bench",
        "--scene",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--dx",
        "0.006,0.008,0.012",
        "--cfl",
        "0.5",
        "--precision",
        "f64",
        "--transfer",
        "apic",
        "--end-time",
        "0.06",
        "--threads",
        "2",
    ];
    args.extend_from_slice(extra);
    deform().args(&args).output().unwrap()
}

#[test]
fn the_pinch_error_grows_with_dx_and_is_zero_against_itself() {
    let dir = scratch("bench-pinch");
    let out = dir.join("front");
    let o = coarse_pinch(&out, &["--reference-dx", "0.004"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("grip-force error"), "{stdout}");
    let points = front_points(&out);
    assert_eq!(points.len(), 3);
    let errors: Vec<f64> = points
        .iter()
        .map(|p| p["error"]["error"].as_f64().unwrap())
        .collect();
    let dxs: Vec<f64> = points.iter().map(|p| p["dx_m"].as_f64().unwrap()).collect();
    assert_eq!(dxs, [0.006, 0.008, 0.012]);
    assert!(
        errors[0] > 0.0 && errors[0] < errors[1] && errors[1] < errors[2],
        "the error grows with dx: {errors:?}"
    );
    // Each point lifted the dough (the lift height is reported) and the files are there.
    for p in &points {
        assert!(p["error"]["lift"].as_f64().unwrap() > 0.0, "{p}");
        assert!(p["real_time_factor"].as_f64().unwrap() > 0.0, "{p}");
    }
    for f in ["front.md", "front.csv", "front.svg", "reference/series.csv"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let svg = std::fs::read_to_string(out.join("front.svg")).unwrap();
    assert!(svg.contains("Pareto-optimal"), "the front is marked");
    let csv = std::fs::read_to_string(out.join("front.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    // Every point's series against itself, and the reference's: exactly zero.
    let m = Measure::Grip {
        fingers: vec![
            ("left_finger".into(), [1.0, 0.0, 0.0]),
            ("right_finger".into(), [-1.0, 0.0, 0.0]),
        ],
        window: (0.0, 0.06),
        up: [0.0, 1.0, 0.0],
    };
    for p in &points {
        let s = Series::read(
            &out.join("runs")
                .join(p["label"].as_str().unwrap())
                .join("series.csv"),
        )
        .unwrap();
        assert_eq!(error(&m, &s, &s).unwrap().error, 0.0);
    }
    // The frames are deleted after each run (series and summary kept).
    let run0 = out.join("runs").join(points[0]["label"].as_str().unwrap());
    assert!(!run0.join("frame_00000.vtu").exists());
    assert!(run0.join("summary.json").exists() && run0.join("scene.toml").exists());
    // The point's scene file is a valid scene that `deform check` accepts.
    let c = deform()
        .arg("check")
        .arg(run0.join("scene.toml"))
        .output()
        .unwrap();
    assert!(c.status.success(), "{}", stderr(&c));

    // The reference reused from the first sweep gives the same errors (the runs are
    // deterministic), without running it again.
    // (With --floor-window, front.md also scores the reference's own moving average.)
    let out2 = dir.join("front2");
    let o = coarse_pinch(
        &out2,
        &[
            "--reference",
            out.to_str().unwrap(),
            "--floor-window",
            "0.01",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out2.join("front.md")).unwrap();
    assert!(
        md.contains("its own 10.0 ms centred moving average scores 0."),
        "{md}"
    );
    assert!(
        !out2.join("reference").exists(),
        "the reference was not rerun"
    );
    let again: Vec<f64> = front_points(&out2)
        .iter()
        .map(|p| p["error"]["error"].as_f64().unwrap())
        .collect();
    assert_eq!(again, errors);
}

/// `deform bench --scene … <args>` in `dir`: exit 2 and one line containing `needle`.
fn rejected(dir: &std::path::Path, args: &[&str], needle: &str) {
    let o = run_in(dir, args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "exit code for {args:?}: {err}");
    assert!(err.contains(needle), "`{needle}` not in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_flags_and_scenes_are_located_with_exit_2() {
    let dir = scratch("bench-bad");
    let pinch = scenes_dir().join("gripper_pinch_dough.toml");
    let p = pinch.to_str().unwrap();
    rejected(&dir, &["bench", "--scene", p, "--dx", "-0.004"], "--dx");
    rejected(&dir, &["bench", "--scene", p, "--dx", "abc"], "--dx");
    rejected(
        &dir,
        &["bench", "--scene", p, "--cfl", "1.5"],
        "(0, 1], got 1.5",
    );
    rejected(
        &dir,
        &["bench", "--scene", p, "--precision", "f16"],
        "--precision",
    );
    // A dx too coarse for the domain: the scene's own error, named by the flags.
    rejected(
        &dir,
        &[
            "bench",
            "--scene",
            p,
            "--dx",
            "0.05",
            "--cfl",
            "0.5",
            "--precision",
            "f64",
            "--transfer",
            "apic",
        ],
        "--dx 0.05 --cfl 0.5 --precision f64 --transfer apic: ",
    );
    rejected(
        &dir,
        &["bench", "--scene", p, "--tools", "thumb"],
        "--tools thumb",
    );
    rejected(
        &dir,
        &[
            "bench",
            "--scene",
            p,
            "--reference",
            dir.join("nothing").to_str().unwrap(),
        ],
        "--reference",
    );
    rejected(
        &dir,
        &["bench", "--dx", "0.004"],
        "--dx belongs to the scene sweep",
    );
    rejected(&dir, &["bench", "--scene", "missing.toml"], "missing.toml");
    // A broken scene file: file:line:column.
    std::fs::write(
        dir.join("bad.toml"),
        scene_text("gripper_pinch_dough.toml").replacen("dx = 0.003", "dx = \"fine\"", 1),
    )
    .unwrap();
    let (l, _) = {
        let t = std::fs::read_to_string(dir.join("bad.toml")).unwrap();
        let off = t.find("dx = \"fine\"").unwrap();
        (t[..off].matches('\n').count() + 1, 0)
    };
    rejected(
        &dir,
        &["bench", "--scene", "bad.toml"],
        &format!("bad.toml:{l}:"),
    );
    // An SPH scene has no dx to sweep.
    rejected(
        &dir,
        &[
            "bench",
            "--scene",
            scenes_dir().join("seed_bar_8.toml").to_str().unwrap(),
        ],
        "needs an MPM scene",
    );
    // Nothing written by an earlier sweep is lost: without --force the folder is kept.
    let out = dir.join("earlier");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("front.json"), "{\"kept\": true}").unwrap();
    rejected(
        &dir,
        &["bench", "--scene", p, "--out", out.to_str().unwrap()],
        "pass --force",
    );
    assert_eq!(
        std::fs::read_to_string(out.join("front.json")).unwrap(),
        "{\"kept\": true}"
    );
}

#[test]
fn the_realtime_scenes_parse() {
    for name in [
        "gripper_pinch_dough_realtime.toml",
        "rolling_pin_realtime.toml",
        "band_on_pegs_realtime.toml",
    ] {
        let path = scenes_dir().join(name);
        assert!(path.exists(), "{name} is shipped");
        let o = deform().arg("check").arg(&path).output().unwrap();
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let so = String::from_utf8_lossy(&o.stdout);
        assert!(!so.contains("warning:"), "{name}: {so}");
    }
}
