// One-thread bookkeeping at the start and end of a step (`red`, integer atomics):
//   0 |v|max bits, 1 c² max bits, 2 first bad particle of the step   (this step)
//   4 |v|max bits, 5 c² bits of the last completed step, 6 steps completed
//   8 step at which the run failed (none: 0xffffffff), 9 why (1 bad particle,
//     2 dt above the CFL limit), 10 the particle, 11 the limit's bits.
//   12–14 smallest, 15–17 largest bin coordinate + 1 of the particles (`bounds`)
//   18–20 the grid box's first node + 1, 21–23 its size in nodes, 24 its node count.


const NONE: u32 = 0xffffffffu;

@compute @workgroup_size(1)
fn begin() {
    atomicStore(&red[0], 0u);
    atomicStore(&red[1], 0u);
    atomicStore(&red[2], NONE);
    for (var d = 0u; d < 3u; d = d + 1u) {
        atomicStore(&red[12u + d], NONE);
        atomicStore(&red[15u + d], 0u);
    }
    if atomicLoad(&red[8]) != NONE {
        return;
    }
    // Solver::step's check: refuse dt > dx / (c_wave + |v|max) of the state before.
    let c = sqrt(bitcast<f32>(atomicLoad(&red[5])));
    let v = bitcast<f32>(atomicLoad(&red[4]));
    let limit = P.dx / max(c + v, 1e-30);
    if S.dt > limit {
        atomicStore(&red[8], atomicLoad(&red[6]));
        atomicStore(&red[9], 2u);
        atomicStore(&red[11], bitcast<u32>(limit));
    }
}

@compute @workgroup_size(1)
fn finish() {
    if atomicLoad(&red[8]) != NONE {
        return;
    }
    let bad = atomicLoad(&red[2]);
    if bad != NONE {
        atomicStore(&red[8], atomicLoad(&red[6]));
        atomicStore(&red[9], 1u);
        atomicStore(&red[10], bad);
        return;
    }
    atomicStore(&red[4], atomicLoad(&red[0]));
    atomicStore(&red[5], atomicLoad(&red[1]));
    atomicAdd(&red[6], 1u);
}

// The box of nodes the particles' stencils reach: bins bmin … bmax, nodes bmin … bmax + 2.
@compute @workgroup_size(128)
fn bounds(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let p = flat_id(gid, nwg);
    if p >= P.n_particles {
        return;
    }
    let b = vec3u(clamp(bin_of(pos[p].xyz), vec3i(-1), P.cells) + vec3i(1));
    for (var d = 0u; d < 3u; d = d + 1u) {
        atomicMin(&red[12u + d], b[d]);
        atomicMax(&red[15u + d], b[d]);
    }
}

@compute @workgroup_size(1)
fn plan() {
    var n = 1u;
    for (var d = 0u; d < 3u; d = d + 1u) {
        let lo = atomicLoad(&red[12u + d]);
        let hi = atomicLoad(&red[15u + d]);
        let dims = hi - lo + 3u;
        atomicStore(&red[18u + d], lo);
        atomicStore(&red[21u + d], dims);
        n = n * dims;
    }
    atomicStore(&red[24], n);
}
