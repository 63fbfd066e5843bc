//! The colour scale: viridis (perceptually uniform, readable in grey and by
//! colour-blind readers), as 9 control points of the matplotlib table linearly
//! interpolated.

use super::canvas::Rgb;

const VIRIDIS: [Rgb; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// The colour of `t` in 0…1 (clamped; NaN is drawn grey).
pub fn viridis(t: f64) -> Rgb {
    if t.is_nan() {
        return [150, 150, 150];
    }
    let x = t.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    std::array::from_fn(|d| (a[d] as f64 + (b[d] as f64 - a[d] as f64) * f).round() as u8)
}

/// A value range mapped onto the colour scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Value drawn at the bottom of the scale.
    pub min: f64,
    /// Value drawn at the top.
    pub max: f64,
}

impl Range {
    /// The range of the finite `values`; a constant field gets a range around its
    /// value, so it is drawn mid-scale.
    pub fn of(values: impl Iterator<Item = f64>) -> Self {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if lo > hi {
            return Self { min: 0.0, max: 1.0 };
        }
        if hi - lo <= 1e-12 * hi.abs().max(lo.abs()) {
            let pad = if hi == 0.0 { 1.0 } else { 0.5 * hi.abs() };
            return Self {
                min: lo - pad,
                max: hi + pad,
            };
        }
        Self { min: lo, max: hi }
    }

    /// The position of `v` on the scale, 0…1 (unclamped).
    pub fn unit(&self, v: f64) -> f64 {
        (v - self.min) / (self.max - self.min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_constant_fields() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[8]);
        assert_eq!(viridis(2.0), VIRIDIS[8]);
        let r = Range::of([3.0, 3.0].into_iter());
        assert!(r.min < 3.0 && r.max > 3.0 && (r.unit(3.0) - 0.5).abs() < 1e-12);
        let r = Range::of([1.0, f64::NAN, 5.0].into_iter());
        assert_eq!((r.min, r.max), (1.0, 5.0));
    }
}
