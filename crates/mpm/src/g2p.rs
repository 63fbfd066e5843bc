//! Grid → particle: velocity, affine velocity C = B D⁻¹ (B = Σ w v_i dᵀ), the
//! deformation gradient update F ← (I + dt C) F and the advection x ← x + dt v
//! (symplectic Euler). PIC/FLIP blends v ← (1 − r) v_PIC + r (v + Σ w Δv_i) and moves
//! with v_PIC. Each particle block gathers its 8³-node neighbourhood once; blocks run
//! in parallel and write disjoint particles (see `parallel.rs`).
//!
//! The pass also checks the new state: a non-finite value, det F ≤ 0 for a law that is
//! not invertible, or a position outside the domain flags the particle; the lowest
//! flagged slot is returned (deterministic), and the step reports it.

use deform_core::{Lane4, Mat3, Real, Vec3};
use rayon::prelude::*;

use crate::grid::{local_index, Grid, Node, BLOCK, BLOCK_NODES, LOCAL_NODES};
use crate::kernel::{stencil, Stencil};
use crate::p2g::Ctx;
use crate::parallel::DisjointSlice;
use crate::particles::Particles;

/// Outcome of the pass.
#[derive(Clone, Copy, Debug)]
pub(crate) struct G2pResult<T> {
    /// Largest particle speed, m/s.
    pub vmax: T,
    /// Lowest particle slot with a bad state.
    pub bad: Option<usize>,
}

/// What G2P needs besides the grid and particles.
pub(crate) struct G2pSetup<'a, T> {
    pub ctx: Ctx<T>,
    /// FLIP ratio (only with `AUX > 0`).
    pub flip_ratio: T,
    /// Per material: may det F ≤ 0 pass?
    pub invertible: &'a [bool],
    pub lo: Vec3<T>,
    pub hi: Vec3<T>,
}

/// Gathers grid velocities to all particles. `AUX > 0` selects PIC/FLIP.
pub(crate) fn g2p<T: Real, K: Stencil, const AUX: usize>(
    grid: &Grid<T>,
    parts: &mut Particles<T>,
    s: &G2pSetup<'_, T>,
) -> G2pResult<T> {
    let n_pb = grid.particle_blocks;
    let material = &parts.material;
    let xs = DisjointSlice::new(&mut parts.x);
    let vs = DisjointSlice::new(&mut parts.v);
    let cs = DisjointSlice::new(&mut parts.c);
    let fs = DisjointSlice::new(&mut parts.f);
    let none = G2pResult {
        vmax: T::zero(),
        bad: None,
    };
    (0..n_pb)
        .into_par_iter()
        .map(|b| {
            let zero = T::L4::splat(T::zero());
            let mut local = [zero; LOCAL_NODES];
            let mut local_aux = [zero; AUX];
            gather(&grid.nodes, &grid.neighbors[b], &mut local);
            if AUX > 0 {
                gather(&grid.aux, &grid.neighbors[b], &mut local_aux);
            }
            let origin_node = grid.coords[b].map(|c| c * BLOCK);
            let mut out = none;
            for &p in &grid.order[grid.start[b] as usize..grid.start[b + 1] as usize] {
                let p = p as usize;
                // SAFETY: particle p belongs to block b only (`order` is a permutation).
                let (x, v, c, f) =
                    unsafe { (xs.get_mut(p), vs.get_mut(p), cs.get_mut(p), fs.get_mut(p)) };
                let ok = update_one::<T, K, AUX>(
                    x,
                    v,
                    c,
                    f,
                    s,
                    origin_node,
                    &local,
                    &local_aux,
                    s.invertible[material[p] as usize],
                );
                let sp = v.norm();
                if sp > out.vmax {
                    out.vmax = sp;
                }
                if !ok && out.bad.is_none_or(|q| p < q) {
                    out.bad = Some(p);
                }
            }
            out
        })
        .reduce(
            || none,
            |a, b| G2pResult {
                vmax: if b.vmax > a.vmax { b.vmax } else { a.vmax },
                bad: match (a.bad, b.bad) {
                    (Some(x), Some(y)) => Some(x.min(y)),
                    (x, None) => x,
                    (None, y) => y,
                },
            },
        )
}

#[inline]
fn gather<T: Real, const N: usize>(nodes: &[Node<T>], nb: &[u32; 8], local: &mut [T::L4; N]) {
    for (o, &id) in nb.iter().enumerate() {
        let (oi, oj, ok) = ((o >> 2) * 4, ((o >> 1) & 1) * 4, (o & 1) * 4);
        let g = &nodes[id as usize * BLOCK_NODES..(id as usize + 1) * BLOCK_NODES];
        for a in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    if let Some(l) = local.get_mut(local_index(oi + a, oj + b, ok + c)) {
                        *l = T::L4::from_array(g[(a * 16 + b * 4 + c) & (BLOCK_NODES - 1)]);
                    }
                }
            }
        }
    }
}

/// Updates one particle; returns false when its new state is bad.
#[inline(always)]
fn update_one<T: Real, K: Stencil, const AUX: usize>(
    x: &mut Vec3<T>,
    v: &mut Vec3<T>,
    c: &mut Mat3<T>,
    f: &mut Mat3<T>,
    s: &G2pSetup<'_, T>,
    origin_node: [i32; 3],
    local: &[T::L4; LOCAL_NODES],
    local_aux: &[T::L4; AUX],
    invertible: bool,
) -> bool {
    let ctx = &s.ctx;
    let st = stencil::<T, K>(x, &ctx.origin, ctx.inv_dx);
    let lb: [usize; 3] = std::array::from_fn(|d| (st.base[d] - origin_node[d]) as usize);
    let off: [[T; 4]; 3] =
        std::array::from_fn(|d| std::array::from_fn(|i| (T::lit(i as f64) - st.frac[d]) * ctx.dx));
    // Lane 0 holds the node mass and is ignored. The sums factor by axis: along each
    // line of nodes (fixed i, j) first Σ_k w_k v and Σ_k w_k d_k v, then the line's
    // weight w_i w_j and offsets d_i, d_j (fewer multiplications than per node).
    let zero = T::L4::splat(T::zero());
    let (mut vp, mut dv, mut b0, mut b1, mut b2) = (zero, zero, zero, zero, zero);
    let w2: [T::L4; 4] = std::array::from_fn(|k| T::L4::splat(st.w[2][k]));
    let wo2: [T::L4; 4] = std::array::from_fn(|k| T::L4::splat(st.w[2][k] * off[2][k]));
    for i in 0..K::N {
        let wi = st.w[0][i];
        for j in 0..K::N {
            let wij = wi * st.w[1][j];
            let row = local_index(lb[0] + i, lb[1] + j, lb[2]);
            let (mut s, mut t, mut u) = (zero, zero, zero);
            for k in 0..K::N {
                let li = (row + k) & (LOCAL_NODES - 1);
                let n = local[li];
                s += w2[k] * n;
                t += wo2[k] * n;
                if AUX > 0 {
                    if let Some(a) = local_aux.get(li) {
                        u += w2[k] * *a;
                    }
                }
            }
            let w = T::L4::splat(wij);
            vp += w * s;
            b0 += T::L4::splat(wij * off[0][i]) * s;
            b1 += T::L4::splat(wij * off[1][j]) * s;
            b2 += w * t;
            if AUX > 0 {
                dv += w * u;
            }
        }
    }
    let (vp, dv, b0, b1, b2) = (
        vp.to_array(),
        dv.to_array(),
        b0.to_array(),
        b1.to_array(),
        b2.to_array(),
    );
    let vp = Vec3::new(vp[1], vp[2], vp[3]);
    let dvp = Vec3::new(dv[1], dv[2], dv[3]);
    let b = Mat3::new(
        b0[1], b1[1], b2[1], b0[2], b1[2], b2[2], b0[3], b1[3], b2[3],
    );
    let cn = b * ctx.d_inv;
    if AUX > 0 {
        let r = s.flip_ratio;
        *v = vp * (T::one() - r) + (*v + dvp) * r;
    } else {
        *v = vp;
    }
    *x += vp * ctx.dt;
    *c = cn;
    *f = (Mat3::identity() + cn * ctx.dt) * *f;
    // NaN and ±∞ propagate through a sum; a finite sum means all entries are finite
    // (an overflowing sum of finite entries is flagged too, and rightly so).
    let sum = x.x + x.y + x.z + v.x + v.y + v.z + f.iter().fold(T::zero(), |a, &q| a + q);
    let finite = sum.is_finite();
    let inside = (0..3).all(|d| x[d] >= s.lo[d] && x[d] <= s.hi[d]);
    finite && inside && (invertible || f.determinant() > T::zero())
}
