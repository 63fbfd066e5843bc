// Mooney–Rivlin's first Piola–Kirchhoff stress for the deform GPU solver (plugin ABI 1.1
// `gpu_wgsl`, docs/plugins.md "A GPU kernel"): the same law as lib.rs, in f32.
//   Ψ = C10 (Ī1 − 3) + C01 (Ī2 − 3) + κ/2 (J − 1)²,
//   P = C10 J^(−2/3) (2F − ⅔ I1 F⁻ᵀ) + C01 J^(−4/3) (2 (I1 F − F C) − ⁴⁄₃ I2 F⁻ᵀ)
//       + κ (J − 1) J F⁻ᵀ,
// C = FᵀF, I1 = tr C, I2 = ½ (I1² − C:C). k = (c10, c01, kappa, …) in schema order.
// J ≤ 0 gives NaN, as the CPU law (not invertible).

fn plugin_first_piola(f: mat3x3<f32>, k: array<f32, 8>) -> mat3x3<f32> {
    let c10 = k[0];
    let c01 = k[1];
    let kappa = k[2];
    let j = determinant(f);
    // F⁻ᵀ: the columns of cof F over J.
    let fit = mat3x3<f32>(cross(f[1], f[2]), cross(f[2], f[0]), cross(f[0], f[1])) * (1.0 / j);
    let c = transpose(f) * f;
    let i1 = c[0][0] + c[1][1] + c[2][2];
    let cc = dot(c[0], c[0]) + dot(c[1], c[1]) + dot(c[2], c[2]);
    let i2 = 0.5 * (i1 * i1 - cc);
    let j23 = pow(j, -2.0 / 3.0);
    let j43 = j23 * j23;
    let d1 = f * 2.0 - fit * (2.0 / 3.0 * i1);
    let d2 = (f * i1 - f * c) * 2.0 - fit * (4.0 / 3.0 * i2);
    return d1 * (c10 * j23) + d2 * (c01 * j43) + fit * (kappa * (j - 1.0) * j);
}

// An upper bound of the squared wave speed at F (m²/s²) for the GPU's CFL limit: of the
// principal-frame probe σⱼ² (uᵢ ⊗ vⱼ) : ∂P/∂F : (uᵢ ⊗ vⱼ) / ρ the CPU takes. Along
// E = uᵢ vⱼᵀ the second derivative of Ψ is, with k the third index,
//   i ≠ j:  2 C10 J^(−2/3) + 2 C01 σₖ² J^(−4/3)                  (J and F:E constant),
//   i = j:  [C10 J^(−2/3) (10/9 I1 − ⅔ σᵢ²) + C01 J^(−4/3) (28/9 I2 − 10/3 σᵢ² (σⱼ² + σₖ²))
//            + κ J²] / σᵢ²,
// so with σⱼ² ≤ g (the Gershgorin bound of FᵀF), σⱼ² σₖ² ≤ I2, σᵢ² ≤ I1 and
// σᵢ² (σⱼ² + σₖ²) ≤ I2 (each coefficient's sign taken into account):
//   c² ≤ max(2 C10⁺ J^(−2/3) g + 2 C01⁺ J^(−4/3) I2,
//            J^(−2/3) (C10 ≥ 0 ? 10/9 : 4/9) C10 I1 + J^(−4/3) (C01 ≥ 0 ? 28/9 : −2/9) C01 I2
//            + κ J²) / ρ.
// At rest the exact value is (κ + 4μ/3)/ρ; the bound is above it (by 37 % for the GPU
// test's constants), never below.
fn plugin_wave_speed2(f: mat3x3<f32>, k: array<f32, 8>, rho: f32) -> f32 {
    let c10 = k[0];
    let c01 = k[1];
    let kappa = k[2];
    let j = determinant(f);
    if !(j > 0.0) {
        return 0.0;
    }
    let c = transpose(f) * f;
    let g = max(
        c[0][0] + abs(c[0][1]) + abs(c[0][2]),
        max(c[1][1] + abs(c[1][0]) + abs(c[1][2]), c[2][2] + abs(c[2][0]) + abs(c[2][1])),
    );
    let i1 = c[0][0] + c[1][1] + c[2][2];
    let i2 = 0.5 * (i1 * i1 - (dot(c[0], c[0]) + dot(c[1], c[1]) + dot(c[2], c[2])));
    let j23 = pow(j, -2.0 / 3.0);
    let j43 = j23 * j23;
    let off = 2.0 * max(c10, 0.0) * j23 * g + 2.0 * max(c01, 0.0) * j43 * i2;
    let a10 = select(4.0 / 9.0, 10.0 / 9.0, c10 >= 0.0);
    let a01 = select(-2.0 / 9.0, 28.0 / 9.0, c01 >= 0.0);
    let diag = j23 * a10 * c10 * i1 + j43 * a01 * c01 * i2 + kappa * j * j;
    return max(off, diag) / rho;
}
