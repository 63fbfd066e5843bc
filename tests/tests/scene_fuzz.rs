//! The scene parser never panics (issue 6): arbitrary text, and mutations of the
//! example scenes (bytes deleted, inserted, lines duplicated or dropped, numbers
//! replaced by extreme or non-finite values, keys renamed), are fed to
//! `Scene::parse`; every input must give `Ok` or an error with a location (only
//! `SceneError::Io`, which `parse` never returns, has none).
//!
//! Run: `cargo test -p deform-tests --release --test scene_fuzz`
//! (`PROPTEST_CASES=N` for more cases; the cargo-fuzz target is in `fuzz/`,
//! `docs/stability.md`).

use deform_scene::Scene;
use proptest::prelude::*;

const SCENES: [&str; 5] = [
    include_str!("../../scenes/jelly_drop.toml"),
    include_str!("../../scenes/dough_squeeze.toml"),
    include_str!("../../scenes/rubber_band.toml"),
    include_str!("../../scenes/bench_cube_small.toml"),
    include_str!("../../scenes/bench_cube_big.toml"),
];

fn check(text: &str) -> Result<(), TestCaseError> {
    let r = std::panic::catch_unwind(|| Scene::parse(text, "fuzz.toml"));
    match r {
        Err(_) => Err(TestCaseError::fail(format!(
            "Scene::parse panicked on:\n{text}"
        ))),
        Ok(Ok(_)) => Ok(()),
        Ok(Err(e)) => {
            prop_assert!(
                e.location().is_some(),
                "error without a location: {e}\ninput:\n{text}"
            );
            prop_assert!(!e.to_string().is_empty());
            Ok(())
        }
    }
}

/// A mutation of a valid scene.
#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize, usize),
    Insert(usize, String),
    DuplicateLine(usize),
    DropLine(usize),
    Number(usize, String),
    RenameKey(usize, String),
}

fn apply(text: &str, m: &Mutation) -> String {
    let clamp = |i: usize| {
        let mut i = i % (text.len() + 1);
        while !text.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    let lines: Vec<&str> = text.lines().collect();
    match m {
        Mutation::Delete(a, len) => {
            let a = clamp(*a);
            let b = clamp(a + len % 40);
            let b = b.max(a);
            format!("{}{}", &text[..a], &text[b..])
        }
        Mutation::Insert(a, s) => {
            let a = clamp(*a);
            format!("{}{}{}", &text[..a], s, &text[a..])
        }
        Mutation::DuplicateLine(i) => {
            let i = i % lines.len().max(1);
            let mut v = lines.clone();
            if let Some(l) = lines.get(i) {
                v.insert(i, l);
            }
            v.join("\n")
        }
        Mutation::DropLine(i) => {
            let i = i % lines.len().max(1);
            let mut v = lines.clone();
            if i < v.len() {
                v.remove(i);
            }
            v.join("\n")
        }
        Mutation::Number(k, value) => {
            // Replace the k-th numeric token.
            let mut count = 0;
            let mut out = String::new();
            let mut rest = text;
            let n_numbers = text
                .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
                .filter(|t| t.parse::<f64>().is_ok())
                .count()
                .max(1);
            let target = k % n_numbers;
            while !rest.is_empty() {
                let start = rest
                    .find(|c: char| c.is_ascii_digit())
                    .unwrap_or(rest.len());
                out.push_str(&rest[..start]);
                rest = &rest[start..];
                let end = rest
                    .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                    .unwrap_or(rest.len());
                if end == 0 {
                    break;
                }
                if count == target {
                    out.push_str(value);
                } else {
                    out.push_str(&rest[..end]);
                }
                count += 1;
                rest = &rest[end..];
            }
            out.push_str(rest);
            out
        }
        Mutation::RenameKey(i, name) => {
            let i = i % lines.len().max(1);
            let mut v: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            if let Some(l) = v.get_mut(i) {
                if let Some(eq) = l.find('=') {
                    *l = format!("{name} {}", &l[eq..]);
                }
            }
            v.join("\n")
        }
    }
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("1e-320".to_string()),
        Just("18446744073709551616".to_string()),
        Just("-1".to_string()),
        Just("\"text\"".to_string()),
        Just("[1, 2]".to_string()),
        Just("true".to_string()),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        any::<i64>().prop_map(|x| x.to_string()),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::Delete(a, b)),
        (any::<usize>(), "[\\[\\]{}=\",.#\n a-z0-9_-]{1,12}")
            .prop_map(|(a, s)| Mutation::Insert(a, s)),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        any::<usize>().prop_map(Mutation::DropLine),
        (any::<usize>(), number()).prop_map(|(k, v)| Mutation::Number(k, v)),
        (any::<usize>(), "[a-z_]{1,12}").prop_map(|(i, s)| Mutation::RenameKey(i, s)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,400}") {
        check(&text)?;
    }

    #[test]
    fn toml_like_text_never_panics(text in "(\\[\\[?[a-z]{1,10}\\]\\]?\n|[a-z_]{1,12} = (-?[0-9.e]{1,8}|\"[a-z-]{0,10}\"|\\[[0-9., -]{0,20}\\]|true|nan|inf)\n){0,30}") {
        check(&text)?;
    }

    #[test]
    fn mutated_scenes_never_panic(which in 0usize..SCENES.len(), muts in prop::collection::vec(mutation(), 1..5)) {
        let mut text = SCENES[which].to_string();
        for m in &muts {
            text = apply(&text, m);
        }
        check(&text)?;
    }
}

#[test]
fn the_example_scenes_parse() {
    for s in SCENES {
        if let Err(e) = Scene::parse(s, "example.toml") {
            panic!("example scene rejected: {e}");
        }
    }
}
