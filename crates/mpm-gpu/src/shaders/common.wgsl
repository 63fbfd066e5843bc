// Shared declarations of every deform-mpm-gpu compute shader (prepended to each phase).
// One bind group; each phase uses the bindings it needs.

struct Params {
    origin: vec3f, dx: f32,
    gravity: vec3f, inv_dx: f32,
    lo: vec3f, d_inv: f32,
    hi: vec3f, wall_friction: f32,
    cells: vec3i, wall_t: i32,
    // Grid side G (nodes and bins per axis), particles, bins G³, wall kind.
    side: u32, n_particles: u32, n_bins: u32, wall_kind: u32,
    // tool_contact 0: grid projection of the colliders; 1: the particle tool contact
    // (`contact.wgsl`).
    n_materials: u32, n_colliders: u32, row: u32, tool_contact: u32,
}

// Per-step inputs, one 256-byte-aligned slot per step of a submission.
struct Collider {
    // Shape: 0 box, 1 sphere, 2 cylinder, 3 half-space. Boundary: 0 sticky, 1 slip, 2 separate.
    kind: u32, boundary: u32, friction: f32, moving: u32,
    // Half extents (box), (radius, half height) (cylinder), radius (sphere), unit normal (half-space).
    size: vec4f,
    position: vec4f,
    // Rotation (rows) and the linear and angular velocity.
    rot0: vec4f, rot1: vec4f, rot2: vec4f,
    lin: vec4f, ang: vec4f,
    // Cylinder axis (local frame, unit).
    axis: vec4f,
}

struct StepIn {
    dt: f32, _a: f32, _b: f32, _c: f32,
    colliders: array<Collider, 4>,
}

struct Mat {
    // kind 0: fixed corotated, 1: Neo-Hookean, 2: St. Venant–Kirchhoff; plastic 0: none,
    // 1: von Mises, 2: snow. Lamé parameters, density, rest wave speed, the return's two
    // constants (von Mises: yield stress and hardening modulus, Pa; snow: θc and θs),
    // and κ M, the contact spring of the particle tool contact per unit particle size (Pa).
    kind: u32, invertible: u32, plastic: u32, _q: u32,
    mu: f32, lambda: f32, rho: f32, c0: f32,
    yield_stress: f32, hardening: f32, contact_k: f32, _s: f32,
    // kind ≥ 16: plugin law kind − 16 (pipelines.rs); its parameters in schema order.
    k0: vec4f, k1: vec4f,
}

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<uniform> S: StepIn;
@group(0) @binding(2) var<storage, read> mats: array<Mat>;
// x, mass
@group(0) @binding(3) var<storage, read_write> pos: array<vec4f>;
// v, V⁰
@group(0) @binding(4) var<storage, read_write> vel: array<vec4f>;
// APIC C and F, three rows each per particle; the w of C's first row is the
// accumulated plastic strain α, of its second row det Fp (`volume_ratio`).
@group(0) @binding(5) var<storage, read_write> cmat: array<vec4f>;
@group(0) @binding(6) var<storage, read_write> fmat: array<vec4f>;
@group(0) @binding(7) var<storage, read> pmat: array<u32>;
@group(0) @binding(8) var<storage, read_write> keys: array<u32>;
@group(0) @binding(10) var<storage, read_write> starts: array<u32>;
@group(0) @binding(11) var<storage, read_write> sorted: array<u32>;
// P2G record per particle: (x, m), then row d of A = m C − dt V⁰ D⁻¹ τ with (m v)_d in w.
@group(0) @binding(12) var<storage, read_write> rec: array<vec4f>;
// Node velocity and mass after the grid update.
@group(0) @binding(13) var<storage, read_write> grid: array<vec4f>;
@group(0) @binding(15) var<storage, read_write> blocks: array<u32>;
// The step's status words (`control.wgsl`), read without atomics where only read.
@group(0) @binding(14) var<storage, read_write> red: array<atomic<u32>>;

fn load_box() -> Box {
    let lo = vec3i(i32(atomicLoad(&red[18])), i32(atomicLoad(&red[19])), i32(atomicLoad(&red[20]))) - vec3i(1);
    let dims = vec3i(i32(atomicLoad(&red[21])), i32(atomicLoad(&red[22])), i32(atomicLoad(&red[23])));
    return Box(lo, dims, atomicLoad(&red[24]));
}
// Per node and collider: the momentum change m Δv (xyz), for the wrench reduction.
// After them, per particle and collider: the particle's impulses m Δv and x × m Δv
// (the contact's normal impulse and the push-out). With the particle tool contact, then
// per particle its touch record (`contact.wgsl`).
@group(0) @binding(16) var<storage, read_write> impulse: array<vec4f>;

// The first of particle p's two impulse slots for collider ci.
fn particle_slot(p: u32, ci: u32) -> u32 {
    return P.n_bins * P.n_colliders + 2u * (p * P.n_colliders + ci);
}

// The first of particle p's two touch slots: (n, J), (collider or −1, 0, 0, 0).
fn touch_slot(p: u32) -> u32 {
    return P.n_bins * P.n_colliders + 2u * P.n_particles * P.n_colliders + 2u * p;
}

const WG: u32 = 128u;

fn flat_id(gid: vec3u, nwg: vec3u) -> u32 {
    return gid.x + gid.y * nwg.x * WG;
}

// The grid of a step is the box of nodes the particles reach (`bin.wgsl`, `plan`):
// nodes lo … lo + dims − 1, numbered locally; bins (stencil base nodes) share it.
struct Box { lo: vec3i, dims: vec3i, n: u32, }

fn local_index(b: Box, c: vec3i) -> u32 {
    let r = c - b.lo;
    return u32((r.x * b.dims.y + r.y) * b.dims.z + r.z);
}

fn local_coords(b: Box, k: u32) -> vec3i {
    let dz = u32(b.dims.z);
    let dyz = u32(b.dims.y) * dz;
    return b.lo + vec3i(i32(k / dyz), i32((k / dz) % u32(b.dims.y)), i32(k % dz));
}

fn inside_box(b: Box, c: vec3i) -> bool {
    let r = c - b.lo;
    return all(r >= vec3i(0)) && all(r < b.dims);
}

fn bin_of(x: vec3f) -> vec3i {
    let f = (x - P.origin) * P.inv_dx;
    return vec3i(floor(f - vec3f(0.5)));
}

// Quadratic B-spline weights for the offset fr ∈ [0.5, 1.5) (as kernel.rs).
fn weights(fr: f32) -> vec3f {
    let a = 1.5 - fr;
    let b = fr - 1.0;
    let c = fr - 0.5;
    return vec3f(0.5 * a * a, 0.75 - b * b, 0.5 * c * c);
}

fn rows_to_mat(r0: vec4f, r1: vec4f, r2: vec4f) -> mat3x3f {
    return transpose(mat3x3f(r0.xyz, r1.xyz, r2.xyz));
}
