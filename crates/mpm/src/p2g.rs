//! Particle → grid: mass, APIC momentum and the MLS-MPM stress impulse.
//!
//! For every node i of particle p's stencil (weight w_ip, offset d = x_i − x_p):
//! m_i += w m_p, (m v)_i += w (m_p v_p + A_p d) with the affine matrix
//! A_p = m_p C_p − dt V⁰_p D⁻¹ τ_p (Hu et al. 2018, "A moving least squares material
//! point method", eq. 29; τ = P Fᵀ the Kirchhoff stress, D⁻¹ = 4/dx² or 3/dx²). For
//! PIC/FLIP the m_p C_p term is absent and the stress impulse goes to a second record
//! so that the grid update can form the FLIP increment.
//!
//! Particle blocks of one colour run in parallel (see `parallel.rs`); each scatters
//! into an 8³-node local scratch, then adds it into the 8 grid blocks of its
//! neighbourhood. Stresses come from the material's batched method, one call per run
//! of ≤ 32 particles of the same material: no per-particle dynamic dispatch (except for
//! a law with a history, whose τ is read from each particle's row, `history.rs`).

use deform_core::{Lane4, Mat3, Real, Vec3};
use rayon::prelude::*;

use crate::grid::{local_index, Grid, Node, BLOCK, BLOCK_NODES, LOCAL_NODES};
use crate::history::kirchhoff_one;
use crate::kernel::{stencil, Stencil};
use crate::parallel::DisjointSlice;
use crate::particles::Particles;
use crate::stress::kirchhoff_batch;
use crate::MaterialGroup;

/// Particles per batched stress call.
pub(crate) const CHUNK: usize = 32;

/// Step constants shared by the phases.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ctx<T> {
    pub origin: Vec3<T>,
    pub dx: T,
    pub inv_dx: T,
    pub dt: T,
    /// D⁻¹ = D_INV_DX2 / dx².
    pub d_inv: T,
}

/// Scatters all particles to the grid (the grid must be freshly binned and zeroed).
/// `AUX` is `LOCAL_NODES` for PIC/FLIP (stress impulse kept apart) and 0 for APIC.
pub(crate) fn p2g<T: Real, K: Stencil, const AUX: usize>(
    grid: &mut Grid<T>,
    parts: &Particles<T>,
    materials: &[MaterialGroup<T>],
    pre: Option<(&[Mat3<T>], &[bool])>,
    ctx: &Ctx<T>,
) {
    let Grid {
        coords,
        nodes,
        aux,
        neighbors,
        start,
        order,
        colors,
        ..
    } = grid;
    let nodes = DisjointSlice::new(nodes);
    let aux = DisjointSlice::new(aux);
    for color in colors.iter() {
        color.par_iter().for_each(|&b| {
            let b = b as usize;
            let idx = &order[start[b] as usize..start[b + 1] as usize];
            let zero = T::L4::splat(T::zero());
            let mut local = [zero; LOCAL_NODES];
            let mut local_aux = [zero; AUX];
            let origin_node = coords[b].map(|c| c * BLOCK);
            scatter_block::<T, K, AUX>(
                idx,
                parts,
                materials,
                pre,
                ctx,
                origin_node,
                &mut local,
                &mut local_aux,
            );
            // SAFETY: same-coloured blocks have disjoint neighbourhoods (parallel.rs),
            // and every neighbour id is a block of this grid.
            unsafe {
                flush(&local, &neighbors[b], &nodes);
                if AUX > 0 {
                    flush(&local_aux, &neighbors[b], &aux);
                }
            }
        });
    }
}

/// Adds a local scratch into the 8 grid blocks of a neighbourhood.
///
/// # Safety
/// No other task may access those blocks meanwhile.
#[inline]
unsafe fn flush<T: Real>(local: &[T::L4], nb: &[u32; 8], nodes: &DisjointSlice<'_, Node<T>>) {
    for (o, &id) in nb.iter().enumerate() {
        let (oi, oj, ok) = ((o >> 2) * 4, ((o >> 1) & 1) * 4, (o & 1) * 4);
        // SAFETY: exclusive by the caller's contract; in bounds because `id` is a block id.
        let g = unsafe { nodes.range_mut(id as usize * BLOCK_NODES, BLOCK_NODES) };
        for a in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    let l = local[local_index(oi + a, oj + b, ok + c)];
                    let n = &mut g[(a * 16 + b * 4 + c) & (BLOCK_NODES - 1)];
                    *n = (T::L4::from_array(*n) + l).to_array();
                }
            }
        }
    }
}

/// Scatters the particles `idx` of one block into the local scratch.
#[inline]
fn scatter_block<T: Real, K: Stencil, const AUX: usize>(
    idx: &[u32],
    parts: &Particles<T>,
    materials: &[MaterialGroup<T>],
    pre: Option<(&[Mat3<T>], &[bool])>,
    ctx: &Ctx<T>,
    origin_node: [i32; 3],
    local: &mut [T::L4; LOCAL_NODES],
    local_aux: &mut [T::L4; AUX],
) {
    let mut fbuf = [Mat3::<T>::zeros(); CHUNK];
    let mut tbuf = [Mat3::<T>::zeros(); CHUNK];
    let mut k = 0;
    while k < idx.len() {
        let mat = parts.material[idx[k] as usize];
        let mut n = 1;
        while k + n < idx.len() && n < CHUNK && parts.material[idx[k + n] as usize] == mat {
            n += 1;
        }
        let law = &*materials[mat as usize].law;
        if let Some((tau, _)) = pre.filter(|(_, fused)| fused[mat as usize]) {
            // τ of this state, written by the last step's end (`energy.rs`).
            for j in 0..n {
                tbuf[j] = tau[idx[k + j] as usize];
            }
        } else if let Some(h) = law.history() {
            // A law with a history: τ from the particle's row (`history.rs`).
            for j in 0..n {
                tbuf[j] = kirchhoff_one(parts, h, idx[k + j] as usize);
            }
        } else {
            for j in 0..n {
                fbuf[j] = parts.f[idx[k + j] as usize];
            }
            kirchhoff_batch(law, &fbuf[..n], &mut tbuf[..n]);
        }
        for j in 0..n {
            let p = idx[k + j] as usize;
            let stress = tbuf[j] * (-(ctx.dt * parts.vol0[p] * ctx.d_inv));
            scatter_one::<T, K, AUX>(p, parts, ctx, origin_node, &stress, local, local_aux);
        }
        k += n;
    }
}

#[inline(always)]
fn scatter_one<T: Real, K: Stencil, const AUX: usize>(
    p: usize,
    parts: &Particles<T>,
    ctx: &Ctx<T>,
    origin_node: [i32; 3],
    stress: &Mat3<T>,
    local: &mut [T::L4; LOCAL_NODES],
    local_aux: &mut [T::L4; AUX],
) {
    let xp = parts.x[p];
    let m = parts.mass[p];
    let mv = parts.v[p] * m;
    let st = stencil::<T, K>(&xp, &ctx.origin, ctx.inv_dx);
    let lb: [usize; 3] = std::array::from_fn(|d| (st.base[d] - origin_node[d]) as usize);
    // Affine matrix of the momentum transfer (APIC: m C + stress; FLIP: stress apart).
    let a = if AUX > 0 {
        Mat3::zeros()
    } else {
        parts.c[p] * m + stress
    };
    // Lane 0 carries the mass, lanes 1..4 the momentum.
    let lanes = |v: Vec3<T>| T::L4::from_array([T::zero(), v.x, v.y, v.z]);
    let off = |d: usize, i: usize| (T::lit(i as f64) - st.frac[d]) * ctx.dx;
    let ax: [[T::L4; 4]; 3] =
        std::array::from_fn(|d| std::array::from_fn(|i| lanes(a.column(d) * off(d, i))));
    let zero = T::L4::splat(T::zero());
    let sx: [[T::L4; 4]; 3] = if AUX > 0 {
        std::array::from_fn(|d| std::array::from_fn(|i| lanes(stress.column(d) * off(d, i))))
    } else {
        [[zero; 4]; 3]
    };
    let mv = T::L4::from_array([m, mv.x, mv.y, mv.z]);
    for i in 0..K::N {
        let wi = st.w[0][i];
        let mi = mv + ax[0][i];
        for j in 0..K::N {
            let wij = wi * st.w[1][j];
            let mij = mi + ax[1][j];
            let row = local_index(lb[0] + i, lb[1] + j, lb[2]);
            for k in 0..K::N {
                let wt = T::L4::splat(wij * st.w[2][k]);
                let li = (row + k) & (LOCAL_NODES - 1);
                local[li] += wt * (mij + ax[2][k]);
                if AUX > 0 {
                    if let Some(n) = local_aux.get_mut(li) {
                        *n += wt * (sx[0][i] + sx[1][j] + sx[2][k]);
                    }
                }
            }
        }
    }
}
