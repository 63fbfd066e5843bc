// Stress of each particle and its P2G record: (x, m) and the rows of the affine matrix
// (each with one component of m v in w),
// A = m C − dt V⁰ D⁻¹ τ (Hu et al. 2018, eq. 29), τ = P Fᵀ the Kirchhoff stress.
// Laws (`Mat.kind`): 0 fixed corotated, τ = 2μ (F − R) Fᵀ + λ J (J − 1) I (below);
// 1 Neo-Hookean (neo_hookean.wgsl); 2 St. Venant–Kirchhoff (stvk.wgsl).

fn kirchhoff(m: Mat, f: Rows) -> Rows {
    if m.kind == 1u {
        return neo_hookean_kirchhoff(m, f);
    }
    if m.kind == 2u {
        return stvk_kirchhoff(m, f);
    }
    return fixed_corotated_kirchhoff(m, f);
}

fn fixed_corotated_kirchhoff(m: Mat, f: Rows) -> Rows {
    let r = polar_rotation(f);
    let j = det_rows(f);
    let d = Rows(f.r0 - r.r0, f.r1 - r.r1, f.r2 - r.r2);
    // (F − R) Fᵀ: entry (a, b) = row a of (F − R) · row b of F.
    let two_mu = 2.0 * m.mu;
    let vol = m.lambda * j * (j - 1.0);
    return Rows(
        vec3f(dot(d.r0, f.r0), dot(d.r0, f.r1), dot(d.r0, f.r2)) * two_mu + vec3f(vol, 0.0, 0.0),
        vec3f(dot(d.r1, f.r0), dot(d.r1, f.r1), dot(d.r1, f.r2)) * two_mu + vec3f(0.0, vol, 0.0),
        vec3f(dot(d.r2, f.r0), dot(d.r2, f.r1), dot(d.r2, f.r2)) * two_mu + vec3f(0.0, 0.0, vol),
    );
}

@compute @workgroup_size(128)
fn stress(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let p = flat_id(gid, nwg);
    if p >= P.n_particles {
        return;
    }
    let xm = pos[p];
    let vv = vel[p];
    let f = Rows(fmat[3u * p].xyz, fmat[3u * p + 1u].xyz, fmat[3u * p + 2u].xyz);
    let tau = kirchhoff(mats[pmat[p]], f);
    let s = -(S.dt * vv.w * P.d_inv);
    let m = xm.w;
    let mv = vv.xyz * m;
    rec[4u * p] = xm;
    rec[4u * p + 1u] = vec4f(cmat[3u * p].xyz * m + tau.r0 * s, mv.x);
    rec[4u * p + 2u] = vec4f(cmat[3u * p + 1u].xyz * m + tau.r1 * s, mv.y);
    rec[4u * p + 3u] = vec4f(cmat[3u * p + 2u].xyz * m + tau.r2 * s, mv.z);
}
