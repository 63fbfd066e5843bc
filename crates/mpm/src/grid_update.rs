//! Grid update: v_i = (m v)_i / m_i + dt g, then the domain walls and the colliders,
//! node by node. The change of momentum each collider (and the walls) imposes,
//! Σ m_i Δv_i / dt, is the force it exerts on the material; it is summed per block and
//! then over blocks in block order (deterministic for any thread count).

use deform_core::collider::ColliderState;
use deform_core::{Real, Vec3};
use nalgebra::Vector3;
use rayon::prelude::*;

use crate::grid::{Grid, Node, BLOCK, BLOCK_NODES};
use crate::p2g::Ctx;
use crate::params::Wall;
use crate::particle_contact::{node_friction, NodeTouch};

/// Wall description in node indices.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Walls {
    pub kind: Wall,
    /// Thickness t in nodes.
    pub t: i32,
    /// Cells per axis n_d.
    pub n: [i32; 3],
    pub friction: f64,
}

/// Per-block partial sums: for each collider then the walls, force (N) and torque (N m).
pub(crate) type Partial = [f64; 6];

/// Updates every node; writes the velocity into the momentum slots (and Δv into `aux`
/// for FLIP). `partials` gets `(colliders.len() + 1)` entries per block. With
/// `touches` (one per node, particle contact) the colliders act only through the
/// friction of `particle_contact.rs` at the nodes touched; empty: grid projection.
pub(crate) fn grid_update<T: Real>(
    grid: &mut Grid<T>,
    ctx: &Ctx<T>,
    gravity: &Vec3<T>,
    walls: &Walls,
    colliders: &[ColliderState],
    touches: &[NodeTouch],
    domain_min: [f64; 3],
    dx: f64,
    partials: &mut Vec<Partial>,
) {
    let nc = colliders.len() + 1;
    let nb = grid.coords.len();
    partials.clear();
    partials.resize(nb * nc, [0.0; 6]);
    let coords = &grid.coords;
    let job =
        |b: usize, nodes: &mut [Node<T>], aux: Option<&mut [Node<T>]>, part: &mut [Partial]| {
            let touches = touches.get(b * BLOCK_NODES..(b + 1) * BLOCK_NODES);
            update_block(
                coords[b], nodes, aux, part, ctx, gravity, walls, colliders, touches, domain_min,
                dx,
            );
        };
    if grid.aux.is_empty() {
        grid.nodes
            .par_chunks_mut(BLOCK_NODES)
            .zip(partials.par_chunks_mut(nc))
            .enumerate()
            .for_each(|(b, (n, part))| job(b, n, None, part));
    } else {
        grid.nodes
            .par_chunks_mut(BLOCK_NODES)
            .zip(grid.aux.par_chunks_mut(BLOCK_NODES))
            .zip(partials.par_chunks_mut(nc))
            .enumerate()
            .for_each(|(b, ((n, a), part))| job(b, n, Some(a), part));
    }
}

#[inline]
fn update_block<T: Real>(
    coord: [i32; 3],
    nodes: &mut [Node<T>],
    mut aux: Option<&mut [Node<T>]>,
    part: &mut [Partial],
    ctx: &Ctx<T>,
    gravity: &Vec3<T>,
    walls: &Walls,
    colliders: &[ColliderState],
    touches: Option<&[NodeTouch]>,
    domain_min: [f64; 3],
    dx: f64,
) {
    let inv_dt = 1.0 / ctx.dt.to_f64();
    let nc = colliders.len();
    for (l, node) in nodes.iter_mut().enumerate() {
        let m = node[0];
        if m <= T::zero() {
            continue;
        }
        let gi = [
            coord[0] * BLOCK + (l >> 4) as i32,
            coord[1] * BLOCK + ((l >> 2) & 3) as i32,
            coord[2] * BLOCK + (l & 3) as i32,
        ];
        let inv_m = T::one() / m;
        let mut v = Vec3::new(node[1], node[2], node[3]) * inv_m;
        let v_old = v;
        if let Some(a) = aux.as_deref() {
            v += Vec3::new(a[l][1], a[l][2], a[l][3]) * inv_m;
        }
        v += gravity * ctx.dt;
        let xi = || {
            Vector3::from(std::array::from_fn::<f64, 3, _>(|d| {
                domain_min[d] + gi[d] as f64 * dx
            }))
        };
        if walls.kind != Wall::None {
            let before = v;
            apply_walls(&mut v, gi, walls);
            if before != v {
                let f = (v - before).map(|c| c.to_f64()) * (m.to_f64() * inv_dt);
                let x = xi();
                add(&mut part[nc], &f, &x.cross(&f));
            }
        }
        if let Some(t) = touches {
            // Particle contact: friction only, at nodes that carry a normal impulse.
            let t = &t[l];
            if t.weight > 0.0 {
                let ci = t.collider as usize;
                let c = &colliders[ci];
                let x = xi();
                let vf = v.map(|c| c.to_f64());
                let dv = node_friction(t, c, &x, m.to_f64(), &vf);
                if dv != Vector3::zeros() {
                    let f = dv * (m.to_f64() * inv_dt);
                    add(&mut part[ci], &f, &(x - c.reference).cross(&f));
                    v = (vf + dv).map(T::lit);
                }
            }
        }
        for (ci, c) in colliders.iter().enumerate() {
            if touches.is_some() {
                break;
            }
            let x = xi();
            if let Some(contact) = c.contact(&x) {
                let vf = v.map(|c| c.to_f64());
                let vn = c.project(&vf, &contact);
                if vn != vf {
                    let f = (vn - vf) * (m.to_f64() * inv_dt);
                    add(&mut part[ci], &f, &(x - c.reference).cross(&f));
                    v = vn.map(T::lit);
                }
            }
        }
        node[1] = v.x;
        node[2] = v.y;
        node[3] = v.z;
        if let Some(a) = aux.as_deref_mut() {
            let dv = v - v_old;
            a[l] = [T::zero(), dv.x, dv.y, dv.z];
        }
    }
}

#[inline(always)]
fn add(p: &mut Partial, f: &Vector3<f64>, t: &Vector3<f64>) {
    for d in 0..3 {
        p[d] += f[d];
        p[3 + d] += t[d];
    }
}

/// The wall rule per axis (`docs/reference-cases.md` for `Separate` without friction).
#[inline(always)]
fn apply_walls<T: Real>(v: &mut Vec3<T>, gi: [i32; 3], w: &Walls) {
    for d in 0..3 {
        // Outward direction of the wall solid: −1 at the low side, +1 at the high side.
        let side = if gi[d] < w.t {
            -T::one()
        } else if gi[d] > w.n[d] - w.t {
            T::one()
        } else {
            continue;
        };
        match w.kind {
            Wall::None => {}
            Wall::Sticky => *v = Vec3::zeros(),
            Wall::Slip | Wall::Separate => {
                let into = v[d] * side; // > 0: moving into the wall
                if w.kind == Wall::Separate && into <= T::zero() {
                    continue;
                }
                let vn_abs = into.max(T::zero());
                v[d] = T::zero();
                if w.friction > 0.0 {
                    let mut vt = *v;
                    vt[d] = T::zero();
                    let n = vt.norm();
                    if n > T::zero() {
                        let s = (T::one() - T::lit(w.friction) * vn_abs / n).max(T::zero());
                        *v = vt * s;
                    }
                }
            }
        }
    }
}
