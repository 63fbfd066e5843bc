//! A rubber band four cells thick stretched towards λ = 3 by two pegs: the resolution
//! rule (`docs/mpm.md`, "Resolution rule") says where MPM's default resolution tears it,
//! and the run agrees on both sides of it; `deform check` warns, naming the body.

mod common;

use std::path::Path;

use common::*;

/// Tube 6 mm across on a 1.5 mm grid (4 cells), major radius 12 mm, 2 particles per
/// cell (5128 particles); pegs of radius 3 mm move apart at 0.4 m/s each for 0.12 s, which
/// would take the loop to λ ≈ 3.
const BAND: &str = r#"
[simulation]
solver = "mpm"
end_time = 0.09
dt = "auto"
gravity = [0.0, 0.0, 0.0]

[mpm]
domain_min = [0.0, 0.0, 0.0]
domain_max = [0.14, 0.03, 0.045]
dx = 0.0015

[[material]]
name = "rubber"
model = "neo-hookean"
youngs_modulus = 3e4
poisson_ratio = 0.45
density = 930

[[body]]
material = "rubber"
shape = "torus"
center = [0.07, 0.015, 0.0225]
major_radius = 0.012
minor_radius = 0.003
expected_stretch = 3

[[collider]]
name = "left_peg"
shape = "cylinder"
center = [0.066, 0.015, 0.0225]
radius = 0.003
length = 0.02
boundary = "separate"
motion = "keyframes"
keyframes = [{ time = 0.0 }, { time = 0.12, position = [0.0175, 0.015, 0.0225] }]

[[collider]]
name = "right_peg"
shape = "cylinder"
center = [0.074, 0.015, 0.0225]
radius = 0.003
length = 0.02
boundary = "separate"
motion = "keyframes"
keyframes = [{ time = 0.0 }, { time = 0.12, position = [0.1225, 0.015, 0.0225] }]

[output]
frame_every = 0.0025
fields = ["J"]
"#;

/// The band's material loop length over its rest length at each frame: the particles
/// binned by their rest angle about the torus axis (48 bins), the polygon through the
/// bins' centroids.
fn loop_stretch(out: &Path) -> Vec<(f64, f64)> {
    const BINS: usize = 48;
    let frames = pvd_frames(out);
    let read = |f: &str| vtu_f64_array(&std::fs::read_to_string(out.join(f)).unwrap(), "position");
    let x0 = read(&frames[0].1);
    let bin: Vec<usize> = x0
        .chunks(3)
        .map(|p| {
            let a = (p[2] - 0.0225).atan2(p[0] - 0.07) + std::f64::consts::PI;
            ((a / std::f64::consts::TAU * BINS as f64) as usize) % BINS
        })
        .collect();
    let length = |x: &[f64]| {
        let mut c = [[0.0f64; 4]; BINS];
        for (p, &b) in x.chunks(3).zip(&bin) {
            c[b][0] += 1.0;
            for d in 0..3 {
                c[b][1 + d] += p[d];
            }
        }
        let m: Vec<[f64; 3]> = c
            .iter()
            .map(|c| [c[1] / c[0], c[2] / c[0], c[3] / c[0]])
            .collect();
        (0..BINS)
            .map(|i| {
                let (a, b) = (m[i], m[(i + 1) % BINS]);
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
            })
            .sum::<f64>()
    };
    let l0 = length(&x0);
    frames
        .iter()
        .map(|(t, f)| (*t, length(&read(f)) / l0))
        .collect()
}

#[test]
fn the_rule_says_where_the_default_resolution_tears_a_band_four_cells_thick() {
    let dir = scratch("band-rule");
    std::fs::write(dir.join("band.toml"), BAND).unwrap();
    let rule = deform_mpm::resolution::stretch_limit(2);

    // deform check: the body named, with what it holds and what would hold λ = 3.
    let o = run_in(&dir, &["check", "band.toml"]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        text.contains("4.0 cells across its thinnest part (0.006 m), 2 particles per cell: holds stretches below 2 in one piece"),
        "{text}"
    );
    let warning = text
        .lines()
        .find(|l| l.starts_with("warning: body 1 (material `rubber`) is expected to stretch to 3"))
        .unwrap_or_else(|| panic!("no warning in {text}"));
    assert!(
        warning.contains("particles_per_cell >= 4") && warning.contains("solver = \"sph\""),
        "{warning}"
    );
    // Within what the resolution holds: no warning.
    let within = replace(BAND, "expected_stretch = 3", "expected_stretch = 1.9");
    std::fs::write(dir.join("within.toml"), within).unwrap();
    let o = run_in(&dir, &["check", "within.toml"]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(!text.contains("warning: body 1"), "{text}");

    // The run: the outer fibre of the band at the pegs (a 6 mm tube round 3 mm pegs)
    // reaches the rule's stretch within a frame of the split the watch sees: whole below
    // it, torn at it, long before the loop reaches λ = 3.
    let o = run_in(&dir, &["run", "band.toml", "--out", "out", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = read_summary(&dir.join("out"));
    let t_split = s["first_split_time"]
        .as_f64()
        .expect("the default resolution tears");
    let outer: Vec<(f64, f64)> = loop_stretch(&dir.join("out"))
        .into_iter()
        .map(|(t, l)| (t, deform_mpm::resolution::wrapped_stretch(l, 0.006, 0.003)))
        .collect();
    let k = outer
        .iter()
        .position(|(t, _)| (t - t_split).abs() < 1e-9)
        .expect("the split is at a frame");
    assert!(
        outer[..k].iter().all(|(_, l)| *l < 1.25 * rule),
        "whole far beyond the rule: {outer:?}"
    );
    let (before, at) = (outer[k - 1].1, outer[k].1);
    assert!(
        before >= 0.9 * rule,
        "torn at an outer stretch of {before:.3}, well below the rule's {rule}"
    );
    assert!(at < 3.0, "{outer:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The remedy, on the same band four cells thick: five particles per cell in the loop's
/// plane (two along the torus axis, across which the band only contracts) and the
/// particle tool contact. The band reaches a loop stretch of 3 (outer fibre about 4.5 at
/// the pegs, below the rule's 5) and stays in one piece at every frame; the watch is
/// quiet. With the grid contact the same particles tear at the pegs at a loop stretch
/// of about 1.8 (`docs/mpm.md`, "Resolution rule"): the pegs cut through the band.
#[test]
fn five_particles_per_cell_in_plane_and_the_particle_contact_hold_a_band_at_stretch_3() {
    let dir = scratch("band-remedy");
    let text = replace(
        BAND,
        "dx = 0.0015\n",
        "dx = 0.0015\ntool_contact = \"particle\"\n",
    );
    let text = replace(
        &text,
        "expected_stretch = 3\n",
        "particles_per_cell = [5, 2, 5]\n",
    );
    // The pegs travel 2 mm further (to 0.125 s), so the loop passes λ = 3.
    let text = replace(&text, "end_time = 0.09", "end_time = 0.125");
    let text = replace(&text, "frame_every = 0.0025", "frame_every = 0.005");
    let text = replace(
        &text,
        "{ time = 0.12, position = [0.0175, 0.015, 0.0225] }",
        "{ time = 0.125, position = [0.0155, 0.015, 0.0225] }",
    );
    let text = replace(
        &text,
        "{ time = 0.12, position = [0.1225, 0.015, 0.0225] }",
        "{ time = 0.125, position = [0.1245, 0.015, 0.0225] }",
    );
    std::fs::write(dir.join("band.toml"), text).unwrap();
    let o = run_in(&dir, &["run", "band.toml", "--out", "out", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = read_summary(&dir.join("out"));
    assert_eq!(s["pieces"], 1, "{s}");
    assert!(s["first_split_time"].is_null(), "{s}");
    let stretch = loop_stretch(&dir.join("out"));
    let last = stretch.last().unwrap().1;
    assert!(last >= 3.0, "the loop reached only {last:.3}: {stretch:?}");
    // Never shorter than the frame before while the pegs pull (a tear would let it
    // spring back).
    for w in stretch.windows(2) {
        assert!(w[1].1 > w[0].1 - 1e-3, "the loop shortened: {stretch:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
