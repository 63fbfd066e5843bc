// The particle tool contact (`tool_contact = "particle"`, the CPU's particle_contact.rs),
// step 1: the normal impulse, before P2G. One thread per particle, no atomics; step 2,
// the friction at the nodes, is in p2g_grid.wgsl.
//
// A particle p stands for a cube of side V⁰^(1/3): it touches collider c when the signed
// distance of its centre is below its radius r = ½ V⁰^(1/3), φ = φ_c(x_p) − r < 0. With
// the relative normal velocity v_n = (v_p − v_c)·n it gets the velocity change
//   Δv_n = s (−φ) / dt − min(v_n, 0),   s = min(1, k dt² / m_p),   k = κ M (2 r)
// along the outward normal n (κ M = `Mat.contact_k`), when Δv_n > 0. The colliders are
// taken in order, each seeing the velocity the ones before left. The impulses m Δv_n n
// and their moments x × m Δv_n n go to the particle's slots of `impulse` (the wrench;
// the push-out of g2p.wgsl adds to them), and the touch record keeps the collider of the
// particle's largest impulse J with its normal: (n, J), (collider or −1, 0, 0, 0).
//
// As on the CPU, particles farther than a cell (φ_c ≥ dx) are skipped before r is formed
// (the CPU's bounding-box reject `ColliderState::is_far` only skips what this test skips).

// ∛v for v ≥ 0: pow, then one Newton step (pow is exp2(log2) in f32, a few ulps off).
fn cube_root(v: f32) -> f32 {
    if !(v > 0.0) {
        return 0.0;
    }
    let y = pow(v, 1.0 / 3.0);
    return y - (y * y * y - v) / (3.0 * y * y);
}

@compute @workgroup_size(128)
fn contact(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let p = flat_id(gid, nwg);
    if p >= P.n_particles {
        return;
    }
    let xm = pos[p];
    let vv = vel[p];
    let x = xm.xyz;
    let m = xm.w;
    var v = vv.xyz;
    let r = 0.5 * cube_root(vv.w);
    // Spring k = κ M h (h = 2 r), at most m / dt² (the whole overlap removed in a step).
    let k = mats[pmat[p]].contact_k * 2.0 * r;
    let fraction = min(k * S.dt * S.dt / m, 1.0);
    let inv_dt = 1.0 / S.dt;
    var best = 0.0;
    var best_ci = -1.0;
    var best_n = vec3f(0.0);
    for (var ci = 0u; ci < P.n_colliders; ci = ci + 1u) {
        let slot = particle_slot(p, ci);
        impulse[slot] = vec4f(0.0);
        impulse[slot + 1u] = vec4f(0.0);
        let c = S.colliders[ci];
        let s = world_sdf(c, x);
        if s.phi >= P.dx {
            continue;
        }
        let phi = s.phi - r;
        if phi >= 0.0 {
            continue;
        }
        let vc = c.lin.xyz + cross(c.ang.xyz, x - c.position.xyz);
        let vn = dot(v - vc, s.n);
        let dvn = -phi * fraction * inv_dt - min(vn, 0.0);
        if dvn <= 0.0 {
            continue;
        }
        let j = m * dvn;
        v = v + s.n * dvn;
        let f = s.n * j;
        impulse[slot] = vec4f(f, 0.0);
        impulse[slot + 1u] = vec4f(cross(x, f), 0.0);
        if j > best {
            best = j;
            best_ci = f32(ci);
            best_n = s.n;
        }
    }
    vel[p] = vec4f(v, vv.w);
    let ts = touch_slot(p);
    impulse[ts] = vec4f(best_n, best);
    impulse[ts + 1u] = vec4f(best_ci, 0.0, 0.0, 0.0);
}
