// The rotation R of the polar decomposition F = R S, as `deform_core::math::polar_rotation`:
// the scaled Newton iteration X ← (X + X⁻ᵀ)/2 (through the cofactor) while F is well
// conditioned (det F > 1e-3 max|F|³), the same stopping rule; otherwise (near-singular
// or inverted F) the rotation maximising tr(RᵀF) by the quaternion iteration of Müller
// et al. 2016 ("A robust method to extract the rotational part of deformations"),
// which for det F ≤ 0 is the rotation of the rotation-variant SVD (U Vᵀ) the CPU uses.
// Matrices are passed as rows.

struct Rows { r0: vec3f, r1: vec3f, r2: vec3f, }

fn max_abs_rows(m: Rows) -> f32 {
    let a = max(abs(m.r0), max(abs(m.r1), abs(m.r2)));
    return max(a.x, max(a.y, a.z));
}

fn det_rows(m: Rows) -> f32 {
    return dot(m.r0, cross(m.r1, m.r2));
}

fn cofactor_rows(m: Rows) -> Rows {
    return Rows(cross(m.r1, m.r2), cross(m.r2, m.r0), cross(m.r0, m.r1));
}

fn quat_mul(a: vec4f, b: vec4f) -> vec4f {
    // (x, y, z, w)
    return vec4f(a.w * b.xyz + b.w * a.xyz + cross(a.xyz, b.xyz), a.w * b.w - dot(a.xyz, b.xyz));
}

fn quat_rows(q: vec4f) -> Rows {
    let x = q.x; let y = q.y; let z = q.z; let w = q.w;
    return Rows(
        vec3f(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)),
        vec3f(2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)),
        vec3f(2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)),
    );
}

fn robust_rotation(a: Rows) -> Rows {
    // Columns of A.
    let a0 = vec3f(a.r0.x, a.r1.x, a.r2.x);
    let a1 = vec3f(a.r0.y, a.r1.y, a.r2.y);
    let a2 = vec3f(a.r0.z, a.r1.z, a.r2.z);
    var q = vec4f(0.0, 0.0, 0.0, 1.0);
    for (var it = 0; it < 64; it = it + 1) {
        let r = quat_rows(q);
        let c0 = vec3f(r.r0.x, r.r1.x, r.r2.x);
        let c1 = vec3f(r.r0.y, r.r1.y, r.r2.y);
        let c2 = vec3f(r.r0.z, r.r1.z, r.r2.z);
        let num = cross(c0, a0) + cross(c1, a1) + cross(c2, a2);
        let den = abs(dot(c0, a0) + dot(c1, a1) + dot(c2, a2)) + 1e-9;
        let omega = num / den;
        let w = length(omega);
        if !(w >= 1e-9) {
            break;
        }
        let h = 0.5 * w;
        let dq = vec4f(omega / w * sin(h), cos(h));
        q = normalize(quat_mul(dq, q));
    }
    return quat_rows(q);
}

fn polar_rotation(a: Rows) -> Rows {
    let scale = max_abs_rows(a);
    let det_a = det_rows(a);
    if !(scale > 0.0 && det_a > 1e-3 * scale * scale * scale) {
        return robust_rotation(a);
    }
    // sqrt(16 ε) of f32.
    let stop = sqrt(1.1920929e-7 * 16.0);
    var x = Rows(a.r0 / scale, a.r1 / scale, a.r2 / scale);
    for (var it = 0; it < 12; it = it + 1) {
        let c = cofactor_rows(x);
        let det = dot(x.r0, c.r0);
        if !(det > 0.0) {
            break;
        }
        let n = Rows((x.r0 + c.r0 / det) * 0.5, (x.r1 + c.r1 / det) * 0.5, (x.r2 + c.r2 / det) * 0.5);
        let delta = max_abs_rows(Rows(n.r0 - x.r0, n.r1 - x.r1, n.r2 - x.r2));
        x = n;
        if delta <= stop {
            return x;
        }
    }
    return robust_rotation(a);
}
