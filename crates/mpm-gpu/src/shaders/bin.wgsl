// Binning: particles are sorted by the first node of their stencil (the "bin"), with a
// deterministic order inside each bin (ascending particle index). Integer atomics only
// (counts and slots), whose result does not depend on the order they run in once each
// bin's list is sorted.

@group(0) @binding(9) var<storage, read_write> counts: array<atomic<u32>>;

@compute @workgroup_size(128)
fn clear_bins(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let k = flat_id(gid, nwg);
    if k < atomicLoad(&red[24]) {
        atomicStore(&counts[k], 0u);
    }
}

@compute @workgroup_size(128)
fn count(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let p = flat_id(gid, nwg);
    if p >= P.n_particles {
        return;
    }
    let b = clamp(bin_of(pos[p].xyz), vec3i(-1), P.cells);
    let k = local_index(load_box(), b);
    keys[p] = k;
    atomicAdd(&counts[k], 1u);
}

// Exclusive prefix sum of the counts in three passes: per workgroup of 256 bins, over
// the workgroup totals (one workgroup), and the offsets added back.
var<workgroup> tmp: array<u32, 256>;
var<workgroup> wn: u32;

@compute @workgroup_size(256)
fn scan_local(@builtin(local_invocation_id) lid: vec3u, @builtin(workgroup_id) wid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let block = wid.x + wid.y * nwg.x;
    if lid.x == 0u {
        wn = atomicLoad(&red[24]);
    }
    let n = workgroupUniformLoad(&wn);
    if block * 256u >= n {
        return;
    }
    let k = block * 256u + lid.x;
    var c = 0u;
    if k < n {
        c = atomicLoad(&counts[k]);
    }
    tmp[lid.x] = c;
    workgroupBarrier();
    for (var o = 1u; o < 256u; o = o * 2u) {
        var add = 0u;
        if lid.x >= o {
            add = tmp[lid.x - o];
        }
        workgroupBarrier();
        tmp[lid.x] = tmp[lid.x] + add;
        workgroupBarrier();
    }
    if k < n {
        starts[k] = tmp[lid.x] - c;
    }
    if lid.x == 255u {
        blocks[block] = tmp[255];
    }
}

@compute @workgroup_size(256)
fn scan_blocks(@builtin(local_invocation_id) lid: vec3u) {
    let nb = (atomicLoad(&red[24]) + 255u) / 256u;
    let per = (nb + 255u) / 256u;
    let first = lid.x * per;
    var sum = 0u;
    for (var i = 0u; i < per; i = i + 1u) {
        if first + i < nb {
            sum = sum + blocks[first + i];
        }
    }
    tmp[lid.x] = sum;
    workgroupBarrier();
    for (var o = 1u; o < 256u; o = o * 2u) {
        var add = 0u;
        if lid.x >= o {
            add = tmp[lid.x - o];
        }
        workgroupBarrier();
        tmp[lid.x] = tmp[lid.x] + add;
        workgroupBarrier();
    }
    var run = tmp[lid.x] - sum;
    for (var i = 0u; i < per; i = i + 1u) {
        if first + i < nb {
            let b = blocks[first + i];
            blocks[first + i] = run;
            run = run + b;
        }
    }
}

@compute @workgroup_size(256)
fn scan_add(@builtin(local_invocation_id) lid: vec3u, @builtin(workgroup_id) wid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let block = wid.x + wid.y * nwg.x;
    let k = block * 256u + lid.x;
    let n = atomicLoad(&red[24]);
    if k < n {
        let s = starts[k] + blocks[block];
        starts[k] = s;
        // The counts become the insertion cursors of `place`.
        atomicStore(&counts[k], s);
    }
    if k == 0u {
        starts[n] = P.n_particles;
    }
}

@compute @workgroup_size(128)
fn place(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let p = flat_id(gid, nwg);
    if p >= P.n_particles {
        return;
    }
    let slot = atomicAdd(&counts[keys[p]], 1u);
    sorted[slot] = p;
}

// Insertion sort of each bin's particle list: the order of `place` varies from run to
// run, the sorted list does not.
@compute @workgroup_size(128)
fn sort_bins(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {
    let k = flat_id(gid, nwg);
    if k >= atomicLoad(&red[24]) {
        return;
    }
    let a = starts[k];
    let b = starts[k + 1u];
    for (var i = a + 1u; i < b; i = i + 1u) {
        let v = sorted[i];
        var j = i;
        loop {
            if j <= a || sorted[j - 1u] <= v {
                break;
            }
            sorted[j] = sorted[j - 1u];
            j = j - 1u;
        }
        sorted[j] = v;
    }
}
