//! The camera: an orthographic projection along one of four directions.
//!
//! A view is a right-handed frame (right, up, towards the viewer): the image's
//! horizontal axis, its vertical axis, and the depth (larger is nearer). The plane
//! views name their horizontal then vertical axis (`xy`: x to the right, y up, seen
//! from +z); `iso` looks at the origin from (1, 1, 1) with y up, the convention of
//! the shipped scenes (gravity along −y).

/// Which way the camera looks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum View {
    /// x to the right, y up (seen from +z).
    Xy,
    /// x to the right, z up (seen from −y).
    Xz,
    /// y to the right, z up (seen from +x).
    Yz,
    /// Isometric: seen from (1, 1, 1), y up.
    Iso,
}

impl View {
    /// The name as typed after `--view`.
    pub fn name(self) -> &'static str {
        match self {
            View::Xy => "xy",
            View::Xz => "xz",
            View::Yz => "yz",
            View::Iso => "iso",
        }
    }

    /// (right, up, towards the viewer), orthonormal and right-handed.
    pub fn basis(self) -> [[f64; 3]; 3] {
        match self {
            View::Xy => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            View::Xz => [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]],
            View::Yz => [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]],
            View::Iso => {
                let s2 = std::f64::consts::FRAC_1_SQRT_2;
                let s3 = 1.0 / 3f64.sqrt();
                let s6 = 1.0 / 6f64.sqrt();
                [[s2, 0.0, -s2], [-s6, 2.0 * s6, -s6], [s3, s3, s3]]
            }
        }
    }

    /// (horizontal, vertical, depth) of a point, m.
    pub fn project(self, p: [f64; 3]) -> [f64; 3] {
        let b = self.basis();
        std::array::from_fn(|k| b[k][0] * p[0] + b[k][1] * p[1] + b[k][2] * p[2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bases_are_right_handed_and_orthonormal() {
        for v in [View::Xy, View::Xz, View::Yz, View::Iso] {
            let [r, u, n] = v.basis();
            let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            let cross = |a: [f64; 3], b: [f64; 3]| {
                [
                    a[1] * b[2] - a[2] * b[1],
                    a[2] * b[0] - a[0] * b[2],
                    a[0] * b[1] - a[1] * b[0],
                ]
            };
            for (a, b) in [(r, u), (u, n), (r, n)] {
                assert!(dot(a, b).abs() < 1e-15, "{v:?}");
            }
            for a in [r, u, n] {
                assert!((dot(a, a) - 1.0).abs() < 1e-15, "{v:?}");
            }
            let c = cross(r, u);
            assert!((0..3).all(|d| (c[d] - n[d]).abs() < 1e-15), "{v:?}");
        }
        // Iso: y is up on the image.
        assert!(View::Iso.project([0.0, 1.0, 0.0])[1] > 0.0);
    }
}
