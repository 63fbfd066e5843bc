//! `docs/tutorial.md` stays true: its scene passes `deform check`, the ball it drops
//! lands on the table (its force turns on after about 0.09 s of fall), and the
//! mistake the tutorial shows is the located error it quotes.

mod common;
use common::*;

/// The first ```toml block of the tutorial.
fn tutorial_scene() -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/tutorial.md");
    let text = std::fs::read_to_string(path).unwrap();
    let start = text.find("```toml\n").expect("the tutorial has a scene") + 8;
    let end = start + text[start..].find("```").unwrap();
    text[start..end].to_string()
}

#[test]
fn the_tutorial_scene_checks_and_its_ball_lands_on_the_table() {
    let dir = scratch("tutorial");
    let scene = tutorial_scene();
    std::fs::write(dir.join("ball.toml"), &scene).unwrap();
    let out = run_in(&dir, &["check", "ball.toml"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("4224 particles"));
    // The first 0.12 s: the fall (0.09 s) and the landing.
    let short = replace(&scene, "end_time = 0.6 ", "end_time = 0.12");
    std::fs::write(dir.join("short.toml"), short).unwrap();
    let out = run_in(&dir, &["run", "short.toml", "--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (h, rows) = read_series(&dir.join("out/ball/series.csv"));
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (t, fy) = (col("time"), col("table_fy"));
    let landing = rows
        .iter()
        .find(|r| r[fy] > 0.0)
        .map(|r| r[t])
        .expect("the ball never touched the table");
    // Free fall of the 0.05 m gap from rest: √(2 · 0.05 / 9.81) = 0.101 s, less the
    // grid's reach (the contact acts within about a cell of the surface).
    assert!((0.07..0.11).contains(&landing), "landed at {landing} s");
    assert!(rows.last().unwrap()[fy] > 1.0, "the table carries the ball");
    // The mistake of section 3.
    let bad = replace(&scene, "youngs_modulus = 2.0e4", "youngs_modulus = -2.0e4");
    std::fs::write(dir.join("ball.toml"), bad).unwrap();
    let out = run_in(&dir, &["check", "ball.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains(
            "ball.toml:17:1: material `jelly`: parameter `youngs_modulus` = -20000 is out of range"
        ),
        "{}",
        stderr(&out)
    );
}
