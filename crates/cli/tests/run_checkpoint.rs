//! `deform run --checkpoint-every` / `--resume` and `realtime = true`, end to end
//! (issue 7): a resumed run writes the same series rows, frames and later checkpoints
//! as the run that never stopped, byte for byte; the real-time mode steps at the CFL
//! limit whatever the scene's `dt` says and reports `real_time_factor`.

mod common;
use common::*;

use std::path::Path;

/// The built-in jelly drop (auto dt, a ground collider with friction, a probe, a
/// spinning body) shortened to `end_time`, output in `dir/out`.
fn jelly(dir: &Path, end_time: &str, extra_sim: &str) -> std::path::PathBuf {
    let text = scene_text("jelly_drop.toml");
    let text = replace(&text, "end_time = 1.0", &format!("end_time = {end_time}"));
    let text = replace(&text, "cfl = 0.5", &format!("cfl = 0.5\n{extra_sim}"));
    let text = replace(&text, "dir = \"output/jelly_drop\"", "dir = \"out\"");
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn series_lines(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("series.csv"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

fn checkpoints(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("checkpoint_") && n.ends_with(".bin"))
        .collect();
    v.sort();
    v
}

#[test]
fn resumed_run_writes_the_same_outputs_byte_for_byte() {
    let dir = scratch("resume");
    jelly(&dir, "0.36", "");
    // The uninterrupted run, with a checkpoint every 0.1 s of simulated time. The cube
    // reaches the ground at t ≈ 0.28 s, after the first checkpoints: the resumed part
    // has contact, friction and a collider wrench.
    let out = run_in(
        &dir,
        &[
            "run",
            "scene.toml",
            "--quiet",
            "--threads",
            "2",
            "--checkpoint-every",
            "0.1",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let full = dir.join("out");
    let cks = checkpoints(&full);
    assert_eq!(cks.len(), 3, "{cks:?}");
    // Resume from the first one into another directory, on 1 thread (results do not
    // depend on the thread count), writing checkpoints again.
    let resumed = dir.join("resumed");
    let ck = full.join(&cks[0]);
    let out = run_in(
        &dir,
        &[
            "run",
            "scene.toml",
            "--quiet",
            "--threads",
            "1",
            "--out",
            resumed.to_str().unwrap(),
            "--resume",
            ck.to_str().unwrap(),
            "--checkpoint-every",
            "0.1",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));

    // series.csv: same header; the resumed rows are exactly the uninterrupted run's
    // rows after the checkpoint (step numbers included).
    let a = series_lines(&full);
    let b = series_lines(&resumed);
    assert_eq!(a[0], b[0]);
    assert!(a[0].contains("ground_fx,ground_fy,ground_fz,top_x"));
    assert!(a[0].ends_with("top_fz,ground_tx,ground_ty,ground_tz"));
    assert!(b.len() > 100, "{} rows", b.len());
    let first_step: usize = b[1].split(',').next().unwrap().parse().unwrap();
    assert!(first_step > 1);
    assert_eq!(
        &a[first_step..],
        &b[1..],
        "series rows differ after the resume"
    );
    // The collider is in contact in the resumed part.
    let fy = a[0].split(',').position(|h| h == "ground_fy").unwrap();
    assert!(b[1..]
        .iter()
        .any(|l| l.split(',').nth(fy).unwrap().parse::<f64>().unwrap() > 0.0));

    // The torque columns: the ground's torque about its reference point (0, 0.1, 0) is
    // that of its normal force F_y acting at the contact centroid (x_c, 0.1, z_c):
    // τ_x = −z_c F_y, τ_z = x_c F_y (friction acts at r_y ≈ 0). The centroid lies under
    // the cube (within its half-width 0.1 m of the centre of mass, row by row) and,
    // averaged over the contact with weight F_y, under the centre of mass.
    let h: Vec<&str> = a[0].split(',').collect();
    let c = |n: &str| h.iter().position(|x| *x == n).unwrap();
    let (mut n, mut sf, mut sx, mut sz, mut tx, mut tz) = (0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for l in &a[1..] {
        let r: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let f = r[c("ground_fy")];
        if f > 100.0 {
            n += 1;
            let (xc, zc) = (r[c("ground_tz")] / f, -r[c("ground_tx")] / f);
            assert!((xc - r[c("com_x")]).abs() < 0.1, "{l}");
            assert!((zc - r[c("com_z")]).abs() < 0.1, "{l}");
            sf += f;
            sx += f * r[c("com_x")];
            sz += f * r[c("com_z")];
            tx += r[c("ground_tx")];
            tz += r[c("ground_tz")];
        }
    }
    assert!(n > 10, "{n} contact rows");
    assert!(
        (tz / sf - sx / sf).abs() < 0.01,
        "{} vs {}",
        tz / sf,
        sx / sf
    );
    assert!(
        (-tx / sf - sz / sf).abs() < 0.01,
        "{} vs {}",
        -tx / sf,
        sz / sf
    );

    // Frames: the resumed run starts with the checkpoint's state; every later frame is
    // written at the same time as one of the uninterrupted run and equals it.
    let fa = pvd_frames(&full);
    let fb = pvd_frames(&resumed);
    assert!(fb.len() >= 10, "{fb:?}");
    for (t, f) in &fb[1..] {
        let (_, g) = fa
            .iter()
            .find(|(s, _)| s == t)
            .unwrap_or_else(|| panic!("no frame at t = {t} in the uninterrupted run"));
        assert_eq!(
            std::fs::read(resumed.join(f)).unwrap(),
            std::fs::read(full.join(g)).unwrap(),
            "frame at t = {t}"
        );
    }
    assert_eq!(fa.last().unwrap().0, fb.last().unwrap().0);
    // The later checkpoints are the same files.
    let ckb = checkpoints(&resumed);
    assert_eq!(ckb, cks[1..].to_vec());
    for c in &ckb {
        assert_eq!(
            std::fs::read(resumed.join(c)).unwrap(),
            std::fs::read(full.join(c)).unwrap(),
            "{c}"
        );
    }
    let sa = read_summary(&full);
    let sb = read_summary(&resumed);
    assert_eq!(sa["simulated_time"], sb["simulated_time"]);
    assert_eq!(sb["stop_reason"], "completed");
    assert_eq!(
        sa["steps"].as_u64().unwrap(),
        first_step as u64 - 1 + sb["steps"].as_u64().unwrap()
    );
    assert_no_temporaries(&resumed);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn resume_refuses_a_checkpoint_of_another_scene() {
    let dir = scratch("resume-other");
    jelly(&dir, "0.05", "");
    let out = run_in(
        &dir,
        &["run", "scene.toml", "--quiet", "--checkpoint-every", "0.02"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let ck = dir.join("out").join(&checkpoints(&dir.join("out"))[0]);
    // Same scene with another stiffness: another physics hash (another end time would
    // be accepted: `nothing_lost.rs`).
    let p = jelly(&dir, "0.05", "");
    let t = std::fs::read_to_string(&p).unwrap();
    std::fs::write(
        &p,
        replace(&t, "youngs_modulus = 5.0e4", "youngs_modulus = 6.0e4"),
    )
    .unwrap();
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
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("checkpoint was written for scene"),
        "{}",
        stderr(&out)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn realtime_mode_steps_at_the_cfl_limit_and_reports_the_factor() {
    let dir = scratch("realtime");
    // A fixed dt far above the limit: the real-time mode ignores it.
    let p = jelly(&dir, "0.1", "realtime = true");
    let text = replace(
        &std::fs::read_to_string(&p).unwrap(),
        "dt = \"auto\"",
        "dt = 0.01",
    );
    std::fs::write(&p, text).unwrap();
    let out = run_in(&dir, &["run", "scene.toml", "--threads", "2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("× real time")
            || String::from_utf8_lossy(&out.stdout).contains("× real time")
    );
    let o = dir.join("out");
    let s = read_summary(&o);
    assert_eq!(s["stop_reason"], "completed");
    let sim_t = s["simulated_time"].as_f64().unwrap();
    let wall = s["wall_seconds"].as_f64().unwrap();
    let rtf = s["real_time_factor"].as_f64().unwrap();
    assert!((sim_t - 0.1).abs() < 1e-12, "{sim_t}");
    assert!(
        rtf > 0.0 && (rtf - sim_t / wall).abs() <= 1e-12 * rtf,
        "{rtf}"
    );

    // The first step is exactly the CFL limit 0.5 dx / (c + |v|max) at t = 0: the
    // jelly (E = 5e4 Pa, ν = 0.3, ρ = 1000) at rest has c = sqrt((λ + 2μ)/ρ), and
    // |v|max is the fastest lattice particle of the spinning cube.
    let (e, nu, rho) = (5.0e4f64, 0.3f64, 1000.0f64);
    let c = (e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu)) / rho).sqrt();
    let dx = 0.0208333333333333f64;
    let h = dx / 2.0;
    let (lo, hi) = ([0.4, 0.45, 0.4], [0.6, 0.65, 0.6]);
    let mut xs = Vec::new();
    for d in 0..3 {
        let i0 = (lo[d] / h - 0.5f64).ceil() as i64;
        let i1 = (hi[d] / h - 0.5f64).floor() as i64;
        xs.push(
            (i0..=i1)
                .map(|i| (i as f64 + 0.5) * h)
                .collect::<Vec<f64>>(),
        );
    }
    let n = (xs[0].len() * xs[1].len() * xs[2].len()) as f64;
    // The rotation is about the shape's reference point, the box centre.
    let centre = [0.5, 0.55, 0.5];
    let w = [1.0, 0.0, 2.0];
    let mut vmax = 0.0f64;
    for &x in &xs[0] {
        for &y in &xs[1] {
            for &z in &xs[2] {
                let r = [x - centre[0], y - centre[1], z - centre[2]];
                let v = [
                    w[1] * r[2] - w[2] * r[1],
                    -1.0 + w[2] * r[0] - w[0] * r[2],
                    w[0] * r[1] - w[1] * r[0],
                ];
                vmax = vmax.max((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
            }
        }
    }
    assert_eq!(s["particles"].as_f64().unwrap(), n);
    let (header, rows) = read_series(&o.join("series.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (dt_c, t_c) = (col("dt"), col("time"));
    let expect = 0.5 * dx / (c + vmax);
    assert!(
        (rows[0][dt_c] - expect).abs() <= 1e-9 * expect,
        "first dt {} vs the CFL limit {expect}",
        rows[0][dt_c]
    );
    // Every step is adaptive (below the rest-state limit, which it can only tighten),
    // the last one shortened to land on the end time.
    for r in &rows[..rows.len() - 1] {
        assert!(
            r[dt_c] <= 0.5 * dx / c && r[dt_c] > 0.2 * dx / c,
            "{}",
            r[dt_c]
        );
    }
    assert!(rows.windows(2).any(|p| p[0][dt_c] != p[1][dt_c]));
    assert!((rows.last().unwrap()[t_c] - 0.1).abs() < 1e-12);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--checkpoint-every` writes one checkpoint per interval, also when the step's time
/// lands a hair below the multiple (100 steps of 1e-4 s sum to 0.009999999999999995 s):
/// 300 fixed steps with a checkpoint every 0.01 s give exactly the checkpoints after
/// steps 100, 200 and 300 (it used to write one after step 101 too).
#[test]
fn one_checkpoint_per_interval_when_the_time_lands_just_below_it() {
    let dir = scratch("checkpoint-every");
    let p = jelly(&dir, "0.03", "");
    let text = replace(
        &std::fs::read_to_string(&p).unwrap(),
        "dt = \"auto\"",
        "dt = 1e-4",
    );
    std::fs::write(&p, text).unwrap();
    let out = run_in(
        &dir,
        &["run", "scene.toml", "--quiet", "--checkpoint-every", "0.01"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let names = checkpoints(&dir.join("out"));
    let steps: Vec<&str> = names
        .iter()
        .map(|n| {
            n.trim_start_matches("checkpoint_")
                .split('_')
                .next()
                .unwrap()
        })
        .collect();
    assert_eq!(steps.len(), 3, "{names:?}");
    assert!(
        steps
            .iter()
            .map(|s| s.trim_start_matches('0'))
            .eq(["100", "200", "300"]),
        "{names:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The explicit SPH solver checkpoints too (`crates/sph/src/checkpoint.rs`): the 8-node
/// bar resumed from its first checkpoint writes the rows of the run that never stopped,
/// byte for byte; `--checkpoint-every` with an implicit SPH integrator is refused before
/// anything runs.
#[test]
fn an_sph_run_resumes_byte_for_byte_and_an_implicit_one_is_refused() {
    let dir = scratch("resume-sph");
    let text = replace(
        &scene_text("seed_bar_8.toml"),
        "end_time = 0.5",
        "end_time = 0.3",
    );
    std::fs::write(dir.join("bar.toml"), &text).unwrap();
    let out = run_in(
        &dir,
        &[
            "run",
            "bar.toml",
            "--quiet",
            "--out",
            "full",
            "--checkpoint-every",
            "0.1",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let cks = checkpoints(&dir.join("full"));
    assert_eq!(cks.len(), 3, "{cks:?}");
    let ck = dir.join("full").join(&cks[0]);
    let out = run_in(
        &dir,
        &[
            "run",
            "bar.toml",
            "--quiet",
            "--out",
            "resumed",
            "--resume",
            ck.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let (full, resumed) = (
        series_lines(&dir.join("full")),
        series_lines(&dir.join("resumed")),
    );
    assert_eq!(full.len(), 3001, "header and 3000 steps");
    // The resumed run's rows are those after the checkpoint (step 1000), equal to the
    // full run's to the byte.
    assert!(resumed.len() > 1000 && resumed.len() < full.len());
    assert_eq!(resumed[0], full[0]);
    let tail = &full[full.len() - (resumed.len() - 1)..];
    assert!(tail == &resumed[1..], "the resumed rows differ");
    assert!(resumed[1].starts_with("1001,"), "{}", resumed[1]);
    // An implicit integrator: refused up front, exit 2, no output.
    let implicit = replace(
        &text,
        "integrator = \"symplectic-euler\"",
        "integrator = \"backward-euler\"",
    );
    std::fs::write(dir.join("implicit.toml"), implicit).unwrap();
    let out = run_in(
        &dir,
        &[
            "run",
            "implicit.toml",
            "--quiet",
            "--out",
            "implicit",
            "--checkpoint-every",
            "0.1",
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("cannot write checkpoints (an implicit SPH integrator"),
        "{}",
        stderr(&out)
    );
    assert!(!dir.join("implicit/series.csv").exists());
}
