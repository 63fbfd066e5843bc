// Per-collider wrench of the last step: Σ m Δv over the nodes and the particles' own
// impulses (the push-out; with the particle tool contact also its normal impulses) (and Σ x_i × m Δv (about the origin; the host moves it to the collider's reference point)) over the
// nodes, as a fixed tree inside each workgroup of 256 nodes; the host adds the
// workgroup partials in order (f64) and divides by dt. Deterministic.

// Per workgroup and collider: (Σ m Δv, 0), (Σ x × m Δv, 0).
@group(0) @binding(17) var<storage, read_write> partials: array<vec4f>;

var<workgroup> fsum: array<vec3f, 256>;
var<workgroup> tsum: array<vec3f, 256>;

@compute @workgroup_size(256)
fn wrench(@builtin(local_invocation_id) lid: vec3u, @builtin(workgroup_id) wid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let block = wid.x + wid.y * nwg.x;
    let k = block * 256u + lid.x;
    let bx = load_box();
    for (var ci = 0u; ci < P.n_colliders; ci = ci + 1u) {
        var f = vec3f(0.0);
        var t = vec3f(0.0);
        if k < bx.n {
            f = impulse[k * P.n_colliders + ci].xyz;
            let c = local_coords(bx, k);
            let x = P.origin + vec3f(c) * P.dx;
            t = cross(x, f);
        }
        if k < P.n_particles {
            // The push-out's impulses on particle k.
            let slot = particle_slot(k, ci);
            f = f + impulse[slot].xyz;
            t = t + impulse[slot + 1u].xyz;
        }
        fsum[lid.x] = f;
        tsum[lid.x] = t;
        workgroupBarrier();
        for (var o = 128u; o > 0u; o = o / 2u) {
            if lid.x < o {
                fsum[lid.x] = fsum[lid.x] + fsum[lid.x + o];
                tsum[lid.x] = tsum[lid.x] + tsum[lid.x + o];
            }
            workgroupBarrier();
        }
        if lid.x == 0u {
            partials[2u * (block * P.n_colliders + ci)] = vec4f(fsum[0], 0.0);
            partials[2u * (block * P.n_colliders + ci) + 1u] = vec4f(tsum[0], 0.0);
        }
        workgroupBarrier();
    }
}
