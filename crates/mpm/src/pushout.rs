//! Particle push-out for moving colliders (after G2P): the guarantee that no particle
//! ends a step inside a kinematic tool, however thin or fast it is.
//!
//! The grid update already projects the velocity of every node inside a collider
//! relative to the collider's own velocity, so material and tool never approach at
//! those nodes. A particle's velocity is still a B-spline blend of its 27 (64) nodes,
//! some outside the tool, so it can creep up to about half a cell into a finger, and a
//! finger thinner than a cell has nodes inside only part of the time. After G2P each
//! particle with φ(x) < 0 for a moving collider is therefore moved to just outside the
//! surface along the normal, x ← x − (φ − ε) n (repeated, at most 4 times, while φ < 0
//! for an interpolated mesh field; ε = 1e-6 dx), and its velocity gets the same
//! contact projection as a grid node (sticky / slip / separate with Coulomb friction,
//! relative to the tool's velocity). The momentum change m Δv / dt is added to that
//! collider's wrench, so the readout stays the total force of the tool on the material.
//!
//! This is the particle-level collision of Stomakhin et al. 2013 (§8, "we also apply
//! collisions to particles") restricted to moving bodies; static colliders (floors,
//! clamps) keep the pure grid condition.

use deform_core::collider::{Collider, ColliderState, Motion};
use deform_core::solver::Wrench;
use deform_core::{Real, Vec3};
use nalgebra::Vector3;
use rayon::prelude::*;

use crate::particles::Particles;

const CHUNK: usize = 2048;

/// Pushes particles out of the moving colliders (motion not `Static`; `states` are
/// the colliders evaluated at the end of the step); adds the impulses to
/// `wrenches[i]` (force N, torque N m about the collider's reference point, exerted
/// on the material). Only particles deeper than `depth` (m, ≥ 0) are moved.
/// `partials` is scratch. Returns the number of particles moved.
pub(crate) fn push_out<T: Real>(
    parts: &mut Particles<T>,
    defs: &[Collider],
    colliders: &[ColliderState],
    dt: f64,
    dx: f64,
    depth: f64,
    partials: &mut Vec<[f64; 6]>,
    wrenches: &mut [Wrench],
) -> usize {
    let nc = colliders.len();
    let mut active = [false; 64];
    for (a, c) in active.iter_mut().zip(defs) {
        *a = !matches!(c.motion, Motion::Static { .. });
    }
    // (More than 64 colliders: the ones after the 64th get the grid condition only.)
    if !active.iter().any(|&a| a) {
        return 0;
    }
    let n = parts.x.len();
    let chunks = n.div_ceil(CHUNK);
    partials.clear();
    partials.resize(chunks * nc, [0.0; 6]);
    // Margin: 1e-6 dx, or a few ulps of the coordinates (f32) if that is more.
    let ulp = 8.0 * T::eps().to_f64();
    let inv_dt = 1.0 / dt;
    let moved: usize = parts
        .x
        .par_chunks_mut(CHUNK)
        .zip(parts.v.par_chunks_mut(CHUNK))
        .zip(parts.mass.par_chunks(CHUNK))
        .zip(partials.par_chunks_mut(nc.max(1)))
        .map(|(((xs, vs), ms), part)| {
            let mut moved = 0;
            for ((x, v), m) in xs.iter_mut().zip(vs.iter_mut()).zip(ms) {
                for (ci, c) in colliders.iter().enumerate() {
                    if !active.get(ci).copied().unwrap_or(false) {
                        continue;
                    }
                    let mut xf = x.map(|q| q.to_f64());
                    // Outside the bounding box φ > 0 ≥ −depth: nothing to do.
                    if c.is_far(&xf, 0.0) {
                        continue;
                    }
                    let (mut phi, mut normal) = c.signed_distance(&xf);
                    if phi >= -depth {
                        continue;
                    }
                    let contact_normal = normal;
                    let eps = (1e-6 * dx).max(ulp * (xf.amax() + dx));
                    let mut tries = 0;
                    while phi < 0.0 && tries < 4 {
                        xf -= normal * (phi - eps);
                        (phi, normal) = c.signed_distance(&xf);
                        tries += 1;
                    }
                    *x = xf.map(T::lit);
                    moved += 1;
                    let vf = v.map(|q| q.to_f64());
                    let vc = c.velocity_at(&xf);
                    let vn = deform_core::collider::project_velocity(
                        c.boundary,
                        c.friction,
                        &vf,
                        &vc,
                        &contact_normal,
                    );
                    if vn != vf {
                        let f: Vector3<f64> = (vn - vf) * (m.to_f64() * inv_dt);
                        let t = (xf - c.reference).cross(&f);
                        for d in 0..3 {
                            part[ci][d] += f[d];
                            part[ci][3 + d] += t[d];
                        }
                        *v = Vec3::from(vn).map(T::lit);
                    }
                }
            }
            moved
        })
        .sum();
    for chunk in partials.chunks_exact(nc.max(1)) {
        for (w, p) in wrenches.iter_mut().zip(chunk) {
            for d in 0..3 {
                w.force[d] += p[d];
                w.torque[d] += p[3 + d];
            }
        }
    }
    moved
}
