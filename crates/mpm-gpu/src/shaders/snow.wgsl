// Snow plasticity by singular-value clamping (`deform_materials::plastic::snow`,
// Stomakhin et al. 2013 §5, without the modulus hardening, as the CPU): with
// Fe = U diag(σ) Vᵀ each σᵢ is clamped to [1 − θc, 1 + θs], Fe ← U diag(clamp σ) Vᵀ,
// det Fp ← det Fp Π σᵢ / Π clamp σᵢ, α ← α + √(2/3) ‖ln σ − ln clamp σ‖.
//
// SVD-free, as the von Mises return (von_mises.wgsl, whose eigenvalue and matrix helpers
// it uses): with b = Fe Feᵀ = U diag(σ²) Uᵀ and g(β) = clamp(√β) / √β,
// U diag(clamp σ) Vᵀ = g(b) Fe, and g(b) is formed from b and its eigenvalues β₁ ≤ β₂ ≤ β₃
// by divided differences (sym3_function): g(b) = g₁ I + (b − β₁) g[β₁, β₂]
// + (b − β₁)(b − β₂) g[β₁, β₂, β₃]. Within one branch of the clamp the first divided
// difference has a closed form without cancellation (−c / (√β √β' (√β + √β')) for
// g = c/√β, 0 in between). As on the CPU (σ₃ ≤ 0: no flow defined), det Fe ≤ 0 is left
// unreturned.

fn snow_g(beta: f32, lo: f32, hi: f32) -> f32 {
    let s = sqrt(beta);
    return clamp(s, lo, hi) / s;
}

// g[b0, b1] for b0 ≤ b1.
fn snow_dd(b0: f32, b1: f32, lo: f32, hi: f32) -> f32 {
    let s0 = sqrt(b0);
    let s1 = sqrt(b1);
    if b1 <= lo * lo {
        return -lo / (s0 * s1 * (s0 + s1));
    }
    if b0 >= hi * hi {
        return -hi / (s0 * s1 * (s0 + s1));
    }
    if b0 >= lo * lo && b1 <= hi * hi {
        return 0.0;
    }
    // Different branches: b0 < b1.
    return (snow_g(b1, lo, hi) - snow_g(b0, lo, hi)) / (b1 - b0);
}

// 0.5 ln(β / c²) = ln(√β / c), accurate near 1.
fn snow_log_excess(beta: f32, c: f32) -> f32 {
    return 0.5 * ln1p_(beta / (c * c) - 1.0);
}

struct SnowReturned { fe: Rows, alpha: f32, volume_ratio: f32, }

// Mat.yield_stress holds θc and Mat.hardening θs for this return (common.wgsl).
fn snow_return(m: Mat, fe: Rows, alpha: f32, volume_ratio: f32) -> SnowReturned {
    let unchanged = SnowReturned(fe, alpha, volume_ratio);
    let j = det_rows(fe);
    if !(j > 0.0 && j <= 3.4028235e38) {
        return unchanged;
    }
    let lo = 1.0 - m.yield_stress;
    let hi = 1.0 + m.hardening;
    let b = times_transpose(fe);
    let beta = max(sym3_eigenvalues(sym_of(b)), vec3f(0.0));
    if !(beta.x > 0.0 && beta.z <= 3.4028235e38) {
        return unchanged;
    }
    if sqrt(beta.x) >= lo && sqrt(beta.z) <= hi {
        return unchanged;
    }
    let g1 = snow_g(beta.x, lo, hi);
    let d01 = snow_dd(beta.x, beta.y, lo, hi);
    let a1 = Rows(b.r0 - vec3f(beta.x, 0.0, 0.0), b.r1 - vec3f(0.0, beta.x, 0.0), b.r2 - vec3f(0.0, 0.0, beta.x));
    var mm = Rows(vec3f(g1, 0.0, 0.0) + a1.r0 * d01, vec3f(0.0, g1, 0.0) + a1.r1 * d01, vec3f(0.0, 0.0, g1) + a1.r2 * d01);
    let spread = beta.z - beta.x;
    if spread > 0.0 {
        let d123 = (snow_dd(beta.y, beta.z, lo, hi) - d01) / spread;
        let a2 = Rows(b.r0 - vec3f(beta.y, 0.0, 0.0), b.r1 - vec3f(0.0, beta.y, 0.0), b.r2 - vec3f(0.0, 0.0, beta.y));
        let a12 = mul_rows(a1, a2);
        mm = Rows(mm.r0 + a12.r0 * d123, mm.r1 + a12.r1 * d123, mm.r2 + a12.r2 * d123);
    }
    // ln σ − ln clamp σ per value, and Π σ / Π clamp σ = Π 1 / g.
    var de = vec3f(0.0);
    var ratio = 1.0;
    for (var i = 0; i < 3; i = i + 1) {
        let s = sqrt(beta[i]);
        if s < lo {
            de[i] = snow_log_excess(beta[i], lo);
        } else if s > hi {
            de[i] = snow_log_excess(beta[i], hi);
        }
        ratio = ratio / snow_g(beta[i], lo, hi);
    }
    return SnowReturned(mul_rows(mm, fe), alpha + 0.81649658 * length(de), volume_ratio * ratio);
}
