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
    std::fs::write(o.join("series.csv"), format!("{series}99999,1,1,1,1,1,1,1,1,1,1")).unwrap();
    let out = run(&["--resume", ck.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(files(&o)["series.csv"] == before["series.csv"]);
    assert_no_temporaries(&o);

    // Another scene's output in the folder (other series columns): refused, untouched.
    let other = String::from("step,time,dt,something_else\n1,0.1,0.1,3\n");
    std::fs::write(o.join("series.csv"), &other).unwrap();
    let out = run(&["--resume", ck.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("columns are not this scene's"), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(o.join("series.csv")).unwrap(), other);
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
    assert_eq!(read_summary(&o)["simulated_time"], 0.15);
    // A physical edit (the stiffness) is refused, naming what may differ.
    let p = dir.join("scene.toml");
    let t = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, replace(&t, "youngs_modulus = 5.0e4", "youngs_modulus = 6.0e4")).unwrap();
    let out = run_in(&dir, &a);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("checkpoint was written for scene"), "{}", stderr(&out));
    std::fs::remove_dir_all(&dir).unwrap();
}
