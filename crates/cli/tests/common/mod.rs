//! Helpers of the end-to-end tests: run the `deform` binary, scratch directories,
//! the example scenes.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `deform` binary under test.
pub fn deform() -> Command {
    Command::new(env!("CARGO_BIN_EXE_deform"))
}

/// Runs `deform args…` in `cwd`.
pub fn run_in(cwd: &Path, args: &[&str]) -> Output {
    deform()
        .current_dir(cwd)
        .args(args)
        .output()
        .expect("deform runs")
}

/// A fresh scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("deform-e2e-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The repository's `scenes/` directory.
pub fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// The text of `scenes/<name>`.
pub fn scene_text(name: &str) -> String {
    std::fs::read_to_string(scenes_dir().join(name)).unwrap()
}

/// Replaces the first `from` (which must occur) by `to`.
pub fn replace(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` not in the scene");
    text.replacen(from, to, 1)
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Standard base64 decoding (the `.vtu` arrays).
pub fn base64_decode(s: &str) -> Vec<u8> {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let s = s.trim().as_bytes();
    assert_eq!(s.len() % 4, 0, "base64 length");
    let mut out = Vec::new();
    for q in s.chunks(4) {
        let pad = q.iter().filter(|&&c| c == b'=').count();
        let mut n = 0u32;
        for &c in &q[..4 - pad] {
            n = (n << 6) | A.iter().position(|&a| a == c).expect("base64 symbol") as u32;
        }
        n <<= 6 * pad as u32;
        out.extend_from_slice(&[(n >> 16) as u8, (n >> 8) as u8, n as u8][..3 - pad]);
    }
    out
}

/// The `f64` values of the array `name` of a `.vtu` file (binary, UInt64 header).
pub fn vtu_f64_array(xml: &str, name: &str) -> Vec<f64> {
    let at = xml
        .find(&format!("Name=\"{name}\""))
        .unwrap_or_else(|| panic!("no array {name}"));
    let start = at + xml[at..].find('>').unwrap() + 1;
    let end = start + xml[start..].find("</DataArray>").unwrap();
    let raw = base64_decode(&xml[start..end]);
    let len = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
    assert_eq!(len, raw.len() - 8, "header of {name}");
    raw[8..]
        .chunks(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// Parsed `series.csv`: header and rows.
pub fn read_series(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "series.csv ends at a line boundary");
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            let r: Vec<f64> = l
                .split(',')
                .map(|c| c.parse().unwrap_or(f64::NAN))
                .collect();
            assert_eq!(r.len(), header.len(), "row width: {l}");
            r
        })
        .collect();
    (header, rows)
}

/// Parsed `summary.json`.
pub fn read_summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The files listed in `frames.pvd`, with their times.
pub fn pvd_frames(dir: &Path) -> Vec<(f64, String)> {
    let pvd = std::fs::read_to_string(dir.join("frames.pvd")).unwrap();
    assert!(pvd.contains("<VTKFile type=\"Collection\"") && pvd.trim_end().ends_with("</VTKFile>"));
    pvd.lines()
        .filter(|l| l.contains("<DataSet"))
        .map(|l| {
            let attr = |a: &str| {
                let k = l.find(&format!("{a}=\"")).unwrap() + a.len() + 2;
                l[k..k + l[k..].find('"').unwrap()].to_string()
            };
            (attr("timestep").parse().unwrap(), attr("file"))
        })
        .collect()
}

/// No temporary files (`.name.tmp-…`) left in `dir`.
pub fn assert_no_temporaries(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            !n.starts_with('.') && !n.contains(".tmp"),
            "temporary file left: {n}"
        );
    }
}
