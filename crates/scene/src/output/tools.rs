//! The tools' surfaces at their poses, for ParaView: `tools_NNNNN.vtu` (one
//! triangle mesh of every collider per frame, cell array `tool` = the collider's
//! index in the scene) and their index `tools.pvd`, beside `frames.pvd` with the same
//! frame numbers and times.
//!
//! Each collider is tessellated once, in its local frame (origin at the shape's
//! reference point): a box as its 12 triangles, a sphere as a UV sphere, a cylinder
//! as a prism with capped ends, a mesh as given, and a half-space as a square of its
//! boundary plane centred under the scene's material (the unbounded solid has no
//! surface to draw; the square spans the scene's extent). Every frame then maps the
//! vertices through the pose the collider's motion gives at the frame's time — the
//! motion the solvers evaluate ([`ColliderSpec::motion`]).

use std::fmt::Write;

use nalgebra::Vector3;

use super::vtu::data_array;
use crate::{ColliderSpec, Scene, Shape};
use deform_core::collider::{Motion, TriangleMesh};

/// Segments around a sphere or cylinder.
const SLICES: usize = 32;

/// The colliders of a scene, tessellated in their local frames.
#[derive(Clone, Debug, Default)]
pub struct ToolSurfaces {
    tools: Vec<(Motion, TriangleMesh)>,
}

/// The tools' surfaces at one time, in world coordinates, m.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ToolFrame {
    /// Vertex positions, m.
    pub vertices: Vec<[f64; 3]>,
    /// Triangles (indices into `vertices`).
    pub triangles: Vec<[u32; 3]>,
    /// For each triangle, the index of its collider in the scene.
    pub tool: Vec<u32>,
}

impl ToolSurfaces {
    /// The tessellated colliders of `scene` (a torus collider, which no solver
    /// accepts, is left out).
    pub fn from_scene(scene: &Scene) -> Self {
        let (lo, hi) = scene_extent(scene);
        let tools = scene
            .colliders
            .iter()
            .filter_map(|c| Some((c.motion(), local_surface(c, lo, hi)?)))
            .collect();
        Self { tools }
    }

    /// Whether there is no tool to draw.
    pub fn is_empty(&self) -> bool {
        self.tools.is_empty()
    }

    /// The surfaces at time `t` (s), written into `out` (cleared first).
    pub fn at(&self, t: f64, out: &mut ToolFrame) {
        out.vertices.clear();
        out.triangles.clear();
        out.tool.clear();
        for (k, (motion, mesh)) in self.tools.iter().enumerate() {
            let (pose, _, _) = motion.evaluate(t);
            let base = out.vertices.len() as u32;
            out.vertices
                .extend(mesh.vertices.iter().map(|v| -> [f64; 3] {
                    (pose.position + pose.orientation * Vector3::from(*v)).into()
                }));
            out.triangles.extend(
                mesh.triangles
                    .iter()
                    .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
            );
            out.tool
                .extend(std::iter::repeat_n(k as u32, mesh.triangles.len()));
        }
    }
}

/// The `.vtu` text of the tools' surfaces: triangles (VTK_TRIANGLE) with the cell
/// array `tool`.
pub fn tools_vtu_bytes(frame: &ToolFrame) -> String {
    let (nv, nt) = (frame.vertices.len(), frame.triangles.len());
    let mut s = String::with_capacity(nv * 40 + nt * 60 + 1024);
    let _ = write!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{nv}\" NumberOfCells=\"{nt}\">\n      <CellData>\n"
    );
    let tool: Vec<u8> = frame
        .tool
        .iter()
        .flat_map(|&k| (k as i32).to_le_bytes())
        .collect();
    data_array(&mut s, "Int32", "tool", 1, &tool);
    s.push_str("      </CellData>\n      <Points>\n");
    let xyz: Vec<u8> = frame
        .vertices
        .iter()
        .flatten()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    data_array(&mut s, "Float64", "position", 3, &xyz);
    s.push_str("      </Points>\n      <Cells>\n");
    let conn: Vec<u8> = frame
        .triangles
        .iter()
        .flatten()
        .flat_map(|&i| i64::from(i).to_le_bytes())
        .collect();
    data_array(&mut s, "Int64", "connectivity", 1, &conn);
    let offs: Vec<u8> = (1..=nt as i64)
        .flat_map(|k| (3 * k).to_le_bytes())
        .collect();
    data_array(&mut s, "Int64", "offsets", 1, &offs);
    // VTK_TRIANGLE = 5.
    data_array(&mut s, "UInt8", "types", 1, &vec![5u8; nt]);
    s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// The box the material lives in: the MPM domain, else the bodies' bounding boxes
/// (with half their size again around them), m.
fn scene_extent(scene: &Scene) -> ([f64; 3], [f64; 3]) {
    if let Some(m) = &scene.mpm {
        return (m.domain_min, m.domain_max);
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for b in &scene.bodies {
        if let Some((a, c)) = b.shape.bounding_box() {
            for d in 0..3 {
                lo[d] = lo[d].min(a[d]);
                hi[d] = hi[d].max(c[d]);
            }
        }
    }
    if !(0..3).all(|d| lo[d] <= hi[d]) {
        return ([-1.0; 3], [1.0; 3]);
    }
    let pad = (0..3).map(|d| hi[d] - lo[d]).fold(0.0, f64::max) * 0.5;
    (lo.map(|x| x - pad), hi.map(|x| x + pad))
}

/// A collider's surface in its local frame (origin at the reference point).
fn local_surface(c: &ColliderSpec, lo: [f64; 3], hi: [f64; 3]) -> Option<TriangleMesh> {
    Some(match &c.shape {
        Shape::Box { min, max } => {
            TriangleMesh::cuboid(std::array::from_fn(|d| 0.5 * (max[d] - min[d])))
        }
        Shape::Sphere { radius, .. } => TriangleMesh::uv_sphere(*radius, SLICES / 2, SLICES),
        Shape::Cylinder {
            axis,
            radius,
            length,
            ..
        } => cylinder(*radius, 0.5 * length, *axis),
        Shape::HalfSpace { point, normal } => {
            let centre: [f64; 3] = std::array::from_fn(|d| 0.5 * (lo[d] + hi[d]) - point[d]);
            let half = 0.5 * (0..3).map(|d| (hi[d] - lo[d]).powi(2)).sum::<f64>().sqrt();
            plane_square(*normal, centre, half)
        }
        Shape::Mesh { mesh, .. } => (**mesh).clone(),
        Shape::Torus { .. } => return None,
    })
}

/// Two unit vectors completing the unit `n` to a right-handed frame.
fn frame_of(n: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let t = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = (t - n * n.dot(&t)).normalize();
    (u, n.cross(&u))
}

/// A capped cylinder about the origin, axis `axis`, outward oriented.
fn cylinder(radius: f64, half_height: f64, axis: [f64; 3]) -> TriangleMesh {
    let a = Vector3::from(axis).normalize();
    let (u, w) = frame_of(a);
    let mut vertices = vec![(-a * half_height).into(), (a * half_height).into()];
    for end in [-1.0, 1.0] {
        for j in 0..SLICES {
            let ph = std::f64::consts::TAU * j as f64 / SLICES as f64;
            let p = (u * ph.cos() + w * ph.sin()) * radius + a * (end * half_height);
            vertices.push(p.into());
        }
    }
    let ring = |end: u32, j: usize| 2 + end * SLICES as u32 + (j % SLICES) as u32;
    let mut triangles = Vec::new();
    for j in 0..SLICES {
        // Bottom cap (normal −a), top cap (+a), side (outward).
        triangles.push([0, ring(0, j + 1), ring(0, j)]);
        triangles.push([1, ring(1, j), ring(1, j + 1)]);
        triangles.push([ring(0, j), ring(0, j + 1), ring(1, j + 1)]);
        triangles.push([ring(0, j), ring(1, j + 1), ring(1, j)]);
    }
    TriangleMesh {
        vertices,
        triangles,
    }
}

/// The square of side 2 `half` in the plane through the origin with normal `normal`,
/// centred at the projection of `centre`, facing along the normal.
fn plane_square(normal: [f64; 3], centre: [f64; 3], half: f64) -> TriangleMesh {
    let n = Vector3::from(normal).normalize();
    let c = Vector3::from(centre);
    let c = c - n * n.dot(&c);
    let (u, w) = frame_of(n);
    let corner = |a: f64, b: f64| -> [f64; 3] { (c + (u * a + w * b) * half).into() };
    TriangleMesh {
        vertices: vec![
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(colliders: &str) -> Scene {
        let text = format!(
            r#"
[simulation]
solver = "mpm"
end_time = 1.0
gravity = [0.0, 0.0, 0.0]

[mpm]
domain_min = [0.0, 0.0, 0.0]
domain_max = [1.0, 1.0, 1.0]
dx = 0.1

[[material]]
name = "jelly"
model = "neo-hookean"
density = 1000.0
youngs_modulus = 1e5
poisson_ratio = 0.3

[[body]]
material = "jelly"
shape = "box"
min = [0.4, 0.4, 0.4]
max = [0.6, 0.6, 0.6]
{colliders}
"#
        );
        Scene::parse(&text, "tools.toml").unwrap()
    }

    #[test]
    fn primitives_move_with_their_motion() {
        let s = scene(
            r#"
[[collider]]
name = "plate"
shape = "box"
min = [0.2, 0.8, 0.2]
max = [0.8, 0.9, 0.8]
motion = "kinematic"
velocity = [0.0, -0.5, 0.0]

[[collider]]
name = "pin"
shape = "cylinder"
center = [0.5, 0.2, 0.5]
axis = [0.0, 0.0, 1.0]
radius = 0.05
length = 0.6

[[collider]]
name = "ball"
shape = "sphere"
center = [0.1, 0.1, 0.1]
radius = 0.05

[[collider]]
name = "ground"
shape = "half-space"
point = [0.0, 0.05, 0.0]
normal = [0.0, 1.0, 0.0]
"#,
        );
        let tools = ToolSurfaces::from_scene(&s);
        let mut f = ToolFrame::default();
        tools.at(0.2, &mut f);
        assert_eq!(f.triangles.len(), f.tool.len());
        let of = |k: u32| -> Vec<[f64; 3]> {
            let mut v: Vec<[f64; 3]> = f
                .triangles
                .iter()
                .zip(&f.tool)
                .filter(|(_, &t)| t == k)
                .flat_map(|(t, _)| t.map(|i| f.vertices[i as usize]))
                .collect();
            v.dedup();
            v
        };
        let bounds = |v: &[[f64; 3]]| {
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for p in v {
                for d in 0..3 {
                    lo[d] = lo[d].min(p[d]);
                    hi[d] = hi[d].max(p[d]);
                }
            }
            (lo, hi)
        };
        let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|d| (a[d] - b[d]).abs() < 1e-12);
        // The plate moved down by 0.5 m/s × 0.2 s.
        let (lo, hi) = bounds(&of(0));
        assert!(
            close(lo, [0.2, 0.7, 0.2]) && close(hi, [0.8, 0.8, 0.8]),
            "{lo:?} {hi:?}"
        );
        // The pin: every side vertex at the radius from the axis, ends at z = 0.2, 0.8.
        let (lo, hi) = bounds(&of(1));
        assert!((lo[2] - 0.2).abs() < 1e-12 && (hi[2] - 0.8).abs() < 1e-12);
        for p in of(1) {
            let r = ((p[0] - 0.5).powi(2) + (p[1] - 0.2).powi(2)).sqrt();
            assert!(r < 0.05 + 1e-12 && (r < 1e-12 || (r - 0.05).abs() < 1e-12));
        }
        // Closed surfaces: the enclosed volume is the primitive's (the tessellation's).
        let volume = |k: u32| -> f64 {
            f.triangles
                .iter()
                .zip(&f.tool)
                .filter(|(_, &t)| t == k)
                .map(|(t, _)| {
                    let [a, b, c] = t.map(|i| Vector3::from(f.vertices[i as usize]));
                    a.dot(&b.cross(&c)) / 6.0
                })
                .sum()
        };
        assert!((volume(0) - 0.6 * 0.1 * 0.6).abs() < 1e-12);
        let prism = 0.5 * SLICES as f64 * (std::f64::consts::TAU / SLICES as f64).sin();
        assert!((volume(1) - prism * 0.05f64.powi(2) * 0.6).abs() < 1e-12);
        assert!(volume(2) > 0.0 && volume(2) < 4.0 / 3.0 * std::f64::consts::PI * 0.05f64.powi(3));
        // The ground: a square in y = 0.05 under the domain's centre.
        let g = of(3);
        assert!(g.iter().all(|p| (p[1] - 0.05).abs() < 1e-12));
        let (lo, hi) = bounds(&g);
        assert!(lo[0] < 0.0 && hi[0] > 1.0 && lo[2] < 0.0 && hi[2] > 1.0);
        // The text: one triangle cell per triangle.
        let xml = tools_vtu_bytes(&f);
        assert!(xml.contains(&format!(
            "NumberOfPoints=\"{}\" NumberOfCells=\"{}\"",
            f.vertices.len(),
            f.triangles.len()
        )));
        assert!(xml.contains("Name=\"tool\""));
    }

    #[test]
    fn keyframes_rotate_the_surface() {
        let s = scene(
            r#"
[[collider]]
name = "finger"
shape = "box"
min = [0.0, 0.0, 0.0]
max = [0.2, 0.1, 0.1]
motion = "keyframes"
keyframes = [
  { time = 0.0, position = [0.1, 0.05, 0.05], rotation = [0.0, 0.0, 0.0] },
  { time = 1.0, position = [0.5, 0.5, 0.5], rotation = [0.0, 0.0, 1.5707963267948966] },
]
"#,
        );
        let tools = ToolSurfaces::from_scene(&s);
        let mut f = ToolFrame::default();
        tools.at(1.0, &mut f);
        // Turned a quarter about z: the long side (x) now lies along y.
        let ext = |d: usize| {
            let v = f.vertices.iter().map(|p| p[d]);
            v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min)
        };
        assert!((ext(0) - 0.1).abs() < 1e-12 && (ext(1) - 0.2).abs() < 1e-12);
        let c: f64 = f.vertices.iter().map(|p| p[0]).sum::<f64>() / f.vertices.len() as f64;
        assert!((c - 0.5).abs() < 1e-12);
    }
}
