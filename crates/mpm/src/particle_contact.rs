//! Particle–tool contact with a Coulomb friction cone (`ToolContact::Particle`): the
//! alternative to the grid-node projection of `grid_update.rs` for tools.
//!
//! Why: the grid-node contact projects the velocity of every *node* inside a tool, so
//! the contact surface is wherever the node lattice cuts the tool (a face on a node
//! plane and a face half a cell off it grip differently), material stops about half a
//! cell short of the face, and Coulomb friction acts on node velocities, bounded by the
//! normal velocity a node happens to carry rather than by the normal force the contact
//! transmits. Here the contact is decided per particle by the particle's own signed
//! distance, so it does not depend on where a face falls between nodes, and friction
//! is bounded by μ times the normal impulse of the same particle in the same step.
//!
//! Per step, for every collider (`states` at the end of the step):
//!
//! 1. **Normal impulse, before P2G** ([`normal_pass`]). A particle p stands for a cube
//!    of material of side V⁰^(1/3) around it, so it touches a solid when the solid's
//!    signed distance at its centre is below its radius r_p = ½ V⁰_p^(1/3): the face of
//!    a sampled body meets the tool face, not its outermost particle centres. With
//!    φ = φ_solid(x_p) − r_p < 0 and the relative normal velocity v_n = (v_p − v_c)·n,
//!    the particle gets J_n = m_p (s (−φ) / dt − min(v_n, 0)) along the outward normal
//!    n, s = min(1, k dt² / m_p) for a spring k = κ M h (M = ρ c₀² the P-wave modulus,
//!    h = 2 r_p, κ = [`KAPPA`]): the approach stops and the overlap is pushed back, so
//!    under a sustained stress σ the particle sits (σ / M) h inside. J_n is added to
//!    v_p, so P2G carries it to the grid and the stress answers it in the same step.
//! 2. **Friction, at the grid nodes** ([`scatter`], [`node_friction`]). The particles'
//!    normal impulses are spread onto the nodes with their own B-spline weights,
//!    J_i = Σ_p w_ip J_n,p n_p. After the grid update, a node's velocity relative to
//!    the tool loses its tangential part v_t if m_i |v_t| ≤ μ |J_i| (stick), else
//!    μ |J_i| / m_i of it (slip); `Sticky` tools stick without bound, `Slip` and
//!    `Separate` use the collider's `friction`. Acting on the grid velocity, a stuck
//!    contact strains the material (F sees it) and carries a static load without creep.
//!
//! Both impulses, m Δv / dt, go into the collider's wrench. As Σ_i w_ip = 1, the
//! friction of a tool never exceeds μ times its normal force (per node, hence in
//! total). A node reached by two tools takes the one of its largest contribution.
//!
//! The grid nodes get no velocity projection from these tools (only friction, and the
//! domain walls). The push-out (`pushout.rs`) stays as a safety net for particles
//! deeper than a quarter cell.

use deform_core::collider::{Boundary, ColliderState};
use deform_core::solver::Wrench;
use deform_core::{Real, Vec3};
use nalgebra::Vector3;
use rayon::prelude::*;

use crate::grid::Grid;
use crate::kernel::{stencil, Stencil};
use crate::particles::Particles;

const CHUNK: usize = 2048;

/// Contact spring per unit particle spacing, in units of the P-wave modulus M:
/// k = κ M h. At κ = 1 a particle pressed with the stress σ sits (σ / M) h inside.
pub(crate) const KAPPA: f64 = 1.0;

/// No contact this step.
pub(crate) const NONE: u32 = u32::MAX;

/// One particle's normal contact of the current step: the collider, the normal impulse
/// J_n (N s) and the outward normal.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Touch {
    pub collider: u32,
    pub impulse: f64,
    pub normal: [f64; 3],
}

impl Default for Touch {
    fn default() -> Self {
        Self {
            collider: NONE,
            impulse: 0.0,
            normal: [0.0; 3],
        }
    }
}

/// Adds per-chunk partial wrenches (in chunk order) into `wrenches`.
fn reduce(partials: &[[f64; 6]], nc: usize, wrenches: &mut [Wrench]) {
    for chunk in partials.chunks_exact(nc.max(1)) {
        for (w, p) in wrenches.iter_mut().zip(chunk) {
            for d in 0..3 {
                w.force[d] += p[d];
                w.torque[d] += p[3 + d];
            }
        }
    }
}

#[inline(always)]
fn add(p: &mut [f64; 6], f: &Vector3<f64>, t: &Vector3<f64>) {
    for d in 0..3 {
        p[d] += f[d];
        p[3 + d] += t[d];
    }
}

/// Step 1 (module docs): normal impulses on the particles inside a collider, recorded
/// in `touch` (resized to the particle count), added to `wrenches`. `reach` (m) bounds
/// the particle radii from above (the cell size); `stiffness[material]` is κ M (Pa).
pub(crate) fn normal_pass<T: Real>(
    parts: &mut Particles<T>,
    colliders: &[ColliderState],
    dt: f64,
    reach: f64,
    stiffness: &[f64],
    touch: &mut Vec<Touch>,
    partials: &mut Vec<[f64; 6]>,
    wrenches: &mut [Wrench],
) {
    let n = parts.x.len();
    touch.clear();
    touch.resize(n, Touch::default());
    let nc = colliders.len();
    if nc == 0 {
        return;
    }
    partials.clear();
    partials.resize(n.div_ceil(CHUNK) * nc, [0.0; 6]);
    let inv_dt = 1.0 / dt;
    parts
        .x
        .par_chunks(CHUNK)
        .zip(parts.v.par_chunks_mut(CHUNK))
        .zip(parts.mass.par_chunks(CHUNK))
        .zip(parts.vol0.par_chunks(CHUNK))
        .zip(parts.material.par_chunks(CHUNK))
        .zip(touch.par_chunks_mut(CHUNK))
        .zip(partials.par_chunks_mut(nc))
        .for_each(|((((((xs, vs), ms), vols), mats), ts), part)| {
            let items = xs.iter().zip(vs.iter_mut()).zip(ms).zip(vols).zip(mats);
            for (((((x, v), m), vol), mat), t) in items.zip(ts.iter_mut()) {
                let xf = x.map(|q| q.to_f64());
                for (ci, c) in colliders.iter().enumerate() {
                    // Cheap rejects before the particle radius r = ½ V⁰^(1/3) is
                    // formed: the bounding box, then the distance.
                    if c.is_far(&xf, reach) {
                        continue;
                    }
                    let (d, normal) = c.signed_distance(&xf);
                    if d >= reach {
                        continue;
                    }
                    let r = 0.5 * vol.to_f64().cbrt();
                    let phi = d - r;
                    if phi >= 0.0 {
                        continue;
                    }
                    let vf = v.map(|q| q.to_f64());
                    let vn = (vf - c.velocity_at(&xf)).dot(&normal);
                    let mf = m.to_f64();
                    // Spring k = κ M h (h = 2 r_p), at most m / dt² (the whole
                    // penetration removed in one step).
                    let k = stiffness[*mat as usize] * 2.0 * r;
                    let fraction = (k * dt * dt / mf).min(1.0);
                    let dvn = -phi * fraction * inv_dt - vn.min(0.0);
                    if dvn <= 0.0 {
                        continue;
                    }
                    let impulse = mf * dvn;
                    *v = Vec3::from(vf + normal * dvn).map(T::lit);
                    let f = normal * (impulse * inv_dt);
                    add(&mut part[ci], &f, &(xf - c.reference).cross(&f));
                    if impulse > t.impulse {
                        *t = Touch {
                            collider: ci as u32,
                            impulse,
                            normal: normal.into(),
                        };
                    }
                }
            }
        });
    reduce(partials, nc, wrenches);
}

/// A grid node's share of this step's normal contact impulses (N s): Σ_p w_ip J_n,p n_p
/// over the touching particles p, and the collider of its largest contribution
/// (`weight` = that contribution; 0 when no touching particle reaches the node).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct NodeTouch {
    pub impulse: [f64; 3],
    pub weight: f64,
    pub collider: u32,
}

/// Step 2a (module docs): spreads the particles' normal impulses onto the grid nodes
/// with the particles' own B-spline weights (serial, in storage order: deterministic).
/// `out` gets one entry per node of `grid.nodes`.
pub(crate) fn scatter<T: Real, K: Stencil>(
    grid: &Grid<T>,
    parts: &Particles<T>,
    touch: &[Touch],
    origin: &Vec3<T>,
    inv_dx: T,
    out: &mut Vec<NodeTouch>,
) {
    out.clear();
    out.resize(grid.nodes.len(), NodeTouch::default());
    for (x, t) in parts.x.iter().zip(touch) {
        if t.collider == NONE {
            continue;
        }
        let st = stencil::<T, K>(x, origin, inv_dx);
        for a in 0..K::N {
            for b in 0..K::N {
                for c in 0..K::N {
                    let w = (st.w[0][a] * st.w[1][b] * st.w[2][c]).to_f64();
                    let gi = [
                        st.base[0] + a as i32,
                        st.base[1] + b as i32,
                        st.base[2] + c as i32,
                    ];
                    let Some(k) = grid.node_index(gi) else {
                        continue;
                    };
                    let node = &mut out[k];
                    let share = w * t.impulse;
                    for d in 0..3 {
                        node.impulse[d] += share * t.normal[d];
                    }
                    if share > node.weight {
                        node.weight = share;
                        node.collider = t.collider;
                    }
                }
            }
        }
    }
}

/// Step 2b (module docs), at one grid node with mass `m` (kg) and velocity `v` after
/// the grid update: Coulomb friction against the node's collider, bounded by μ times
/// the node's normal impulse. Returns the velocity change.
#[inline]
pub(crate) fn node_friction(
    touch: &NodeTouch,
    c: &ColliderState,
    x: &Vector3<f64>,
    m: f64,
    v: &Vector3<f64>,
) -> Vector3<f64> {
    let j = Vector3::from(touch.impulse);
    let jn = j.norm();
    // No impulse (or a NaN one): nothing to do.
    if jn.is_nan() || jn <= 0.0 {
        return Vector3::zeros();
    }
    let n = j / jn;
    let vr = v - c.velocity_at(x);
    let vt = vr - n * vr.dot(&n);
    let vt_norm = vt.norm();
    if vt_norm == 0.0 {
        return Vector3::zeros();
    }
    let scale = match c.boundary {
        Boundary::Sticky => 1.0,
        Boundary::Slip | Boundary::Separate => (c.friction * jn / (m * vt_norm)).min(1.0),
    };
    -vt * scale
}
