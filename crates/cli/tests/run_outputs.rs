//! `deform run` end to end: the files it writes, the exact free-fall answer of
//! `docs/reference-cases.md`, a run that goes unstable, Ctrl-C, and the built-in default scene.

mod common;
use common::*;

const FIXED: [&str; 11] = [
    "step",
    "time",
    "dt",
    "kinetic_energy",
    "elastic_energy",
    "momentum_x",
    "momentum_y",
    "momentum_z",
    "com_x",
    "com_y",
    "com_z",
];

/// The small bench cube for `end_time` seconds, frames every `frame_every`, output in `dir/out`.
fn bench_small(
    dir: &std::path::Path,
    end_time: &str,
    frame_every: &str,
    extra: &str,
) -> std::path::PathBuf {
    let text = scene_text("bench_cube_small.toml");
    let text = replace(&text, "end_time = 0.3", &format!("end_time = {end_time}"));
    let text = replace(
        &text,
        "frame_every = 0.01",
        &format!("frame_every = {frame_every}"),
    );
    let text = replace(&text, "dir = \"output/bench_cube_small\"", "dir = \"out\"");
    let p = dir.join("scene.toml");
    std::fs::write(&p, format!("{text}\n{extra}")).unwrap();
    p
}

#[test]
fn free_fall_series_matches_the_exact_discrete_answer() {
    let dir = scratch("freefall");
    // 500 steps; a probe on the top layer and a collider far away (no contact) add
    // their columns.
    let extra = r#"
[[collider]]
name = "shelf"
shape = "box"
min = [0.8, 0.8, 0.8]
max = [0.9, 0.9, 0.9]

[[probe]]
name = "top"
region = { shape = "box", min = [0.4, 0.59, 0.4], max = [0.6, 0.6, 0.6] }
"#;
    bench_small(&dir, "0.05", "0.025", extra);
    let out = run_in(&dir, &["run", "scene.toml", "--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        out.stdout.is_empty() && out.stderr.is_empty(),
        "--quiet prints nothing"
    );
    let o = dir.join("out");

    // series.csv: exact columns, one row per step.
    let (header, rows) = read_series(&o.join("series.csv"));
    let mut expected: Vec<String> = FIXED.iter().map(|s| s.to_string()).collect();
    for s in ["fx", "fy", "fz"] {
        expected.push(format!("shelf_{s}"));
    }
    for s in ["x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz"] {
        expected.push(format!("top_{s}"));
    }
    // MPM: the collider torques (about its reference point) come last.
    for s in ["tx", "ty", "tz"] {
        expected.push(format!("shelf_{s}"));
    }
    assert_eq!(header, expected);
    assert_eq!(rows.len(), 500);

    // Free fall (docs/reference-cases.md): after k steps v_y = −1 − k dt g, mean y = 0.5 − dt (k + g dt k(k+1)/2).
    let (dt, g) = (1e-4, 9.81);
    let mass = 1000.0 * (1.0f64 / 128.0).powi(3) * 17576.0;
    for r in &rows {
        let k = r[0];
        assert_eq!(r[2], dt);
        assert!((r[1] - k * dt).abs() < 1e-12, "time at step {k}");
        let vy = -1.0 - k * dt * g;
        let y = 0.5 - dt * (k + g * dt * k * (k + 1.0) / 2.0);
        assert!(
            (r[6] / mass - vy).abs() < 1e-10,
            "v_y at step {k}: {} vs {vy}",
            r[6] / mass
        );
        assert!(
            (r[9] - y).abs() < 1e-10,
            "com_y at step {k}: {} vs {y}",
            r[9]
        );
        assert!((r[8] - 0.5).abs() < 1e-10 && (r[10] - 0.5).abs() < 1e-10);
        assert!(r[5].abs() < 1e-10 && r[7].abs() < 1e-10);
        // Kinetic energy ½ m v² of the uniform motion.
        assert!((r[3] - 0.5 * mass * vy * vy).abs() < 1e-9 * r[3]);
        // The shelf is never touched: no force, no torque.
        assert_eq!(&r[11..14], &[0.0, 0.0, 0.0]);
        assert_eq!(&r[23..26], &[0.0, 0.0, 0.0]);
        // The top probe (one layer of 26 × 26 particles) falls with the cube: its
        // velocity is the cube's and the force on it is its weight.
        assert!(
            (r[18] - vy).abs() < 1e-9,
            "probe velocity {} vs {vy}",
            r[18]
        );
        let weight = 676.0 * 1000.0 * (1.0f64 / 128.0).powi(3) * g;
        assert!(
            (r[21] + weight).abs() < 1e-6 * weight,
            "probe force {} vs {}",
            r[21],
            -weight
        );
    }
    let last = rows.last().unwrap();
    assert_eq!(last[0], 500.0);
    assert!((last[6] / mass - (-1.4905)).abs() < 1e-10);
    assert!((last[9] - 0.437712975).abs() < 1e-10, "{}", last[9]);

    // Frames: t = 0, 0.025, 0.05, listed in frames.pvd, each a valid .vtu.
    let frames = pvd_frames(&o);
    assert_eq!(frames.len(), 3, "{frames:?}");
    for (i, (t, f)) in frames.iter().enumerate() {
        assert!((t - 0.025 * i as f64).abs() < 1e-9, "{frames:?}");
        let xml = std::fs::read_to_string(o.join(f)).unwrap();
        assert!(xml.starts_with("<?xml") && xml.trim_end().ends_with("</VTKFile>"));
        assert!(
            xml.contains("<VTKFile type=\"UnstructuredGrid\"")
                && xml.contains("NumberOfPoints=\"17576\"")
        );
        for name in [
            "velocity",
            "J",
            "von_mises",
            "plastic_strain",
            "material_id",
            "connectivity",
            "offsets",
            "types",
        ] {
            assert!(
                xml.contains(&format!("Name=\"{name}\"")),
                "{f} lacks {name}"
            );
        }
        let x = vtu_f64_array(&xml, "position");
        assert_eq!(x.len(), 3 * 17576);
        let mean_y = x.iter().skip(1).step_by(3).sum::<f64>() / 17576.0;
        let k = (t / dt).round();
        assert!((mean_y - (0.5 - dt * (k + g * dt * k * (k + 1.0) / 2.0))).abs() < 1e-10);
        let j = vtu_f64_array(&xml, "J");
        assert!(
            j.iter().all(|&j| (j - 1.0).abs() < 1e-9),
            "free fall does not deform"
        );
    }

    // summary.json: the keys, and consistent values.
    let s = read_summary(&o);
    for key in [
        "scene_hash",
        "particles",
        "steps",
        "wall_seconds",
        "ns_per_particle_step",
        "real_time_factor",
        "stop_reason",
        "versions",
        "deform_version",
    ] {
        assert!(s.get(key).is_some(), "summary lacks {key}: {s}");
    }
    assert_eq!(s["particles"], 17576);
    assert_eq!(s["steps"], 500);
    assert_eq!(s["stop_reason"], "completed");
    assert_eq!(s["scene_hash"].as_str().unwrap().len(), 64);
    assert!(s["ns_per_particle_step"].as_f64().unwrap() > 0.0);
    let rtf = s["real_time_factor"].as_f64().unwrap();
    let wall = s["wall_seconds"].as_f64().unwrap();
    assert!((rtf * wall - 0.05).abs() < 1e-9);
    assert_no_temporaries(&o);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_that_goes_unstable_stops_clearly_and_keeps_its_last_good_frame() {
    let dir = scratch("unstable");
    // dt = 1.22e-3 s is below the CFL limit dx / (c + |v|) = 1.240e-3 s at the start
    // (|v| = 1 m/s) but above it once the cube falls faster than 1.207 m/s (step ~18).
    let text = replace(
        &std::fs::read_to_string(bench_small(&dir, "0.3", "0.005", "")).unwrap(),
        "dt = 1e-4",
        "dt = 1.22e-3",
    );
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    let out = run_in(&dir, &["run", "scene.toml"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("exceeds the stable limit"), "{err}");
    assert!(err.contains("run stopped at step"), "{err}");
    let o = dir.join("out");
    let s = read_summary(&o);
    assert_eq!(s["stop_reason"], "unstable", "{s}");
    assert!(s["message"]
        .as_str()
        .unwrap()
        .contains("exceeds the stable limit"));
    let steps = s["steps"].as_u64().unwrap();
    assert!(steps > 1 && steps < 245, "{steps}");
    // Frames up to the failure are there, listed, and readable; the last is finite.
    let frames = pvd_frames(&o);
    assert!(frames.len() >= 3, "{frames:?}");
    for (_, f) in &frames {
        assert!(o.join(f).exists());
    }
    let last = std::fs::read_to_string(o.join(&frames.last().unwrap().1)).unwrap();
    assert!(vtu_f64_array(&last, "position")
        .iter()
        .all(|x| x.is_finite()));
    let (_, rows) = read_series(&o.join("series.csv"));
    assert_eq!(rows.len() as u64, steps);
    assert_no_temporaries(&o);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(unix)]
#[test]
fn ctrl_c_finishes_the_step_writes_frame_and_summary_and_exits_non_zero() {
    let dir = scratch("ctrlc");
    bench_small(&dir, "10.0", "0.001", "");
    let mut child = deform()
        .current_dir(&dir)
        .args(["run", "scene.toml", "--quiet"])
        .spawn()
        .unwrap();
    let o = dir.join("out");
    let t0 = std::time::Instant::now();
    while !o.join("frame_00002.vtu").exists() {
        assert!(t0.elapsed().as_secs() < 120, "no frames written");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let ok = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(1));
    let s = read_summary(&o);
    assert_eq!(s["stop_reason"], "interrupted");
    let steps = s["steps"].as_u64().unwrap();
    // The final frame is the state after the last step.
    let frames = pvd_frames(&o);
    let (t, f) = frames.last().unwrap();
    assert!(
        (t - steps as f64 * 1e-4).abs() < 1e-9,
        "{t} vs {steps} steps"
    );
    assert!(o.join(f).exists());
    let (_, rows) = read_series(&o.join("series.csv"));
    assert_eq!(rows.len() as u64, steps);
    assert_no_temporaries(&o);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn default_scene_runs_without_a_file() {
    let dir = scratch("default");
    let out = run_in(&dir, &["run", "--out", "jelly", "--threads", "2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let o = dir.join("jelly");
    let s = read_summary(&o);
    assert_eq!(s["stop_reason"], "completed");
    assert_eq!(s["threads"], 2);
    assert!((s["simulated_time"].as_f64().unwrap() - 1.0).abs() < 1e-9);
    let (header, rows) = read_series(&o.join("series.csv"));
    assert!(header.iter().any(|h| h == "ground_fy") && header.iter().any(|h| h == "top_vy"));
    // The jelly lands: the ground pushes up, and it ends slower than it fell.
    let fy = header.iter().position(|h| h == "ground_fy").unwrap();
    assert!(rows.iter().any(|r| r[fy] > 0.0));
    assert_eq!(pvd_frames(&o).len(), 51);
    assert_no_temporaries(&o);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn f32_precision_runs_the_same_scene() {
    let dir = scratch("f32");
    let p = bench_small(&dir, "0.01", "0.01", "");
    let text = replace(
        &std::fs::read_to_string(&p).unwrap(),
        "dt = 1e-4",
        "dt = 1e-4\nprecision = \"f32\"",
    );
    std::fs::write(&p, text).unwrap();
    let out = run_in(&dir, &["run", "scene.toml", "--quiet", "--threads", "1"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let o = dir.join("out");
    assert_eq!(read_summary(&o)["precision"], "f32");
    let (_, rows) = read_series(&o.join("series.csv"));
    assert_eq!(rows.len(), 100);
    let mass = 1000.0 * (1.0f64 / 128.0).powi(3) * 17576.0;
    let vy = -1.0 - 100.0 * 1e-4 * 9.81;
    // Single precision: the free-fall answer to f32 round-off.
    assert!(
        (rows[99][6] / mass - vy).abs() < 1e-5 * vy.abs(),
        "{}",
        rows[99][6] / mass
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
