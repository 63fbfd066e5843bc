use super::*;
use deform_core::material::{MaterialError, MaterialInfo, ParamSpec, Params};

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
fn toy_registry() -> deform_core::material::MaterialRegistry {
    struct Toy;
    impl Material<f64> for Toy {
        fn energy_density(&self, _f: &deform_core::Mat3<f64>) -> f64 {
            0.0
        }
        fn first_piola(&self, _f: &deform_core::Mat3<f64>) -> deform_core::Mat3<f64> {
            deform_core::Mat3::zeros()
        }
        fn first_piola_differential(
            &self,
            _f: &deform_core::Mat3<f64>,
            _d: &deform_core::Mat3<f64>,
        ) -> deform_core::Mat3<f64> {
            deform_core::Mat3::zeros()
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
    let mut r = deform_core::material::MaterialRegistry::new();
    r.register(std::sync::Arc::new(deform_core::material::FnFactory::new(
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
    assert_eq!(s.output.fields, Field::DEFAULT.to_vec());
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

/// A scratch folder for mesh files, unique per test.
fn mesh_dir(test: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("deform-scene-mesh-{}-{test}", std::process::id()));
    std::fs::create_dir_all(d.join("meshes")).unwrap();
    d
}

/// GOOD with its plate collider replaced by `collider` lines.
fn with_mesh_collider(collider: &str) -> String {
    replace(
        GOOD,
        "shape = \"box\"\nmin = [0.3, 0.8, 0.3]\nmax = [0.7, 0.85, 0.7]",
        collider,
    )
}

/// A 0.4 × 0.05 × 0.4 m plate centred on its origin, as OBJ text.
fn plate_obj() -> String {
    let m = deform_core::collider::TriangleMesh::cuboid([0.2, 0.025, 0.2]);
    let mut s = String::from("# plate\n");
    for v in &m.vertices {
        s += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    for t in &m.triangles {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

/// Parses `text` as `dir/s.toml`; the error must point at the first `at` and contain
/// every needle.
fn mesh_err_at(dir: &std::path::Path, text: &str, at: &str, needles: &[&str]) -> String {
    let origin = dir.join("s.toml").display().to_string();
    let e = Scene::parse(text, &origin).expect_err("scene should be rejected");
    let (l, c) = pos(text, at);
    let loc = e.location().expect("located");
    assert_eq!((loc.line, loc.column), (l, c), "wrong location for: {e}");
    let msg = e.to_string();
    assert!(msg.starts_with(&format!("{origin}:{l}:{c}: ")), "{msg}");
    for n in needles {
        assert!(msg.contains(n), "`{n}` not in: {msg}");
    }
    msg
}

#[test]
fn mesh_collider_reads_obj_and_stl_relative_to_the_scene() {
    let dir = mesh_dir("good");
    std::fs::write(dir.join("meshes/plate.obj"), plate_obj()).unwrap();
    // The same plate in millimetres as binary STL.
    let mm = deform_core::collider::TriangleMesh::cuboid([200.0, 25.0, 200.0]);
    std::fs::write(dir.join("meshes/plate_mm.stl"), mm.to_binary_stl()).unwrap();
    let origin = dir.join("s.toml").display().to_string();
    let obj = with_mesh_collider(
        "shape = \"mesh\"\nfile = \"meshes/plate.obj\"\nposition = [0.5, 0.825, 0.5]",
    );
    let s = Scene::parse(&obj, &origin).unwrap_or_else(|e| panic!("{e}"));
    let Shape::Mesh {
        file,
        position,
        scale,
        mesh,
        sdf,
    } = &s.colliders[0].shape
    else {
        panic!("not a mesh: {:?}", s.colliders[0].shape.kind_name());
    };
    assert_eq!(file, &dir.join("meshes/plate.obj"));
    assert_eq!((*position, *scale), ([0.5, 0.825, 0.5], [1.0; 3]));
    assert_eq!(mesh.triangles.len(), 12);
    // Default node spacing dx / 2, padding SDF_PADDING_NODES spacings.
    assert_eq!(sdf.spacing(), 0.5 * 0.015625);
    assert!((sdf.origin()[1] - (-0.025 - SDF_PADDING_NODES * sdf.spacing())).abs() < 1e-15);
    let shape = &s.colliders[0].shape;
    assert_eq!(shape.reference_point(), [0.5, 0.825, 0.5]);
    assert!((shape.volume() - 0.4 * 0.05 * 0.4).abs() < 1e-15);
    let (lo, hi) = shape.bounding_box().unwrap();
    assert!((lo[1] - 0.8).abs() < 1e-15 && (hi[0] - 0.7).abs() < 1e-15);
    assert!(shape.contains([0.5, 0.81, 0.69]) && !shape.contains([0.5, 0.86, 0.5]));
    // Kinematic motion and the contact rule are the collider's, as for primitives.
    assert_eq!(s.colliders[0].boundary, Boundary::Slip);
    assert_eq!(
        s.colliders[0].motion,
        Motion::Kinematic {
            velocity: [0.0, -0.1, 0.0],
            angular_velocity: [0.0; 3]
        }
    );

    // The STL in mm, scaled, with an explicit spacing: the same field.
    let stl = with_mesh_collider(
        "shape = \"mesh\"\nfile = \"meshes/plate_mm.stl\"\nscale = 0.001\nsdf_spacing = 0.0078125\nposition = [0.5, 0.825, 0.5]",
    );
    let s2 = Scene::parse(&stl, &origin).unwrap_or_else(|e| panic!("{e}"));
    let (Shape::Mesh { sdf: a, .. }, Shape::Mesh { sdf: b, .. }) =
        (&s.colliders[0].shape, &s2.colliders[0].shape)
    else {
        panic!()
    };
    assert_eq!(a.dims(), b.dims());
    let worst = a
        .values()
        .iter()
        .zip(b.values())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    // STL stores f32: 0.2 m has a relative rounding of ~3e-8.
    assert!(worst < 1e-8, "{worst}");
    // A per-axis scale.
    let t =
        with_mesh_collider("shape = \"mesh\"\nfile = \"meshes/plate.obj\"\nscale = [1, 2, 0.5]");
    let s3 = Scene::parse(&t, &origin).unwrap_or_else(|e| panic!("{e}"));
    let (lo, hi) = s3.colliders[0].shape.bounding_box().unwrap();
    assert_eq!((lo, hi), ([-0.2, -0.05, -0.1], [0.2, 0.05, 0.1]));
    // Keyframes move the mesh origin; the first defaults to `position`.
    let t = replace(
        &obj,
        "motion = \"kinematic\"\nvelocity = [0.0, -0.1, 0.0]",
        "motion = \"keyframes\"\nkeyframes = [{ time = 0.0 }, { time = 1.0, position = [0.5, 0.7, 0.5] }]",
    );
    let s4 = Scene::parse(&t, &origin).unwrap_or_else(|e| panic!("{e}"));
    let Motion::Keyframes(k) = &s4.colliders[0].motion else {
        panic!()
    };
    assert_eq!(k[0].position, [0.5, 0.825, 0.5]);
}

#[test]
fn mesh_collider_errors_are_located() {
    let dir = mesh_dir("errors");
    std::fs::write(dir.join("meshes/plate.obj"), plate_obj()).unwrap();
    std::fs::write(
        dir.join("meshes/bad.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 x\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(dir.join("meshes/empty.obj"), "# nothing\nv 0 0 0\n").unwrap();
    std::fs::write(dir.join("meshes/plate.ply"), "ply\n").unwrap();
    let mesh = |rest: &str| with_mesh_collider(&format!("shape = \"mesh\"\n{rest}"));

    // Missing file.
    let t = mesh("file = \"meshes/nope.obj\"");
    mesh_err_at(
        &dir,
        &t,
        "\"meshes/nope.obj\"",
        &["collider `plate`", "nope.obj"],
    );
    // Unknown extension.
    let t = mesh("file = \"meshes/plate.ply\"");
    mesh_err_at(
        &dir,
        &t,
        "\"meshes/plate.ply\"",
        &["unknown mesh format (expected .obj or .stl)"],
    );
    // A malformed line: the mesh file and its line.
    let t = mesh("file = \"meshes/bad.obj\"");
    let bad = dir.join("meshes/bad.obj").display().to_string();
    mesh_err_at(
        &dir,
        &t,
        "\"meshes/bad.obj\"",
        &[&format!("{bad}:3: `x` is not a number")],
    );
    // No triangles.
    let t = mesh("file = \"meshes/empty.obj\"");
    mesh_err_at(
        &dir,
        &t,
        "\"meshes/empty.obj\"",
        &["the mesh has no triangles"],
    );
    // A field too big, with an explicit spacing and with the default (dx / 2 of a
    // 1 km plate).
    let t = mesh("file = \"meshes/plate.obj\"\nsdf_spacing = 1e-5");
    mesh_err_at(
        &dir,
        &t,
        "1e-5",
        &[
            "`collider.sdf_spacing` = 0.00001 m gives",
            "at most 16777216 nodes",
        ],
    );
    let t = mesh("file = \"meshes/plate.obj\"\nscale = 5000");
    mesh_err_at(
        &dir,
        &t,
        "\"meshes/plate.obj\"",
        &[
            "(the default, dx / 2)",
            "distance-field nodes",
            "coarser sdf_spacing",
        ],
    );
    // Bad values.
    let t = mesh("file = \"meshes/plate.obj\"\nscale = [1, 0, 1]");
    mesh_err_at(
        &dir,
        &t,
        "[1, 0, 1]",
        &["`collider.scale` is [1.0, 0.0, 1.0]"],
    );
    let t = mesh("file = \"meshes/plate.obj\"\nsdf_spacing = -1");
    mesh_err_at(&dir, &t, "-1\n", &["`collider.sdf_spacing` is -1"]);
    let t = mesh("file = \"\"");
    mesh_err_at(&dir, &t, "\"\"", &["`collider.file` is empty"]);
    // Keys of the wrong shape, both ways; a mesh needs its file.
    let t = mesh("file = \"meshes/plate.obj\"\nradius = 0.1");
    mesh_err_at(
        &dir,
        &t,
        "0.1\n",
        &[
            "`collider.radius` does not apply to shape \"mesh\"",
            "takes file",
        ],
    );
    let t = mesh("position = [0.5, 0.5, 0.5]");
    mesh_err_at(&dir, &t, "\"mesh\"", &["`collider.file` is missing"]);
    let t = replace(
        GOOD,
        "max = [0.7, 0.85, 0.7]",
        "max = [0.7, 0.85, 0.7]\nfile = \"a.obj\"",
    );
    mesh_err_at(
        &dir,
        &t,
        "\"a.obj\"",
        &["`collider.file` does not apply to shape \"box\""],
    );
    // Bodies cannot be meshes.
    let t = replace(
        GOOD,
        "shape = \"box\"\nmin = [0.4, 0.4, 0.4]\nmax = [0.6, 0.6, 0.6]",
        "shape = \"mesh\"",
    );
    mesh_err_at(
        &dir,
        &t,
        "\"mesh\"",
        &["`body.shape` is \"mesh\", which only colliders support"],
    );
}

/// The physics hash ignores comments, layout, `end_time`, `threads` and `[output]`, and
/// changes with anything a step depends on (issue 13: a checkpoint survives harmless
/// edits).
#[test]
fn physics_hash_ignores_harmless_edits_only() {
    let h = |t: &str| Scene::parse(t, "s.toml").unwrap().physics_hash;
    let base = h(GOOD);
    assert_eq!(base.len(), 64);
    let harmless = [
        GOOD.replace("end_time = 0.3", "end_time = 0.9  # longer"),
        GOOD.replace("[mpm]", "# a comment\n\n[mpm]"),
        GOOD.replace("dt = 1e-4", "dt = 0.0001\nthreads = 3"),
        GOOD.replace(
            "frame_every = 0.01",
            "frame_every = 0.02\ndir = \"elsewhere\"",
        ),
        GOOD.replace(
            "stiffness = 1e5\ndensity = 1000",
            "density = 1000\nstiffness = 100000.0",
        ),
    ];
    for t in &harmless {
        assert_eq!(h(t), base, "{t}");
        assert_ne!(
            Scene::parse(t, "s.toml").unwrap().hash,
            Scene::parse(GOOD, "s.toml").unwrap().hash
        );
    }
    let physical = [
        GOOD.replace("stiffness = 1e5", "stiffness = 2e5"),
        GOOD.replace("dt = 1e-4", "dt = 2e-4"),
        GOOD.replace("friction = 0.3", "friction = 0.4"),
        GOOD.replace("dx = 0.015625", "dx = 0.03125"),
        GOOD.replace("gravity = [0.0, -9.81, 0.0]", "gravity = [0.0, -9.8, 0.0]"),
        GOOD.replace("velocity = [0.0, -1.0, 0.0]", "velocity = [0.0, -1.5, 0.0]"),
    ];
    for t in &physical {
        assert_ne!(h(t), base, "{t}");
    }
}
