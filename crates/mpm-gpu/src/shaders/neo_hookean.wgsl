// Compressible Neo-Hookean with the logarithmic volume term (the CPU's neo_hookean.rs,
// Bonet & Wood eq. 6.27): Ψ = μ/2 (I₁ − 3) − μ ln J + λ/2 (ln J)²,
// P = μ (F − F⁻ᵀ) + λ ln J F⁻ᵀ, hence the Kirchhoff stress
//   τ = P Fᵀ = μ (F Fᵀ − I) + λ ln J I.
// Not invertible: J ≤ 0 stops the step at the G2P check before the stress sees it.
//
// Wave speed bound (for the CFL reduction of g2p.wgsl): in the principal frame
// F = U Σ Vᵀ the CPU probes the tangent along uᵢ ⊗ vⱼ; with
// dP = μ dF + (μ − λ ln J) F⁻ᵀ dFᵀ F⁻ᵀ + λ tr(F⁻¹ dF) F⁻ᵀ its values are
//   σⱼ² μ / ρ (i ≠ j),   (μ σᵢ² + μ + λ (1 − ln J)) / ρ (i = j),
// both at most (μ g + max(0, μ + λ (1 − ln J))) / ρ with g ≥ σ_max² (Gershgorin). At
// rest it is (2μ + λ)/ρ = c₀², exact.

fn neo_hookean_kirchhoff(m: Mat, f: Rows) -> Rows {
    let vol = m.lambda * log(det_rows(f));
    // F Fᵀ: entry (a, b) = row a · row b.
    let b01 = dot(f.r0, f.r1);
    let b02 = dot(f.r0, f.r2);
    let b12 = dot(f.r1, f.r2);
    return Rows(
        vec3f(dot(f.r0, f.r0) - 1.0, b01, b02) * m.mu + vec3f(vol, 0.0, 0.0),
        vec3f(b01, dot(f.r1, f.r1) - 1.0, b12) * m.mu + vec3f(0.0, vol, 0.0),
        vec3f(b02, b12, dot(f.r2, f.r2) - 1.0) * m.mu + vec3f(0.0, 0.0, vol),
    );
}

fn neo_hookean_wave_speed2(m: Mat, g: f32, j: f32) -> f32 {
    return (m.mu * g + max(0.0, m.mu + m.lambda * (1.0 - log(j)))) / m.rho;
}
