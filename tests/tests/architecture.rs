//! The dependency rules of `ARCHITECTURE.md`: every dependency of one workspace crate on
//! another (normal or build) is one of the arrows listed there, and the rules stated
//! beside the list hold (core depends on no workspace crate; a material plugin on core
//! alone; MPM and SPH never on each other, and on the built-in materials only in their
//! tests). Reads `cargo metadata`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// One dependency of a workspace crate on another: (from, to, kind).
type Arrow = (String, String, String);

/// The workspace crates (name → manifest directory relative to the root) and their
/// arrows between each other.
fn workspace() -> (BTreeMap<String, String>, Vec<Arrow>) {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(root())
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let root_dir = m["workspace_root"].as_str().unwrap().to_string();
    let members: BTreeSet<&str> = m["workspace_members"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let packages: Vec<&serde_json::Value> = m["packages"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| members.contains(p["id"].as_str().unwrap()))
        .collect();
    let mut crates = BTreeMap::new();
    for p in &packages {
        let manifest = p["manifest_path"].as_str().unwrap();
        let dir = Path::new(manifest).parent().unwrap();
        let rel = dir.strip_prefix(&root_dir).unwrap_or(dir);
        crates.insert(
            p["name"].as_str().unwrap().to_string(),
            rel.display().to_string(),
        );
    }
    let mut arrows = Vec::new();
    for p in &packages {
        for d in p["dependencies"].as_array().unwrap() {
            let to = d["name"].as_str().unwrap();
            if crates.contains_key(to) {
                let kind = d["kind"].as_str().unwrap_or("normal").to_string();
                arrows.push((
                    p["name"].as_str().unwrap().to_string(),
                    to.to_string(),
                    kind,
                ));
            }
        }
    }
    (crates, arrows)
}

/// The ```arrows block of ARCHITECTURE.md: `from -> to, to` per line (`from` may end
/// in `*`).
fn allowed() -> Vec<(String, BTreeSet<String>)> {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let start = text
        .find("```arrows\n")
        .expect("ARCHITECTURE.md has an arrows block")
        + 10;
    let end = start + text[start..].find("```").unwrap();
    text[start..end]
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (from, to) = l
                .split_once("->")
                .unwrap_or_else(|| panic!("bad line `{l}`"));
            let to = to
                .split(',')
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty())
                .collect();
            (from.trim().to_string(), to)
        })
        .collect()
}

fn matches(pattern: &str, name: &str) -> bool {
    match pattern.strip_suffix('*') {
        Some(prefix) => name.starts_with(prefix),
        None => pattern == name,
    }
}

/// The arrows (and rule breaks) of the workspace that ARCHITECTURE.md does not allow.
fn violations(crates: &BTreeMap<String, String>, arrows: &[Arrow]) -> Vec<String> {
    let list = allowed();
    let mut bad = Vec::new();
    for (from, to, kind) in arrows {
        if kind != "dev" {
            let ok = list
                .iter()
                .any(|(f, tos)| matches(f, from) && tos.contains(to));
            if !ok {
                bad.push(format!(
                    "{from} -> {to} ({kind}) is not an arrow of ARCHITECTURE.md"
                ));
            }
        }
        if from == "deform-core" {
            bad.push(format!(
                "deform-core depends on {to} ({kind}): core depends on no workspace crate"
            ));
        }
        let dir = &crates[from];
        let plugin = (dir.starts_with("plugins/")
            && !["plugins/native", "plugins/testkit"].contains(&dir.as_str()))
            || dir.starts_with("tests/fixtures/plugins/");
        if plugin && to != "deform-core" {
            bad.push(format!(
                "material plugin {from} depends on {to} ({kind}): plugins depend on deform-core alone"
            ));
        }
        let solvers = ["deform-mpm", "deform-sph"];
        if solvers.contains(&from.as_str()) && solvers.contains(&to.as_str()) {
            bad.push(format!(
                "{from} depends on {to} ({kind}): the solvers never depend on each other"
            ));
        }
        if solvers.contains(&from.as_str()) && to == "deform-materials" && kind != "dev" {
            bad.push(format!(
                "{from} depends on {to} ({kind}): the solvers use the built-in laws only in tests"
            ));
        }
    }
    bad
}

#[test]
fn every_dependency_between_workspace_crates_is_an_allowed_arrow() {
    let (crates, arrows) = workspace();
    // The workspace really was read: the crates and a few known arrows are there.
    for c in [
        "deform-core",
        "deform-scene",
        "deform-mpm",
        "deform-sph",
        "mooney-rivlin",
    ] {
        assert!(crates.contains_key(c), "{c} missing from {crates:?}");
    }
    assert!(arrows
        .iter()
        .any(|(f, t, k)| f == "deform-cli" && t == "deform-scene" && k == "normal"));
    let bad = violations(&crates, &arrows);
    assert!(
        bad.is_empty(),
        "dependency rules broken:\n{}",
        bad.join("\n")
    );
}

/// The check is not vacuous: each kind of wrong arrow is caught.
#[test]
fn planted_wrong_arrows_are_caught() {
    let (crates, arrows) = workspace();
    for (from, to, kind, words) in [
        (
            "deform-mpm",
            "deform-sph",
            "normal",
            "never depend on each other",
        ),
        (
            "deform-core",
            "deform-scene",
            "dev",
            "core depends on no workspace crate",
        ),
        (
            "mooney-rivlin",
            "deform-scene",
            "normal",
            "plugins depend on deform-core alone",
        ),
        (
            "deform-scene",
            "deform-mpm",
            "normal",
            "not an arrow of ARCHITECTURE.md",
        ),
        (
            "deform-fit",
            "deform-sph",
            "normal",
            "not an arrow of ARCHITECTURE.md",
        ),
        (
            "deform-mpm",
            "deform-materials",
            "normal",
            "the solvers use the built-in laws only in tests",
        ),
        (
            "deform-sph",
            "deform-materials",
            "build",
            "the solvers use the built-in laws only in tests",
        ),
    ] {
        let mut planted = arrows.clone();
        planted.push((from.into(), to.into(), kind.into()));
        let bad = violations(&crates, &planted);
        assert!(
            bad.iter().any(|b| b.contains(from) && b.contains(words)),
            "{from} -> {to} ({kind}) not caught: {bad:?}"
        );
    }
}
