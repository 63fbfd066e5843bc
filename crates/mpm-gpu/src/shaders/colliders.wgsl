// Rigid colliders on the grid, the collider model of `deform_core::collider` (shape.rs,
// mod.rs) in f32: the node's signed distance φ in the collider's local frame; where
// φ ≤ 0 the node velocity is projected (sticky: the collider's velocity; slip: the
// normal relative velocity removed; separate: only an approaching one; Coulomb friction
// on the tangential part). Poses and velocities come per step from the host (`StepIn`),
// so keyframes, kinematic motion and poses set between steps need no rebuild.
// Kept in this one file so that it can follow the CPU model.

fn sgn(x: f32) -> f32 {
    return select(1.0, -1.0, x < 0.0);
}

struct Sdf { phi: f32, n: vec3f, }

fn shape_sdf(c: Collider, p: vec3f) -> Sdf {
    if c.kind == 3u {
        return Sdf(dot(c.size.xyz, p), c.size.xyz);
    }
    if c.kind == 1u {
        let r = length(p);
        var n = vec3f(0.0, 1.0, 0.0);
        if r > 0.0 {
            n = p / r;
        }
        return Sdf(r - c.size.x, n);
    }
    if c.kind == 0u {
        let q = abs(p) - c.size.xyz;
        let outside = max(q, vec3f(0.0));
        let on = length(outside);
        if on > 0.0 {
            return Sdf(on, outside * vec3f(sgn(p.x), sgn(p.y), sgn(p.z)) / on);
        }
        // Inside: the nearest face (the first axis of the largest q, as the CPU).
        var axis = 0;
        var d = q.x;
        if q.y > d { axis = 1; d = q.y; }
        if q.z > d { axis = 2; d = q.z; }
        var n = vec3f(0.0);
        n[axis] = sgn(p[axis]);
        return Sdf(d, n);
    }
    // Cylinder: radius size.x, half height size.y, unit axis (local) in `axis`.
    let a = c.axis.xyz;
    let h = dot(a, p);
    let radial = p - a * h;
    let r = length(radial);
    var er: vec3f;
    if r > 0.0 {
        er = radial / r;
    } else {
        var t = vec3f(0.0, 1.0, 0.0);
        if abs(a.x) < 0.9 {
            t = vec3f(1.0, 0.0, 0.0);
        }
        er = normalize(t - a * dot(a, t));
    }
    let dr = r - c.size.x;
    let dh = abs(h) - c.size.y;
    let ea = a * sgn(h);
    if dr > 0.0 && dh > 0.0 {
        let d = sqrt(dr * dr + dh * dh);
        return Sdf(d, (er * dr + ea * dh) / d);
    } else if dr > dh {
        return Sdf(dr, er);
    }
    return Sdf(dh, ea);
}

fn project_velocity(boundary: u32, friction: f32, v: vec3f, vc: vec3f, n: vec3f) -> vec3f {
    if boundary == 0u {
        return vc;
    }
    let vr = v - vc;
    let vn = dot(vr, n);
    if boundary == 2u && vn >= 0.0 {
        return v;
    }
    var vt = vr - n * vn;
    let vt_norm = length(vt);
    if friction > 0.0 && vt_norm > 0.0 {
        vt = vt * max(1.0 + friction * min(vn, 0.0) / vt_norm, 0.0);
    }
    return vt + vc;
}

// The node velocity after collider `ci` at world point x.
fn collide(ci: u32, x: vec3f, v: vec3f) -> vec3f {
    let c = S.colliders[ci];
    let rel = x - c.position.xyz;
    // local = Rᵀ (x − position), R's rows given.
    let local = rel.x * c.rot0.xyz + rel.y * c.rot1.xyz + rel.z * c.rot2.xyz;
    let s = shape_sdf(c, local);
    if !(s.phi <= 0.0) {
        return v;
    }
    let n = vec3f(dot(c.rot0.xyz, s.n), dot(c.rot1.xyz, s.n), dot(c.rot2.xyz, s.n));
    let vc = c.lin.xyz + cross(c.ang.xyz, rel);
    return project_velocity(c.boundary, c.friction, v, vc, n);
}

// Particle push-out (pushout.rs): a particle inside a moving collider goes back to just
// outside its surface along the normal (at most 4 tries) and its velocity gets the
// contact projection; m Δv and x × m Δv go to `impulse` (after the nodes' entries) for the wrench.
struct Pushed { x: vec3f, v: vec3f, }

fn world_sdf(c: Collider, x: vec3f) -> Sdf {
    let rel = x - c.position.xyz;
    let local = rel.x * c.rot0.xyz + rel.y * c.rot1.xyz + rel.z * c.rot2.xyz;
    let s = shape_sdf(c, local);
    return Sdf(s.phi, vec3f(dot(c.rot0.xyz, s.n), dot(c.rot1.xyz, s.n), dot(c.rot2.xyz, s.n)));
}

// With the particle tool contact (`contact.wgsl`) the slots already hold the step's
// normal impulse, the push-out adds to them, and it moves only particles deeper than a
// quarter cell (the contact's safety net, as `solver.rs` of the CPU).
fn push_out(ci: u32, x_in: vec3f, v_in: vec3f, m: f32, p: u32) -> Pushed {
    let c = S.colliders[ci];
    let slot = particle_slot(p, ci);
    var depth = 0.0;
    if P.tool_contact == 0u {
        impulse[slot] = vec4f(0.0);
        impulse[slot + 1u] = vec4f(0.0);
    } else {
        depth = 0.25 * P.dx;
    }
    if c.moving == 0u {
        return Pushed(x_in, v_in);
    }
    var s = world_sdf(c, x_in);
    if !(s.phi < -depth) {
        return Pushed(x_in, v_in);
    }
    let contact_normal = s.n;
    let ax = abs(x_in);
    let eps = max(1e-6 * P.dx, 8.0 * 1.1920929e-7 * (max(ax.x, max(ax.y, ax.z)) + P.dx));
    var x = x_in;
    for (var t = 0; t < 4 && s.phi < 0.0; t = t + 1) {
        x = x - s.n * (s.phi - eps);
        s = world_sdf(c, x);
    }
    let vc = c.lin.xyz + cross(c.ang.xyz, x - c.position.xyz);
    let vn = project_velocity(c.boundary, c.friction, v_in, vc, contact_normal);
    let f = (vn - v_in) * m;
    impulse[slot] = impulse[slot] + vec4f(f, 0.0);
    impulse[slot + 1u] = impulse[slot + 1u] + vec4f(cross(x, f), 0.0);
    return Pushed(x, vn);
}
