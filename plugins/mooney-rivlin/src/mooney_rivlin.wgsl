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
