//! `deform fit --model` end to end: a fit of Treloar's data writes `fit.json` with the
//! documented keys and one SVG per mode; each bad input is one located line, exit 2.

mod common;
use common::*;

fn treloar(file: &str) -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/treloar")
        .join(file)
        .to_string_lossy()
        .into_owned()
}

#[test]
fn yeoh_fit_of_treloar_writes_the_report_and_plots() {
    let dir = scratch("fit-yeoh");
    let (u, b, p) = (
        treloar("uniaxial.csv"),
        treloar("biaxial.csv"),
        treloar("planar.csv"),
    );
    let out = run_in(
        &dir,
        &[
            "fit",
            "--model",
            "yeoh",
            "--data",
            &u,
            "--data",
            &b,
            "--data",
            &p,
            "--param",
            "c10=1e5:0:1e7",
            "--param",
            "c20=0",
            "--param",
            "c30=0",
            "--fix",
            "kappa=1e9",
            "--out",
            "res",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(dir.join("res/fit.json")).unwrap();
    let j: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in ["params", "errors", "std_errors", "stable"] {
        assert!(j.get(key).is_some(), "fit.json has no `{key}`: {text}");
    }
    assert!(j["stable"].is_boolean());
    for mode in ["uniaxial", "biaxial", "planar"] {
        let e = &j["errors"][mode];
        assert!(
            e["rms"].as_f64().unwrap() > 0.0 && e["mean_rel"].as_f64().unwrap() < 0.5,
            "{text}"
        );
        assert!(dir.join(format!("res/{mode}.svg")).exists());
    }
    let c10 = j["params"]["c10"].as_f64().unwrap();
    // Treloar's rubber has a shear modulus near 0.4 MPa: C10 ≈ μ/2.
    assert!((1e5..3e5).contains(&c10), "c10 = {c10}");
    assert!(j["std_errors"]["c10"].as_f64().unwrap() > 0.0);
    assert_eq!(j["params"]["kappa"].as_f64().unwrap(), 1e9);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("uniaxial") && table.contains("Drucker"),
        "{table}"
    );
}

fn fails_with(dir: &std::path::Path, args: &[&str], wants: &[&str]) {
    let out = run_in(dir, args);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
    let e = stderr(&out);
    assert_eq!(e.trim().lines().count(), 1, "one line: {e}");
    for w in wants {
        assert!(e.contains(w), "{args:?}: `{w}` not in: {e}");
    }
}

#[test]
fn bad_inputs_are_located_errors_with_exit_code_2() {
    let dir = scratch("fit-bad");
    std::fs::write(dir.join("nocol.csv"), "mode,stretch\nuniaxial,1.5\n").unwrap();
    std::fs::write(
        dir.join("neg.csv"),
        "mode,stretch,nominal_stress\nuniaxial,1.5,1e5\nuniaxial,-0.5,1e5\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("one.csv"),
        "mode,stretch,nominal_stress\nuniaxial,1.5,1e5\n",
    )
    .unwrap();
    let u = treloar("uniaxial.csv");
    let base = |data: &'static str| -> Vec<&'static str> {
        vec![
            "fit",
            "--model",
            "gent",
            "--data",
            data,
            "--fix",
            "kappa=1e9",
            "--out",
            "o",
        ]
    };
    let mut a = base("nocol.csv");
    a.extend(["--param", "mu=3e5", "--param", "jm=80"]);
    fails_with(
        &dir,
        &a,
        &["nocol.csv:1:", "missing column `nominal_stress`"],
    );
    let mut a = base("neg.csv");
    a.extend(["--param", "mu=3e5", "--param", "jm=80"]);
    fails_with(&dir, &a, &["neg.csv:3:2:", "stretch must be > 0"]);
    let mut a = vec![
        "fit",
        "--model",
        "gent",
        "--data",
        &u,
        "--fix",
        "kappa=1e9",
        "--out",
        "o",
    ];
    a.extend(["--param", "mu=3e5", "--param", "jn=80"]);
    fails_with(
        &dir,
        &a,
        &["`jn=80`", "unknown parameter `jn` of model `gent`"],
    );
    // Jm = 10 locks the chains before Treloar's largest uniaxial stretches.
    let mut a = vec![
        "fit",
        "--model",
        "gent",
        "--data",
        &u,
        "--fix",
        "kappa=1e9",
        "--out",
        "o",
    ];
    a.extend(["--param", "mu=3e5", "--param", "jm=10"]);
    fails_with(
        &dir,
        &a,
        &[
            "uniaxial.csv:",
            "cannot evaluate mode `uniaxial` at stretch",
        ],
    );
    let mut a = base("one.csv");
    a.extend(["--param", "mu=3e5", "--param", "jm=80"]);
    fails_with(
        &dir,
        &a,
        &[
            "do not determine",
            "1 data point(s) cannot determine 2 parameters",
        ],
    );
    fails_with(
        &dir,
        &[
            "fit",
            "--model",
            "ogden",
            "--data",
            &u,
            "--fix",
            "kappa=1e9",
            "--fix",
            "alpha1=2",
            "--param",
            "mu1=3e5",
            "--param",
            "alpha2=3",
            "--out",
            "o",
        ],
        &["do not determine `alpha2`"],
    );
    fails_with(
        &dir,
        &[
            "fit", "--model", "gent", "--data", &u, "--param", "mu=3e5", "--weight", "shear=2",
            "--out", "o",
        ],
        &["--weight `shear=2`"],
    );
}
