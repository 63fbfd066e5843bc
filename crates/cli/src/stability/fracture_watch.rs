//! The numerical-fracture watch of a run (`deform run`, `docs/mpm.md`, "Numerical
//! fracture"): a body whose law cannot fracture (every elastic law: none of them has a
//! damage or failure model) must stay in as many pieces as it started in. At each frame
//! the particles of every watched material are joined when they are closer than the
//! link radius r (one grid cell for MPM); the connected components of that graph are
//! the pieces ([`connected_components`], a hash grid of cell r, O(N) expected). A
//! material in more pieces than at t = 0 has split.
//!
//! Called at frame times only, it allocates there (a hash map per watched material), never
//! inside a solver step.

use deform_core::solver::FrameData;

use super::connected_components;

/// A watched material's count of pieces.
#[derive(Clone, Debug, PartialEq)]
pub struct WatchedPieces {
    /// Index of the material in the scene's list (the frame's `material_id`).
    pub material: u32,
    /// What messages call it (e.g. "material `rubber` (body 1)").
    pub label: String,
    /// Pieces at t = 0.
    pub initial: usize,
    /// Pieces at the last frame observed.
    pub current: usize,
    /// The most pieces seen at one frame.
    pub most: usize,
    /// Time of the first frame with more pieces than at t = 0, s.
    pub first_split_time: Option<f64>,
}

/// What [`FractureWatch::observe`] found new at a frame: a material in more pieces than
/// ever before (the first split, or a further one).
#[derive(Clone, Debug, PartialEq)]
pub struct Split {
    /// The material's label.
    pub label: String,
    /// Simulated time of the frame, s.
    pub time: f64,
    /// Pieces now.
    pub pieces: usize,
    /// Pieces at t = 0.
    pub initial: usize,
}

impl std::fmt::Display for Split {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} is in {} pieces at t = {:.6} s ({} at t = 0)",
            self.label, self.pieces, self.time, self.initial
        )
    }
}

/// Counts the pieces of the watched materials frame by frame.
#[derive(Clone, Debug)]
pub struct FractureWatch {
    radius: f64,
    groups: Vec<WatchedPieces>,
    positions: Vec<[f64; 3]>,
    most_total: usize,
}

impl FractureWatch {
    /// Watches `materials` (index in the scene's list, label) with link radius `radius`
    /// (m), counting their pieces in the initial frame.
    pub fn new(frame0: &FrameData, materials: &[(u32, String)], radius: f64) -> Self {
        let mut w = Self {
            radius,
            groups: materials
                .iter()
                .map(|(m, label)| WatchedPieces {
                    material: *m,
                    label: label.clone(),
                    initial: 0,
                    current: 0,
                    most: 0,
                    first_split_time: None,
                })
                .collect(),
            positions: Vec::new(),
            most_total: 0,
        };
        for g in 0..w.groups.len() {
            let n = w.count(frame0, w.groups[g].material);
            let g = &mut w.groups[g];
            (g.initial, g.current, g.most) = (n, n, n);
        }
        w.most_total = w.groups.iter().map(|g| g.initial).sum();
        w
    }

    fn count(&mut self, frame: &FrameData, material: u32) -> usize {
        self.positions.clear();
        self.positions.extend(
            frame
                .position
                .iter()
                .zip(&frame.material_id)
                .filter(|(_, &m)| m == material)
                .map(|(x, _)| *x),
        );
        connected_components(&self.positions, self.radius)
    }

    /// Counts the pieces in `frame` (at `time`, s) and returns each material that is now
    /// in more pieces than at any earlier frame and than at t = 0.
    pub fn observe(&mut self, time: f64, frame: &FrameData) -> Vec<Split> {
        let mut out = Vec::new();
        for g in 0..self.groups.len() {
            let n = self.count(frame, self.groups[g].material);
            let g = &mut self.groups[g];
            g.current = n;
            if n > g.initial && g.first_split_time.is_none() {
                g.first_split_time = Some(time);
            }
            if n > g.most {
                g.most = n;
                if n > g.initial {
                    out.push(Split {
                        label: g.label.clone(),
                        time,
                        pieces: n,
                        initial: g.initial,
                    });
                }
            }
        }
        let total = self.groups.iter().map(|g| g.current).sum();
        self.most_total = self.most_total.max(total);
        out
    }

    /// Whether anything is watched.
    pub fn is_active(&self) -> bool {
        !self.groups.is_empty()
    }

    /// The link radius, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The watched materials.
    pub fn materials(&self) -> &[WatchedPieces] {
        &self.groups
    }

    /// The most pieces the watched bodies were in together at one frame (`None` when
    /// nothing is watched).
    pub fn pieces(&self) -> Option<usize> {
        self.is_active().then_some(self.most_total)
    }

    /// The time of the first frame at which a watched material was in more pieces than at
    /// t = 0, s.
    pub fn first_split_time(&self) -> Option<f64> {
        self.groups
            .iter()
            .filter_map(|g| g.first_split_time)
            .min_by(f64::total_cmp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(points: &[([f64; 3], u32)]) -> FrameData {
        FrameData {
            position: points.iter().map(|p| p.0).collect(),
            material_id: points.iter().map(|p| p.1).collect(),
            ..Default::default()
        }
    }

    /// A row of `n` points spaced `h` along x, starting at `x0`.
    fn row(n: usize, h: f64, x0: f64, m: u32) -> Vec<([f64; 3], u32)> {
        (0..n).map(|i| ([x0 + i as f64 * h, 0.0, 0.0], m)).collect()
    }

    #[test]
    fn a_bar_pulled_apart_is_seen_splitting_once_and_the_time_kept() {
        let f0 = frame(&row(10, 0.5, 0.0, 0));
        let mut w = FractureWatch::new(&f0, &[(0, "material `a`".into())], 1.0);
        assert_eq!(w.pieces(), Some(1));
        // Stretched uniformly to 0.9 spacing: still one piece.
        assert!(w.observe(0.1, &frame(&row(10, 0.9, 0.0, 0))).is_empty());
        // The right half moved 2 away: two pieces, reported once.
        let mut torn = row(5, 0.5, 0.0, 0);
        torn.extend(row(5, 0.5, 4.0, 0));
        let s = w.observe(0.2, &frame(&torn));
        assert_eq!(s.len(), 1);
        assert_eq!((s[0].pieces, s[0].initial, s[0].time), (2, 1, 0.2));
        assert!(w.observe(0.3, &frame(&torn)).is_empty());
        assert_eq!(w.pieces(), Some(2));
        assert_eq!(w.first_split_time(), Some(0.2));
        assert_eq!(w.materials()[0].current, 2);
    }

    #[test]
    fn separate_bodies_and_unwatched_materials_are_not_splits() {
        // Material 0: two bars apart from the start; material 1 (not watched) breaks up.
        let mut f0 = row(4, 0.5, 0.0, 0);
        f0.extend(row(4, 0.5, 10.0, 0));
        f0.extend(row(4, 0.5, 20.0, 1));
        let mut w = FractureWatch::new(&frame(&f0), &[(0, "m0".into())], 1.0);
        assert_eq!(w.pieces(), Some(2));
        let mut later = row(4, 0.5, 1.0, 0);
        later.extend(row(4, 0.5, 8.0, 0));
        later.extend(row(4, 3.0, 20.0, 1));
        assert!(w.observe(1.0, &frame(&later)).is_empty());
        assert_eq!(w.first_split_time(), None);
        assert_eq!(w.pieces(), Some(2));
        let idle = FractureWatch::new(&frame(&f0), &[], 1.0);
        assert_eq!(idle.pieces(), None);
    }
}
