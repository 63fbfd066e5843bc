// Von Mises (J2) plasticity on the Hencky strain, exact radial return with linear
// hardening: `deform_materials::plastic::von_mises` in f32, by its SVD-free route.
// With b̄ = J^(−2/3) Fe Feᵀ (eigenvalues β̄ᵢ), dev e = ½ ln β̄ᵢ; yield when
// 2μ ‖dev e‖ > √(2/3) (σ_y + H α); then Δγ = f / (2μ + ⅔H), Fe ← exp(−k dev e) Fe
// with k = Δγ / ‖dev e‖ (formed in b̄'s eigenbasis from b̄ and three values), and
// α ← α + √(2/3) Δγ. States the CPU hands to its SVD route (det Fe ≤ 0, or b̄ so
// anisotropic that β̄₁ < ε^(1/3) β̄₃, stretch ratios above ≈ 14 in f32) are left
// unreturned here.

// ln(1 + y) and exp(x) − 1 accurate near 0 without relying on the precision of the
// device's log and exp there (Vulkan allows 2⁻²¹ absolute error of log near 1).
fn ln1p_(y: f32) -> f32 {
    if abs(y) > 0.25 {
        return log(1.0 + y);
    }
    let s = y / (2.0 + y);
    let s2 = s * s;
    return 2.0 * s * (1.0 + s2 * (1.0 / 3.0 + s2 * (0.2 + s2 * (1.0 / 7.0 + s2 * (1.0 / 9.0 + s2 / 11.0)))));
}

fn expm1_(x: f32) -> f32 {
    if abs(x) > 0.5 {
        return exp(x) - 1.0;
    }
    var t = x;
    var sum = x;
    for (var i = 2; i <= 10; i = i + 1) {
        t = t * x / f32(i);
        sum = sum + t;
    }
    return sum;
}

// Symmetric 3×3 as (diagonal, off-diagonal (01, 02, 12)).
struct Sym { d: vec3f, o: vec3f, }

fn sym_of(r: Rows) -> Sym {
    return Sym(vec3f(r.r0.x, r.r1.y, r.r2.z), vec3f(r.r0.y, r.r0.z, r.r1.z));
}

// Eigenvalues, ascending, by cyclic Jacobi rotations (sym3.rs).
fn sym3_eigenvalues_jacobi(a: Sym) -> vec3f {
    var d = a.d;
    // o[k]: the entry opposite index k: (1,2), (0,2), (0,1).
    var o = vec3f(a.o.z, a.o.y, a.o.x);
    let eps = 1.1920929e-7;
    for (var sweep = 0; sweep < 10; sweep = sweep + 1) {
        var rotated = false;
        for (var pi = 0; pi < 3; pi = pi + 1) {
            var p = 0; var q = 1; var k = 2;
            if pi == 1 { p = 0; q = 2; k = 1; }
            if pi == 2 { p = 1; q = 2; k = 0; }
            let apq = o[k];
            if apq == 0.0 || abs(apq) <= eps * sqrt(abs(d[p]) * abs(d[q])) {
                continue;
            }
            rotated = true;
            let theta = (d[q] - d[p]) / (2.0 * apq);
            var t = 1.0;
            if theta != 0.0 {
                t = sign(theta) / (abs(theta) + sqrt(theta * theta + 1.0));
            }
            let c = 1.0 / sqrt(t * t + 1.0);
            let s = t * c;
            d[p] = d[p] - t * apq;
            d[q] = d[q] + t * apq;
            o[k] = 0.0;
            let r = 3 - p - q;
            let irp = 3 - r - p;
            let irq = 3 - r - q;
            let arp = o[irp];
            let arq = o[irq];
            o[irp] = c * arp - s * arq;
            o[irq] = s * arp + c * arq;
        }
        if !rotated {
            break;
        }
    }
    var e = d;
    if e.y < e.x { e = vec3f(e.y, e.x, e.z); }
    if e.z < e.y { e = vec3f(e.x, e.z, e.y); }
    if e.y < e.x { e = vec3f(e.y, e.x, e.z); }
    return e;
}

// Eigenvalues, ascending: the closed trigonometric form, Jacobi near a double value.
fn sym3_eigenvalues(a: Sym) -> vec3f {
    let q = (a.d.x + a.d.y + a.d.z) / 3.0;
    let off = dot(a.o, a.o);
    let dd = a.d - vec3f(q);
    let p2 = dot(dd, dd) + 2.0 * off;
    if p2 == 0.0 {
        return vec3f(q);
    }
    let p = sqrt(p2 / 6.0);
    let b = dd / p;
    let bo = a.o / p;
    // det of [[b.x, bo.x, bo.y], [bo.x, b.y, bo.z], [bo.y, bo.z, b.z]]
    let det = b.x * (b.y * b.z - bo.z * bo.z) - bo.x * (bo.x * b.z - bo.z * bo.y)
        + bo.y * (bo.x * bo.z - b.y * bo.y);
    let r = det / 2.0;
    if !(abs(r) < 1.0 - 1e-4) {
        return sym3_eigenvalues_jacobi(a);
    }
    let phi = acos(r) / 3.0;
    let largest = q + 2.0 * p * cos(phi);
    let smallest = q + 2.0 * p * cos(phi + 2.0943951);
    return vec3f(smallest, 3.0 * q - largest - smallest, largest);
}

fn mul_rows(a: Rows, b: Rows) -> Rows {
    return Rows(
        a.r0.x * b.r0 + a.r0.y * b.r1 + a.r0.z * b.r2,
        a.r1.x * b.r0 + a.r1.y * b.r1 + a.r1.z * b.r2,
        a.r2.x * b.r0 + a.r2.y * b.r1 + a.r2.z * b.r2,
    );
}

fn times_transpose(a: Rows) -> Rows {
    return Rows(
        vec3f(dot(a.r0, a.r0), dot(a.r0, a.r1), dot(a.r0, a.r2)),
        vec3f(dot(a.r1, a.r0), dot(a.r1, a.r1), dot(a.r1, a.r2)),
        vec3f(dot(a.r2, a.r0), dot(a.r2, a.r1), dot(a.r2, a.r2)),
    );
}

struct Returned { fe: Rows, alpha: f32, flowed: bool, }

fn von_mises_return(m: Mat, fe: Rows, alpha: f32) -> Returned {
    let unchanged = Returned(fe, alpha, false);
    let two_mu = 2.0 * m.mu;
    let radius = 0.81649658 * (m.yield_stress + m.hardening * alpha);
    // certainly_elastic: ‖b̄ − I‖ = δ bounds ‖dev e‖ by ½ δ / (1 − δ).
    let b = times_transpose(fe);
    let j2 = det_rows(b);
    if !(j2 > 0.0 && j2 <= 3.4028235e38) {
        return unchanged;
    }
    let cb = pow(j2, 1.0 / 3.0);
    let bbar = Rows(b.r0 / cb, b.r1 / cb, b.r2 / cb);
    let e0 = bbar.r0 - vec3f(1.0, 0.0, 0.0);
    let e1 = bbar.r1 - vec3f(0.0, 1.0, 0.0);
    let e2 = bbar.r2 - vec3f(0.0, 0.0, 1.0);
    let delta = sqrt(dot(e0, e0) + dot(e1, e1) + dot(e2, e2));
    if delta < 0.5 && 0.5 * delta / (1.0 - delta) <= radius / two_mu * (1.0 - 3.4526698e-4) {
        return unchanged;
    }
    let j = det_rows(fe);
    if !(j > 0.0) {
        return unchanged;
    }
    let beta = sym3_eigenvalues(sym_of(bbar));
    if !(beta.x > beta.z * 4.9215666e-3 && beta.z <= 3.4028235e38) {
        return unchanged;
    }
    let l = vec3f(ln1p_(beta.x - 1.0), ln1p_(beta.y - 1.0), ln1p_(beta.z - 1.0));
    let mean = (l.x + l.y + l.z) / 3.0;
    let dev = 0.5 * (l - vec3f(mean));
    let norm = length(dev);
    let f = two_mu * norm - radius;
    if !(f > 0.0) {
        return unchanged;
    }
    let dgamma = f / (two_mu + 2.0 / 3.0 * m.hardening);
    let k = dgamma / norm;
    let g = vec3f(exp(-k * dev.x), exp(-k * dev.y), exp(-k * dev.z));
    // Divided differences of g(β) = exp(−k dev e(β)).
    var d01 = -g.x * k * 0.5 / beta.x;
    let gap01 = beta.y - beta.x;
    if gap01 > 0.0 {
        d01 = g.x * expm1_(-k * 0.5 * ln1p_(gap01 / beta.x)) / gap01;
    }
    var d12 = -g.y * k * 0.5 / beta.y;
    let gap12 = beta.z - beta.y;
    if gap12 > 0.0 {
        d12 = g.y * expm1_(-k * 0.5 * ln1p_(gap12 / beta.y)) / gap12;
    }
    // sym3_function: M = g₁ I + (b̄ − β₁) d₁₂ + (b̄ − β₁)(b̄ − β₂) d₁₂₃.
    let a1 = Rows(bbar.r0 - vec3f(beta.x, 0.0, 0.0), bbar.r1 - vec3f(0.0, beta.x, 0.0), bbar.r2 - vec3f(0.0, 0.0, beta.x));
    var mm = Rows(vec3f(g.x, 0.0, 0.0) + a1.r0 * d01, vec3f(0.0, g.x, 0.0) + a1.r1 * d01, vec3f(0.0, 0.0, g.x) + a1.r2 * d01);
    let spread = beta.z - beta.x;
    if spread > 0.0 {
        let d123 = (d12 - d01) / spread;
        let a2 = Rows(bbar.r0 - vec3f(beta.y, 0.0, 0.0), bbar.r1 - vec3f(0.0, beta.y, 0.0), bbar.r2 - vec3f(0.0, 0.0, beta.y));
        let a12 = mul_rows(a1, a2);
        mm = Rows(mm.r0 + a12.r0 * d123, mm.r1 + a12.r1 * d123, mm.r2 + a12.r2 * d123);
    }
    return Returned(mul_rows(mm, fe), alpha + 0.81649658 * dgamma, true);
}
