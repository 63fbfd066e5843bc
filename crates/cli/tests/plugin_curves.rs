//! `deform curves --plugin LIB` end to end, through the real `deform` binary of this
//! package (`CARGO_BIN_EXE_deform`) and the Mooney–Rivlin plugin built as a cdylib by
//! the plugin testkit (in its own target directory, never under this build's feet).

use std::process::Command;

use deform_plugin_testkit::{cdylib, workspace_root};

/// `deform curves --plugin LIB` evaluates the law through the loaded library (it
/// replaces the statically linked copy) and must print exactly the statically linked
/// curves; a path that is not a plugin is one clear line and exit code 2.
#[test]
fn curves_through_the_dynamic_plugin_equal_the_static_ones() {
    let bin = env!("CARGO_BIN_EXE_deform");
    let args = [
        "curves",
        "--material",
        "mooney-rivlin",
        "--param",
        "c10=40",
        "--param",
        "c01=10",
        "--param",
        "kappa=900",
        "--mode",
        "uniaxial",
        "--stretch",
        "0.5:2.5:0.05",
    ];
    let run = |extra: &[&str]| {
        Command::new(bin)
            .args(args)
            .args(extra)
            .output()
            .expect("run deform")
    };
    let linked = run(&[]);
    assert!(
        linked.status.success(),
        "{}",
        String::from_utf8_lossy(&linked.stderr)
    );
    let lib = cdylib("mooney-rivlin");
    let dynamic = run(&["--plugin", lib.to_str().expect("utf-8 path")]);
    assert!(
        dynamic.status.success(),
        "{}",
        String::from_utf8_lossy(&dynamic.stderr)
    );
    let csv = String::from_utf8_lossy(&linked.stdout);
    assert!(csv.starts_with("stretch,mooney-rivlin\n"), "{csv}");
    assert_eq!(csv.lines().count(), 42, "{csv}");
    assert_eq!(linked.stdout, dynamic.stdout);

    let not_lib = workspace_root().join("tests/fixtures/not-a-library.so");
    let bad = run(&["--plugin", not_lib.to_str().expect("utf-8 path")]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("not-a-library.so"), "{err}");
}
