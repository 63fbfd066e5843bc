//! The cubic B-spline kernel (Monaghan 1992, "Smoothed particle hydrodynamics"), written
//! with support radius h as in SPlisHSPlasH: with q = r/h and σ = 8/(π h³),
//!
//! W = σ (6 q³ − 6 q² + 1) for q ≤ ½, W = 2σ (1 − q)³ for ½ < q ≤ 1, 0 beyond.

use std::f64::consts::PI;

/// W(r, h), 1/m³.
pub fn w(r: f64, h: f64) -> f64 {
    let q = r / h;
    let s = 8.0 / (PI * h * h * h);
    if q <= 0.5 {
        s * (6.0 * q * q * q - 6.0 * q * q + 1.0)
    } else if q < 1.0 {
        2.0 * s * (1.0 - q).powi(3)
    } else {
        0.0
    }
}

/// dW/dr, 1/m⁴.
pub fn dw(r: f64, h: f64) -> f64 {
    let q = r / h;
    let s = 8.0 / (PI * h * h * h);
    if q <= 0.5 {
        s * (18.0 * q * q - 12.0 * q) / h
    } else if q < 1.0 {
        -6.0 * s * (1.0 - q).powi(2) / h
    } else {
        0.0
    }
}
