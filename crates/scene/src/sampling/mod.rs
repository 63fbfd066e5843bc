//! Filling a body's shape with particles.
//!
//! Particles sit on a cell-centred lattice anchored at the grid origin: along axis d,
//! with spacing h_d = dx / n_d (n_d particles per cell), the coordinates are
//! `origin_d + (i + ½) h_d` for integer i (`docs/reference-cases.md`). A lattice point is kept
//! when it lies inside the shape. For a box the index range is computed directly,
//! i from ceil((lo − origin)/h − ½) to floor((hi − origin)/h − ½), so faces that fall
//! exactly on lattice points are not at the mercy of rounding in the inside test.
//! Each particle's rest volume is the lattice cell volume h_x h_y h_z (dx³ divided by
//! the particles per cell), its mass ρ times that.

use crate::{Body, Shape};

/// The particles of one body.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sampled {
    /// Positions, m.
    pub positions: Vec<[f64; 3]>,
    /// Initial velocities, m/s.
    pub velocities: Vec<[f64; 3]>,
    /// Rest volume of each particle, m³.
    pub volume: f64,
}

/// Lattice indices along one axis of the points `origin + (i + ½) h` in `[lo, hi]`.
fn index_range(origin: f64, h: f64, lo: f64, hi: f64) -> std::ops::RangeInclusive<i64> {
    let a = ((lo - origin) / h - 0.5).ceil() as i64;
    let b = ((hi - origin) / h - 0.5).floor() as i64;
    a..=b
}

/// Lattice positions inside `shape` (not a half-space: returns nothing for one), m.
pub fn lattice_points(
    shape: &Shape,
    origin: [f64; 3],
    dx: f64,
    particles_per_cell: [usize; 3],
) -> Vec<[f64; 3]> {
    let Some((lo, hi)) = shape.bounding_box() else {
        return Vec::new();
    };
    let h: [f64; 3] = std::array::from_fn(|d| dx / particles_per_cell[d] as f64);
    let r: [_; 3] = std::array::from_fn(|d| index_range(origin[d], h[d], lo[d], hi[d]));
    let is_box = matches!(shape, Shape::Box { .. });
    let mut out = Vec::new();
    for i in r[0].clone() {
        let x = origin[0] + (i as f64 + 0.5) * h[0];
        for j in r[1].clone() {
            let y = origin[1] + (j as f64 + 0.5) * h[1];
            for k in r[2].clone() {
                let p = [x, y, origin[2] + (k as f64 + 0.5) * h[2]];
                if is_box || shape.contains(p) {
                    out.push(p);
                }
            }
        }
    }
    out
}

/// Number of lattice points inside `shape`, without storing them.
pub fn count_lattice_points(
    shape: &Shape,
    origin: [f64; 3],
    dx: f64,
    particles_per_cell: [usize; 3],
) -> u64 {
    let Some((lo, hi)) = shape.bounding_box() else {
        return 0;
    };
    let h: [f64; 3] = std::array::from_fn(|d| dx / particles_per_cell[d] as f64);
    let r: [_; 3] = std::array::from_fn(|d| index_range(origin[d], h[d], lo[d], hi[d]));
    if matches!(shape, Shape::Box { .. }) {
        return r
            .iter()
            .map(|r| (r.end() - r.start() + 1).max(0) as u64)
            .product();
    }
    let mut n = 0;
    for i in r[0].clone() {
        let x = origin[0] + (i as f64 + 0.5) * h[0];
        for j in r[1].clone() {
            let y = origin[1] + (j as f64 + 0.5) * h[1];
            for k in r[2].clone() {
                if shape.contains([x, y, origin[2] + (k as f64 + 0.5) * h[2]]) {
                    n += 1;
                }
            }
        }
    }
    n
}

/// Samples a body: lattice points in its shape, and their initial velocities.
pub fn sample_body(body: &Body, origin: [f64; 3], dx: f64) -> Sampled {
    let positions = lattice_points(&body.shape, origin, dx, body.particles_per_cell);
    let velocities = positions.iter().map(|&x| body.velocity_at(x)).collect();
    let ppc = body.particles_per_cell;
    Sampled {
        positions,
        velocities,
        volume: dx.powi(3) / (ppc[0] * ppc[1] * ppc[2]) as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(lo: f64, hi: f64) -> Shape {
        Shape::Box {
            min: [lo; 3],
            max: [hi; 3],
        }
    }

    #[test]
    fn bench_cube_counts_match_bench_md() {
        let dx = 1.0 / 64.0;
        let small = lattice_points(&cube(0.4, 0.6), [0.0; 3], dx, [2; 3]);
        assert_eq!(small.len(), 26usize.pow(3));
        assert_eq!(
            count_lattice_points(&cube(0.4, 0.6), [0.0; 3], dx, [2; 3]),
            26u64.pow(3)
        );
        let big = lattice_points(&cube(0.3, 0.7), [0.0; 3], dx, [2; 3]);
        assert_eq!(big.len(), 52usize.pow(3));
        // First coordinate (i + 0.5) h with i = ceil(0.4·128 − 0.5) = 51.
        assert_eq!(small[0], [51.5 / 128.0; 3]);
        // Centre of mass at the cube centre.
        let my: f64 = small.iter().map(|p| p[1]).sum::<f64>() / small.len() as f64;
        assert!((my - 0.5).abs() < 1e-12);
    }

    #[test]
    fn sphere_volume_converges() {
        let s = Shape::Sphere {
            center: [0.5; 3],
            radius: 0.2,
        };
        let dx = 0.01;
        let n = lattice_points(&s, [0.0; 3], dx, [2; 3]).len() as f64;
        assert_eq!(count_lattice_points(&s, [0.0; 3], dx, [2; 3]) as f64, n);
        let v = n * (dx / 2.0).powi(3);
        assert!((v / s.volume() - 1.0).abs() < 0.01, "{v} vs {}", s.volume());
    }

    #[test]
    fn anisotropic_particles_per_cell_and_rotation() {
        let body = Body {
            material: 0,
            shape: cube(0.0, 1.0),
            particles_per_cell: [1, 2, 3],
            velocity: [1.0, 0.0, 0.0],
            angular_velocity: Some([0.0, 0.0, 2.0]),
            expected_stretch: None,
        };
        let s = sample_body(&body, [0.0; 3], 0.5);
        assert_eq!(s.positions.len(), 2 * 4 * 6);
        assert!((s.volume - 0.125 / 6.0).abs() < 1e-15);
        // v = v0 + ω × (x − c), c = (0.5, 0.5, 0.5).
        let (x, v) = (s.positions[0], s.velocities[0]);
        assert!((v[0] - (1.0 - 2.0 * (x[1] - 0.5))).abs() < 1e-15);
        assert!((v[1] - 2.0 * (x[0] - 0.5)).abs() < 1e-15);
    }
}
