//! From the spanned raw tables to a validated [`Scene`].

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use super::raw::{self, RawDt, RawPpc, RawScale, ShapeFields, S, V3};
use super::*;
use deform_core::collider::sdf::MAX_SDF_NODES;
use deform_core::collider::{MeshSdf, TriangleMesh};

/// A mesh collider's signed distance field covers the mesh's bounding box padded by
/// this many node spacings on every side.
pub const SDF_PADDING_NODES: f64 = 2.0;

/// Text and file name, to turn spans into locations.
struct Ctx<'a> {
    text: &'a str,
    origin: &'a str,
}

impl Ctx<'_> {
    fn loc(&self, span: Range<usize>) -> Location {
        Location::from_offset(self.origin, self.text, span.start)
    }

    fn invalid<T>(
        &self,
        span: Range<usize>,
        key: &str,
        problem: impl Into<String>,
        expected: &str,
    ) -> Result<T, SceneError> {
        Err(SceneError::Invalid {
            location: self.loc(span),
            key: key.to_string(),
            problem: problem.into(),
            expected: expected.to_string(),
        })
    }

    fn positive(&self, v: &S<f64>, key: &str, unit: &str) -> Result<f64, SceneError> {
        let x = *v.get_ref();
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            self.invalid(
                v.span(),
                key,
                format!("is {x}"),
                &format!("a positive number ({unit})"),
            )
        }
    }

    fn finite3(&self, v: &V3, key: &str) -> Result<[f64; 3], SceneError> {
        let x = *v.get_ref();
        if x.iter().all(|c| c.is_finite()) {
            Ok(x)
        } else {
            self.invalid(
                v.span(),
                key,
                format!("is {x:?}"),
                "an array of 3 finite numbers",
            )
        }
    }

    fn unit3(&self, v: &V3, key: &str) -> Result<[f64; 3], SceneError> {
        let x = self.finite3(v, key)?;
        let n = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        if n > 0.0 {
            Ok(x.map(|c| c / n))
        } else {
            self.invalid(
                v.span(),
                key,
                "is the zero vector",
                "a non-zero direction [x, y, z]",
            )
        }
    }

    fn count(&self, v: &S<i64>, key: &str, min: i64, max: i64) -> Result<usize, SceneError> {
        let x = *v.get_ref();
        if (min..=max).contains(&x) {
            Ok(x as usize)
        } else {
            self.invalid(
                v.span(),
                key,
                format!("is {x}"),
                &format!("an integer from {min} to {max}"),
            )
        }
    }
}

/// A name usable as a CSV column prefix.
fn check_name(ctx: &Ctx, name: &S<String>, key: &str) -> Result<String, SceneError> {
    let n = name.get_ref();
    if !n.is_empty()
        && n.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        Ok(n.clone())
    } else {
        ctx.invalid(
            name.span(),
            key,
            format!("is \"{n}\""),
            "a non-empty name of letters, digits, `_` and `-`",
        )
    }
}

pub(super) fn parse(text: &str, origin: &str) -> Result<Scene, SceneError> {
    let ctx = Ctx { text, origin };
    let raw: raw::RawScene = toml::from_str(text).map_err(|e| SceneError::Syntax {
        location: ctx.loc(e.span().unwrap_or(0..0)),
        message: e.message().trim().to_string(),
    })?;

    let simulation = simulation(&ctx, raw.simulation.get_ref())?;
    let mpm = match &raw.mpm {
        Some(m) => Some(mpm(&ctx, m.get_ref())?),
        None if simulation.solver == SolverKind::Mpm => {
            return ctx.invalid(
                raw.simulation.get_ref().solver.span(),
                "simulation.solver",
                "is \"mpm\" but the scene has no [mpm] table",
                "an [mpm] table with domain_min, domain_max and dx",
            )
        }
        None => None,
    };
    let sph = raw.sph.as_ref().map(|s| {
        let mut section = s.get_ref().clone();
        section.locate(text, origin, s.span());
        section
    });

    // Materials.
    let scene_dir = Path::new(origin).parent().unwrap_or(Path::new(""));
    let mut materials = Vec::new();
    let mut material_lines: BTreeMap<String, usize> = BTreeMap::new();
    for m in &raw.material {
        let table = ctx.loc(m.span());
        let spec = material(&ctx, m.get_ref(), table, scene_dir)?;
        if let Some(&first_line) = material_lines.get(&spec.name) {
            return Err(SceneError::Duplicate {
                location: ctx.loc(m.get_ref().name.as_ref().map_or(m.span(), |n| n.span())),
                kind: "material".into(),
                name: spec.name,
                first_line,
            });
        }
        material_lines.insert(spec.name.clone(), spec.table.line);
        materials.push(spec);
    }

    // Bodies.
    let mut bodies = Vec::new();
    for (i, b) in raw.body.iter().enumerate() {
        bodies.push(body(&ctx, b, i, &materials, mpm.as_ref())?);
    }

    // Colliders and probes share one namespace (their series columns).
    let mut names: BTreeMap<String, usize> = BTreeMap::new();
    let mut claim = |name: &S<String>, n: String| -> Result<String, SceneError> {
        let loc = ctx.loc(name.span());
        if let Some(&first_line) = names.get(&n) {
            return Err(SceneError::Duplicate {
                location: loc,
                kind: "collider or probe".into(),
                name: n,
                first_line,
            });
        }
        names.insert(n.clone(), loc.line);
        Ok(n)
    };
    // A mesh's distance field defaults to half the solver's resolution.
    let sdf_default = match simulation.solver {
        SolverKind::Mpm => mpm.as_ref().map(|m| (0.5 * m.dx, "dx / 2")),
        SolverKind::Sph => sph
            .as_ref()
            .and_then(|s| {
                s.spacing.or_else(|| {
                    s.spacing_per_axis
                        .map(|a| a.iter().cloned().fold(f64::INFINITY, f64::min))
                })
            })
            .filter(|h| h.is_finite() && *h > 0.0)
            .map(|h| (0.5 * h, "sph.spacing / 2")),
    };
    let mut colliders = Vec::new();
    for c in &raw.collider {
        let spec = collider(&ctx, c.get_ref(), scene_dir, sdf_default)?;
        let name = claim(&c.get_ref().name, spec.name.clone())?;
        colliders.push(ColliderSpec { name, ..spec });
    }
    let mut probes = Vec::new();
    for p in &raw.probe {
        let p = p.get_ref();
        let name = check_name(&ctx, &p.name, "probe.name")?;
        let name = claim(&p.name, name)?;
        let region = shape(
            &ctx,
            &p.region.get_ref().shape_fields(),
            "probe.region",
            false,
        )?;
        probes.push(Probe { name, region });
    }

    let output = output(
        &ctx,
        raw.output.as_ref().map(|o| o.get_ref()),
        origin,
        &simulation,
    )?;

    if bodies.is_empty() {
        return ctx.invalid(0..0, "body", "is missing", "at least one [[body]] table");
    }

    use sha2::Digest;
    let hash = sha2::Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();

    Ok(Scene {
        origin: origin.to_string(),
        physics_hash: physics_hash(text),
        hash,
        simulation,
        mpm,
        sph,
        materials,
        bodies,
        colliders,
        probes,
        output,
    })
}

/// SHA-256 (hex) of what the physics depends on: the scene's tables in a canonical form
/// (keys sorted, numbers and strings re-printed, no comments or layout) without
/// `simulation.end_time`, `simulation.threads` and `[output]` (results are the same for
/// every thread count; the end and the outputs do not change a step). The `[sph]`
/// spellings of the adaptive neighbour rule are hashed in their old form
/// ([`crate::sph::OLD_ADAPTIVE`], `report_factor`, `report_h_factor`), so that both
/// spellings give one hash and checkpoints written before the rename stay valid.
fn physics_hash(text: &str) -> String {
    use sha2::Digest;
    let canonical = match text.parse::<toml::Table>() {
        Ok(mut t) => {
            if let Some(toml::Value::Table(sim)) = t.get_mut("simulation") {
                sim.remove("end_time");
                sim.remove("threads");
            }
            t.remove("output");
            if let Some(toml::Value::Table(sph)) = t.get_mut("sph") {
                *sph = old_sph_spellings(std::mem::take(sph));
            }
            toml::to_string(&t).unwrap_or_else(|_| text.to_string())
        }
        Err(_) => text.to_string(),
    };
    sha2::Sha256::digest(canonical.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// `sph` with the adaptive rule's keys and value in their old spelling, in place (the
/// order of the keys kept).
fn old_sph_spellings(sph: toml::Table) -> toml::Table {
    use crate::sph::{ADAPTIVE, OLD_ADAPTIVE};
    sph.into_iter()
        .map(|(k, v)| match (k.as_str(), v) {
            ("adaptive_factor", v) => ("report_factor".to_string(), v),
            ("adaptive_h_factor", v) => ("report_h_factor".to_string(), v),
            ("neighbour_rule", toml::Value::String(r)) if r == ADAPTIVE => {
                (k, toml::Value::String(OLD_ADAPTIVE.to_string()))
            }
            (_, v) => (k, v),
        })
        .collect()
}

fn simulation(ctx: &Ctx, s: &raw::RawSimulation) -> Result<Simulation, SceneError> {
    let end_time = ctx.positive(&s.end_time, "simulation.end_time", "s")?;
    let dt = match &s.dt {
        None => TimeStep::Auto,
        Some(d) => match d.get_ref() {
            RawDt::Auto => TimeStep::Auto,
            RawDt::Fixed(x) if x.is_finite() && *x > 0.0 => TimeStep::Fixed(*x),
            RawDt::Fixed(x) => {
                return ctx.invalid(
                    d.span(),
                    "simulation.dt",
                    format!("is {x}"),
                    "a positive time step in s, or \"auto\"",
                )
            }
        },
    };
    let cfl = match &s.cfl {
        None => 0.5,
        Some(c) => {
            let x = *c.get_ref();
            if !(x > 0.0 && x <= 1.0) {
                return ctx.invalid(
                    c.span(),
                    "simulation.cfl",
                    format!("is {x}"),
                    "a number with 0 < cfl <= 1",
                );
            }
            x
        }
    };
    let gravity = match &s.gravity {
        None => [0.0, -9.81, 0.0],
        Some(g) => ctx.finite3(g, "simulation.gravity")?,
    };
    let threads = match &s.threads {
        None => None,
        Some(t) => Some(ctx.count(t, "simulation.threads", 1, 1024)?),
    };
    Ok(Simulation {
        solver: *s.solver.get_ref(),
        end_time,
        dt,
        cfl,
        gravity,
        threads,
        precision: s
            .precision
            .as_ref()
            .map_or(Precision::F64, |p| *p.get_ref()),
        realtime: s.realtime.as_ref().is_some_and(|r| *r.get_ref()),
        must_stay_whole: s.must_stay_whole.as_ref().is_some_and(|r| *r.get_ref()),
        device: s.device.as_ref().map_or(Device::Cpu, |d| *d.get_ref()),
        precision_at: s.precision.as_ref().map(|p| ctx.loc(p.span())),
        device_at: s.device.as_ref().map(|d| ctx.loc(d.span())),
    })
}

fn mpm(ctx: &Ctx, m: &raw::RawMpm) -> Result<MpmSettings, SceneError> {
    let lo = ctx.finite3(&m.domain_min, "mpm.domain_min")?;
    let hi = ctx.finite3(&m.domain_max, "mpm.domain_max")?;
    if (0..3).any(|d| hi[d] <= lo[d]) {
        return ctx.invalid(
            m.domain_max.span(),
            "mpm.domain_max",
            format!("{hi:?} is not above domain_min {lo:?} on every axis"),
            "domain_max > domain_min componentwise",
        );
    }
    let dx = ctx.positive(&m.dx, "mpm.dx", "m")?;
    let kernel = m
        .kernel
        .as_ref()
        .map_or(Kernel::Quadratic, |k| *k.get_ref());
    let wall_thickness = match &m.wall_thickness {
        None => 3.0 * dx,
        Some(t) => {
            let x = ctx.positive(t, "mpm.wall_thickness", "m")?;
            if (x / dx).round() < 1.0 {
                return ctx.invalid(
                    t.span(),
                    "mpm.wall_thickness",
                    format!("{x} is less than half a cell (dx = {dx})"),
                    "a thickness of at least dx / 2, m",
                );
            }
            x
        }
    };
    let settings = MpmSettings {
        domain_min: lo,
        domain_max: hi,
        dx,
        kernel,
        transfer: m.transfer.as_ref().map_or(Transfer::Apic, |t| *t.get_ref()),
        flip_ratio: 0.95,
        wall: m.wall.as_ref().map_or(Wall::Separate, |w| *w.get_ref()),
        wall_thickness,
        particle_pushout: m.particle_pushout.as_ref().is_none_or(|b| *b.get_ref()),
        tool_contact: m
            .tool_contact
            .as_ref()
            .map_or_else(Default::default, |t| *t.get_ref()),
    };
    let n = settings.grid_nodes();
    let min_nodes = 2 * settings.wall_nodes() + 2;
    if n.iter().any(|&k| k < min_nodes) {
        return ctx.invalid(
            m.dx.span(),
            "mpm.dx",
            format!("{dx} gives only {n:?} grid nodes"),
            &format!("at least {min_nodes} nodes per axis (2 × wall_thickness + 2)"),
        );
    }
    if n.iter().map(|&k| k as f64).product::<f64>() > 1e11 {
        return ctx.invalid(
            m.dx.span(),
            "mpm.dx",
            format!("{dx} gives {n:?} grid nodes"),
            "at most 1e11 grid nodes in the domain box",
        );
    }
    let flip_ratio = match &m.flip_ratio {
        None => settings.flip_ratio,
        Some(f) => {
            let x = *f.get_ref();
            if !(0.0..=1.0).contains(&x) {
                return ctx.invalid(
                    f.span(),
                    "mpm.flip_ratio",
                    format!("is {x}"),
                    "a number from 0 (PIC) to 1 (FLIP)",
                );
            }
            if settings.transfer != Transfer::Flip {
                return ctx.invalid(
                    f.span(),
                    "mpm.flip_ratio",
                    "is set but transfer is not \"flip\"",
                    "transfer = \"flip\" with flip_ratio, or no flip_ratio",
                );
            }
            x
        }
    };
    Ok(MpmSettings {
        flip_ratio,
        ..settings
    })
}

fn material(
    ctx: &Ctx,
    m: &raw::RawMaterial,
    table: Location,
    scene_dir: &Path,
) -> Result<MaterialSpec, SceneError> {
    let missing = |key: &str, expected: &str| -> SceneError {
        SceneError::Invalid {
            location: table.clone(),
            key: format!("material.{key}"),
            problem: "is missing".into(),
            expected: expected.into(),
        }
    };
    let name_s = m
        .name
        .as_ref()
        .ok_or_else(|| missing("name", "name = \"…\" (what bodies refer to)"))?;
    let name = check_name(ctx, name_s, "material.name")?;
    let density_s = m
        .density
        .as_ref()
        .ok_or_else(|| missing("density", "density = <kg/m³>, a positive number"))?;
    let density = ctx.positive(density_s, "material.density", "kg/m³")?;
    let (source, model_at) = match (&m.model, &m.plugin) {
        (Some(model), None) => (
            MaterialSource::Model(model.get_ref().clone()),
            ctx.loc(model.span()),
        ),
        (model, Some(plugin)) => (
            MaterialSource::Plugin {
                path: scene_dir.join(plugin.get_ref()),
                model: model.as_ref().map(|m| m.get_ref().clone()),
            },
            ctx.loc(plugin.span()),
        ),
        (None, None) => {
            return Err(missing(
                "model",
                "model = \"<name>\" (see `deform materials`) or plugin = \"<path to library>\"",
            ))
        }
    };
    let mut params = Params::new();
    let mut param_at = BTreeMap::new();
    for (k, (key_span, v)) in &m.params {
        params.insert(k, v.get_ref().clone());
        param_at.insert(k.clone(), ctx.loc(key_span.clone()));
    }
    Ok(MaterialSpec {
        name,
        source,
        params,
        density,
        table,
        model_at,
        param_at,
    })
}

/// Builds a shape from its keys; keys that do not apply to the shape are errors.
fn shape(
    ctx: &Ctx,
    f: &ShapeFields,
    table: &str,
    allow_unbounded: bool,
) -> Result<Shape, SceneError> {
    let kind = *f.shape.get_ref();
    let kind_name = match kind {
        ShapeKind::Box => "box",
        ShapeKind::Sphere => "sphere",
        ShapeKind::Cylinder => "cylinder",
        ShapeKind::Torus => "torus",
        ShapeKind::HalfSpace => "half-space",
        ShapeKind::Mesh => "mesh",
    };
    if kind == ShapeKind::Mesh {
        // Colliders build their mesh before coming here; bodies and regions have none.
        return ctx.invalid(
            f.shape.span(),
            &format!("{table}.shape"),
            "is \"mesh\", which only colliders support",
            "\"box\", \"sphere\", \"cylinder\" or \"torus\"",
        );
    }
    let takes: &[&str] = match kind {
        ShapeKind::Box => &["min", "max"],
        ShapeKind::Sphere => &["center", "radius"],
        ShapeKind::Cylinder => &["center", "radius", "length", "axis"],
        ShapeKind::Torus => &["center", "major_radius", "minor_radius", "axis"],
        ShapeKind::HalfSpace => &["point", "normal"],
        ShapeKind::Mesh => &[],
    };
    let expected = format!("shape \"{kind_name}\" takes {}", takes.join(", "));
    let given: [(&str, Option<Range<usize>>); 10] = [
        ("min", f.min.map(|v| v.span())),
        ("max", f.max.map(|v| v.span())),
        ("center", f.center.map(|v| v.span())),
        ("radius", f.radius.map(|v| v.span())),
        ("axis", f.axis.map(|v| v.span())),
        ("length", f.length.map(|v| v.span())),
        ("major_radius", f.major_radius.map(|v| v.span())),
        ("minor_radius", f.minor_radius.map(|v| v.span())),
        ("point", f.point.map(|v| v.span())),
        ("normal", f.normal.map(|v| v.span())),
    ];
    for (key, span) in &given {
        if let Some(span) = span {
            if !takes.contains(key) {
                return ctx.invalid(
                    span.clone(),
                    &format!("{table}.{key}"),
                    format!("does not apply to shape \"{kind_name}\""),
                    &expected,
                );
            }
        }
    }
    let need3 = |v: Option<&V3>, key: &str| -> Result<[f64; 3], SceneError> {
        match v {
            Some(v) => ctx.finite3(v, &format!("{table}.{key}")),
            None => ctx.invalid(
                f.shape.span(),
                &format!("{table}.{key}"),
                "is missing",
                &expected,
            ),
        }
    };
    let need = |v: Option<&S<f64>>, key: &str| -> Result<f64, SceneError> {
        match v {
            Some(v) => ctx.positive(v, &format!("{table}.{key}"), "m"),
            None => ctx.invalid(
                f.shape.span(),
                &format!("{table}.{key}"),
                "is missing",
                &expected,
            ),
        }
    };
    let axis = || -> Result<[f64; 3], SceneError> {
        match f.axis {
            Some(a) => ctx.unit3(a, &format!("{table}.axis")),
            None => Ok([0.0, 1.0, 0.0]),
        }
    };
    Ok(match kind {
        ShapeKind::Box => {
            let min = need3(f.min, "min")?;
            let max = need3(f.max, "max")?;
            if (0..3).any(|d| max[d] <= min[d]) {
                return ctx.invalid(
                    f.max.map_or(f.shape.span(), |v| v.span()),
                    &format!("{table}.max"),
                    format!("{max:?} is not above min {min:?} on every axis"),
                    "max > min componentwise",
                );
            }
            Shape::Box { min, max }
        }
        ShapeKind::Sphere => Shape::Sphere {
            center: need3(f.center, "center")?,
            radius: need(f.radius, "radius")?,
        },
        ShapeKind::Cylinder => Shape::Cylinder {
            center: need3(f.center, "center")?,
            axis: axis()?,
            radius: need(f.radius, "radius")?,
            length: need(f.length, "length")?,
        },
        ShapeKind::Torus => {
            let major_radius = need(f.major_radius, "major_radius")?;
            let minor_radius = need(f.minor_radius, "minor_radius")?;
            if minor_radius >= major_radius {
                return ctx.invalid(
                    f.minor_radius.map_or(f.shape.span(), |v| v.span()),
                    &format!("{table}.minor_radius"),
                    format!("{minor_radius} is not below major_radius {major_radius}"),
                    "0 < minor_radius < major_radius",
                );
            }
            Shape::Torus {
                center: need3(f.center, "center")?,
                axis: axis()?,
                major_radius,
                minor_radius,
            }
        }
        ShapeKind::Mesh => unreachable!("rejected above"),
        ShapeKind::HalfSpace => {
            if !allow_unbounded {
                return ctx.invalid(
                    f.shape.span(),
                    &format!("{table}.shape"),
                    "is \"half-space\", which is unbounded",
                    "\"box\", \"sphere\", \"cylinder\" or \"torus\"",
                );
            }
            let normal = match f.normal {
                Some(n) => ctx.unit3(n, &format!("{table}.normal"))?,
                None => {
                    return ctx.invalid(
                        f.shape.span(),
                        &format!("{table}.normal"),
                        "is missing",
                        &expected,
                    )
                }
            };
            Shape::HalfSpace {
                point: need3(f.point, "point")?,
                normal,
            }
        }
    })
}

fn body(
    ctx: &Ctx,
    b: &S<raw::RawBody>,
    index: usize,
    materials: &[MaterialSpec],
    mpm: Option<&MpmSettings>,
) -> Result<Body, SceneError> {
    let r = b.get_ref();
    let material = match materials
        .iter()
        .position(|m| &m.name == r.material.get_ref())
    {
        Some(i) => i,
        None => {
            return Err(SceneError::UnknownMaterial {
                location: ctx.loc(r.material.span()),
                name: r.material.get_ref().clone(),
                known: if materials.is_empty() {
                    "(none defined)".into()
                } else {
                    materials
                        .iter()
                        .map(|m| m.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                },
            })
        }
    };
    let shape = shape(ctx, &r.shape_fields(), "body", false)?;
    let particles_per_cell = match &r.particles_per_cell {
        None => [2, 2, 2],
        Some(p) => {
            let v = match p.get_ref() {
                RawPpc::Same(n) => [*n; 3],
                RawPpc::PerAxis(a) => *a,
            };
            if v.iter().any(|&n| !(1..=16).contains(&n)) {
                return ctx.invalid(
                    p.span(),
                    "body.particles_per_cell",
                    format!("is {v:?}"),
                    "an integer from 1 to 16, or 3 of them [nx, ny, nz]",
                );
            }
            v.map(|n| n as usize)
        }
    };
    let velocity = match &r.velocity {
        None => [0.0; 3],
        Some(v) => ctx.finite3(v, "body.velocity")?,
    };
    let angular_velocity = match &r.angular_velocity {
        None => None,
        Some(v) => Some(ctx.finite3(v, "body.angular_velocity")?),
    };
    let expected_stretch = match &r.expected_stretch {
        None => None,
        Some(l) => {
            let x = *l.get_ref();
            if !(x.is_finite() && x >= 1.0) {
                return ctx.invalid(
                    l.span(),
                    "body.expected_stretch",
                    format!("is {x}"),
                    "a number >= 1 (the largest principal stretch the body is expected to take)",
                );
            }
            Some(x)
        }
    };
    if let (Some(m), Some((lo, hi))) = (mpm, shape.bounding_box()) {
        for d in 0..3 {
            let axis = ["x", "y", "z"][d];
            let detail = if lo[d] < m.domain_min[d] {
                Some(format!(
                    "{axis} from {} is below domain_min {}",
                    lo[d], m.domain_min[d]
                ))
            } else if hi[d] > m.domain_max[d] {
                Some(format!(
                    "{axis} up to {} is above domain_max {}",
                    hi[d], m.domain_max[d]
                ))
            } else {
                None
            };
            if let Some(detail) = detail {
                return Err(SceneError::OutsideDomain {
                    location: ctx.loc(r.shape.span()),
                    index: index + 1,
                    detail,
                });
            }
        }
    }
    Ok(Body {
        material,
        shape,
        particles_per_cell,
        velocity,
        angular_velocity,
        expected_stretch,
    })
}

fn collider(
    ctx: &Ctx,
    c: &raw::RawCollider,
    scene_dir: &Path,
    sdf_default: Option<(f64, &str)>,
) -> Result<ColliderSpec, SceneError> {
    let name = check_name(ctx, &c.name, "collider.name")?;
    let fields = c.shape_fields();
    let kind = *fields.shape.get_ref();
    if kind == ShapeKind::Torus {
        return ctx.invalid(
            fields.shape.span(),
            "collider.shape",
            "is \"torus\", which colliders do not support",
            "\"box\", \"sphere\", \"cylinder\", \"half-space\" or \"mesh\"",
        );
    }
    let shape = if kind == ShapeKind::Mesh {
        mesh_shape(ctx, c, &name, scene_dir, sdf_default)?
    } else {
        let mesh_keys = [
            ("file", c.file.as_ref().map(|v| v.span())),
            ("scale", c.scale.as_ref().map(|v| v.span())),
            ("sdf_spacing", c.sdf_spacing.as_ref().map(|v| v.span())),
            ("position", c.position.as_ref().map(|v| v.span())),
        ];
        if let Some((key, Some(span))) = mesh_keys.into_iter().find(|(_, s)| s.is_some()) {
            return ctx.invalid(
                span,
                &format!("collider.{key}"),
                format!("does not apply to shape \"{}\"", shape_kind_name(kind)),
                "shape = \"mesh\" for file, scale, sdf_spacing and position",
            );
        }
        shape(ctx, &fields, "collider", true)?
    };
    let kind = c
        .motion
        .as_ref()
        .map_or(MotionKind::Static, |m| *m.get_ref());
    let motion_span = c.motion.as_ref().map_or(c.shape.span(), |m| m.span());
    let reject =
        |span: Option<Range<usize>>, key: &str, expected: &str| -> Result<(), SceneError> {
            match span {
                Some(s) => ctx.invalid(
                    s,
                    &format!("collider.{key}"),
                    format!(
                        "does not apply to motion \"{}\"",
                        match kind {
                            MotionKind::Static => "static",
                            MotionKind::Kinematic => "kinematic",
                            MotionKind::Keyframes => "keyframes",
                        }
                    ),
                    expected,
                ),
                None => Ok(()),
            }
        };
    let motion = match kind {
        MotionKind::Static => {
            let e = "motion = \"kinematic\" for velocity / angular_velocity, \"keyframes\" for keyframes";
            reject(c.velocity.as_ref().map(|v| v.span()), "velocity", e)?;
            reject(
                c.angular_velocity.as_ref().map(|v| v.span()),
                "angular_velocity",
                e,
            )?;
            reject(c.keyframes.as_ref().map(|v| v.span()), "keyframes", e)?;
            Motion::Static
        }
        MotionKind::Kinematic => {
            reject(
                c.keyframes.as_ref().map(|v| v.span()),
                "keyframes",
                "motion = \"keyframes\" for keyframes",
            )?;
            let velocity = match &c.velocity {
                None => [0.0; 3],
                Some(v) => ctx.finite3(v, "collider.velocity")?,
            };
            let angular_velocity = match &c.angular_velocity {
                None => [0.0; 3],
                Some(v) => ctx.finite3(v, "collider.angular_velocity")?,
            };
            Motion::Kinematic {
                velocity,
                angular_velocity,
            }
        }
        MotionKind::Keyframes => {
            let e = "motion = \"kinematic\" for velocity / angular_velocity";
            reject(c.velocity.as_ref().map(|v| v.span()), "velocity", e)?;
            reject(
                c.angular_velocity.as_ref().map(|v| v.span()),
                "angular_velocity",
                e,
            )?;
            let Some(frames) = &c.keyframes else {
                return ctx.invalid(
                    motion_span,
                    "collider.keyframes",
                    "is missing",
                    "keyframes = [{ time = 0.0, position = [x, y, z], rotation = [rx, ry, rz] }, …]",
                );
            };
            let reference = shape.reference_point();
            let mut out: Vec<Keyframe> = Vec::new();
            for k in frames.get_ref() {
                let kr = k.get_ref();
                let time = *kr.time.get_ref();
                if !time.is_finite() || time < 0.0 || out.last().is_some_and(|p| time <= p.time) {
                    return ctx.invalid(
                        kr.time.span(),
                        "collider.keyframes.time",
                        format!("is {time}"),
                        "non-negative times in increasing order",
                    );
                }
                out.push(Keyframe {
                    time,
                    position: match &kr.position {
                        Some(p) => ctx.finite3(p, "collider.keyframes.position")?,
                        None => out.last().map_or(reference, |p| p.position),
                    },
                    rotation: match &kr.rotation {
                        Some(p) => ctx.finite3(p, "collider.keyframes.rotation")?,
                        None => out.last().map_or([0.0; 3], |p| p.rotation),
                    },
                });
            }
            if out.is_empty() {
                return ctx.invalid(
                    frames.span(),
                    "collider.keyframes",
                    "is empty",
                    "at least one keyframe",
                );
            }
            Motion::Keyframes(out)
        }
    };
    let friction = match &c.friction {
        None => 0.0,
        Some(f) => {
            let x = *f.get_ref();
            if !(x.is_finite() && x >= 0.0) {
                return ctx.invalid(
                    f.span(),
                    "collider.friction",
                    format!("is {x}"),
                    "a Coulomb coefficient >= 0",
                );
            }
            x
        }
    };
    Ok(ColliderSpec {
        name,
        shape,
        motion,
        boundary: c
            .boundary
            .as_ref()
            .map_or(Boundary::Sticky, |b| *b.get_ref()),
        friction,
    })
}

fn shape_kind_name(kind: ShapeKind) -> &'static str {
    match kind {
        ShapeKind::Box => "box",
        ShapeKind::Sphere => "sphere",
        ShapeKind::Cylinder => "cylinder",
        ShapeKind::Torus => "torus",
        ShapeKind::HalfSpace => "half-space",
        ShapeKind::Mesh => "mesh",
    }
}

/// A `shape = "mesh"` collider: reads the file (relative to the scene's folder),
/// scales it and samples its signed distance field. Every failure points at the key
/// responsible (`file` for the mesh itself, `sdf_spacing` — or `file` when the
/// spacing is the default — for a field too large).
fn mesh_shape(
    ctx: &Ctx,
    c: &raw::RawCollider,
    name: &str,
    scene_dir: &Path,
    sdf_default: Option<(f64, &str)>,
) -> Result<Shape, SceneError> {
    let f = c.shape_fields();
    let expected = "shape \"mesh\" takes file, scale, sdf_spacing, position";
    let primitive = [
        ("min", f.min.map(|v| v.span())),
        ("max", f.max.map(|v| v.span())),
        ("center", f.center.map(|v| v.span())),
        ("radius", f.radius.map(|v| v.span())),
        ("axis", f.axis.map(|v| v.span())),
        ("length", f.length.map(|v| v.span())),
        ("major_radius", f.major_radius.map(|v| v.span())),
        ("minor_radius", f.minor_radius.map(|v| v.span())),
        ("point", f.point.map(|v| v.span())),
        ("normal", f.normal.map(|v| v.span())),
    ];
    if let Some((key, Some(span))) = primitive.into_iter().find(|(_, s)| s.is_some()) {
        return ctx.invalid(
            span,
            &format!("collider.{key}"),
            "does not apply to shape \"mesh\"",
            expected,
        );
    }
    let Some(file) = &c.file else {
        return ctx.invalid(
            f.shape.span(),
            "collider.file",
            "is missing",
            "file = \"<path to an .obj or .stl file>\", relative to the scene file's folder",
        );
    };
    if file.get_ref().is_empty() {
        return ctx.invalid(
            file.span(),
            "collider.file",
            "is empty",
            "a path to an .obj or .stl file, relative to the scene file's folder",
        );
    }
    let scale = match &c.scale {
        None => [1.0; 3],
        Some(s) => {
            let v = match s.get_ref() {
                RawScale::Same(x) => [*x; 3],
                RawScale::PerAxis(a) => *a,
            };
            if !v.iter().all(|x| x.is_finite() && *x > 0.0) {
                return ctx.invalid(
                    s.span(),
                    "collider.scale",
                    format!("is {v:?}"),
                    "a positive number, or 3 of them [sx, sy, sz] (e.g. 0.001 for a file in mm)",
                );
            }
            v
        }
    };
    let position = match &c.position {
        None => [0.0; 3],
        Some(p) => ctx.finite3(p, "collider.position")?,
    };
    let located = |error| SceneError::Mesh {
        location: ctx.loc(file.span()),
        collider: name.to_string(),
        error: Box::new(error),
    };
    let path = scene_dir.join(file.get_ref());
    let mesh = TriangleMesh::load(&path).map_err(located)?;
    let mesh = if scale == [1.0; 3] {
        mesh
    } else {
        mesh.scaled_by(scale)
    };
    let (spacing, spacing_span, how) = match &c.sdf_spacing {
        Some(h) => (
            ctx.positive(h, "collider.sdf_spacing", "m")?,
            h.span(),
            String::new(),
        ),
        None => match sdf_default {
            Some((h, rule)) => (h, file.span(), format!(" (the default, {rule})")),
            None => {
                return ctx.invalid(
                    f.shape.span(),
                    "collider.sdf_spacing",
                    "is missing and the scene has no grid or particle spacing to take it from",
                    "sdf_spacing = <m>, the node spacing of the mesh's signed distance field",
                )
            }
        },
    };
    let padding = SDF_PADDING_NODES * spacing;
    let (_, nodes) = MeshSdf::grid(&mesh, spacing, padding);
    let total: f64 = nodes.iter().product();
    if total.is_nan() || total > MAX_SDF_NODES as f64 {
        let (lo, hi) = mesh.bounds();
        let size: [f64; 3] = std::array::from_fn(|d| hi[d] - lo[d]);
        return ctx.invalid(
            spacing_span,
            "collider.sdf_spacing",
            format!(
                "= {spacing} m{how} gives {:.0} × {:.0} × {:.0} = {total:.3e} distance-field nodes around the {:.4} × {:.4} × {:.4} m mesh `{}`",
                nodes[0],
                nodes[1],
                nodes[2],
                size[0],
                size[1],
                size[2],
                path.display()
            ),
            &format!("at most {MAX_SDF_NODES} nodes (MAX_SDF_NODES): set a coarser sdf_spacing"),
        );
    }
    let sdf = MeshSdf::from_mesh(&mesh, spacing, padding).map_err(located)?;
    Ok(Shape::Mesh {
        file: path,
        position,
        scale,
        mesh: Arc::new(mesh),
        sdf: Arc::new(sdf),
    })
}

fn output(
    ctx: &Ctx,
    o: Option<&raw::RawOutput>,
    origin: &str,
    sim: &Simulation,
) -> Result<OutputSettings, SceneError> {
    let stem = Path::new(origin)
        .file_stem()
        .map_or("scene".to_string(), |s| s.to_string_lossy().into_owned());
    let default_dir = Path::new("output").join(stem);
    let Some(o) = o else {
        return Ok(OutputSettings {
            dir: default_dir,
            frame_every: sim.end_time / 50.0,
            fields: Field::DEFAULT.to_vec(),
            series_every: 1,
        });
    };
    let dir = match &o.dir {
        None => default_dir,
        Some(d) if d.get_ref().is_empty() => {
            return ctx.invalid(d.span(), "output.dir", "is empty", "a directory path")
        }
        Some(d) => d.get_ref().into(),
    };
    let frame_every = match &o.frame_every {
        None => sim.end_time / 50.0,
        Some(f) => ctx.positive(f, "output.frame_every", "s")?,
    };
    let mut fields = o
        .fields
        .as_ref()
        .map_or(Field::DEFAULT.to_vec(), |f| f.get_ref().clone());
    fields.sort();
    fields.dedup();
    let series_every = match &o.series_every {
        None => 1,
        Some(s) => ctx.count(s, "output.series_every", 1, i64::MAX)?,
    };
    Ok(OutputSettings {
        dir,
        frame_every,
        fields,
        series_every,
    })
}
