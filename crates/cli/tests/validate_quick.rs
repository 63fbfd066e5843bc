//! CI runs `deform validate --quick` on the built binary (issue 6): every row of the
//! quick table must pass, and the files must be written.

use std::process::Command;

#[test]
fn validate_quick_passes_and_writes_its_files() {
    let out = std::env::temp_dir().join(format!("deform-validate-quick-{}", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_deform"))
        .args(["validate", "--quick", "--out"])
        .arg(&out)
        .output()
        .expect("run deform");
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success(),
        "deform validate --quick failed:\n{stdout}\n{stderr}"
    );
    assert!(stdout.contains("| free-fall | mpm |"), "{stdout}");
    assert!(stdout.contains("| bar-wave | mpm |"), "{stdout}");
    assert!(stdout.contains("| conservation | mpm |"), "{stdout}");
    assert!(stdout.contains("| compression-10% | mpm |"), "{stdout}");
    assert!(stdout.contains("| homogeneous-stretch | mpm |"), "{stdout}");
    assert!(!stdout.contains("FAIL"), "{stdout}");
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("validation.json")).expect("validation.json"),
    )
    .expect("valid JSON");
    let rows = json["results"].as_array().expect("results");
    assert!(rows.len() >= 10, "{json}");
    assert!(rows.iter().all(|r| r["pass"] == true), "{json}");
    for f in [
        "validation.md",
        "free_fall.svg",
        "bar_wave.svg",
        "bar_wave_convergence.svg",
    ] {
        let text = std::fs::read_to_string(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(!text.is_empty(), "{f} is empty");
    }
    let _ = std::fs::remove_dir_all(&out);
}
