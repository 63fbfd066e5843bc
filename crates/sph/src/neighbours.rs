//! Rest-configuration neighbour lists by a uniform cell grid, built once (total
//! Lagrangian: the stencil never changes while the rest shape does not).
//!
//! Two rules (`docs/sph.md`):
//! * [`NeighbourRule::FixedRadius`]: every particle's neighbours are the others within
//!   the support radius h (a symmetric graph);
//! * [`NeighbourRule::Adaptive`]: the adaptive rule (`neighbour_rule = "adaptive"`), per particle: neighbours within
//!   τ_i = `factor` × (distance to the closest particle), the kernel radius
//!   h_i = `h_factor` × (distance to the farthest of them) (defaults 4.5 and 1.01). The
//!   graph need not be symmetric; the force assembly does not assume it.

use std::collections::HashMap;

use deform_core::Vec3;

/// How neighbours and kernel radii are chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NeighbourRule {
    /// All particles within the support radius `h` (m); the kernel radius is `h`.
    FixedRadius {
        /// Support radius, m.
        h: f64,
    },
    /// The adaptive rule: τ_i = `factor` × closest distance, h_i = `h_factor` × farthest
    /// neighbour distance.
    Adaptive {
        /// Multiple of the closest-neighbour distance that bounds the search (4.5).
        factor: f64,
        /// Multiple of the farthest neighbour distance giving the kernel radius (1.01).
        h_factor: f64,
    },
}

/// Compressed neighbour lists: particle i's neighbours are
/// `index[start[i]..start[i + 1]]` (i itself excluded, sorted), with kernel radius
/// `radius[i]`; `tr_*` is the transposed graph: for particle k the pairs p with
/// `index[p] == k` and their owners.
#[derive(Clone, Debug, Default)]
pub struct NeighbourLists {
    /// Row starts, length n + 1.
    pub start: Vec<usize>,
    /// Neighbour indices.
    pub index: Vec<u32>,
    /// Kernel radius of each particle, m.
    pub radius: Vec<f64>,
    /// Transposed row starts, length n + 1.
    pub tr_start: Vec<usize>,
    /// Pair index p (into `index`) of each transposed entry.
    pub tr_pair: Vec<u32>,
    /// Owner i of each transposed entry (the particle whose list holds p).
    pub tr_owner: Vec<u32>,
}

impl NeighbourLists {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.radius.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.radius.is_empty()
    }

    /// Neighbours of `i`.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.index[self.start[i]..self.start[i + 1]]
    }

    /// Pair range of `i`.
    pub fn pairs(&self, i: usize) -> std::ops::Range<usize> {
        self.start[i]..self.start[i + 1]
    }

    /// Builds the lists for rest positions `x0`.
    pub fn build(x0: &[Vec3<f64>], rule: NeighbourRule) -> Self {
        assert!(
            x0.len() <= u32::MAX as usize,
            "{} particles: neighbour indices are 32-bit",
            x0.len()
        );
        let n = x0.len();
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut radius = vec![0.0; n];
        match rule {
            NeighbourRule::FixedRadius { h } => {
                let grid = CellGrid::new(x0, h);
                // Both kernels and their derivatives vanish at r = h: a pair at the edge
                // (every lattice particle two spacings away at support 2) adds nothing
                // but work, so the search stops just short of it (W there ≤ 1e−27 W(0)).
                let search = h * (1.0 - 1e-9);
                for i in 0..n {
                    grid.for_each_within(x0, &x0[i], search, |j| {
                        if j != i {
                            lists[i].push(j as u32);
                        }
                    });
                    radius[i] = h;
                }
            }
            NeighbourRule::Adaptive { factor, h_factor } => {
                let closest = closest_distances(x0);
                let tau_max = closest.iter().fold(0.0f64, |a, &d| a.max(d * factor));
                let grid = CellGrid::new(x0, tau_max.max(f64::MIN_POSITIVE));
                for i in 0..n {
                    let tau = closest[i] * factor;
                    let mut far = 0.0f64;
                    grid.for_each_within(x0, &x0[i], tau, |j| {
                        if j != i {
                            lists[i].push(j as u32);
                            far = far.max((x0[j] - x0[i]).norm());
                        }
                    });
                    radius[i] = h_factor * far;
                }
            }
        }
        let mut start = Vec::with_capacity(n + 1);
        let mut index = Vec::new();
        start.push(0);
        for l in &mut lists {
            l.sort_unstable();
            index.extend_from_slice(l);
            start.push(index.len());
        }
        // Transpose by counting.
        let mut count = vec![0usize; n + 1];
        for &k in &index {
            count[k as usize + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let tr_start = count.clone();
        let mut fill = count;
        let mut tr_pair = vec![0u32; index.len()];
        let mut tr_owner = vec![0u32; index.len()];
        for i in 0..n {
            for p in start[i]..start[i + 1] {
                let k = index[p] as usize;
                tr_pair[fill[k]] = p as u32;
                tr_owner[fill[k]] = i as u32;
                fill[k] += 1;
            }
        }
        Self {
            start,
            index,
            radius,
            tr_start,
            tr_pair,
            tr_owner,
        }
    }
}

/// Distance from each particle to its closest other particle (∞ for a lone particle).
pub fn closest_distances(x0: &[Vec3<f64>]) -> Vec<f64> {
    let n = x0.len();
    if n < 2 {
        return vec![f64::INFINITY; n];
    }
    let (lo, hi) = bounds(x0);
    let ext = hi - lo;
    let vol = ext.x.max(1e-12) * ext.y.max(1e-12) * ext.z.max(1e-12);
    let mut cell = (vol / n as f64).cbrt();
    let diag = ext.norm().max(f64::MIN_POSITIVE);
    if !(cell.is_finite() && cell > 0.0) || cell < diag * 1e-6 {
        cell = diag / (n as f64).cbrt();
    }
    let grid = CellGrid::new(x0, cell);
    (0..n)
        .map(|i| {
            let mut r = cell;
            loop {
                let mut best = f64::INFINITY;
                grid.for_each_within(x0, &x0[i], r, |j| {
                    if j != i {
                        best = best.min((x0[j] - x0[i]).norm());
                    }
                });
                if best.is_finite() || r > 2.0 * diag {
                    return best;
                }
                r *= 2.0;
            }
        })
        .collect()
}

fn bounds(x: &[Vec3<f64>]) -> (Vec3<f64>, Vec3<f64>) {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for p in x {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

/// A uniform grid of cubic cells holding particle indices.
struct CellGrid {
    cell: f64,
    cells: HashMap<[i64; 3], Vec<u32>>,
}

impl CellGrid {
    fn new(x: &[Vec3<f64>], cell: f64) -> Self {
        let mut cells: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        for (i, p) in x.iter().enumerate() {
            cells.entry(Self::key(p, cell)).or_default().push(i as u32);
        }
        Self { cell, cells }
    }

    fn key(p: &Vec3<f64>, cell: f64) -> [i64; 3] {
        [
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        ]
    }

    /// Calls `f(j)` for every particle j with |x_j − c| ≤ r (a small relative slack
    /// keeps lattice neighbours at exactly r).
    fn for_each_within(&self, x: &[Vec3<f64>], c: &Vec3<f64>, r: f64, mut f: impl FnMut(usize)) {
        let reach = (r / self.cell).ceil() as i64;
        let k = Self::key(c, self.cell);
        let r2 = r * r * (1.0 + 1e-9);
        for a in -reach..=reach {
            for b in -reach..=reach {
                for d in -reach..=reach {
                    if let Some(list) = self.cells.get(&[k[0] + a, k[1] + b, k[2] + d]) {
                        for &j in list {
                            if (x[j as usize] - c).norm_squared() <= r2 {
                                f(j as usize);
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brute_force_agrees_and_transpose_is_consistent() {
        let mut x = Vec::new();
        let mut s = 12345u64;
        for _ in 0..300 {
            let mut r = || {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            };
            x.push(Vec3::new(r(), r(), 0.5 * r()));
        }
        for rule in [
            NeighbourRule::FixedRadius { h: 0.17 },
            NeighbourRule::Adaptive {
                factor: 4.5,
                h_factor: 1.01,
            },
        ] {
            let nl = NeighbourLists::build(&x, rule);
            let closest = closest_distances(&x);
            for i in 0..x.len() {
                let tau = match rule {
                    NeighbourRule::FixedRadius { h } => h,
                    NeighbourRule::Adaptive { factor, .. } => factor * closest[i],
                };
                let brute: Vec<u32> = (0..x.len())
                    .filter(|&j| j != i && (x[j] - x[i]).norm() <= tau)
                    .map(|j| j as u32)
                    .collect();
                assert_eq!(nl.of(i), &brute[..]);
            }
            for k in 0..x.len() {
                for e in nl.tr_start[k]..nl.tr_start[k + 1] {
                    let p = nl.tr_pair[e] as usize;
                    let i = nl.tr_owner[e] as usize;
                    assert_eq!(nl.index[p] as usize, k);
                    assert!(nl.pairs(i).contains(&p));
                }
            }
        }
    }
}
