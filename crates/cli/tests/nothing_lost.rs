//! Issue 13, "nothing lost": a resume continues the output it was started from, a
//! plain run does not overwrite an earlier run's output, interrupts and checkpoints
//! leave whole files only.

mod common;
use common::*;

use std::collections::BTreeMap;
use std::path::Path;

/// The built-in jelly drop shortened to `end_time`, output in `dir/out`.
fn jelly(dir: &Path, end_time: &str) -> std::path::PathBuf {
    let text = scene_text("jelly_drop.toml");
    let text = replace(&text, "end_time = 1.0", &format!("end_time = {end_time}"));
    let text = replace(&text, "dir = \"output/jelly_drop\"", "dir = \"out\"");
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Every file of `dir` by name (summary.json left out: it holds wall-clock times).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "summary.json")
        .map(|n| {
            let b = std::fs::read(dir.join(&n)).unwrap();
            (n, b)
        })
        .collect()
}

fn checkpoints(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = files(dir)
        .into_keys()
        .filter(|n| n.starts_with("checkpoint_"))
        .collect();
    v.sort();
    v
}

#[test]
fn a_resume_into_the_first_runs_folder_continues_its_output() {
    let dir = scratch("resume-same-folder");
    jelly(&dir, "0.25");
    let run = |extra: &[&str]| {
        let mut a = vec![
            "run",
            "scene.toml",
            "--quiet",
            "--threads",
            "2",
            "--checkpoint-every",
            "0.1",
        ];
        a.extend_from_slice(extra);
        run_in(&dir, &a)
    };
    let out = run(&[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let o = dir.join("out");
    let before = files(&o);
    let cks = checkpoints(&o);
    assert_eq!(cks.len(), 2, "{cks:?}");
    // Resume from the first checkpoint into the same (default) folder.
    let ck = o.join(&cks[0]);
    let out = run(&["--resume", ck.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let after = files(&o);
    // Every file — the series from t = 0, the index, every frame before and after the
    // checkpoint, the checkpoints — is what the uninterrupted run wrote, byte for byte.
    assert_eq!(
        before.keys().collect::<Vec<_>>(),
        after.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in &before {
        assert!(after[name] == *bytes, "{name} differs after the resume");
    }
    assert!(before["series.csv"].len() > 1000);
    assert_eq!(read_summary(&o)["stop_reason"], "completed");

    // A folder the first run wrote more into (a later frame and a row past the
    // checkpoint, as a run killed later leaves): the later parts are replaced.
    let series = String::from_utf8(before["series.csv"].clone()).unwrap();
    std::fs::write(
        o.join("series.csv"),
        format!("{series}99999,1,1,1,1,1,1,1,1,1,1"),
    )
    .unwrap();
    let out = run(&["--resume", ck.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(files(&o)["series.csv"] == before["series.csv"]);
    assert_no_temporaries(&o);

    // Another scene's output in the folder (other series columns): refused, untouched.
    let other = String::from("step,time,dt,something_else\n1,0.1,0.1,3\n");
    std::fs::write(o.join("series.csv"), &other).unwrap();
    let out = run(&["--resume", ck.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("columns are not this scene's"),
        "{}",
        stderr(&out)
    );
    assert_eq!(
        std::fs::read_to_string(o.join("series.csv")).unwrap(),
        other
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_plain_run_refuses_a_folder_holding_another_runs_output() {
    let dir = scratch("refuse-overwrite");
    jelly(&dir, "0.02");
    let out = run_in(&dir, &["run", "scene.toml", "--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let o = dir.join("out");
    let before = files(&o);
    let summary = std::fs::read(o.join("summary.json")).unwrap();
    let out = run_in(&dir, &["run", "scene.toml", "--quiet"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(
        e.contains("holds the output of an earlier run") && e.contains("--force"),
        "{e}"
    );
    assert!(files(&o) == before);
    assert_eq!(std::fs::read(o.join("summary.json")).unwrap(), summary);
    // --out to a new folder, or --force, runs.
    let out = run_in(&dir, &["run", "scene.toml", "--quiet", "--out", "new"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = run_in(&dir, &["run", "scene.toml", "--quiet", "--force"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(files(&o).len(), before.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_continues_past_its_end_time_after_harmless_edits() {
    let dir = scratch("continue-past-end");
    // Fixed dt, frames every 0.01 s: a run to 0.1 s continued to 0.15 s writes what a
    // run to 0.15 s writes.
    let edit = |end: &str, extra: &str| {
        let p = jelly(&dir, end);
        let t = std::fs::read_to_string(&p).unwrap();
        let t = replace(&t, "dt = \"auto\"", "dt = 5e-4");
        let t = replace(&t, "frame_every = 0.02", "frame_every = 0.01");
        let t = replace(&t, "[output]", &format!("{extra}[output]"));
        std::fs::write(&p, t).unwrap();
    };
    edit("0.1", "");
    let args = ["run", "scene.toml", "--quiet", "--checkpoint-every", "0.05"];
    let out = run_in(&dir, &args);
    assert!(out.status.success(), "{}", stderr(&out));
    let o = dir.join("out");
    let last = dir.join("out").join(checkpoints(&o).last().unwrap());
    // A later end time and a comment: the checkpoint still fits.
    edit("0.15", "# continued to 0.15 s\n");
    let mut a = args.to_vec();
    a.extend(["--resume", last.to_str().unwrap()]);
    let out = run_in(&dir, &a);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = run_in(&dir, &[&args[..], &["--out", "straight"]].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    let (x, y) = (files(&o), files(&dir.join("straight")));
    assert_eq!(x.keys().collect::<Vec<_>>(), y.keys().collect::<Vec<_>>());
    for (name, bytes) in &x {
        assert!(y[name] == *bytes, "{name} differs from the straight run");
    }
    let t = read_summary(&o)["simulated_time"].as_f64().unwrap();
    assert!((t - 0.15).abs() < 1e-9, "{t}");
    // A physical edit (the stiffness) is refused, naming what may differ.
    let p = dir.join("scene.toml");
    let t = std::fs::read_to_string(&p).unwrap();
    std::fs::write(
        &p,
        replace(&t, "youngs_modulus = 5.0e4", "youngs_modulus = 6.0e4"),
    )
    .unwrap();
    let out = run_in(&dir, &a);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("checkpoint was written for scene"),
        "{}",
        stderr(&out)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Spawns `deform run scene.toml --quiet ARGS` in `dir` and waits for `out/frame_00002.vtu`.
fn spawn_and_wait(dir: &Path, args: &[&str]) -> std::process::Child {
    let child = deform()
        .current_dir(dir)
        .args(["run", "scene.toml", "--quiet"])
        .args(args)
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !dir.join("out").join("frame_00002.vtu").exists() {
        assert!(t0.elapsed().as_secs() < 120, "no frames written");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child
}

fn signal(child: &std::process::Child, sig: &str) {
    let ok = std::process::Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

#[test]
fn sigterm_stops_like_ctrl_c_and_leaves_a_checkpoint_to_resume_from() {
    let dir = scratch("sigterm");
    jelly(&dir, "30.0");
    let mut child = spawn_and_wait(&dir, &["--checkpoint-every", "100"]);
    signal(&child, "-TERM");
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(1), "SIGTERM is handled: {status:?}");
    let o = dir.join("out");
    let s = read_summary(&o);
    assert_eq!(s["stop_reason"], "interrupted");
    let t = s["simulated_time"].as_f64().unwrap();
    // The final frame is the state it stopped in, and a checkpoint of it was written
    // (none was due: one every 100 s).
    assert_eq!(pvd_frames(&o).last().unwrap().0, t);
    let cks = checkpoints(&o);
    assert_eq!(cks.len(), 1, "{cks:?}");
    assert!(
        cks[0].ends_with(&format!("_{t:.6}s.bin")),
        "{cks:?} vs t = {t}"
    );
    assert_no_temporaries(&o);
    // Resuming from it (to an end time a little later) continues the same folder.
    let p = jelly(&dir, &format!("{}", t + 0.01));
    assert!(p.exists());
    let ck = o.join(&cks[0]);
    let out = run_in(
        &dir,
        &[
            "run",
            "scene.toml",
            "--quiet",
            "--resume",
            ck.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let (_, rows) = read_series(&o.join("series.csv"));
    let steps: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert!(
        steps.windows(2).all(|w| w[1] == w[0] + 1.0),
        "rows are continuous"
    );
    assert!((rows.last().unwrap()[1] - (t + 0.01)).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_second_ctrl_c_leaves_whole_files_and_no_temporaries() {
    let dir = scratch("second-ctrl-c");
    jelly(&dir, "30.0");
    // Frames every step: the process is almost always writing when the signals come.
    let p = dir.join("scene.toml");
    let t = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, replace(&t, "frame_every = 0.02", "frame_every = 1e-6")).unwrap();
    for round in 0..5 {
        let _ = std::fs::remove_dir_all(dir.join("out"));
        let mut child = spawn_and_wait(&dir, &["--checkpoint-every", "0.001"]);
        signal(&child, "-INT");
        signal(&child, "-INT");
        let status = child.wait().unwrap();
        assert!(matches!(status.code(), Some(1) | Some(130)), "{status:?}");
        let o = dir.join("out");
        assert_no_temporaries(&o);
        let series = std::fs::read_to_string(o.join("series.csv")).unwrap();
        assert!(
            series.ends_with('\n'),
            "round {round}: a partial series line"
        );
        // The index names only frames that exist.
        for (_, f) in pvd_frames(&o) {
            assert!(
                o.join(&f).exists(),
                "round {round}: {f} indexed but missing"
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_scene_too_big_for_the_ids_or_the_memory_is_refused_before_allocating() {
    let dir = scratch("too-big");
    // dx = 1.5 mm (a grid the scene check accepts), 16 or 12 particles per cell and
    // axis: 9.7e9 particles (beyond u32), 4.1e9 (within u32, about 1260 GiB).
    for (ppc, needle) in [
        ("16", "more than the limit of 4294967295"),
        ("12", "available"),
    ] {
        let p = jelly(&dir, "0.1");
        let t = std::fs::read_to_string(&p).unwrap();
        let t = replace(&t, "dx = 0.0208333333333333", "dx = 0.0015");
        let t = replace(
            &t,
            "particles_per_cell = 2",
            &format!("particles_per_cell = {ppc}"),
        );
        std::fs::write(&p, t).unwrap();
        let t0 = std::time::Instant::now();
        let out = run_in(&dir, &["run", "scene.toml", "--quiet"]);
        let e = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{e}");
        assert!(
            e.contains("particles") && e.contains("memory estimate") && e.contains(needle),
            "{e}"
        );
        assert!(t0.elapsed().as_secs() < 20, "counted, not sampled");
        assert!(!dir.join("out").exists(), "nothing written");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
