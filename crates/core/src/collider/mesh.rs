//! Triangle meshes for tool geometry: loading Wavefront OBJ and STL (ASCII and binary)
//! into an indexed [`TriangleMesh`], and the exact point–triangle distance and solid
//! angle that the signed distance field ([`super::sdf`]) is built from.
//!
//! Units are whatever the file uses; deform reads them as metres (scale the mesh with
//! [`TriangleMesh::scaled`] if the file is in millimetres). Only geometry is read: OBJ
//! `v` and `f` records (polygons are fan-triangulated, negative indices count from the
//! end, `v/vt/vn` references use the vertex index), STL facets (the stored facet
//! normal is ignored; orientation comes from the vertex order).

use std::path::Path;

use nalgebra::Vector3;

/// Why a mesh could not be read or used.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read.
    #[error("{path}: {error}")]
    Io {
        /// File path.
        path: String,
        /// The I/O error.
        #[source]
        error: std::io::Error,
    },
    /// A line (OBJ, ASCII STL) or record (binary STL) is malformed.
    #[error("{origin}:{line}: {why}")]
    Parse {
        /// File name (or `<memory>`).
        origin: String,
        /// 1-based line (text formats) or triangle record (binary STL).
        line: usize,
        /// What is wrong.
        why: String,
    },
    /// The file extension is neither `.obj` nor `.stl`.
    #[error("{0}: unknown mesh format (expected .obj or .stl)")]
    UnknownFormat(String),
    /// No triangles.
    #[error("{0}: the mesh has no triangles")]
    Empty(String),
    /// A vertex coordinate is NaN or infinite.
    #[error("{origin}: vertex {index} is not finite")]
    NonFinite {
        /// File name.
        origin: String,
        /// Vertex index (0-based).
        index: usize,
    },
    /// The requested signed distance field is unusable (spacing, size).
    #[error("signed distance field: {0}")]
    Sdf(String),
}

/// An indexed triangle mesh. Triangles are counter-clockwise seen from outside for an
/// outward orientation (the sign of the distance field does not depend on it).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions, m.
    pub vertices: Vec<[f64; 3]>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// Reads an `.obj` or `.stl` file (chosen by extension, case-insensitive).
    pub fn load(path: &Path) -> Result<Self, MeshError> {
        let origin = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|error| MeshError::Io {
            path: origin.clone(),
            error,
        })?;
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "obj" => Self::from_obj(&String::from_utf8_lossy(&bytes), &origin),
            "stl" => Self::from_stl(&bytes, &origin),
            _ => Err(MeshError::UnknownFormat(origin)),
        }
    }

    /// Parses Wavefront OBJ text.
    pub fn from_obj(text: &str, origin: &str) -> Result<Self, MeshError> {
        let mut mesh = TriangleMesh::default();
        let err = |line: usize, why: String| MeshError::Parse {
            origin: origin.into(),
            line,
            why,
        };
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            let content = raw.split('#').next().unwrap_or("");
            let mut it = content.split_whitespace();
            match it.next() {
                Some("v") => {
                    let mut p = [0.0; 3];
                    for (d, slot) in p.iter_mut().enumerate() {
                        let s = it.next().ok_or_else(|| {
                            err(line, format!("vertex needs 3 coordinates, got {d}"))
                        })?;
                        *slot = s
                            .parse()
                            .map_err(|_| err(line, format!("`{s}` is not a number")))?;
                    }
                    mesh.vertices.push(p);
                }
                Some("f") => {
                    let n = mesh.vertices.len() as i64;
                    let mut poly = Vec::with_capacity(4);
                    for s in it {
                        let first = s.split('/').next().unwrap_or("");
                        let i: i64 = first
                            .parse()
                            .map_err(|_| err(line, format!("`{s}` is not a vertex index")))?;
                        let idx = if i > 0 { i - 1 } else { n + i };
                        if i == 0 || idx < 0 || idx >= n {
                            return Err(err(
                                line,
                                format!("vertex index {i} out of range (1..={n} or negative)"),
                            ));
                        }
                        poly.push(idx as u32);
                    }
                    if poly.len() < 3 {
                        return Err(err(
                            line,
                            format!("a face needs ≥ 3 vertices, got {}", poly.len()),
                        ));
                    }
                    for j in 1..poly.len() - 1 {
                        mesh.triangles.push([poly[0], poly[j], poly[j + 1]]);
                    }
                }
                _ => {}
            }
        }
        mesh.checked(origin)
    }

    /// Parses STL, binary or ASCII. A file is binary when its length is exactly
    /// 84 + 50 n bytes for the triangle count n in its header; otherwise it must be
    /// ASCII (`solid … facet … vertex x y z …`).
    pub fn from_stl(bytes: &[u8], origin: &str) -> Result<Self, MeshError> {
        if bytes.len() >= 84 {
            let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
            if n.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()) {
                return Self::from_binary_stl(bytes, n, origin);
            }
        }
        let text = std::str::from_utf8(bytes).map_err(|_| MeshError::Parse {
            origin: origin.into(),
            line: 1,
            why: "neither binary STL (size ≠ 84 + 50 n) nor UTF-8 ASCII STL".into(),
        })?;
        Self::from_ascii_stl(text, origin)
    }

    fn from_binary_stl(bytes: &[u8], n: usize, origin: &str) -> Result<Self, MeshError> {
        let mut soup = Vec::with_capacity(3 * n);
        for t in 0..n {
            let rec = &bytes[84 + 50 * t..84 + 50 * (t + 1)];
            for v in 0..3 {
                let at = 12 + 12 * v;
                let f = |o: usize| {
                    f32::from_le_bytes([
                        rec[at + o],
                        rec[at + o + 1],
                        rec[at + o + 2],
                        rec[at + o + 3],
                    ]) as f64
                };
                soup.push([f(0), f(4), f(8)]);
            }
        }
        Self::from_soup(soup).checked(origin)
    }

    fn from_ascii_stl(text: &str, origin: &str) -> Result<Self, MeshError> {
        let mut soup = Vec::new();
        let mut in_facet = 0usize;
        let mut ended = false;
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            let mut it = raw.split_whitespace();
            match it.next() {
                Some("vertex") => {
                    let mut p = [0.0; 3];
                    for slot in p.iter_mut() {
                        let s = it.next().ok_or_else(|| MeshError::Parse {
                            origin: origin.into(),
                            line,
                            why: "vertex needs 3 coordinates".into(),
                        })?;
                        *slot = s.parse().map_err(|_| MeshError::Parse {
                            origin: origin.into(),
                            line,
                            why: format!("`{s}` is not a number"),
                        })?;
                    }
                    soup.push(p);
                    in_facet += 1;
                }
                Some("endfacet") => {
                    if in_facet != 3 {
                        return Err(MeshError::Parse {
                            origin: origin.into(),
                            line,
                            why: format!("a facet needs 3 vertices, got {in_facet}"),
                        });
                    }
                    in_facet = 0;
                }
                Some("endsolid") => ended = true,
                _ => {}
            }
        }
        if soup.len() % 3 != 0 || in_facet != 0 || !ended {
            return Err(MeshError::Parse {
                origin: origin.into(),
                line: text.lines().count(),
                why: "truncated ASCII STL (unterminated facet or no `endsolid`)".into(),
            });
        }
        Self::from_soup(soup).checked(origin)
    }

    /// Welds a triangle soup (3 vertices per triangle) by exact coordinate equality.
    fn from_soup(soup: Vec<[f64; 3]>) -> Self {
        use std::collections::HashMap;
        let mut index: HashMap<[u64; 3], u32> = HashMap::new();
        let mut mesh = TriangleMesh::default();
        let mut ids = Vec::with_capacity(soup.len());
        for p in soup {
            let key = p.map(|x| (x + 0.0).to_bits());
            let id = *index.entry(key).or_insert_with(|| {
                mesh.vertices.push(p);
                (mesh.vertices.len() - 1) as u32
            });
            ids.push(id);
        }
        mesh.triangles = ids.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
        mesh
    }

    fn checked(self, origin: &str) -> Result<Self, MeshError> {
        if let Some(index) = self
            .vertices
            .iter()
            .position(|v| !v.iter().all(|x| x.is_finite()))
        {
            return Err(MeshError::NonFinite {
                origin: origin.into(),
                index,
            });
        }
        if self.triangles.is_empty() {
            return Err(MeshError::Empty(origin.into()));
        }
        Ok(self)
    }

    /// Writes binary STL (f32 coordinates, facet normals from the vertex order).
    pub fn to_binary_stl(&self) -> Vec<u8> {
        let mut out = vec![0u8; 80];
        out.extend_from_slice(&(self.triangles.len() as u32).to_le_bytes());
        for t in &self.triangles {
            let [a, b, c] = self.corners(t);
            let n = (b - a).cross(&(c - a));
            let n = n.try_normalize(0.0).unwrap_or_else(Vector3::zeros);
            for v in [n, a, b, c] {
                for d in 0..3 {
                    out.extend_from_slice(&(v[d] as f32).to_le_bytes());
                }
            }
            out.extend_from_slice(&[0, 0]);
        }
        out
    }

    /// Writes ASCII STL.
    pub fn to_ascii_stl(&self, name: &str) -> String {
        use std::fmt::Write;
        let mut s = format!("solid {name}\n");
        for t in &self.triangles {
            let [a, b, c] = self.corners(t);
            let n = (b - a)
                .cross(&(c - a))
                .try_normalize(0.0)
                .unwrap_or_else(Vector3::zeros);
            let _ = writeln!(
                s,
                "  facet normal {:e} {:e} {:e}\n    outer loop",
                n.x, n.y, n.z
            );
            for v in [a, b, c] {
                let _ = writeln!(s, "      vertex {:e} {:e} {:e}", v.x, v.y, v.z);
            }
            s.push_str("    endloop\n  endfacet\n");
        }
        let _ = writeln!(s, "endsolid {name}");
        s
    }

    /// A copy with every vertex multiplied by `factor` (e.g. 1e-3 for a file in mm).
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            vertices: self
                .vertices
                .iter()
                .map(|v| v.map(|x| x * factor))
                .collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// A copy with vertex coordinate d multiplied by `factors[d]` (a non-uniform scale;
    /// positive factors keep the orientation).
    pub fn scaled_by(&self, factors: [f64; 3]) -> Self {
        Self {
            vertices: self
                .vertices
                .iter()
                .map(|v| std::array::from_fn(|d| v[d] * factors[d]))
                .collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// Enclosed volume, m³: |Σ_t a·(b × c)| / 6 over the triangles (the divergence
    /// theorem; exact for a closed mesh of either orientation, meaningless for an open
    /// one).
    pub fn volume(&self) -> f64 {
        let v: f64 = self
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                a.dot(&b.cross(&c))
            })
            .sum();
        v.abs() / 6.0
    }

    /// A copy with every vertex moved by `offset`, m.
    pub fn translated(&self, offset: [f64; 3]) -> Self {
        Self {
            vertices: self
                .vertices
                .iter()
                .map(|v| std::array::from_fn(|d| v[d] + offset[d]))
                .collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// Axis-aligned bounds (min, max) of the vertices, m.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            for d in 0..3 {
                lo[d] = lo[d].min(v[d]);
                hi[d] = hi[d].max(v[d]);
            }
        }
        (lo, hi)
    }

    /// The closed box [−h, h] as 12 outward-oriented triangles.
    pub fn cuboid(half_extents: [f64; 3]) -> Self {
        let [hx, hy, hz] = half_extents;
        let vertices = (0..8)
            .map(|i| {
                [
                    if i & 1 == 0 { -hx } else { hx },
                    if i & 2 == 0 { -hy } else { hy },
                    if i & 4 == 0 { -hz } else { hz },
                ]
            })
            .collect();
        // Quads (outward, counter-clockwise) split in two.
        let quads = [
            [0, 4, 6, 2], // −x
            [1, 3, 7, 5], // +x
            [0, 1, 5, 4], // −y
            [2, 6, 7, 3], // +y
            [0, 2, 3, 1], // −z
            [4, 5, 7, 6], // +z
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        Self {
            vertices,
            triangles,
        }
    }

    /// A UV sphere of `radius` centred at the origin (`stacks` ≥ 2, `slices` ≥ 3),
    /// outward oriented; vertices lie on the sphere.
    pub fn uv_sphere(radius: f64, stacks: usize, slices: usize) -> Self {
        use std::f64::consts::PI;
        let stacks = stacks.max(2);
        let slices = slices.max(3);
        let mut vertices = vec![[0.0, 0.0, radius]];
        for i in 1..stacks {
            let th = PI * i as f64 / stacks as f64;
            for j in 0..slices {
                let ph = 2.0 * PI * j as f64 / slices as f64;
                vertices.push([
                    radius * th.sin() * ph.cos(),
                    radius * th.sin() * ph.sin(),
                    radius * th.cos(),
                ]);
            }
        }
        vertices.push([0.0, 0.0, -radius]);
        let south = (vertices.len() - 1) as u32;
        let ring = |i: usize, j: usize| (1 + (i - 1) * slices + j % slices) as u32;
        let mut triangles = Vec::new();
        for j in 0..slices {
            triangles.push([0, ring(1, j), ring(1, j + 1)]);
            triangles.push([south, ring(stacks - 1, j + 1), ring(stacks - 1, j)]);
        }
        for i in 1..stacks - 1 {
            for j in 0..slices {
                let (a, b, c, d) = (
                    ring(i, j),
                    ring(i, j + 1),
                    ring(i + 1, j),
                    ring(i + 1, j + 1),
                );
                triangles.push([a, c, d]);
                triangles.push([a, d, b]);
            }
        }
        Self {
            vertices,
            triangles,
        }
    }

    /// The corner positions of triangle `t`.
    #[inline]
    pub(crate) fn corners(&self, t: &[u32; 3]) -> [Vector3<f64>; 3] {
        t.map(|i| Vector3::from(self.vertices[i as usize]))
    }
}

/// Squared distance from `p` to the triangle (a, b, c): the closest point by Voronoi
/// region (Ericson, "Real-Time Collision Detection", 2005, §5.1.5).
pub(crate) fn point_triangle_distance_squared(
    p: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> f64 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.norm_squared();
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return bp.norm_squared();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (ap - ab * v).norm_squared();
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return cp.norm_squared();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (ap - ac * w).norm_squared();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (bp - (c - b) * w).norm_squared();
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (ap - ab * v - ac * w).norm_squared()
}

/// Signed solid angle (sr) the triangle (a, b, c) subtends at `p`, positive when the
/// triangle is counter-clockwise seen from `p`'s side opposite its normal (van Oosterom
/// & Strackee 1983, "The solid angle of a plane triangle", IEEE Trans. Biomed. Eng.).
pub(crate) fn solid_angle(
    p: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> f64 {
    let (a, b, c) = (a - p, b - p, c - p);
    let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
    let num = a.dot(&b.cross(&c));
    let den = la * lb * lc + a.dot(&b) * lc + b.dot(&c) * la + c.dot(&a) * lb;
    2.0 * num.atan2(den)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obj_with_quads_negative_indices_and_slashes() {
        let text = "# a unit square pyramid\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\n\
                    f 4/1/1 3/2/2 2/3/3 1/4/4\nf 1 2 5\nf 2 3 5\nf -3 -2 -1\nf 4 1 5 # last\n";
        let m = TriangleMesh::from_obj(text, "pyr.obj").unwrap();
        assert_eq!(m.vertices.len(), 5);
        assert_eq!(m.triangles.len(), 6);
        assert_eq!(m.triangles[0], [3, 2, 1]);
        assert_eq!(m.triangles[1], [3, 1, 0]);
        assert_eq!(m.triangles[4], [2, 3, 4]);
        let bad = TriangleMesh::from_obj("v 0 0 0\nv 1 0 0\nf 1 2 3\n", "bad.obj");
        match bad {
            Err(MeshError::Parse { line: 3, .. }) => {}
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            TriangleMesh::from_obj("v 0 0 0\n", "e.obj"),
            Err(MeshError::Empty(_))
        ));
        assert!(matches!(
            TriangleMesh::from_obj("v 0 x 0\n", "e.obj"),
            Err(MeshError::Parse { line: 1, .. })
        ));
    }

    #[test]
    fn stl_binary_and_ascii_round_trip() {
        let cube = TriangleMesh::cuboid([0.5, 0.25, 0.125]);
        let bin = cube.to_binary_stl();
        assert_eq!(bin.len(), 84 + 50 * 12);
        let back = TriangleMesh::from_stl(&bin, "cube.stl").unwrap();
        assert_eq!(back.triangles.len(), 12);
        assert_eq!(back.vertices.len(), 8, "welded");
        let ascii = cube.to_ascii_stl("cube");
        let back2 = TriangleMesh::from_stl(ascii.as_bytes(), "cube.stl").unwrap();
        assert_eq!(back2, back);
        // Same triangles as the original (coordinates are exact in f32).
        for (t, u) in cube.triangles.iter().zip(&back.triangles) {
            assert_eq!(cube.corners(t), back.corners(u));
        }
        let truncated = &ascii[..ascii.len() / 2];
        assert!(TriangleMesh::from_stl(truncated.as_bytes(), "t.stl").is_err());
    }

    #[test]
    fn distance_regions() {
        let a = Vector3::new(0.0, 0.0, 0.0);
        let b = Vector3::new(1.0, 0.0, 0.0);
        let c = Vector3::new(0.0, 1.0, 0.0);
        let d = |p: [f64; 3]| point_triangle_distance_squared(&Vector3::from(p), &a, &b, &c).sqrt();
        assert!((d([0.2, 0.2, 0.5]) - 0.5).abs() < 1e-15); // face
        assert!((d([-1.0, -1.0, 0.0]) - 2f64.sqrt()).abs() < 1e-15); // vertex a
        assert!((d([0.5, -2.0, 0.0]) - 2.0).abs() < 1e-15); // edge ab
        assert!((d([1.0, 1.0, 0.0]) - 0.5f64.sqrt()).abs() < 1e-15); // edge bc
        assert!((d([3.0, 0.0, 4.0]) - 20f64.sqrt()).abs() < 1e-15); // vertex b
    }

    #[test]
    fn winding_number_of_a_closed_mesh() {
        let m = TriangleMesh::uv_sphere(1.0, 8, 12);
        let w = |p: [f64; 3]| {
            let p = Vector3::from(p);
            m.triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = m.corners(t);
                    solid_angle(&p, &a, &b, &c)
                })
                .sum::<f64>()
                / (4.0 * std::f64::consts::PI)
        };
        assert!((w([0.1, 0.2, -0.3]) - 1.0).abs() < 1e-12);
        assert!(w([2.0, 0.0, 0.0]).abs() < 1e-12);
    }
}
