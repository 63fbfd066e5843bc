//! A signed distance field φ sampled on a regular grid around a triangle mesh, for
//! tools whose geometry is a mesh ([`super::Shape::Mesh`]).
//!
//! Construction (once, when the scene is loaded): at every grid node, the exact
//! distance to the nearest triangle (closest point by Voronoi region) and the sign from
//! the generalised winding number w(x) = Σ_t Ω_t(x) / 4π (Jacobson et al. 2013, "Robust
//! inside-outside segmentation using generalized winding numbers"; Ω_t the signed
//! solid angle of triangle t, van Oosterom & Strackee 1983): inside where |w| > ½. The
//! winding number is 1 inside and 0 outside a closed mesh of either orientation, and
//! degrades gracefully for small holes or self-intersections, where pseudo-normal
//! signs (Bærentzen & Aanæs 2005) flip whole regions.
//!
//! Query: φ by trilinear interpolation of the node values, and its exact gradient
//! (piecewise bilinear in each cell), normalised for the outward normal. Outside the
//! grid box φ is continued as φ(clamp(x)) + |x − clamp(x)|, a conservative
//! (over-)estimate that is positive because the box is padded beyond the mesh.
//! Interpolation error near the surface is O(h²) times the curvature; flat faces and
//! their normals are reproduced up to the node spacing at edges and corners.

use nalgebra::Vector3;

use super::mesh::{point_triangle_distance_squared, solid_angle, MeshError, TriangleMesh};

/// Largest number of grid nodes a field may have (≈ 128 MB of f64).
pub const MAX_SDF_NODES: usize = 16 << 20;

/// A signed distance field on a regular grid (negative inside), in the mesh's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshSdf {
    /// Position of node (0, 0, 0), m.
    origin: [f64; 3],
    /// Node spacing, m.
    spacing: f64,
    /// Nodes per axis (≥ 2).
    dims: [usize; 3],
    /// φ at node (i, j, k), index (i · ny + j) · nz + k, m.
    values: Vec<f64>,
}

impl MeshSdf {
    /// Samples the signed distance of `mesh` with node spacing `spacing` (m) on a box
    /// that pads the mesh bounds by `padding` (m, at least one spacing is used).
    ///
    /// Cost: nodes × triangles distance and solid-angle evaluations, ≈ 20 ns each on
    /// one core of the development machine (e.g. 32³ nodes × 6240 triangles: 4.4 s on
    /// one core), shared by the machine's threads.
    pub fn from_mesh(mesh: &TriangleMesh, spacing: f64, padding: f64) -> Result<Self, MeshError> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(MeshError::Sdf(format!(
                "spacing must be finite and > 0, got {spacing}"
            )));
        }
        if mesh.triangles.is_empty() {
            return Err(MeshError::Empty("<mesh>".into()));
        }
        let nv = mesh.vertices.len();
        if let Some(t) = mesh
            .triangles
            .iter()
            .find(|t| t.iter().any(|&i| i as usize >= nv))
        {
            return Err(MeshError::Sdf(format!(
                "triangle {t:?} refers to a vertex ≥ {nv}"
            )));
        }
        if let Some(index) = mesh
            .vertices
            .iter()
            .position(|v| !v.iter().all(|x| x.is_finite()))
        {
            return Err(MeshError::NonFinite {
                origin: "<mesh>".into(),
                index,
            });
        }
        let (origin, nodes) = Self::grid(mesh, spacing, padding);
        let mut dims = [0usize; 3];
        for d in 0..3 {
            let n = nodes[d];
            if !(n.is_finite() && n <= MAX_SDF_NODES as f64) {
                return Err(MeshError::Sdf(format!(
                    "{n:e} nodes along axis {d} exceed the limit of {MAX_SDF_NODES} nodes; use a coarser spacing"
                )));
            }
            dims[d] = n as usize;
        }
        let total = dims[0]
            .checked_mul(dims[1])
            .and_then(|x| x.checked_mul(dims[2]))
            .filter(|&n| n <= MAX_SDF_NODES)
            .ok_or_else(|| {
                MeshError::Sdf(format!(
                    "{dims:?} nodes exceed the limit of {MAX_SDF_NODES}; use a coarser spacing"
                ))
            })?;
        let tris: Vec<[Vector3<f64>; 3]> = mesh.triangles.iter().map(|t| mesh.corners(t)).collect();
        // Slabs of constant i on the machine's threads: every node is independent, so
        // the field does not depend on the thread count.
        let mut values = vec![0.0; total];
        let slab = dims[1] * dims[2];
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        let per = dims[0].div_ceil(threads.clamp(1, dims[0])) * slab;
        std::thread::scope(|scope| {
            for (c, chunk) in values.chunks_mut(per).enumerate() {
                let tris = &tris;
                scope.spawn(move || {
                    for (n, v) in chunk.iter_mut().enumerate() {
                        let node = c * per + n;
                        let (i, j, k) = (node / slab, (node / dims[2]) % dims[1], node % dims[2]);
                        let p = Vector3::new(
                            origin[0] + i as f64 * spacing,
                            origin[1] + j as f64 * spacing,
                            origin[2] + k as f64 * spacing,
                        );
                        *v = signed_distance_exact(tris, &p);
                    }
                });
            }
        });
        Ok(Self {
            origin,
            spacing,
            dims,
            values,
        })
    }

    /// The grid [`from_mesh`](Self::from_mesh) would sample for these arguments,
    /// without sampling it: the position of node (0, 0, 0) (m) and the node count per
    /// axis (as `f64`, possibly huge; at least 2). Their product is the field's size,
    /// checked against [`MAX_SDF_NODES`].
    pub fn grid(mesh: &TriangleMesh, spacing: f64, padding: f64) -> ([f64; 3], [f64; 3]) {
        let pad = if padding.is_finite() {
            padding.max(spacing)
        } else {
            spacing
        };
        let (lo, hi) = mesh.bounds();
        let origin: [f64; 3] = std::array::from_fn(|d| lo[d] - pad);
        let nodes =
            std::array::from_fn(|d| (((hi[d] + pad - origin[d]) / spacing).ceil() + 1.0).max(2.0));
        (origin, nodes)
    }

    /// Position of node (0, 0, 0), m.
    pub fn origin(&self) -> [f64; 3] {
        self.origin
    }

    /// Node spacing, m.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Nodes per axis.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// φ at every node, m, index (i · ny + j) · nz + k.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    #[inline(always)]
    /// Centre and half extents (m, local frame) of the sampled box, which holds the
    /// solid: outside it the field is positive.
    pub(crate) fn bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        let half = Vector3::from(std::array::from_fn(|d| {
            0.5 * (self.dims[d] - 1) as f64 * self.spacing
        }));
        (Vector3::from(self.origin) + half, half)
    }

    fn at(&self, i: usize, j: usize, k: usize) -> f64 {
        self.values[(i * self.dims[1] + j) * self.dims[2] + k]
    }

    /// Interpolated signed distance (m) and outward unit normal at local point `p`.
    pub fn signed_distance(&self, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let h = self.spacing;
        // Clamp into the box [origin, origin + (n − 1) h].
        let mut q = *p;
        for d in 0..3 {
            let hi = self.origin[d] + (self.dims[d] - 1) as f64 * h;
            q[d] = q[d].clamp(self.origin[d], hi);
        }
        let mut cell = [0usize; 3];
        let mut t = [0.0; 3];
        for d in 0..3 {
            let s = (q[d] - self.origin[d]) / h;
            let c = (s.floor().max(0.0) as usize).min(self.dims[d] - 2);
            cell[d] = c;
            t[d] = (s - c as f64).clamp(0.0, 1.0);
        }
        let [i, j, k] = cell;
        let c = |a: usize, b: usize, e: usize| self.at(i + a, j + b, k + e);
        let (u, v, w) = (t[0], t[1], t[2]);
        // Bilinear in (v, w) on the faces u = 0 and u = 1, etc.
        let c00 = c(0, 0, 0) * (1.0 - w) + c(0, 0, 1) * w;
        let c01 = c(0, 1, 0) * (1.0 - w) + c(0, 1, 1) * w;
        let c10 = c(1, 0, 0) * (1.0 - w) + c(1, 0, 1) * w;
        let c11 = c(1, 1, 0) * (1.0 - w) + c(1, 1, 1) * w;
        let c0 = c00 * (1.0 - v) + c01 * v;
        let c1 = c10 * (1.0 - v) + c11 * v;
        let phi = c0 * (1.0 - u) + c1 * u;
        let dphi_du = c1 - c0;
        let dphi_dv = (c01 - c00) * (1.0 - u) + (c11 - c10) * u;
        let dz = |a: usize, b: usize| c(a, b, 1) - c(a, b, 0);
        let dphi_dw = (dz(0, 0) * (1.0 - v) + dz(0, 1) * v) * (1.0 - u)
            + (dz(1, 0) * (1.0 - v) + dz(1, 1) * v) * u;
        let grad = Vector3::new(dphi_du, dphi_dv, dphi_dw) / h;
        let out = p - q;
        let off = out.norm();
        if off > 0.0 {
            return (phi + off, out / off);
        }
        let n = grad.norm();
        let normal = if n > 0.0 { grad / n } else { Vector3::y() };
        (phi, normal)
    }
}

/// Exact signed distance to a triangle set: nearest-triangle distance, sign by the
/// winding number (inside where |w| > ½).
pub fn signed_distance_exact(tris: &[[Vector3<f64>; 3]], p: &Vector3<f64>) -> f64 {
    let mut d2 = f64::INFINITY;
    let mut omega = 0.0;
    for [a, b, c] in tris {
        d2 = d2.min(point_triangle_distance_squared(p, a, b, c));
        omega += solid_angle(p, a, b, c);
    }
    let w = omega / (4.0 * std::f64::consts::PI);
    let d = d2.sqrt();
    if w.abs() > 0.5 {
        -d
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_field_matches_the_box_distance() {
        let h = [0.3, 0.2, 0.1];
        let mesh = TriangleMesh::cuboid(h);
        let sdf = MeshSdf::from_mesh(&mesh, 0.02, 0.06).unwrap();
        let exact = crate::collider::Shape::Box { half_extents: h };
        let mut worst: f64 = 0.0;
        let mut worst_n: f64 = 0.0;
        // A deterministic scatter of points in and around the box.
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let p = Vector3::new(
                (rnd() - 0.5) * 0.8,
                (rnd() - 0.5) * 0.6,
                (rnd() - 0.5) * 0.4,
            );
            let (phi, n) = sdf.signed_distance(&p);
            let (want, wn) = exact.signed_distance(&p);
            worst = worst.max((phi - want).abs());
            // Away from edges (where the exact normal jumps), normals agree.
            let q = p.abs() - Vector3::from(h);
            let mut sorted = [q.x, q.y, q.z];
            sorted.sort_by(f64::total_cmp);
            if want < 0.0 && sorted[2] - sorted[1] > 0.045 {
                worst_n = worst_n.max((n - wn).norm());
            }
        }
        // Trilinear interpolation of a piecewise-linear field: exact on faces, off by
        // at most ~h/2 near edges and corners (where the field has a kink).
        assert!(worst < 0.5 * 0.02, "worst |Δφ| = {worst}");
        assert!(worst_n < 1e-9, "worst |Δn| = {worst_n}");
        // Signs: centre inside, far point outside (beyond the box: continued).
        assert!(sdf.signed_distance(&Vector3::zeros()).0 < -0.09);
        let (far, n) = sdf.signed_distance(&Vector3::new(2.0, 0.0, 0.0));
        assert!((far - 1.7).abs() < 1e-9 && (n - Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn sphere_field_converges_and_its_gradient_is_the_radial_direction() {
        let r = 0.25;
        let mesh = TriangleMesh::uv_sphere(r, 24, 48);
        let tris: Vec<[Vector3<f64>; 3]> = mesh.triangles.iter().map(|t| mesh.corners(t)).collect();
        // (vs the exact mesh field, vs the sphere, normal vs the radial direction)
        let mut errs = Vec::new();
        for h in [0.04, 0.02] {
            let sdf = MeshSdf::from_mesh(&mesh, h, 0.12).unwrap();
            let (mut e_mesh, mut e_sphere, mut e_n) = (0.0f64, 0.0f64, 0.0f64);
            for i in 0..300 {
                // Fibonacci directions.
                let z = 1.0 - 2.0 * ((i as f64 + 0.5) / 300.0);
                let az = i as f64 * 2.399_963_229_728_653;
                let s = (1.0 - z * z).sqrt();
                let dir = Vector3::new(s * az.cos(), s * az.sin(), z);
                for rad in [0.5 * r, 0.8 * r, 1.2 * r, 1.4 * r] {
                    let p = dir * rad;
                    let (phi, n) = sdf.signed_distance(&p);
                    e_mesh = e_mesh.max((phi - signed_distance_exact(&tris, &p)).abs());
                    e_sphere = e_sphere.max((phi - (rad - r)).abs());
                    e_n = e_n.max((n - dir).norm());
                }
            }
            errs.push((e_mesh, e_sphere, e_n));
        }
        // Interpolation of a smooth field away from the surface kinks: O(h²), so the
        // error vs the exact mesh field falls ~4× when h halves (≥ 2.5× asked).
        assert!(errs[1].0 < errs[0].0 / 2.5, "not second order: {errs:?}");
        assert!(errs[0].0 < 0.01, "{errs:?}");
        // The faceted mesh deviates from the sphere by up to
        // r (1 − cos(π/24) cos(π/48)) = 2.7e-3; the field adds its interpolation error.
        assert!(errs[1].1 < 2.7e-3 + errs[1].0 + 1e-4, "{errs:?}");
        // The gradient of a trilinear interpolant is first order: error ~ h κ / 2 with
        // the level-set curvature κ = 1/(0.5 r) = 8 /m at the innermost points.
        assert!(
            errs[1].2 < 0.6 * errs[0].2,
            "normals not converging: {errs:?}"
        );
        assert!(errs[1].2 < 0.02 * 8.0 * 0.75, "normals: {errs:?}");
    }

    #[test]
    fn orientation_does_not_matter_and_bad_input_is_an_error() {
        let mut mesh = TriangleMesh::cuboid([0.1; 3]);
        let a = MeshSdf::from_mesh(&mesh, 0.05, 0.05).unwrap();
        for t in &mut mesh.triangles {
            t.swap(1, 2);
        }
        let b = MeshSdf::from_mesh(&mesh, 0.05, 0.05).unwrap();
        assert_eq!(a.dims(), b.dims());
        // Equal up to rounding (surface nodes may get ±1e-17).
        let worst = a
            .values()
            .iter()
            .zip(b.values())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{worst}");
        assert!(MeshSdf::from_mesh(&mesh, 0.0, 0.0).is_err());
        assert!(
            MeshSdf::from_mesh(&mesh, 1e-6, 0.0).is_err(),
            "too many nodes"
        );
        mesh.triangles.push([0, 1, 99]);
        assert!(MeshSdf::from_mesh(&mesh, 0.05, 0.05).is_err());
        assert!(MeshSdf::from_mesh(&TriangleMesh::default(), 0.05, 0.05).is_err());
    }
}
