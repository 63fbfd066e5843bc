//! Mesh tools from a scene file (issue 7), end to end: `deform check` and `deform run`
//! accept `scenes/gripper_pinch_dough_mesh.toml` (fingers from an OBJ and an STL); the
//! run's wrenches equal those of the primitive-box fingers of
//! `scenes/gripper_pinch_dough.toml` through the first contact; a bad mesh is a
//! located error with exit code 2.

mod common;
use common::*;

use std::path::Path;

/// `scenes/<name>` shortened to `end_time`, output in `dir/out`, with the mesh files
/// copied to `dir/meshes` (so the relative `file` paths resolve there).
fn short_copy(dir: &Path, name: &str, end_time: &str) -> std::path::PathBuf {
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    for f in ["finger.obj", "finger_mm.stl"] {
        std::fs::copy(
            scenes_dir().join("meshes").join(f),
            dir.join("meshes").join(f),
        )
        .unwrap();
    }
    let text = scene_text(name);
    let text = replace(&text, "end_time = 0.39", &format!("end_time = {end_time}"));
    let text = replace(
        &text,
        "frame_every = 0.005",
        "frame_every = 0.01\ndir = \"out\"",
    );
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Every column of `a` equals `b`'s to 1e-9 of the column's largest magnitude, plus
/// 1e-12 (SI) for columns that are round-off noise throughout (e.g. a momentum that is
/// zero by symmetry): a sampled field and an exact box agree to round-off on flat faces.
fn same_series(header: &[String], a: &[Vec<f64>], b: &[Vec<f64>]) {
    for (c, name) in header.iter().enumerate() {
        let scale = b.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
        for (ra, rb) in a.iter().zip(b) {
            assert!(
                (ra[c] - rb[c]).abs() <= 1e-9 * scale + 1e-12,
                "{name}: mesh {} vs box {} at step {}",
                ra[c],
                rb[c],
                rb[0]
            );
        }
    }
}

#[test]
fn the_mesh_gripper_scene_checks_and_runs_like_the_box_gripper() {
    let root = scenes_dir().join("..");
    let out = run_in(&root, &["check", "scenes/gripper_pinch_dough_mesh.toml"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        text.contains("collider left_finger: mesh") && text.contains("finger_mm.stl"),
        "{text}"
    );

    // Through t = 21 ms the fingers have closed 10.5 mm and touch the ball from 14 ms.
    // (Not 20 ms: there the right finger's contact face, x = 0.102 m, lies exactly on
    // a grid node plane, 34 dx, and whether those nodes count as inside (φ ≤ 0) is
    // decided by round-off, differently for the exact box and the sampled field.)
    let mesh_dir = scratch("mesh-gripper");
    let box_dir = scratch("box-gripper");
    let m = short_copy(&mesh_dir, "gripper_pinch_dough_mesh.toml", "0.021");
    let b = short_copy(&box_dir, "gripper_pinch_dough.toml", "0.021");
    for (dir, scene) in [(&mesh_dir, &m), (&box_dir, &b)] {
        let out = run_in(
            dir,
            &["run", scene.to_str().unwrap(), "--threads", "2", "--quiet"],
        );
        assert!(out.status.success(), "{}", stderr(&out));
        assert_eq!(read_summary(&dir.join("out"))["stop_reason"], "completed");
    }
    let (hm, rm) = read_series(&mesh_dir.join("out/series.csv"));
    let (hb, rb) = read_series(&box_dir.join("out/series.csv"));
    assert_eq!(hm, hb);
    assert_eq!(rm.len(), rb.len());
    let col = hm.iter().position(|h| h == "left_finger_fx").unwrap();
    let grip = rb.last().unwrap()[col];
    assert!(grip.abs() > 0.1, "no contact by the end: {grip} N");
    // The boxes' distance fields are exact on their faces and the sticky fingers use
    // only the sign of φ: the same nodes are constrained, the same numbers come out.
    same_series(&hm, &rm, &rb);
}

#[test]
fn a_bad_mesh_is_a_located_error_with_exit_code_2() {
    let dir = scratch("mesh-errors");
    let text = scene_text("gripper_pinch_dough_mesh.toml");
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::write(
        dir.join("meshes/finger_mm.stl"),
        "solid x\n  facet normal 0 0 1\n",
    )
    .unwrap();
    std::fs::copy(
        scenes_dir().join("meshes/finger.obj"),
        dir.join("meshes/finger.obj"),
    )
    .unwrap();
    let cases = [
        (
            replace(&text, "meshes/finger.obj", "meshes/missing.obj"),
            "\"meshes/missing.obj\"",
            "collider `left_finger`: ",
        ),
        (
            text.clone(),
            "\"meshes/finger_mm.stl\"",
            "truncated ASCII STL",
        ),
        (
            replace(
                &text,
                "file = \"meshes/finger.obj\"",
                "file = \"meshes/finger.obj\"\nsdf_spacing = 1e-6",
            ),
            "1e-6",
            "at most 16777216 nodes",
        ),
    ];
    for (t, at, needle) in cases {
        std::fs::write(dir.join("bad.toml"), &t).unwrap();
        let off = t.find(at).unwrap();
        let line = t[..off].matches('\n').count() + 1;
        let col = off - t[..off].rfind('\n').map_or(0, |i| i + 1) + 1;
        for cmd in ["check", "run"] {
            let out = run_in(
                &dir,
                &[cmd, "bad.toml", "--quiet"][..if cmd == "run" { 3 } else { 2 }],
            );
            let err = stderr(&out);
            assert_eq!(out.status.code(), Some(2), "{cmd}: {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{err}");
            assert!(
                err.starts_with(&format!("error: bad.toml:{line}:{col}: ")) && err.contains(needle),
                "{cmd}: expected bad.toml:{line}:{col} and `{needle}`, got {err}"
            );
        }
    }
}

#[test]
fn the_sph_solver_takes_mesh_colliders_too() {
    // An SPH block (E = 1e4 Pa) dropped 3 mm onto a plate, once a box collider, once
    // the same plate as an OBJ mesh: the block lands (the plate pushes up, the centre
    // of mass ends between the plate's top and its start) and both runs give the same
    // numbers (the field is exact on the top face, where the projection contact acts).
    let dir = scratch("sph-mesh");
    let m = deform_core::collider::TriangleMesh::cuboid([0.05, 0.005, 0.05]);
    let mut obj = String::new();
    for v in &m.vertices {
        obj += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    for t in &m.triangles {
        obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(dir.join("plate.obj"), obj).unwrap();
    let scene = |plate: &str, out: &str| {
        format!(
            r#"
[simulation]
solver = "sph"
end_time = 0.1
dt = 1e-4
gravity = [0.0, -9.81, 0.0]

[[material]]
name = "jelly"
model = "neo-hookean"
youngs_modulus = 1.0e4
poisson_ratio = 0.3
density = 1000.0

[[body]]
material = "jelly"
shape = "box"
min = [0.03, 0.0131, 0.03]
max = [0.07, 0.0531, 0.07]

[sph]
spacing = 0.01
damping = 20.0

[[collider]]
name = "plate"
{plate}
boundary = "sticky"

[output]
dir = "{out}"
frame_every = 0.05
"#
        )
    };
    let with_box = scene(
        "shape = \"box\"\nmin = [0.0, 0.0, 0.0]\nmax = [0.1, 0.01, 0.1]",
        "box",
    );
    let with_mesh = scene(
        "shape = \"mesh\"\nfile = \"plate.obj\"\nposition = [0.05, 0.005, 0.05]",
        "mesh",
    );
    std::fs::write(dir.join("box.toml"), with_box).unwrap();
    std::fs::write(dir.join("mesh.toml"), with_mesh).unwrap();
    let check = run_in(&dir, &["check", "mesh.toml"]);
    assert!(check.status.success(), "{}", stderr(&check));
    for s in ["box.toml", "mesh.toml"] {
        let out = run_in(&dir, &["run", s, "--quiet"]);
        assert!(out.status.success(), "{s}: {}", stderr(&out));
    }
    let (h, rm) = read_series(&dir.join("mesh/series.csv"));
    let (_, rb) = read_series(&dir.join("box/series.csv"));
    assert_eq!(rm.len(), rb.len());
    let fy = h.iter().position(|c| c == "plate_fy").unwrap();
    let com_y = h.iter().position(|c| c == "com_y").unwrap();
    let last = rm.last().unwrap();
    eprintln!(
        "mesh plate: F_y = {} N, com_y = {} m",
        last[fy], last[com_y]
    );
    // Landed: the plate pushes up and the block rests above its top face.
    assert!(rm.iter().any(|r| r[fy] > 0.0), "no contact force");
    assert!(last[com_y] > 0.01 && last[com_y] < 0.0331 + 1e-9);
    same_series(&h, &rm, &rb);
}

#[test]
fn a_mesh_gripper_run_resumes_from_a_checkpoint_byte_for_byte() {
    // The checkpoint stores each mesh field's digest; the resumed run rebuilds the
    // fields from the scene, checks them and continues exactly.
    let dir = scratch("mesh-resume");
    let scene = short_copy(&dir, "gripper_pinch_dough_mesh.toml", "0.021");
    let s = scene.to_str().unwrap();
    let out = run_in(
        &dir,
        &[
            "run",
            s,
            "--quiet",
            "--threads",
            "2",
            "--checkpoint-every",
            "0.01",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    // The first checkpoint (at the first step end ≥ 0.01 s).
    let mut cks: Vec<_> = std::fs::read_dir(dir.join("out"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "bin"))
        .collect();
    cks.sort();
    assert_eq!(cks.len(), 2, "{cks:?}");
    let ck = cks[0].clone();
    let resumed = dir.join("resumed");
    let out = run_in(
        &dir,
        &[
            "run",
            s,
            "--quiet",
            "--threads",
            "1",
            "--out",
            resumed.to_str().unwrap(),
            "--resume",
            ck.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let a = std::fs::read_to_string(dir.join("out/series.csv")).unwrap();
    let b = std::fs::read_to_string(resumed.join("series.csv")).unwrap();
    let (a, b): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    let first: usize = b[1].split(',').next().unwrap().parse().unwrap();
    assert!(first > 1 && b.len() > 10);
    assert_eq!(&a[first..], &b[1..], "series rows differ after the resume");

    // The same scene text with a different mesh file: the scene hash matches, the
    // field's digest does not, and the checkpoint is refused.
    let stl = dir.join("meshes/finger_mm.stl");
    let edited = std::fs::read_to_string(&stl)
        .unwrap()
        .replace(" 35\n", " 34\n");
    std::fs::write(&stl, edited).unwrap();
    let out = run_in(
        &dir,
        &[
            "run",
            s,
            "--quiet",
            "--out",
            "refused",
            "--resume",
            ck.to_str().unwrap(),
        ],
    );
    let err = stderr(&out);
    assert_ne!(
        out.status.code(),
        Some(0),
        "a checkpoint of another mesh was accepted"
    );
    assert!(err.contains("mesh of collider `right_finger`"), "{err}");
}
