//! The numerical-fracture watch of `deform run`: a planted tear (a rubber band only two
//! cells thick, stretched by two pegs) is reported on the terminal with its time and
//! count and recorded in `summary.json`; `must_stay_whole = true` makes it an error; a
//! shipped scene that stays whole is left alone.

mod common;

use std::path::Path;

use common::*;

/// A band of tube diameter 6 mm on a 3 mm grid (two cells across), major radius 12 mm,
/// pulled by two pegs of radius 3 mm moving apart at 0.4 m/s each: too coarse on
/// purpose (`docs/mpm.md`, "Resolution rule"). 632 particles.
const PLANTED: &str = r#"
[simulation]
solver = "mpm"
end_time = 0.07
dt = "auto"
gravity = [0.0, 0.0, 0.0]

[mpm]
domain_min = [0.0, 0.0, 0.0]
domain_max = [0.14, 0.04, 0.06]
dx = 0.003

[[material]]
name = "rubber"
model = "neo-hookean"
youngs_modulus = 3e4
poisson_ratio = 0.45
density = 930

[[body]]
material = "rubber"
shape = "torus"
center = [0.07, 0.02, 0.03]
axis = [0.0, 1.0, 0.0]
major_radius = 0.012
minor_radius = 0.003

[[collider]]
name = "left_peg"
shape = "cylinder"
center = [0.066, 0.02, 0.03]
radius = 0.003
length = 0.02
boundary = "separate"
motion = "keyframes"
keyframes = [{ time = 0.0 }, { time = 0.12, position = [0.0175, 0.02, 0.03] }]

[[collider]]
name = "right_peg"
shape = "cylinder"
center = [0.074, 0.02, 0.03]
radius = 0.003
length = 0.02
boundary = "separate"
motion = "keyframes"
keyframes = [{ time = 0.0 }, { time = 0.12, position = [0.1225, 0.02, 0.03] }]

[output]
frame_every = 0.005
"#;

/// Connected pieces of the points joined below `r`, by brute force (an independent
/// count for the watch's hashed one).
fn pieces(x: &[f64], r: f64) -> usize {
    let n = x.len() / 3;
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut count = n;
    for i in 0..n {
        for j in i + 1..n {
            let d2: f64 = (0..3).map(|d| (x[3 * i + d] - x[3 * j + d]).powi(2)).sum();
            if d2 < r * r {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                if a != b {
                    parent[a] = b;
                    count -= 1;
                }
            }
        }
    }
    count
}

fn frame_pieces(out: &Path, file: &str, r: f64) -> usize {
    let xml = std::fs::read_to_string(out.join(file)).unwrap();
    pieces(&vtu_f64_array(&xml, "position"), r)
}

#[test]
fn a_planted_tear_is_reported_with_its_time_and_count() {
    let dir = scratch("watch-planted");
    std::fs::write(dir.join("band.toml"), PLANTED).unwrap();
    let o = run_in(
        &dir,
        &["run", "band.toml", "--out", "out", "--threads", "1"],
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let s = read_summary(&dir.join("out"));
    assert_eq!(s["stop_reason"], "completed", "{s}");
    let pieces_max = s["pieces"].as_u64().expect("pieces recorded");
    let t_split = s["first_split_time"].as_f64().expect("a split time");
    assert!(pieces_max >= 2, "{s}");
    // The terminal says it, once per new count, with the time.
    let line = err
        .lines()
        .find(|l| l.starts_with("numerical fracture: material `rubber` (body 1) is in "))
        .unwrap_or_else(|| panic!("no fracture line in {err}"));
    assert!(
        line.contains(&format!("at t = {t_split:.6} s (1 at t = 0)")),
        "{line}"
    );
    // An independent count on the frames: one piece before the split, more at it.
    let frames = pvd_frames(&dir.join("out"));
    let k = frames
        .iter()
        .position(|(t, _)| (t - t_split).abs() < 1e-9)
        .expect("the split is at a frame time");
    assert!(
        k >= 2,
        "the band starts whole for a while: split at frame {k}"
    );
    assert_eq!(frame_pieces(&dir.join("out"), &frames[0].1, 0.003), 1);
    assert_eq!(frame_pieces(&dir.join("out"), &frames[k - 1].1, 0.003), 1);
    assert!(frame_pieces(&dir.join("out"), &frames[k].1, 0.003) >= 2);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn must_stay_whole_turns_a_split_into_an_error() {
    let dir = scratch("watch-strict");
    let text = replace(
        PLANTED,
        "gravity = [0.0, 0.0, 0.0]",
        "gravity = [0.0, 0.0, 0.0]\nmust_stay_whole = true",
    );
    std::fs::write(dir.join("band.toml"), text).unwrap();
    let o = run_in(&dir, &["run", "band.toml", "--out", "out", "--quiet"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("numerical fracture: material `rubber` (body 1) is in")
            && err.contains("must_stay_whole = true"),
        "{err}"
    );
    let s = read_summary(&dir.join("out"));
    assert_eq!(s["stop_reason"], "numerical_fracture", "{s}");
    let t_split = s["first_split_time"].as_f64().unwrap();
    assert_eq!(s["simulated_time"].as_f64().unwrap(), t_split, "{s}");
    assert!(s["message"].as_str().unwrap().contains("must_stay_whole"));
    // A value that is not a boolean is a located input error.
    let bad = replace(PLANTED, "gravity = [0.0, 0.0, 0.0]", "must_stay_whole = 1");
    std::fs::write(dir.join("bad.toml"), bad).unwrap();
    let o = run_in(&dir, &["check", "bad.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("bad.toml:6:19"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A viscoelastic law without plasticity cannot part a body (its Maxwell branches relax
/// stress), so the planted tear made of it is still caught; with plasticity it may neck
/// and part, and nothing is watched.
#[test]
fn a_viscoelastic_band_is_watched_and_a_plastic_one_is_not() {
    let dir = scratch("watch-viscoelastic");
    let visco = replace(
        &replace(
            PLANTED,
            "gravity = [0.0, 0.0, 0.0]",
            "gravity = [0.0, 0.0, 0.0]\nmust_stay_whole = true",
        ),
        "model = \"neo-hookean\"",
        "model = \"viscoelastic\"\ng1 = 0.2\ntau1 = 0.01",
    );
    std::fs::write(dir.join("visco.toml"), &visco).unwrap();
    let o = run_in(&dir, &["run", "visco.toml", "--out", "visco", "--quiet"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let s = read_summary(&dir.join("visco"));
    assert_eq!(s["stop_reason"], "numerical_fracture", "{s}");
    let plastic = replace(
        &visco,
        "tau1 = 0.01",
        "tau1 = 0.01\nplasticity = \"von-mises\"\nyield_stress = 1e3",
    );
    std::fs::write(dir.join("plastic.toml"), plastic).unwrap();
    let o = run_in(
        &dir,
        &["run", "plastic.toml", "--out", "plastic", "--quiet"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = read_summary(&dir.join("plastic"));
    assert!(s["pieces"].is_null(), "{s}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_shipped_jelly_stays_whole_and_the_watch_stays_quiet() {
    let dir = scratch("watch-jelly");
    let o = run_in(
        &dir,
        &[
            "run",
            scenes_dir().join("jelly_drop.toml").to_str().unwrap(),
            "--out",
            "out",
        ],
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("numerical fracture"), "{err}");
    let s = read_summary(&dir.join("out"));
    assert_eq!(s["pieces"], 1, "{s}");
    assert!(s["first_split_time"].is_null(), "{s}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every shipped MPM scene, run to its end with `must_stay_whole = true`: none of their
/// elastic bodies splits. Long (all of them, several minutes on 2 cores).
#[test]
#[ignore = "runs every shipped MPM scene to its end (minutes)"]
fn every_shipped_mpm_scene_stays_whole() {
    let dir = scratch("watch-shipped");
    for e in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        if !text.contains("solver = \"mpm\"") {
            continue;
        }
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let strict = text.replacen("[simulation]", "[simulation]\nmust_stay_whole = true", 1);
        let copy = scenes_dir().join(format!(".watch-{name}"));
        std::fs::write(&copy, &strict).unwrap();
        let out = dir.join(&name);
        let o = run_in(
            &dir,
            &[
                "run",
                copy.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--quiet",
            ],
        );
        std::fs::remove_file(&copy).unwrap();
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let s = read_summary(&out);
        assert!(s["first_split_time"].is_null(), "{name}: {s}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
