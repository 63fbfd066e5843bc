// St. Venant–Kirchhoff (the CPU's stvk.rs, Bonet & Wood eq. 6.20): Hooke's law on the
// Green strain E = ½ (FᵀF − I), S = 2μ E + λ (tr E) I, P = F S, so
//   τ = P Fᵀ = F S Fᵀ.
// Not invertible (Ψ cannot tell F from its reflection).
//
// Wave speed bound (g2p.wgsl): in the principal frame the CPU's tangent probe along
// uᵢ ⊗ vⱼ is σⱼ² Aᵢⱼ / ρ with Aᵢⱼ = Sⱼ + μ σᵢ² (i ≠ j), Aᵢᵢ = Sᵢ + (2μ + λ) σᵢ², and
// Sⱼ = μ (σⱼ² − 1) + λ/2 (‖F‖² − 3). With g ≥ σ_max² (Gershgorin) and t = ‖F‖² exact,
//   c² ≤ g max(0, μ (g − 1) + λ/2 (t − 3) + (2μ + λ) g) / ρ,
// (2μ + λ)/ρ = c₀² at rest; in tension it grows like the stiffening the CPU probe sees.

fn stvk_kirchhoff(m: Mat, f: Rows) -> Rows {
    // Columns of F: C = FᵀF has entries column a · column b.
    let a = vec3f(f.r0.x, f.r1.x, f.r2.x);
    let b = vec3f(f.r0.y, f.r1.y, f.r2.y);
    let c = vec3f(f.r0.z, f.r1.z, f.r2.z);
    let e00 = 0.5 * (dot(a, a) - 1.0);
    let e11 = 0.5 * (dot(b, b) - 1.0);
    let e22 = 0.5 * (dot(c, c) - 1.0);
    let e01 = 0.5 * dot(a, b);
    let e02 = 0.5 * dot(a, c);
    let e12 = 0.5 * dot(b, c);
    let vol = m.lambda * (e00 + e11 + e22);
    let two_mu = 2.0 * m.mu;
    // S (symmetric), by rows.
    let s0 = vec3f(two_mu * e00 + vol, two_mu * e01, two_mu * e02);
    let s1 = vec3f(two_mu * e01, two_mu * e11 + vol, two_mu * e12);
    let s2 = vec3f(two_mu * e02, two_mu * e12, two_mu * e22 + vol);
    // Rows of F S: row a of F times S.
    let p0 = f.r0.x * s0 + f.r0.y * s1 + f.r0.z * s2;
    let p1 = f.r1.x * s0 + f.r1.y * s1 + f.r1.z * s2;
    let p2 = f.r2.x * s0 + f.r2.y * s1 + f.r2.z * s2;
    // (F S) Fᵀ: entry (a, b) = row a of F S · row b of F.
    return Rows(
        vec3f(dot(p0, f.r0), dot(p0, f.r1), dot(p0, f.r2)),
        vec3f(dot(p1, f.r0), dot(p1, f.r1), dot(p1, f.r2)),
        vec3f(dot(p2, f.r0), dot(p2, f.r1), dot(p2, f.r2)),
    );
}

fn stvk_wave_speed2(m: Mat, f: Rows, g: f32) -> f32 {
    let t = dot(f.r0, f.r0) + dot(f.r1, f.r1) + dot(f.r2, f.r2);
    let a = m.mu * (g - 1.0) + 0.5 * m.lambda * (t - 3.0) + (2.0 * m.mu + m.lambda) * g;
    return g * max(0.0, a) / m.rho;
}
