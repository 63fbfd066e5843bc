//! The cosine kernel (the one the small-strain SPH deform started from used):
//!
//! W(r, h) = c cos((r + h) π / (2h)) + c for r ≤ h, 0 beyond,
//!
//! which falls from c at r = 0 (cos(π/2) = 0) to 0 at r = h (cos π = −1), with zero
//! slope at r = h and slope −c π/(2h) at r = 0 (a cusp at the particle itself, which
//! never enters: j ≠ i). The normalisation ∫ W dV = 1 gives
//! c = 1 / (4π h³ I), I = ∫₀¹ u² (1 − sin(πu/2)) du = 1/3 − 8/π² + 16/π³.

use std::f64::consts::PI;

/// The normalisation constant c(h), 1/m³.
pub fn constant(h: f64) -> f64 {
    let i = 1.0 / 3.0 - 8.0 / (PI * PI) + 16.0 / (PI * PI * PI);
    1.0 / (4.0 * PI * h * h * h * i)
}

/// W(r, h), 1/m³.
pub fn w(r: f64, h: f64) -> f64 {
    if r >= h {
        return 0.0;
    }
    let c = constant(h);
    c * ((r + h) * PI / (2.0 * h)).cos() + c
}

/// dW/dr = −c π/(2h) sin((r + h) π / (2h)), 1/m⁴. It vanishes at r = h.
pub fn dw(r: f64, h: f64) -> f64 {
    if r >= h {
        return 0.0;
    }
    -constant(h) * PI / (2.0 * h) * ((r + h) * PI / (2.0 * h)).sin()
}
