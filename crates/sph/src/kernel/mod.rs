//! Smoothing kernels W(r, h) of support radius h (W = 0 for r ≥ h), normalised so that
//! ∫ W dV = 1. Only their gradients enter the deformation gradient (through the
//! corrected gradient, which makes the normalisation irrelevant there); the values enter
//! the hourglass weights (normalised per particle again).

pub mod cosine;
pub mod cubic_spline;

/// Which kernel a solver uses. Matched once at set-up; the hot loops see only the
/// precomputed gradients.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum KernelKind {
    /// The cosine kernel, see [`cosine`].
    Cosine,
    /// The cubic B-spline, see [`cubic_spline`].
    #[default]
    CubicSpline,
}

impl KernelKind {
    /// Name used in scene files: `cosine`, `cubic-spline`.
    pub fn name(self) -> &'static str {
        match self {
            KernelKind::Cosine => "cosine",
            KernelKind::CubicSpline => "cubic-spline",
        }
    }

    /// Parses a scene name.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "cosine" => Some(KernelKind::Cosine),
            "cubic-spline" | "cubic_spline" => Some(KernelKind::CubicSpline),
            _ => None,
        }
    }

    /// W(r, h), 1/m³.
    pub fn w(self, r: f64, h: f64) -> f64 {
        match self {
            KernelKind::Cosine => cosine::w(r, h),
            KernelKind::CubicSpline => cubic_spline::w(r, h),
        }
    }

    /// dW/dr (r, h), 1/m⁴.
    pub fn dw(self, r: f64, h: f64) -> f64 {
        match self {
            KernelKind::Cosine => cosine::dw(r, h),
            KernelKind::CubicSpline => cubic_spline::dw(r, h),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integral(k: KernelKind, h: f64) -> f64 {
        // ∫ 4π r² W dr by the midpoint rule.
        let n = 20_000;
        let dr = h / n as f64;
        (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                4.0 * std::f64::consts::PI * r * r * k.w(r, h) * dr
            })
            .sum()
    }

    #[test]
    fn kernels_are_normalised_and_derivatives_match() {
        for k in [KernelKind::Cosine, KernelKind::CubicSpline] {
            for h in [0.3, 1.0, 2.5] {
                assert!(
                    (integral(k, h) - 1.0).abs() < 1e-6,
                    "{k:?} h={h}: {}",
                    integral(k, h)
                );
                assert_eq!(k.w(h * 1.001, h), 0.0);
                assert_eq!(k.dw(h * 1.001, h), 0.0);
                for q in [0.1, 0.3, 0.5, 0.7, 0.95] {
                    let r = q * h;
                    let e = 1e-6 * h;
                    let fd = (k.w(r + e, h) - k.w(r - e, h)) / (2.0 * e);
                    let scale = k.w(0.0, h) / h;
                    assert!((fd - k.dw(r, h)).abs() < 1e-6 * scale, "{k:?} q={q}");
                }
            }
        }
    }
}
