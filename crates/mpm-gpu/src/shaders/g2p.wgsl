// G2P with APIC (Jiang et al. 2015) and the quadratic kernel, one thread per particle:
//   v_p = Σ w v_i, C_p = D⁻¹ Σ w v_i (x_i − x_p)ᵀ, F ← (I + dt C) F, x ← x + dt v_p.
// Then the state checks of g2p.rs, the push-out of moving colliders (colliders.wgsl),
// the plastic return (von_mises.wgsl, snow.wgsl), (finite, inside the domain, det F > 0 for laws that
// are not invertible) and the two maxima of the CFL limit (`cfl.rs`): |v| and the
// squared wave speed, both as the bits of non-negative floats under `atomicMax`
// (ordered like the values, so the result does not depend on the order).
//
// Wave speed: c² = max(c₀², g c₀², law bound) with g the Gershgorin bound of σ_max²
// (the largest row sum of |FᵀF|). The first two terms are cfl.rs's rest and geometric
// bounds; the law's term bounds its principal-frame tangent probe from above. Fixed
// corotated: (2μ g + λ J²)/ρ, the probe's values being σ_i² (2μ + λ J²/σ_i²)/ρ along
// u_i ⊗ v_i and σ² (2μ − 2μ/(σ_i + σ_j))/ρ ≤ 2μ g/ρ across; Neo-Hookean and St.
// Venant–Kirchhoff: neo_hookean.wgsl, stvk.wgsl; a plugin law: its own
// `plugin_wave_speed2` where its WGSL has one, else none (c₀² and g c₀² only).


fn wave_speed2(m: Mat, f: Rows) -> f32 {
    let a = vec3f(f.r0.x, f.r1.x, f.r2.x);
    let b = vec3f(f.r0.y, f.r1.y, f.r2.y);
    let c = vec3f(f.r0.z, f.r1.z, f.r2.z);
    let c01 = abs(dot(a, b));
    let c02 = abs(dot(a, c));
    let c12 = abs(dot(b, c));
    let g = max(dot(a, a) + c01 + c02, max(dot(b, b) + c01 + c12, dot(c, c) + c02 + c12));
    let j = det_rows(f);
    let c0 = m.c0 * m.c0;
    var law = (2.0 * m.mu * g + m.lambda * j * j) / m.rho;
    if m.kind >= 16u {
        law = gpu_plugin_wave_speed2(m, f);
    } else if m.kind == 1u {
        law = neo_hookean_wave_speed2(m, g, j);
    } else if m.kind == 2u {
        law = stvk_wave_speed2(m, f, g);
    }
    return max(c0, max(g * c0, law));
}

@compute @workgroup_size(128)
fn g2p(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let p = flat_id(gid, nwg);
    if p >= P.n_particles || atomicLoad(&red[8]) != 0xffffffffu {
        return;
    }
    let xm = pos[p];
    let bx = load_box();
    let b = bin_of(xm.xyz);
    let fr = (xm.xyz - P.origin) * P.inv_dx - vec3f(b);
    let w = array<vec3f, 3>(weights(fr.x), weights(fr.y), weights(fr.z));
    var vp = vec3f(0.0);
    var b0 = vec3f(0.0);
    var b1 = vec3f(0.0);
    var b2 = vec3f(0.0);
    for (var i = 0; i < 3; i = i + 1) {
        for (var j = 0; j < 3; j = j + 1) {
            for (var l = 0; l < 3; l = l + 1) {
                let gv = grid[local_index(bx, b + vec3i(i, j, l))].xyz;
                let wt = w[0][i] * w[1][j] * w[2][l];
                let d = (vec3f(f32(i), f32(j), f32(l)) - fr) * P.dx;
                let wv = gv * wt;
                vp = vp + wv;
                // Rows of B = Σ w v dᵀ.
                b0 = b0 + wv.x * d;
                b1 = b1 + wv.y * d;
                b2 = b2 + wv.z * d;
            }
        }
    }
    let c = Rows(b0 * P.d_inv, b1 * P.d_inv, b2 * P.d_inv);
    let x = xm.xyz + vp * S.dt;
    let f = Rows(fmat[3u * p].xyz, fmat[3u * p + 1u].xyz, fmat[3u * p + 2u].xyz);
    // (I + dt C) F, row by row.
    let m0 = vec3f(1.0, 0.0, 0.0) + c.r0 * S.dt;
    let m1 = vec3f(0.0, 1.0, 0.0) + c.r1 * S.dt;
    let m2 = vec3f(0.0, 0.0, 1.0) + c.r2 * S.dt;
    let nf = Rows(
        m0.x * f.r0 + m0.y * f.r1 + m0.z * f.r2,
        m1.x * f.r0 + m1.y * f.r1 + m1.z * f.r2,
        m2.x * f.r0 + m2.y * f.r1 + m2.z * f.r2,
    );
    let mat = mats[pmat[p]];
    let sum = x.x + x.y + x.z + vp.x + vp.y + vp.z
        + nf.r0.x + nf.r0.y + nf.r0.z + nf.r1.x + nf.r1.y + nf.r1.z + nf.r2.x + nf.r2.y + nf.r2.z;
    // A finite sum means finite entries (the NaN/∞ test of g2p.rs, written so that a
    // compiler assuming finite math cannot drop it: |sum| ≤ f32::MAX).
    let finite = abs(sum) <= 3.4028235e38;
    let inside = all(x >= P.lo) && all(x <= P.hi);
    let ok = finite && inside && (mat.invertible != 0u || det_rows(nf) > 0.0);
    // The particle push-out of moving colliders (pushout.rs), then the plastic return.
    var xo = x;
    var vo = vp;
    if ok {
        for (var ci = 0u; ci < P.n_colliders; ci = ci + 1u) {
            let o = push_out(ci, xo, vo, xm.w, p);
            xo = o.x;
            vo = o.v;
        }
    }
    var fo = nf;
    var alpha = cmat[3u * p].w;
    var volume_ratio = cmat[3u * p + 1u].w;
    if ok && mat.plastic == 1u {
        let r = von_mises_return(mat, nf, alpha);
        fo = r.fe;
        alpha = r.alpha;
    } else if ok && mat.plastic == 2u {
        let r = snow_return(mat, nf, alpha, volume_ratio);
        fo = r.fe;
        alpha = r.alpha;
        volume_ratio = r.volume_ratio;
    }
    pos[p] = vec4f(xo, xm.w);
    vel[p] = vec4f(vo, vel[p].w);
    cmat[3u * p] = vec4f(c.r0, alpha);
    cmat[3u * p + 1u] = vec4f(c.r1, volume_ratio);
    cmat[3u * p + 2u] = vec4f(c.r2, 0.0);
    fmat[3u * p] = vec4f(fo.r0, 0.0);
    fmat[3u * p + 1u] = vec4f(fo.r1, 0.0);
    fmat[3u * p + 2u] = vec4f(fo.r2, 0.0);
    if !ok {
        atomicMin(&red[2], p);
        return;
    }
    atomicMax(&red[0], bitcast<u32>(length(vo)));
    atomicMax(&red[1], bitcast<u32>(wave_speed2(mat, fo)));
}
