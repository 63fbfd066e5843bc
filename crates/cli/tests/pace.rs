//! `deform run --pace`: simulated time kept in step with the wall clock. A run never
//! gets ahead of it (the wall time is at least the simulated time), a run that cannot
//! keep up says so once and records its lag, and without the flag nothing is paced.
//! Only lower bounds on wall time are asserted (a loaded machine may be slower, never
//! faster than the clock).

mod common;

use common::*;

/// The shipped jelly drop made tiny (one particle per cell on a 1/16 m grid): far faster
/// than real time unpaced.
fn tiny_jelly(end_time: &str) -> String {
    let text = replace(
        &scene_text("jelly_drop.toml"),
        "end_time = 1.0           # s",
        &format!("end_time = {end_time}"),
    );
    let text = replace(&text, "dx = 0.0208333333333333  # 1/48 m", "dx = 0.0625");
    replace(&text, "particles_per_cell = 2", "particles_per_cell = 1")
}

#[test]
fn a_paced_run_never_gets_ahead_of_the_wall_clock() {
    let dir = scratch("pace-fast");
    std::fs::write(dir.join("tiny.toml"), tiny_jelly("0.3")).unwrap();
    let o = run_in(
        &dir,
        &["run", "tiny.toml", "--out", "paced", "--pace", "--quiet"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = read_summary(&dir.join("paced"));
    let sim = s["simulated_time"].as_f64().unwrap();
    let wall = s["wall_seconds"].as_f64().unwrap();
    assert!((sim - 0.3).abs() < 1e-9, "{s}");
    assert!(
        wall >= sim,
        "ran ahead of the clock: {wall} s wall for {sim} s: {s}"
    );
    assert!(s["real_time_factor"].as_f64().unwrap() <= 1.0, "{s}");
    // It waited for the clock (the unpaced run is far faster than real time).
    assert!(s["pace"]["slept_s"].as_f64().unwrap() > 0.0, "{s}");
    // Without the flag nothing is paced.
    let o = run_in(&dir, &["run", "tiny.toml", "--out", "free", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = read_summary(&dir.join("free"));
    assert!(s["pace"].is_null(), "{s}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_run_that_falls_behind_says_so_once_and_records_its_lag() {
    let dir = scratch("pace-slow");
    // The shipped jelly (thousands of particles) at dt = 1 µs: no machine steps it in a
    // microsecond, so the run falls behind the clock from the first steps.
    let text = replace(
        &scene_text("jelly_drop.toml"),
        "end_time = 1.0           # s",
        "end_time = 0.0005",
    );
    let text = replace(
        &text,
        "dt = \"auto\"              # CFL-adaptive",
        "dt = 1e-6",
    );
    let text = replace(
        &text,
        "frame_every = 0.02       # s",
        "frame_every = 0.00025",
    );
    std::fs::write(dir.join("slow.toml"), text).unwrap();
    let o = run_in(&dir, &["run", "slow.toml", "--out", "out", "--pace"]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(err.matches("behind real time").count(), 1, "{err}");
    let s = read_summary(&dir.join("out"));
    let pace = &s["pace"];
    assert!(pace["behind_steps"].as_u64().unwrap() > 0, "{s}");
    let lag = pace["max_lag_s"].as_f64().unwrap();
    let wall = s["wall_seconds"].as_f64().unwrap();
    let sim = s["simulated_time"].as_f64().unwrap();
    assert!(lag > 1e-3 && lag <= wall - sim + 1e-9, "{s}");
    assert!(pace["first_behind_time"].as_f64().unwrap() <= sim, "{s}");
    std::fs::remove_dir_all(&dir).unwrap();
}
