use super::*;
use crate::material::{MaterialError, MaterialInfo, ParamSpec, Params};

const GOOD: &str = r#"
[simulation]
solver = "mpm"
end_time = 0.3
dt = 1e-4
gravity = [0.0, -9.81, 0.0]

[mpm]
domain_min = [0.0, 0.0, 0.0]
domain_max = [1.0, 1.0, 1.0]
dx = 0.015625

[[material]]
name = "jelly"
model = "toy"
stiffness = 1e5
density = 1000

[[body]]
material = "jelly"
shape = "box"
min = [0.4, 0.4, 0.4]
max = [0.6, 0.6, 0.6]
particles_per_cell = 2
velocity = [0.0, -1.0, 0.0]

[[collider]]
name = "plate"
shape = "box"
min = [0.3, 0.8, 0.3]
max = [0.7, 0.85, 0.7]
motion = "kinematic"
velocity = [0.0, -0.1, 0.0]
boundary = "slip"
friction = 0.3

[[probe]]
name = "top"
region = { shape = "box", min = [0.4, 0.55, 0.4], max = [0.6, 0.6, 0.6] }

[output]
frame_every = 0.01
series_every = 2
"#;

/// Parses `text`, expecting an error whose location is `line:col` and whose message
/// contains every one of `needles`.
fn err_at(text: &str, line: usize, col: usize, needles: &[&str]) -> SceneError {
    let e = Scene::parse(text, "s.toml").expect_err("scene should be rejected");
    let loc = e.location().expect("located");
    assert_eq!(
        (loc.line, loc.column),
        (line, col),
        "wrong location for: {e}"
    );
    let msg = e.to_string();
    assert!(msg.starts_with(&format!("s.toml:{line}:{col}: ")), "{msg}");
    for n in needles {
        assert!(msg.contains(n), "`{n}` not in: {msg}");
    }
    e
}

/// (line, column) of the first occurrence of `pat` in `text`, 1-based.
fn pos(text: &str, pat: &str) -> (usize, usize) {
    let off = text
        .find(pat)
        .unwrap_or_else(|| panic!("`{pat}` not in text"));
    let l = Location::from_offset("", text, off);
    (l.line, l.column)
}

fn replace(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` not in text");
    text.replacen(from, to, 1)
}

/// A registry with one model `toy` taking a positive `stiffness`.
fn toy_registry() -> crate::material::MaterialRegistry {
    struct Toy;
    impl Material<f64> for Toy {
        fn energy_density(&self, _f: &crate::Mat3<f64>) -> f64 {
            0.0
        }
        fn first_piola(&self, _f: &crate::Mat3<f64>) -> crate::Mat3<f64> {
            crate::Mat3::zeros()
        }
        fn first_piola_differential(
            &self,
            _f: &crate::Mat3<f64>,
            _d: &crate::Mat3<f64>,
        ) -> crate::Mat3<f64> {
            crate::Mat3::zeros()
        }
        fn p_wave_modulus(&self) -> f64 {
            1.0
        }
    }
    const STIFF: ParamSpec = ParamSpec::positive("stiffness", "Pa", "stiffness");
    fn make64(mut p: Params) -> Result<std::sync::Arc<dyn Material<f64>>, MaterialError> {
        p.take_spec("toy", &STIFF)?;
        p.finish("toy", &["stiffness"])?;
        Ok(std::sync::Arc::new(Toy))
    }
    fn make32(_p: Params) -> Result<std::sync::Arc<dyn Material<f32>>, MaterialError> {
        Err(MaterialError::Plugin {
            plugin: "toy".into(),
            why: "no f32".into(),
        })
    }
    let info = MaterialInfo {
        name: "toy".into(),
        summary: String::new(),
        energy: String::new(),
        source: String::new(),
        params: vec![STIFF],
        origin: "test".into(),
    };
    let mut r = crate::material::MaterialRegistry::new();
    r.register(std::sync::Arc::new(crate::material::FnFactory::new(
        info, make64, make32,
    )))
    .unwrap();
    r
}

#[test]
fn good_scene_parses_with_defaults() {
    let s = Scene::parse(GOOD, "dir/s.toml").unwrap();
    assert_eq!(s.simulation.dt, TimeStep::Fixed(1e-4));
    assert_eq!(s.simulation.cfl, 0.5);
    assert_eq!(s.simulation.precision, Precision::F64);
    let m = s.mpm.as_ref().unwrap();
    assert_eq!(m.grid_nodes(), [64; 3]);
    assert_eq!(
        (m.kernel, m.transfer, m.wall, m.wall_nodes()),
        (Kernel::Quadratic, Transfer::Apic, Wall::Separate, 3)
    );
    assert_eq!(s.materials[0].density, 1000.0);
    assert_eq!(s.materials[0].params, Params::new().with("stiffness", 1e5));
    assert_eq!(s.bodies[0].particles_per_cell, [2; 3]);
    assert_eq!(s.bodies[0].velocity, [0.0, -1.0, 0.0]);
    assert_eq!(s.colliders[0].boundary, Boundary::Slip);
    assert_eq!(
        s.colliders[0].motion,
        Motion::Kinematic {
            velocity: [0.0, -0.1, 0.0],
            angular_velocity: [0.0; 3]
        }
    );
    assert_eq!(s.probes[0].name, "top");
    assert_eq!(s.output.dir, std::path::PathBuf::from("output/s"));
    assert_eq!(s.output.series_every, 2);
    assert_eq!(s.output.fields, Field::ALL.to_vec());
    assert_eq!(
        s.extra_series_columns()[..4],
        ["plate_fx", "plate_fy", "plate_fz", "top_x"].map(String::from)
    );
    // MPM: the torque columns of the colliders come after the probes'.
    let cols = s.extra_series_columns();
    assert_eq!(cols.len(), 3 + 9 + 3);
    assert_eq!(
        cols[12..],
        ["plate_tx", "plate_ty", "plate_tz"].map(String::from)
    );
    assert_eq!(s.hash.len(), 64);
    assert_eq!(
        s.resolve_materials::<f64>(&toy_registry()).unwrap().len(),
        1
    );
}

#[test]
fn unknown_key_is_located_and_lists_expected_keys() {
    let t = replace(GOOD, "dx = 0.015625", "dx = 0.015625\ndxx = 1");
    let (l, c) = pos(&t, "dxx");
    err_at(&t, l, c, &["unknown field `dxx`", "domain_min"]);
}

#[test]
fn wrong_type_is_located() {
    let t = replace(GOOD, "end_time = 0.3", "end_time = \"soon\"");
    let (l, c) = pos(&t, "\"soon\"");
    err_at(&t, l, c, &["invalid type", "f64"]);
    let t = replace(GOOD, "dt = 1e-4", "dt = \"fast\"");
    let (l, c) = pos(&t, "\"fast\"");
    err_at(&t, l, c, &["\"auto\""]);
}

#[test]
fn missing_value_is_reported() {
    let t = replace(GOOD, "dx = 0.015625\n", "");
    let e = Scene::parse(&t, "s.toml").unwrap_err();
    assert!(matches!(e, SceneError::Syntax { .. }), "{e}");
    assert!(e.to_string().contains("missing field `dx`"), "{e}");
    // The [mpm] table.
    assert_eq!(e.location().unwrap().line, pos(&t, "[mpm]").0);
}

#[test]
fn physically_invalid_values() {
    let t = replace(GOOD, "dx = 0.015625", "dx = -0.01");
    let (l, c) = pos(&t, "-0.01");
    err_at(&t, l, c, &["`mpm.dx` is -0.01", "positive"]);

    let t = replace(GOOD, "end_time = 0.3", "end_time = 0");
    let (l, c) = pos(&t, "0\ndt");
    err_at(&t, l, c, &["`simulation.end_time`", "positive"]);

    let t = replace(GOOD, "dt = 1e-4", "dt = -1e-4");
    let (l, c) = pos(&t, "-1e-4");
    err_at(&t, l, c, &["`simulation.dt`", "\"auto\""]);

    let t = replace(GOOD, "density = 1000", "density = 0");
    let (l, c) = pos(&t, "0\n\n[[body]]");
    err_at(&t, l, c, &["`material.density`", "kg/m³"]);

    let t = replace(
        GOOD,
        "particles_per_cell = 2",
        "particles_per_cell = [2, 0, 2]",
    );
    let (l, c) = pos(&t, "[2, 0, 2]");
    err_at(&t, l, c, &["particles_per_cell", "1 to 16"]);

    let t = replace(GOOD, "max = [0.6, 0.6, 0.6]", "max = [0.6, 0.3, 0.6]");
    let (l, c) = pos(&t, "[0.6, 0.3, 0.6]");
    err_at(&t, l, c, &["`body.max`", "max > min"]);
}

#[test]
fn body_outside_domain() {
    let t = replace(GOOD, "max = [0.6, 0.6, 0.6]", "max = [0.6, 1.2, 0.6]");
    let (l, c) = pos(&t, "\"box\"\nmin = [0.4");
    let e = err_at(&t, l, c, &["body 1", "y up to 1.2", "domain_max 1"]);
    assert!(matches!(e, SceneError::OutsideDomain { index: 1, .. }));
}

#[test]
fn unknown_material_name() {
    let t = replace(GOOD, "material = \"jelly\"", "material = \"jely\"");
    let (l, c) = pos(&t, "\"jely\"");
    let e = err_at(&t, l, c, &["unknown material `jely`", "jelly"]);
    assert!(matches!(e, SceneError::UnknownMaterial { .. }));
}

#[test]
fn key_that_does_not_fit_the_shape() {
    let t = replace(
        GOOD,
        "particles_per_cell = 2",
        "particles_per_cell = 2\nradius = 0.1",
    );
    let (l, c) = pos(&t, "0.1\n");
    err_at(
        &t,
        l,
        c,
        &[
            "`body.radius` does not apply to shape \"box\"",
            "takes min, max",
        ],
    );
    let t = replace(
        GOOD,
        "shape = \"box\"\nmin = [0.4",
        "shape = \"sphere\"\nmin = [0.4",
    );
    let (l, c) = pos(&t, "[0.4, 0.4, 0.4]");
    err_at(&t, l, c, &["`body.min` does not apply to shape \"sphere\""]);
    let t = replace(
        GOOD,
        "shape = \"box\"\nmin = [0.4",
        "shape = \"cube\"\nmin = [0.4",
    );
    let (l, c) = pos(&t, "\"cube\"");
    err_at(&t, l, c, &["unknown variant `cube`", "`box`"]);
}

#[test]
fn bad_material_parameters_point_at_the_parameter() {
    let reg = toy_registry();
    let t = replace(GOOD, "stiffness = 1e5", "stiffness = -3");
    let s = Scene::parse(&t, "s.toml").unwrap();
    let e = s.resolve_materials::<f64>(&reg).err().unwrap();
    let (l, c) = pos(&t, "stiffness");
    assert_eq!(e.to_string(), format!("s.toml:{l}:{c}: material `jelly`: parameter `stiffness` = -3 is out of range: expected 0 < stiffness"));

    let t = replace(GOOD, "stiffness = 1e5", "stiffness = 1e5\nstifness = 2");
    let s = Scene::parse(&t, "s.toml").unwrap();
    let e = s.resolve_materials::<f64>(&reg).err().unwrap();
    let (l, c) = pos(&t, "stifness");
    assert_eq!(e.location().unwrap().line, l);
    assert_eq!(e.location().unwrap().column, c);
    assert!(
        e.to_string().contains("unknown parameter `stifness`"),
        "{e}"
    );

    let t = replace(GOOD, "model = \"toy\"", "model = \"toi\"");
    let s = Scene::parse(&t, "s.toml").unwrap();
    let e = s.resolve_materials::<f64>(&reg).err().unwrap();
    let (l, c) = pos(&t, "\"toi\"");
    assert_eq!(
        (e.location().unwrap().line, e.location().unwrap().column),
        (l, c)
    );
    assert!(
        e.to_string()
            .contains("unknown material model `toi` (known: toy)"),
        "{e}"
    );
}

#[test]
fn duplicates_and_names() {
    let t = format!("{GOOD}\n[[probe]]\nname = \"plate\"\nregion = {{ shape = \"sphere\", center = [0.5, 0.5, 0.5], radius = 0.05 }}\n");
    let (l, c) = pos(&t, "\"plate\"\nregion");
    err_at(&t, l, c, &["duplicate collider or probe name `plate`"]);
    let t = replace(GOOD, "name = \"top\"", "name = \"a,b\"");
    let (l, c) = pos(&t, "\"a,b\"");
    err_at(&t, l, c, &["`probe.name`", "letters, digits"]);
}

#[test]
fn collider_motion_keys_must_match_motion() {
    let t = replace(GOOD, "motion = \"kinematic\"\n", "");
    let (l, c) = pos(&t, "[0.0, -0.1, 0.0]");
    err_at(
        &t,
        l,
        c,
        &["`collider.velocity` does not apply to motion \"static\""],
    );
    let t = replace(
        GOOD,
        "motion = \"kinematic\"\nvelocity = [0.0, -0.1, 0.0]",
        "motion = \"keyframes\"\nkeyframes = [{ time = 0.1, position = [0.5, 0.8, 0.5] }, { time = 0.05 }]",
    );
    let (l, c) = pos(&t, "0.05 }");
    err_at(&t, l, c, &["keyframes.time", "increasing"]);
    let good = replace(
        GOOD,
        "motion = \"kinematic\"\nvelocity = [0.0, -0.1, 0.0]",
        "motion = \"keyframes\"\nkeyframes = [{ time = 0.0 }, { time = 0.1, position = [0.5, 0.7, 0.5], rotation = [0.0, 0.1, 0.0] }]",
    );
    let s = Scene::parse(&good, "s.toml").unwrap();
    let Motion::Keyframes(k) = &s.colliders[0].motion else {
        panic!()
    };
    assert!(
        (k[0].position[1] - 0.825).abs() < 1e-12,
        "first keyframe defaults to the shape's centre"
    );
    assert_eq!(k[1].rotation, [0.0, 0.1, 0.0]);
}

#[test]
fn syntax_error_is_located() {
    let t = replace(GOOD, "dt = 1e-4", "dt = 1e-4 4");
    let e = Scene::parse(&t, "s.toml").unwrap_err();
    assert!(matches!(e, SceneError::Syntax { .. }));
    assert_eq!(e.location().unwrap().line, pos(&t, "dt =").0);
}

#[test]
fn mpm_solver_needs_mpm_table() {
    let start = GOOD.find("[mpm]").unwrap();
    let end = GOOD.find("[[material]]").unwrap();
    let t = format!("{}{}", &GOOD[..start], &GOOD[end..]);
    let (l, c) = pos(&t, "\"mpm\"");
    err_at(&t, l, c, &["no [mpm] table"]);
}
