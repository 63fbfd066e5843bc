//! Particle sets: a lattice over a box, or points read from a file, each with a rest
//! volume per particle.

use std::path::Path;

use deform_core::Vec3;

use crate::error::SphError;
use crate::neighbours::closest_distances;

/// Where lattice points sit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Centering {
    /// Points on the nodes of the lattice, including the box faces: a 2×2×2 set sits on
    /// the cube's corners. Volumes by the trapezoidal rule (halved on each face the point
    /// lies on), summing to the box volume.
    #[default]
    Node,
    /// Points at cell centres (SPlisHSPlasH's sampling): volume spacing³ each.
    Cell,
}

/// Rest positions (m) and volumes (m³) of a set of particles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleSet {
    /// Rest positions, m.
    pub position: Vec<Vec3<f64>>,
    /// Rest volumes, m³.
    pub volume: Vec<f64>,
    /// Quadrature weights of the elastic energy, m³ (empty: the volumes). Set by
    /// [`ParticleSet::lattice_corrected`].
    pub quadrature: Vec<f64>,
}

impl ParticleSet {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// A lattice over the box [lo, hi] with spacing close to `spacing` (m): each axis
    /// holds a whole number of spacings (the spacing is adjusted per axis to fit).
    pub fn lattice(
        lo: [f64; 3],
        hi: [f64; 3],
        spacing: f64,
        centering: Centering,
    ) -> Result<Self, SphError> {
        Self::lattice_per_axis(lo, hi, [spacing; 3], centering)
    }

    /// A lattice with a spacing per axis (m), otherwise as [`ParticleSet::lattice`].
    pub fn lattice_per_axis(
        lo: [f64; 3],
        hi: [f64; 3],
        spacing3: [f64; 3],
        centering: Centering,
    ) -> Result<Self, SphError> {
        Self::lattice_general(lo, hi, spacing3, [centering; 3], false)
    }

    /// [`ParticleSet::lattice_per_axis`] with energy quadrature weights corrected at the
    /// faces of the box (see [`ParticleSet::lattice_general`]).
    pub fn lattice_corrected(
        lo: [f64; 3],
        hi: [f64; 3],
        spacing3: [f64; 3],
        centering: Centering,
    ) -> Result<Self, SphError> {
        Self::lattice_general(lo, hi, spacing3, [centering; 3], true)
    }

    /// A lattice with a spacing (m) and a centring per axis (e.g. node-centred along a
    /// beam, so that a layer lies on the clamped face, and cell-centred across it).
    ///
    /// With `corrected`, the elastic energy gets its own quadrature weights
    /// ([`ParticleSet::quadrature`]): per axis, the two outermost layers on each side get
    /// weights s(1 + a) and s(1 − a) (times the plain weight's layout, a from the closed
    /// form below) so that the 1D rule integrates 1, y, y² and (by symmetry) y³ over the
    /// box exactly; the 3D weights are their products (exact for every polynomial of
    /// degree ≤ 3 per axis). The volumes (mass lumping, gradient weights) stay those of
    /// the plain lattice.
    ///
    /// Why: a bent beam's energy density is quadratic across the section. The plain
    /// cell-centred (midpoint) rule gives Σ V y² = I (1 − 1/n²) at n particles across
    /// (−25 / −11 / −6 / −4 % at 2 / 3 / 4 / 5) and the node-centred (trapezoidal) one
    /// I (1 + 2/n²) (n cells), i.e. beams too soft or too stiff by that much. Cell-centred:
    /// a = n / (24 (n − 2)); node-centred (n cells, n + 1 points): a = −n / (12 (n − 1)),
    /// which is Simpson's rule at n = 2. Axes with fewer than three points keep the plain
    /// rule (no three-point correction exists there).
    pub fn lattice_general(
        lo: [f64; 3],
        hi: [f64; 3],
        spacing3: [f64; 3],
        centering3: [Centering; 3],
        corrected: bool,
    ) -> Result<Self, SphError> {
        for spacing in spacing3 {
            if !(spacing.is_finite() && spacing > 0.0) {
                return Err(SphError::Invalid {
                    name: "spacing".into(),
                    problem: format!("{spacing} must be a positive length in m"),
                });
            }
        }
        // Per axis: (coordinate, plain weight, quadrature weight).
        let mut axes: Vec<Vec<(f64, f64, f64)>> = Vec::new();
        for d in 0..3 {
            let spacing = spacing3[d];
            let len = hi[d] - lo[d];
            if !(len.is_finite() && len > 0.0) {
                return Err(SphError::Invalid {
                    name: "box".into(),
                    problem: format!("axis {d}: max {} must exceed min {}", hi[d], lo[d]),
                });
            }
            let cells = ((len / spacing).round() as usize).max(1);
            if cells > 100_000 {
                return Err(SphError::Invalid {
                    name: "spacing".into(),
                    problem: format!("{spacing} m gives {cells} cells along axis {d}"),
                });
            }
            let s = len / cells as f64;
            let mut pts: Vec<(f64, f64, f64)> = match centering3[d] {
                Centering::Node => (0..=cells)
                    .map(|i| {
                        let w = if i == 0 || i == cells { 0.5 * s } else { s };
                        (lo[d] + i as f64 * s, w, w)
                    })
                    .collect(),
                Centering::Cell => (0..cells)
                    .map(|i| (lo[d] + (i as f64 + 0.5) * s, s, s))
                    .collect(),
            };
            let m = pts.len();
            if corrected && m >= 3 {
                let mid = 0.5 * (lo[d] + hi[d]);
                let exact = 2.0 * (0.5 * len).powi(3) / 3.0;
                let have: f64 = pts.iter().map(|p| p.2 * (p.0 - mid).powi(2)).sum();
                let (y0, y1) = (pts[0].0 - mid, pts[1].0 - mid);
                let a = (exact - have) / (2.0 * s * (y0 * y0 - y1 * y1));
                pts[0].2 += s * a;
                pts[m - 1].2 += s * a;
                pts[1].2 -= s * a;
                pts[m - 2].2 -= s * a;
            }
            axes.push(pts);
        }
        let mut set = ParticleSet::default();
        for &(x, wx, qx) in &axes[0] {
            for &(y, wy, qy) in &axes[1] {
                for &(z, wz, qz) in &axes[2] {
                    set.position.push(Vec3::new(x, y, z));
                    set.volume.push(wx * wy * wz);
                    if corrected {
                        set.quadrature.push(qx * qy * qz);
                    }
                }
            }
        }
        Ok(set)
    }

    /// Points from a file: CSV (`x,y,z` per line, an optional header line, extra columns
    /// ignored) or ASCII PLY (the `vertex` element's `x y z` properties), chosen by the
    /// extension `.ply`. Volumes: the cube of each point's closest-neighbour distance,
    /// rescaled so they sum to `total_volume` (m³) when it is given.
    pub fn from_file(path: &Path, total_volume: Option<f64>) -> Result<Self, SphError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| SphError::Io {
            path: name.clone(),
            error,
        })?;
        let is_ply = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("ply"));
        let position = if is_ply {
            parse_ply(&name, &text)?
        } else {
            parse_csv(&name, &text)?
        };
        Self::from_points(position, total_volume).map_err(|e| match e {
            SphError::Invalid { name: n, problem } => SphError::Invalid {
                name: n,
                problem: format!("{problem} (point file {name})"),
            },
            other => other,
        })
    }

    /// Points with volumes estimated as in [`ParticleSet::from_file`].
    pub fn from_points(
        position: Vec<Vec3<f64>>,
        total_volume: Option<f64>,
    ) -> Result<Self, SphError> {
        if position.len() < 2 {
            return Err(SphError::Invalid {
                name: "points".into(),
                problem: format!("{} points; need at least 2", position.len()),
            });
        }
        let d = closest_distances(&position);
        if let Some(i) = d.iter().position(|&x| !(x > 0.0)) {
            return Err(SphError::Invalid {
                name: "points".into(),
                problem: format!("point {i} coincides with another"),
            });
        }
        let mut volume: Vec<f64> = d.iter().map(|x| x * x * x).collect();
        if let Some(v) = total_volume {
            if !(v.is_finite() && v > 0.0) {
                return Err(SphError::Invalid {
                    name: "volume".into(),
                    problem: format!("{v} must be a positive volume in m³"),
                });
            }
            let s = v / volume.iter().sum::<f64>();
            volume.iter_mut().for_each(|x| *x *= s);
        }
        Ok(Self {
            position,
            volume,
            quadrature: Vec::new(),
        })
    }

    /// Appends another set.
    pub fn extend(&mut self, other: &ParticleSet) {
        self.position.extend_from_slice(&other.position);
        self.volume.extend_from_slice(&other.volume);
    }
}

fn parse_xyz(path: &str, line_no: usize, fields: &[&str]) -> Result<Vec3<f64>, SphError> {
    if fields.len() < 3 {
        return Err(SphError::PointFile {
            path: path.into(),
            line: line_no,
            problem: format!("expected x, y, z; found {} fields", fields.len()),
        });
    }
    let mut p = [0.0; 3];
    for d in 0..3 {
        p[d] = fields[d]
            .trim()
            .parse::<f64>()
            .map_err(|_| SphError::PointFile {
                path: path.into(),
                line: line_no,
                problem: format!("`{}` is not a number", fields[d].trim()),
            })?;
        if !p[d].is_finite() {
            return Err(SphError::PointFile {
                path: path.into(),
                line: line_no,
                problem: "coordinate is not finite".into(),
            });
        }
    }
    Ok(Vec3::new(p[0], p[1], p[2]))
}

fn parse_csv(path: &str, text: &str) -> Result<Vec<Vec3<f64>>, SphError> {
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line
            .split([',', ';', ' ', '\t'])
            .filter(|s| !s.is_empty())
            .collect();
        if out.is_empty()
            && fields
                .first()
                .is_some_and(|f| f.trim().parse::<f64>().is_err())
        {
            continue; // header
        }
        out.push(parse_xyz(path, k + 1, &fields)?);
    }
    Ok(out)
}

fn parse_ply(path: &str, text: &str) -> Result<Vec<Vec3<f64>>, SphError> {
    let mut lines = text.lines().enumerate();
    let err = |line: usize, problem: &str| SphError::PointFile {
        path: path.into(),
        line,
        problem: problem.into(),
    };
    match lines.next() {
        Some((_, l)) if l.trim() == "ply" => {}
        _ => return Err(err(1, "expected `ply` on the first line")),
    }
    let mut count = None;
    let mut in_vertex = false;
    let mut props: Vec<String> = Vec::new();
    let mut elements_before = 0usize;
    for (k, l) in lines.by_ref() {
        let t: Vec<&str> = l.split_whitespace().collect();
        match t.as_slice() {
            ["format", fmt, ..] if *fmt != "ascii" => {
                return Err(err(k + 1, "only `format ascii 1.0` PLY is read"))
            }
            ["element", "vertex", n] => {
                count = Some(
                    n.parse::<usize>()
                        .map_err(|_| err(k + 1, "bad vertex count"))?,
                );
                in_vertex = true;
            }
            ["element", ..] => {
                if count.is_none() {
                    elements_before += 1;
                }
                in_vertex = false;
            }
            ["property", .., name] if in_vertex => props.push(name.to_string()),
            ["end_header"] => break,
            _ => {}
        }
    }
    if elements_before > 0 {
        return Err(err(1, "the vertex element must come first"));
    }
    let n = count.ok_or_else(|| err(1, "no `element vertex N` in the header"))?;
    let col = |name: &str| props.iter().position(|p| p == name);
    let (cx, cy, cz) = match (col("x"), col("y"), col("z")) {
        (Some(a), Some(b), Some(c)) => (a, b, c),
        _ => return Err(err(1, "vertex properties x, y, z are required")),
    };
    let mut out = Vec::with_capacity(n);
    for (k, l) in lines {
        if out.len() == n {
            break;
        }
        let t: Vec<&str> = l.split_whitespace().collect();
        if t.is_empty() {
            continue;
        }
        if t.len() < props.len() {
            return Err(err(k + 1, "fewer values than vertex properties"));
        }
        out.push(parse_xyz(path, k + 1, &[t[cx], t[cy], t[cz]])?);
    }
    if out.len() != n {
        return Err(err(
            text.lines().count(),
            &format!("expected {n} vertices, found {}", out.len()),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_lattice_sits_on_corners_and_sums_volume() {
        let s = ParticleSet::lattice([0.0; 3], [0.01; 3], 0.01, Centering::Node).unwrap();
        assert_eq!(s.len(), 8);
        for p in &s.position {
            for d in 0..3 {
                assert!(p[d] == 0.0 || (p[d] - 0.01).abs() < 1e-15);
            }
        }
        assert!((s.volume.iter().sum::<f64>() - 1e-6).abs() < 1e-18);
        let c = ParticleSet::lattice([0.0; 3], [0.5, 0.05, 0.05], 0.01, Centering::Cell).unwrap();
        assert_eq!(c.len(), 50 * 5 * 5);
        assert!((c.volume.iter().sum::<f64>() - 0.5 * 0.05 * 0.05).abs() < 1e-12);
    }

    #[test]
    fn csv_and_ply_read_the_same_points() {
        let dir = std::env::temp_dir().join(format!("deform-sph-pts-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = dir.join("p.csv");
        std::fs::write(&csv, "x,y,z\n0,0,0\n1,0,0\n0,1,0\n0,0,1\n").unwrap();
        let ply = dir.join("p.ply");
        std::fs::write(
            &ply,
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n",
        )
        .unwrap();
        let a = ParticleSet::from_file(&csv, Some(1.0)).unwrap();
        let b = ParticleSet::from_file(&ply, Some(1.0)).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.len(), 4);
        assert!((a.volume.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        std::fs::write(&csv, "0,0,0\n1,zz,0\n").unwrap();
        let e = ParticleSet::from_file(&csv, None).unwrap_err().to_string();
        assert!(e.contains(":2:"), "{e}");
    }
}
