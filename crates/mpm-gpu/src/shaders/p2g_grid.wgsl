// P2G as a sorted gather, fused with the grid update. One thread per node: it visits the
// 27 bins whose particles reach it (bins c − o, o ∈ {0, 1, 2}³, in a fixed order) and,
// inside each bin, the particles in ascending index order (`bin.wgsl`), so every node's
// sums are formed in the same order on every run: no float atomics.
//
//   m_i = Σ w_ip m_p,  (m v)_i = Σ w_ip ((m v)_p + A_p (x_i − x_p))
//   v_i = (m v)_i / m_i + dt g, then the domain walls (grid_update.rs) and colliders:
// their projection (grid tool contact) or the friction of the particle tool contact.

fn apply_walls(v_in: vec3f, gi: vec3i) -> vec3f {
    var v = v_in;
    for (var d = 0; d < 3; d = d + 1) {
        var side = 0.0;
        if gi[d] < P.wall_t {
            side = -1.0;
        } else if gi[d] > P.cells[d] - P.wall_t {
            side = 1.0;
        } else {
            continue;
        }
        if P.wall_kind == 1u {
            v = vec3f(0.0);
        } else if P.wall_kind >= 2u {
            let into = v[d] * side;
            if P.wall_kind == 3u && into <= 0.0 {
                continue;
            }
            let vn_abs = max(into, 0.0);
            v[d] = 0.0;
            if P.wall_friction > 0.0 {
                let n = length(v);
                if n > 0.0 {
                    v = v * max(1.0 - P.wall_friction * vn_abs / n, 0.0);
                }
            }
        }
    }
    return v;
}

// The particle tool contact, step 2 (particle_contact.rs, `node_friction`): at a node
// with the normal impulse J = Σ w J n, the velocity relative to collider ci loses its
// tangential part v_t if m |v_t| ≤ μ |J| (stick), else μ |J| / m of it (slip); sticky
// colliders stick without bound. Returns Δv. The colliders give the nodes no velocity
// projection in this mode (contact.wgsl has the normal part).
fn node_friction(ci: u32, j: vec3f, x: vec3f, m: f32, v: vec3f) -> vec3f {
    let jn = length(j);
    if !(jn > 0.0) {
        return vec3f(0.0);
    }
    let c = S.colliders[ci];
    let n = j / jn;
    let vr = v - (c.lin.xyz + cross(c.ang.xyz, x - c.position.xyz));
    let vt = vr - n * dot(vr, n);
    let vt_norm = length(vt);
    if vt_norm == 0.0 {
        return vec3f(0.0);
    }
    var scale = 1.0;
    if c.boundary != 0u {
        scale = min(c.friction * jn / (m * vt_norm), 1.0);
    }
    return -vt * scale;
}

@compute @workgroup_size(128)
fn p2g_grid(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let k = flat_id(gid, nwg);
    let bx = load_box();
    if k >= bx.n {
        return;
    }
    let c = local_coords(bx, k);
    var m = 0.0;
    var mv = vec3f(0.0);
    // Particle tool contact: the node's share of the normal impulses, Σ w J n, and the
    // collider of its largest share w J (the first in gather order on a tie).
    var nj = vec3f(0.0);
    var nbest = 0.0;
    var nci = 0u;
    for (var o0 = 0; o0 < 3; o0 = o0 + 1) {
        for (var o1 = 0; o1 < 3; o1 = o1 + 1) {
            for (var o2 = 0; o2 < 3; o2 = o2 + 1) {
                let o = vec3i(o0, o1, o2);
                let b = c - o;
                if !inside_box(bx, b) {
                    continue;
                }
                let bk = local_index(bx, b);
                let end = starts[bk + 1u];
                for (var q = starts[bk]; q < end; q = q + 1u) {
                    let p = sorted[q];
                    let r0 = rec[4u * p];
                    let fr = (r0.xyz - P.origin) * P.inv_dx - vec3f(b);
                    let wx = weights(fr.x);
                    let wy = weights(fr.y);
                    let wz = weights(fr.z);
                    let w = wx[o0] * wy[o1] * wz[o2];
                    let dv = (vec3f(o) - fr) * P.dx;
                    let a0 = rec[4u * p + 1u];
                    let a1 = rec[4u * p + 2u];
                    let a2 = rec[4u * p + 3u];
                    m = m + w * r0.w;
                    mv = mv + w * (vec3f(a0.w, a1.w, a2.w) + vec3f(dot(a0.xyz, dv), dot(a1.xyz, dv), dot(a2.xyz, dv)));
                    if P.tool_contact == 1u {
                        let ts = touch_slot(p);
                        let who = impulse[ts + 1u].x;
                        if who >= 0.0 {
                            let t = impulse[ts];
                            let share = w * t.w;
                            nj = nj + t.xyz * share;
                            if share > nbest {
                                nbest = share;
                                nci = u32(who);
                            }
                        }
                    }
                }
            }
        }
    }
    if !(m > 0.0) {
        grid[k] = vec4f(0.0);
        for (var ci = 0u; ci < P.n_colliders; ci = ci + 1u) {
            impulse[k * P.n_colliders + ci] = vec4f(0.0);
        }
        return;
    }
    let inv_m = 1.0 / m;
    var v = mv * inv_m;
    v = v + P.gravity * S.dt;
    if P.wall_kind != 0u {
        v = apply_walls(v, c);
    }
    let xi = P.origin + vec3f(c) * P.dx;
    if P.tool_contact == 1u {
        for (var ci = 0u; ci < P.n_colliders; ci = ci + 1u) {
            impulse[k * P.n_colliders + ci] = vec4f(0.0);
        }
        if nbest > 0.0 {
            let dv = node_friction(nci, nj, xi, m, v);
            impulse[k * P.n_colliders + nci] = vec4f(dv * m, 0.0);
            v = v + dv;
        }
        grid[k] = vec4f(v, m);
        return;
    }
    for (var ci = 0u; ci < P.n_colliders; ci = ci + 1u) {
        let vn = collide(ci, xi, v);
        impulse[k * P.n_colliders + ci] = vec4f((vn - v) * m, 0.0);
        v = vn;
    }
    grid[k] = vec4f(v, m);
}
