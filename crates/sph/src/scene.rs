//! Scene → [`SphSolver`]: the `[sph]` table ([`deform_scene::SphSection`]), the
//! bodies, probes and colliders of a [`Scene`].

use std::path::Path;

use deform_core::collider::{self, Collider};
use deform_core::material::MaterialRegistry;
use deform_scene::sph::SphRegion;
use deform_scene::{self as scene, Scene, Shape, SphSection};

use crate::boundary::{Contact, Load, Prescribed, Probe, Region};
use crate::corrected_gradient::GradientOrder;
use crate::error::SphError;
use crate::implicit::{LinearSolver, NonlinearMethod};
use crate::kernel::KernelKind;
use crate::particles::{Centering, ParticleSet};
use crate::solver::{BodySpec, Boundary, Integrator, SphParams, SphSolver, Support};

/// An error at `sph.key`, prefixed with the key's `file:line:column` (the `[sph]`
/// table's when the key is absent) as the rest of the scene parser does.
fn bad(s: &SphSection, key: &str, problem: impl Into<String>) -> SphError {
    let problem = problem.into();
    match s.location(key) {
        Some(loc) => SphError::SceneValue {
            location: loc.clone(),
            key: key.to_string(),
            problem,
        },
        None => SphError::Scene(format!("`sph.{key}` {problem}")),
    }
}

fn region(s: &SphSection, r: &SphRegion, key: &str) -> Result<Region, SphError> {
    match (r.min, r.max, r.center, r.radius) {
        (Some(min), Some(max), None, None) => Ok(Region::Box { min, max }),
        (None, None, Some(center), Some(radius)) if radius > 0.0 => {
            Ok(Region::Sphere { center, radius })
        }
        _ => Err(bad(
            s,
            key,
            "needs either min and max (a box) or center and a positive radius (a ball)",
        )),
    }
}

fn axis(sec: &SphSection, s: &str, key: &str) -> Result<usize, SphError> {
    match s {
        "x" => Ok(0),
        "y" => Ok(1),
        "z" => Ok(2),
        _ => Err(bad(
            sec,
            key,
            format!("is `{s}`; expected \"x\", \"y\" or \"z\""),
        )),
    }
}

/// Solver settings from the `[sph]` table and `[simulation]`.
pub fn params(scene: &Scene, s: &SphSection) -> Result<SphParams, SphError> {
    let mut p = SphParams {
        gravity: scene.simulation.gravity,
        ..Default::default()
    };
    if let Some(i) = &s.integrator {
        p.integrator = Integrator::from_name(i).ok_or_else(|| {
            bad(
                s,
                "integrator",
                format!("is `{i}`; expected \"symplectic-euler\", \"backward-euler\", \"newmark\" or \"linearised\""),
            )
        })?;
    }
    if let Some(k) = &s.kernel {
        p.kernel = KernelKind::from_name(k).ok_or_else(|| {
            bad(
                s,
                "kernel",
                format!("is `{k}`; expected \"cubic-spline\" or \"cosine\""),
            )
        })?;
    }
    let rule = s.neighbour_rule.as_deref().unwrap_or("fixed-radius");
    p.support = match rule {
        "fixed-radius" => match (s.support, s.support_radius) {
            (Some(_), Some(_)) => {
                return Err(bad(s, "support", "and `sph.support_radius` are exclusive"))
            }
            (Some(k), None) => Support::Spacings(k),
            (None, Some(h)) => Support::Radius(h),
            (None, None) => Support::default(),
        },
        deform_scene::sph::ADAPTIVE => Support::Adaptive {
            factor: s.adaptive_factor.unwrap_or(4.5),
            h_factor: s.adaptive_h_factor.unwrap_or(1.01),
        },
        other => {
            return Err(bad(
                s,
                "neighbour_rule",
                format!("is `{other}`; expected \"fixed-radius\" or \"adaptive\""),
            ))
        }
    };
    let nonneg = |key: &str, v: f64, unit: &str| {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(bad(s, key, format!("is {v}; expected a number ≥ 0{unit}")))
        }
    };
    let positive = |key: &str, v: f64, unit: &str| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(bad(
                s,
                key,
                format!("is {v}; expected a positive number{unit}"),
            ))
        }
    };
    let above_one = |key: &str, v: f64| {
        if v.is_finite() && v > 1.0 {
            Ok(v)
        } else {
            Err(bad(s, key, format!("is {v}; expected a factor > 1")))
        }
    };
    match p.support {
        Support::Spacings(k) => {
            positive("support", k, " (spacings)")?;
        }
        Support::Radius(h) => {
            positive("support_radius", h, " (m)")?;
        }
        Support::Adaptive { factor, h_factor } => {
            above_one("adaptive_factor", factor)?;
            above_one("adaptive_h_factor", h_factor)?;
        }
    }
    if let Some(sp) = s.spacing {
        positive("spacing", sp, " (m)")?;
    }
    if let Some(sp) = s.spacing_per_axis {
        for v in sp {
            positive("spacing_per_axis", v, " (m)")?;
        }
    }
    if let Some(a) = s.hourglass {
        p.hourglass = nonneg("hourglass", a, "")?;
    }
    if let Some(c) = s.damping {
        p.damping = nonneg("damping", c, " (1/s)")?;
    }
    if let Some(c) = &s.contact {
        p.contact = match c.as_str() {
            "projection" => Contact::Projection,
            "penalty" => Contact::Penalty,
            _ => {
                return Err(bad(
                    s,
                    "contact",
                    format!("is `{c}`; expected \"projection\" or \"penalty\""),
                ))
            }
        };
    }
    if let Some(k) = s.penalty_stiffness {
        if !(k > 0.0) {
            return Err(bad(s, "penalty_stiffness", "must be positive (N/m)"));
        }
        p.penalty_stiffness = k;
    }
    if let Some(t) = s.newton_tolerance {
        if !(t > 0.0 && t < 1.0) {
            return Err(bad(
                s,
                "newton_tolerance",
                format!("is {t}; expected 0 < tolerance < 1"),
            ));
        }
        p.newton.tolerance = t;
    }
    if let Some(n) = s.newton_max_iterations {
        if n == 0 {
            return Err(bad(s, "newton_max_iterations", "must be at least 1"));
        }
        p.newton.max_iterations = n;
    }
    if let Some(b) = s.newton_strict {
        p.newton.fail_on_no_convergence = b;
    }
    if let Some(l) = &s.linear_solver {
        p.newton.linear = LinearSolver::from_name(l).ok_or_else(|| {
            bad(
                s,
                "linear_solver",
                format!("is `{l}`; expected \"auto\", \"cholesky\" or \"cg\""),
            )
        })?;
    }
    if let Some(t) = s.cg_tolerance {
        if !(t > 0.0 && t < 1.0) {
            return Err(bad(
                s,
                "cg_tolerance",
                format!("is {t}; expected 0 < tolerance < 1"),
            ));
        }
        p.newton.cg_tolerance = t;
    }
    if let Some(b) = s.line_search {
        p.newton.line_search = b;
    }
    if let Some(b) = s.reuse_factorisation {
        p.newton.reuse_factor = b;
    }
    if let Some(m) = &s.nonlinear_solver {
        p.newton.method = NonlinearMethod::from_name(m).ok_or_else(|| {
            bad(
                s,
                "nonlinear_solver",
                format!("is `{m}`; expected \"newton\" or \"quasi-newton\""),
            )
        })?;
        if p.newton.method == NonlinearMethod::QuasiNewton && p.integrator == Integrator::Linearised
        {
            return Err(bad(
                s,
                "nonlinear_solver",
                "\"quasi-newton\" needs integrator \"backward-euler\" or \"newmark\" (the linearised scheme is one Newton solve)",
            ));
        }
    }
    if let Some(m) = s.lbfgs_history {
        p.newton.lbfgs_history = m;
    }
    if let Some(g) = &s.gradient {
        p.gradient = GradientOrder::from_name(g).ok_or_else(|| {
            bad(
                s,
                "gradient",
                format!("is `{g}`; expected \"linear\" or \"quadratic\""),
            )
        })?;
    }
    if let Some(b) = s.fixed_energy {
        p.fixed_energy = b;
    }
    Ok(p)
}

fn lattice_in_shape(
    shape: &Shape,
    spacing: [f64; 3],
    centering: [Centering; 3],
    corrected: bool,
) -> Result<ParticleSet, SphError> {
    let (lo, hi) = shape
        .bounding_box()
        .ok_or_else(|| SphError::Scene("a body shape must be bounded".into()))?;
    // The face correction of the quadrature is only defined for a box.
    let corrected = corrected && matches!(shape, Shape::Box { .. });
    let set = ParticleSet::lattice_general(lo, hi, spacing, centering, corrected)?;
    if matches!(shape, Shape::Box { .. }) {
        return Ok(set);
    }
    let mut out = ParticleSet::default();
    for (p, v) in set.position.iter().zip(&set.volume) {
        if shape.contains([p.x, p.y, p.z]) {
            out.position.push(*p);
            // Inside a curved shape every point carries its lattice cell.
            out.volume.push(*v);
        }
    }
    Ok(out)
}

fn to_collider(c: &scene::ColliderSpec) -> Result<Collider, SphError> {
    let shape = match c.shape {
        Shape::Box { min, max } => collider::Shape::Box {
            half_extents: std::array::from_fn(|d| 0.5 * (max[d] - min[d])),
        },
        Shape::Sphere { radius, .. } => collider::Shape::Sphere { radius },
        Shape::Cylinder {
            axis,
            radius,
            length,
            ..
        } => collider::Shape::Cylinder {
            radius,
            half_height: 0.5 * length,
            axis,
        },
        Shape::HalfSpace { normal, .. } => collider::Shape::HalfSpace { normal },
        Shape::Mesh { ref sdf, .. } => collider::Shape::Mesh { sdf: sdf.clone() },
        Shape::Torus { .. } => {
            return Err(SphError::Scene(format!(
                "collider `{}`: torus colliders are not supported by the SPH solver",
                c.name
            )))
        }
    };
    let motion = c.motion();
    let boundary = match c.boundary {
        scene::Boundary::Sticky => collider::Boundary::Sticky,
        scene::Boundary::Slip => collider::Boundary::Slip,
        scene::Boundary::Separate => collider::Boundary::Separate,
    };
    let col = Collider {
        name: c.name.clone(),
        shape,
        motion,
        boundary,
        friction: c.friction,
        reference_point: [0.0; 3],
    };
    col.validate()
        .map_err(|e| SphError::Scene(format!("collider `{}`: {e:?}", c.name)))?;
    Ok(col)
}

/// Builds the SPH solver of a scene. `registry` resolves the materials (built-ins and
/// loaded plugins); relative point files are read from the scene file's directory.
pub fn build(scene: &Scene, registry: &MaterialRegistry) -> Result<SphSolver, SphError> {
    let default = SphSection::default();
    let s = scene.sph.as_ref().unwrap_or(&default);
    let params = params(scene, s)?;
    let materials = scene
        .resolve_materials::<f64>(registry)
        .map_err(|e| SphError::Scene(e.to_string()))?;
    // A law with a history (the `viscoelastic` law's Maxwell branches, an Abaqus UMAT
    // with state variables) runs with the explicit integrator, which advances its rows
    // once per step (`history.rs`); an implicit one is refused at its key.
    if params.integrator.is_implicit() {
        let historic = scene
            .materials
            .iter()
            .zip(&materials)
            .enumerate()
            .find(|(i, (_, law))| {
                law.history().is_some() && scene.bodies.iter().any(|b| b.material == *i)
            });
        if let Some((_, (m, _))) = historic {
            return Err(bad(
                s,
                "integrator",
                format!(
                    "is `{}`, but material `{}` (model `{}`) has a history (per-particle \
                     state: Maxwell branches, UMAT state variables), which only the explicit \
                     integrator advances (integrator = \"symplectic-euler\", or leave the key out)",
                    s.integrator.as_deref().unwrap_or("?"),
                    m.name,
                    m.model_name()
                ),
            ));
        }
    }
    let parse_centering = |c: &str, key: &str| match c {
        "node" => Ok(Centering::Node),
        "cell" => Ok(Centering::Cell),
        _ => Err(bad(
            s,
            key,
            format!("is `{c}`; expected \"node\" or \"cell\""),
        )),
    };
    let centering = match (&s.centering, &s.centering_per_axis) {
        (Some(_), Some(_)) => {
            return Err(bad(
                s,
                "centering_per_axis",
                "and `sph.centering` are exclusive",
            ))
        }
        (Some(c), None) => [parse_centering(c, "centering")?; 3],
        (None, Some(c)) => [
            parse_centering(&c[0], "centering_per_axis")?,
            parse_centering(&c[1], "centering_per_axis")?,
            parse_centering(&c[2], "centering_per_axis")?,
        ],
        (None, None) => [Centering::Node; 3],
    };
    let corrected = match s.quadrature.as_deref() {
        None | Some("volume") => false,
        Some("corrected") => true,
        Some(q) => {
            return Err(bad(
                s,
                "quadrature",
                format!("is `{q}`; expected \"volume\" or \"corrected\""),
            ))
        }
    };
    let base = Path::new(&scene.origin).parent().unwrap_or(Path::new("."));
    let f0 = s
        .initial_deformation
        .map(|f| (f, s.initial_deformation_anchor.unwrap_or([0.0; 3])));
    for (k, pts) in s.points.iter().enumerate() {
        if pts.body == 0 || pts.body > scene.bodies.len() {
            return Err(bad(
                s,
                &format!("points.{}", k + 1),
                format!(
                    "has body = {}; expected a body number 1..={}",
                    pts.body,
                    scene.bodies.len()
                ),
            ));
        }
    }
    let mut bodies = Vec::new();
    for (k, b) in scene.bodies.iter().enumerate() {
        let particles = match s.points.iter().find(|p| p.body == k + 1) {
            Some(p) => ParticleSet::from_file(&base.join(&p.file), p.volume)?,
            None => {
                let h = match (s.spacing, s.spacing_per_axis) {
                    (Some(h), None) => [h; 3],
                    (None, Some(h)) => h,
                    (Some(_), Some(_)) => {
                        return Err(bad(
                            s,
                            "spacing",
                            "and `sph.spacing_per_axis` are exclusive",
                        ))
                    }
                    (None, None) => {
                        return Err(bad(
                            s,
                            "spacing",
                            "is required to sample bodies on a lattice (m)",
                        ))
                    }
                };
                lattice_in_shape(&b.shape, h, centering, corrected)?
            }
        };
        let m = &scene.materials[b.material];
        bodies.push(BodySpec {
            particles,
            material: materials[b.material].clone(),
            material_name: m.name.clone(),
            material_id: b.material as u32,
            density: m.density,
            velocity: b.velocity,
            angular_velocity: b.angular_velocity.map(|w| (w, b.shape.reference_point())),
            initial_deformation: f0,
        });
    }
    let mut boundary = Boundary::default();
    for (k, r) in s.fixed.iter().enumerate() {
        boundary
            .fixed
            .push(region(s, r, &format!("fixed.{}", k + 1))?);
    }
    for (k, p) in s.prescribed.iter().enumerate() {
        boundary.prescribed.push(Prescribed {
            region: region(s, &p.region, &format!("prescribed.{}", k + 1))?,
            velocity: p.velocity,
            start: p.start.unwrap_or(0.0),
            stop: p.stop.unwrap_or(f64::INFINITY),
        });
    }
    for (k, l) in s.load.iter().enumerate() {
        boundary.loads.push(Load {
            region: region(s, &l.region, &format!("load.{}", k + 1))?,
            force: l.force,
            release_time: l.release_time.unwrap_or(f64::INFINITY),
        });
    }
    for p in &scene.probes {
        boundary.probes.push(Probe {
            name: p.name.clone(),
            region: Region::Shape(p.region.clone()),
        });
    }
    for c in &scene.colliders {
        boundary.colliders.push(to_collider(c)?);
    }
    if let Some(vp) = &s.velocity_profile {
        boundary.velocity_profile = Some((
            axis(s, &vp.component, "velocity_profile")?,
            axis(s, &vp.axis, "velocity_profile")?,
            vp.amplitude,
            vp.length,
            vp.power.unwrap_or(2.0),
        ));
    }
    SphSolver::new(bodies, params, boundary)
}
