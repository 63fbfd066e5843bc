//! `deform render` end to end: picture size, every view, colouring by a field, the
//! tools drawn, the contact sheet, the errors; and the tools' surfaces and the
//! `stress`, `F`, `id` arrays that `deform run` writes beside the frames.

mod common;
use common::*;

use std::path::Path;

use deform_core::solver::FrameData;
use deform_scene::output::{tools_vtu_bytes, vtu_bytes, PvdIndex, ToolFrame};
use deform_scene::Field;

/// Decodes a PNG: (width, height, RGB pixels).
fn png(path: &Path) -> (usize, usize, Vec<[u8; 3]>) {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let px = buf[..info.buffer_size()]
        .chunks(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width as usize, info.height as usize, px)
}

/// A synthetic run folder: a thin slab in the xy plane (x ∈ [0, 1], y ∈ [0, 0.5],
/// one layer at z = 0), J = 0.5 on its left half and 1.5 on its right half, the
/// same velocity everywhere; two frames, the second moved by 0.1 in x; with `tool`,
/// a square plate standing beside the slab at x = 1.3 (in the yz plane).
fn synthetic_run(dir: &Path, tool: bool) {
    std::fs::create_dir_all(dir).unwrap();
    let h = 0.025;
    let mut pvd = PvdIndex::default();
    let mut tools_pvd = PvdIndex::default();
    for k in 0..2 {
        let mut f = FrameData::default();
        for i in 0..=40 {
            for j in 0..=20 {
                let x = i as f64 * h + 0.1 * k as f64;
                f.position.push([x, j as f64 * h, 0.0]);
                f.jacobian.push(if i < 20 { 0.5 } else { 1.5 });
                f.velocity.push([0.1, 0.0, 0.0]);
                f.id.push(f.id.len() as u32);
            }
        }
        let name = format!("frame_{k:05}.vtu");
        std::fs::write(
            dir.join(&name),
            vtu_bytes(&f, &[Field::Velocity, Field::J, Field::Id]),
        )
        .unwrap();
        pvd.push(0.1 * k as f64, name);
        if tool {
            let t = ToolFrame {
                vertices: vec![
                    [1.3, 0.0, -0.25],
                    [1.3, 0.5, -0.25],
                    [1.3, 0.5, 0.25],
                    [1.3, 0.0, 0.25],
                ],
                triangles: vec![[0, 1, 2], [0, 2, 3]],
                tool: vec![0, 0],
            };
            let name = format!("tools_{k:05}.vtu");
            std::fs::write(dir.join(&name), tools_vtu_bytes(&t)).unwrap();
            tools_pvd.push(0.1 * k as f64, name);
        }
    }
    pvd.write(&dir.join("frames.pvd")).unwrap();
    if tool {
        tools_pvd.write(&dir.join("tools.pvd")).unwrap();
    }
}

/// Pixels that are neither the white background, nor grey ink or tool, nor the
/// colour bar's column: the particles.
fn particle_pixels(px: &[[u8; 3]], width: usize, plot_right: usize) -> Vec<[u8; 3]> {
    px.iter()
        .enumerate()
        .filter(|(k, c)| {
            let x = k % width;
            let spread = c.iter().max().unwrap() - c.iter().min().unwrap();
            x < plot_right && spread > 40
        })
        .map(|(_, c)| *c)
        .collect()
}

/// Tool-coloured pixels: blue-grey, (r, g, b) close together and darker than white.
fn tool_pixels(px: &[[u8; 3]]) -> usize {
    px.iter()
        .filter(|c| {
            let spread = c.iter().max().unwrap() - c.iter().min().unwrap();
            spread <= 40 && c[2] > c[0] && c[0] < 230 && c[0] > 60
        })
        .count()
}

#[test]
fn pictures_have_the_size_asked_for_in_every_view() {
    let dir = scratch("render-views");
    synthetic_run(&dir.join("run"), true);
    let mut coloured = Vec::new();
    for view in ["xy", "xz", "yz", "iso"] {
        let out = run_in(
            &dir,
            &[
                "render", "run", "--view", view, "--width", "400", "--out", view,
            ],
        );
        assert!(out.status.success(), "{view}: {}", stderr(&out));
        for k in 0..2 {
            let (w, h, _) = png(&dir.join(view).join(format!("frame_{k:05}.png")));
            assert_eq!((w, h), (400, 300), "{view}");
        }
        let (w, h, _) = png(&dir.join(view).join("contact_sheet.png"));
        assert_eq!(
            (w, h),
            (2 * 320, 240 + 16),
            "{view}: two frames side by side"
        );
        let (_, _, px) = png(&dir.join(view).join("frame_00000.png"));
        coloured.push(particle_pixels(&px, 400, 400 - 80).len());
    }
    // The slab lies in the xy plane: seen face-on in xy, edge-on (a line) in xz and
    // yz, at a slant in iso.
    let [xy, xz, yz, iso] = coloured[..] else {
        unreachable!()
    };
    assert!(xy > 3 * xz && xy > 3 * yz, "{coloured:?}");
    assert!(iso > 2 * xz && iso > 2 * yz, "{coloured:?}");
    // The default width is 800 px.
    let out = run_in(&dir, &["render", "run", "--every", "5"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (w, h, _) = png(&dir.join("run/render/frame_00000.png"));
    assert_eq!((w, h), (800, 600));
    // --every 5 of two frames: the first and (always) the last.
    assert!(dir.join("run/render/frame_00001.png").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn particles_take_the_colour_of_their_field_value_and_tools_show() {
    let dir = scratch("render-fields");
    synthetic_run(&dir.join("run"), true);
    synthetic_run(&dir.join("bare"), false);
    let colours = |field: &str, run: &str| {
        let out = run_in(
            &dir,
            &[
                "render", run, "--view", "xy", "--field", field, "--width", "400", "--out", field,
            ],
        );
        assert!(out.status.success(), "{field}: {}", stderr(&out));
        let (_, _, px) = png(&dir.join(field).join("frame_00000.png"));
        (particle_pixels(&px, 400, 320), tool_pixels(&px))
    };
    // J has two values: the particles of the left half are dark (low end of the
    // scale), those of the right half bright (high end).
    let (j, tools) = colours("J", "run");
    let dark = j.iter().filter(|c| c[2] > c[1] && c[1] < 100).count();
    let bright = j.iter().filter(|c| c[1] > 150 && c[0] > 150).count();
    assert!(
        dark > j.len() / 4 && bright > j.len() / 4,
        "{dark} dark, {bright} bright of {}",
        j.len()
    );
    // The plate beside the slab shows (edge-on in xy: a line of tool colour) …
    assert!(tools > 20, "{tools} tool pixels");
    // … and is absent from the run without tools.
    let (_, none) = colours("id", "bare");
    assert!(
        none < tools / 4,
        "{none} tool-coloured pixels without a tool"
    );
    // The velocity is the same everywhere: one colour, mid-scale (viridis teal,
    // green ≈ blue ≫ red; neither end).
    let (v, _) = colours("velocity", "run");
    let mid = v
        .iter()
        .filter(|c| 2 * c[0] < c[1] && (c[1] as i32 - c[2] as i32).abs() < 20)
        .count();
    assert!(mid > v.len() * 95 / 100, "{mid} mid-scale of {}", v.len());
    // Seen face-on, the plate is a filled square in yz.
    let out = run_in(
        &dir,
        &[
            "render", "run", "--view", "yz", "--width", "400", "--out", "yz",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let (_, _, px) = png(&dir.join("yz/frame_00000.png"));
    assert!(tool_pixels(&px) > 10 * tools, "the plate face-on");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_a_clear_error_with_exit_code_2() {
    let dir = scratch("render-errors");
    synthetic_run(&dir.join("run"), false);
    let out = run_in(&dir, &["render", "nowhere"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("nowhere: no such folder"),
        "{}",
        stderr(&out)
    );
    std::fs::create_dir_all(dir.join("empty")).unwrap();
    let out = run_in(&dir, &["render", "empty"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("no frames.pvd"), "{}", stderr(&out));
    let out = run_in(&dir, &["render", "run", "--field", "temperature"]);
    assert_eq!(out.status.code(), Some(2));
    let e = stderr(&out);
    assert!(
        e.contains("unknown field `temperature`") && e.contains("`J`") && e.contains("`velocity`"),
        "{e}"
    );
    let out = run_in(&dir, &["render", "run", "--view", "top"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("top"), "{}", stderr(&out));
    let out = run_in(&dir, &["render", "run", "--every", "0"]);
    assert_eq!(out.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

const SCENE: &str = r#"
[simulation]
solver = "mpm"
end_time = 0.02
dt = 5e-4
gravity = [0.0, -9.81, 0.0]

[mpm]
domain_min = [0.0, 0.0, 0.0]
domain_max = [0.5, 0.5, 0.5]
dx = 0.03125

[[material]]
name = "jelly"
model = "neo-hookean"
density = 1000.0
youngs_modulus = 2e4
poisson_ratio = 0.3

[[body]]
material = "jelly"
shape = "box"
min = [0.2, 0.1, 0.2]
max = [0.3, 0.2, 0.3]

[[collider]]
name = "ground"
shape = "half-space"
point = [0.0, 0.1, 0.0]
normal = [0.0, 1.0, 0.0]

[[collider]]
name = "plate"
shape = "box"
min = [0.15, 0.3, 0.15]
max = [0.35, 0.32, 0.35]
motion = "kinematic"
velocity = [0.0, -1.0, 0.0]

[output]
dir = "out"
frame_every = 0.005
fields = ["stress", "F", "id", "J"]
"#;

#[test]
fn a_run_writes_the_tools_and_the_tensors_and_renders() {
    let dir = scratch("render-run");
    std::fs::write(dir.join("scene.toml"), SCENE).unwrap();
    let out = run_in(&dir, &["run", "scene.toml", "--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let frames = pvd_frames(&dir.join("out"));
    let tools = std::fs::read_to_string(dir.join("out/tools.pvd")).unwrap();
    let entries: Vec<&str> = tools.lines().filter(|l| l.contains("<DataSet")).collect();
    assert_eq!(entries.len(), frames.len(), "one tools entry per frame");
    assert_eq!(frames.len(), 5);
    for (k, ((t, _), e)) in frames.iter().zip(&entries).enumerate() {
        assert!(
            e.contains(&format!("file=\"tools_{k:05}.vtu\""))
                && e.contains(&format!("timestep=\"{t:e}\"")),
            "{e}"
        );
    }
    // The plate moves down at 1 m/s: its top at the time of frame 2 is that time × 1 m/s lower.
    let at = |k: usize| {
        let xml = std::fs::read_to_string(dir.join(format!("out/tools_{k:05}.vtu"))).unwrap();
        let p = vtu_f64_array(&xml, "position");
        p.chunks(3).map(|c| c[1]).fold(f64::NEG_INFINITY, f64::max)
    };
    let t2 = frames[2].0;
    assert!(t2 > 0.009 && t2 < 0.011);
    assert!(
        (at(0) - 0.32).abs() < 1e-12 && (at(2) - (0.32 - t2)).abs() < 1e-12,
        "{} {}",
        at(0),
        at(2)
    );
    // The first frame: at rest, F = I, so no stress; ids 0…n−1.
    let xml = std::fs::read_to_string(dir.join("out/frame_00000.vtu")).unwrap();
    let stress = vtu_f64_array(&xml, "stress");
    let f = vtu_f64_array(&xml, "F");
    let n = vtu_f64_array(&xml, "J").len();
    assert_eq!((stress.len(), f.len()), (9 * n, 9 * n));
    assert!(stress.iter().all(|&s| s == 0.0));
    assert!(f
        .chunks(9)
        .all(|m| m == [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]));
    assert!(xml.contains("Name=\"id\"") && !xml.contains("Name=\"velocity\""));
    // Later frames: the block settles on the ground under its weight, a stress that
    // is no longer zero.
    let xml = std::fs::read_to_string(dir.join("out/frame_00004.vtu")).unwrap();
    assert!(vtu_f64_array(&xml, "stress").iter().any(|&s| s.abs() > 1.0));
    // The pictures of this run.
    let out = run_in(
        &dir,
        &["render", "out", "--field", "stress", "--width", "320"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    for k in 0..5 {
        assert_eq!(
            png(&dir.join(format!("out/render/frame_{k:05}.png"))).0,
            320
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
