//! Drucker stability of a fitted law along the homogeneous tests: the tangent dP₁₁/dλ
//! of each mode's nominal stress–stretch curve must stay positive (Drucker's postulate
//! restricted to these paths; Ogden and Mooney–Rivlin fits with negative coefficients
//! often lose it outside the data).
//!
//! Each mode is sampled at 400 evenly spaced stretches over [1, 1.25 λmax], λmax the
//! largest stretch of that mode's data (of all the data for a mode without any): the
//! data's range and a quarter beyond. Compression is covered by the other modes' tension
//! (for a nearly incompressible law uniaxial compression is equibiaxial tension, and
//! planar compression is planar tension across). The tangent is the secant between
//! neighbouring samples; where it is ≤ 0 the law is unstable. Points where the law has no value (e.g. Gent past its
//! extensibility limit) end the checked range on that side and are reported as such.

use deform_core::Material;
use deform_materials::curves::{curve, StressMeasure};
use serde::Serialize;

use crate::data::TestMode;

/// The verdict for one mode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModeStability {
    /// The mode.
    pub mode: &'static str,
    /// Checked stretches: first and last sample.
    pub from: f64,
    /// See `from`.
    pub to: f64,
    /// Whether the tangent is positive over every evaluated sample.
    pub stable: bool,
    /// Stretches at which a region of non-positive tangent begins (walking outwards from
    /// λ = 1).
    pub fails_at: Vec<f64>,
    /// The stretch nearest 1 on each side beyond which the law could not be evaluated.
    pub undefined_beyond: Vec<f64>,
}

/// Samples per mode.
pub const SAMPLES: usize = 400;

/// Checks `law` along every mode; `lmax` gives each mode's largest data stretch.
pub fn drucker(law: &dyn Material<f64>, lmax: &[(TestMode, f64)]) -> Vec<ModeStability> {
    let all = lmax.iter().map(|(_, l)| *l).fold(1.0f64, f64::max);
    TestMode::ALL
        .iter()
        .map(|&mode| {
            let top = lmax
                .iter()
                .find(|(m, _)| *m == mode)
                .map(|(_, l)| *l)
                .unwrap_or(all)
                .max(1.0 + 1e-3)
                * 1.25;
            let (lo, hi) = (1.0, top);
            let s: Vec<f64> = (0..SAMPLES)
                .map(|k| lo + (hi - lo) * k as f64 / (SAMPLES - 1) as f64)
                .collect();
            let p = curve(law, mode.curve_mode(), StressMeasure::Nominal, &s);
            let centre = s.partition_point(|&x| x < 1.0);
            let mut fails_at = Vec::new();
            let mut undefined_beyond = Vec::new();
            // Walk outwards from λ = 1 on each side.
            let sides: [Vec<usize>; 2] = [
                (centre..SAMPLES).collect(),
                (0..centre.min(SAMPLES)).rev().collect(),
            ];
            for side in sides {
                let mut prev: Option<(f64, f64)> = None;
                let mut failing = false;
                for i in side {
                    match p[i] {
                        Ok(y) => {
                            if let Some((x0, y0)) = prev {
                                let slope = (y - y0) / (s[i] - x0);
                                if !(slope > 0.0) {
                                    if !failing {
                                        fails_at.push(s[i]);
                                    }
                                    failing = true;
                                } else {
                                    failing = false;
                                }
                            }
                            prev = Some((s[i], y));
                        }
                        Err(_) => {
                            undefined_beyond.push(prev.map(|(x, _)| x).unwrap_or(s[i]));
                            break;
                        }
                    }
                }
            }
            fails_at.sort_by(f64::total_cmp);
            ModeStability {
                mode: mode.name(),
                from: lo,
                to: hi,
                stable: fails_at.is_empty(),
                fails_at,
                undefined_beyond,
            }
        })
        .collect()
}
