//! The parameters of a fit: `NAME=START[:MIN:MAX]` (free) and `NAME=VALUE` (fixed), and
//! the change of variables that keeps a free parameter inside its bounds.
//!
//! Levenberg–Marquardt is unconstrained, so each free parameter x is written as a
//! function of an unbounded internal variable u (MINUIT's transforms, James & Roos 1975):
//!
//! * two bounds: x = min + (max − min)(1 + sin u)/2;
//! * a lower bound: x = min + s(√(u² + 1) − 1); an upper bound: x = max − s(√(u² + 1) − 1);
//! * none: x = s u;
//!
//! with s the scale of the start value. Every x the solver tries is then within the
//! bounds (the intersection of the user's and the law's own range), by construction.

use crate::FitError;

/// A parameter to fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FreeParam {
    /// Its name in the law's table.
    pub name: String,
    /// Start value.
    pub start: f64,
    /// Lower bound (−∞ when none).
    pub min: f64,
    /// Upper bound (+∞ when none).
    pub max: f64,
    /// The argument as given, for messages.
    pub arg: String,
}

/// Parses `NAME=START` or `NAME=START:MIN:MAX` (an empty MIN or MAX means none).
pub fn parse_free(arg: &str) -> Result<FreeParam, FitError> {
    let bad = |why: &str| FitError::Argument {
        arg: arg.to_string(),
        why: why.to_string(),
    };
    let (name, rest) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected NAME=START or NAME=START:MIN:MAX"))?;
    let name = name.trim();
    if name.is_empty() {
        return Err(bad("empty parameter name"));
    }
    let parts: Vec<&str> = rest.split(':').collect();
    if parts.len() != 1 && parts.len() != 3 {
        return Err(bad("expected NAME=START or NAME=START:MIN:MAX"));
    }
    let num = |s: &str, what: &str, empty: f64| -> Result<f64, FitError> {
        let s = s.trim();
        if s.is_empty() && what != "START" {
            return Ok(empty);
        }
        s.parse::<f64>()
            .ok()
            .filter(|x| !x.is_nan())
            .ok_or_else(|| bad(&format!("{what} `{s}` is not a number")))
    };
    let start = num(parts[0], "START", 0.0)?;
    if !start.is_finite() {
        return Err(bad("START must be finite"));
    }
    let (min, max) = if parts.len() == 3 {
        (
            num(parts[1], "MIN", f64::NEG_INFINITY)?,
            num(parts[2], "MAX", f64::INFINITY)?,
        )
    } else {
        (f64::NEG_INFINITY, f64::INFINITY)
    };
    if !(min < max) {
        return Err(bad("MIN must be below MAX"));
    }
    if !(start >= min && start <= max) {
        return Err(bad("START must lie within MIN:MAX"));
    }
    Ok(FreeParam {
        name: name.to_string(),
        start,
        min,
        max,
        arg: arg.to_string(),
    })
}

/// Parses `NAME=VALUE` of `--fix`.
pub fn parse_fixed(arg: &str) -> Result<(String, f64), FitError> {
    let bad = |why: &str| FitError::Argument {
        arg: arg.to_string(),
        why: why.to_string(),
    };
    let (name, v) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected NAME=VALUE"))?;
    let v = v
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| bad("VALUE is not a finite number"))?;
    Ok((name.trim().to_string(), v))
}

/// The change of variables of one free parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transform {
    /// x = s u.
    Free {
        /// Scale s.
        scale: f64,
    },
    /// x = min + s(√(u² + 1) − 1).
    Lower {
        /// The bound.
        min: f64,
        /// Scale s.
        scale: f64,
    },
    /// x = max − s(√(u² + 1) − 1).
    Upper {
        /// The bound.
        max: f64,
        /// Scale s.
        scale: f64,
    },
    /// x = min + (max − min)(1 + sin u)/2.
    Both {
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
}

impl Transform {
    /// The transform of bounds `[min, max]` (infinite for none) around `start`.
    pub fn new(min: f64, max: f64, start: f64) -> Self {
        let scale = if start != 0.0 { start.abs() } else { 1.0 };
        match (min.is_finite(), max.is_finite()) {
            (true, true) => Transform::Both { min, max },
            (true, false) => Transform::Lower {
                min,
                scale: if start > min { start - min } else { scale },
            },
            (false, true) => Transform::Upper {
                max,
                scale: if start < max { max - start } else { scale },
            },
            (false, false) => Transform::Free { scale },
        }
    }

    /// x(u).
    pub fn external(&self, u: f64) -> f64 {
        match *self {
            Transform::Free { scale } => scale * u,
            Transform::Lower { min, scale } => min + scale * ((u * u + 1.0).sqrt() - 1.0),
            Transform::Upper { max, scale } => max - scale * ((u * u + 1.0).sqrt() - 1.0),
            Transform::Both { min, max } => {
                (min + (max - min) * 0.5 * (1.0 + u.sin())).clamp(min, max)
            }
        }
    }

    /// dx/du.
    pub fn derivative(&self, u: f64) -> f64 {
        match *self {
            Transform::Free { scale } => scale,
            Transform::Lower { scale, .. } => scale * u / (u * u + 1.0).sqrt(),
            Transform::Upper { scale, .. } => -scale * u / (u * u + 1.0).sqrt(),
            Transform::Both { min, max } => (max - min) * 0.5 * u.cos(),
        }
    }

    /// u(x), x inside the bounds. A start on a bound is moved 10⁻³ of the way in (the
    /// transform is flat there and the solver could not leave it).
    pub fn internal(&self, x: f64) -> f64 {
        match *self {
            Transform::Free { scale } => x / scale,
            Transform::Lower { min, scale } => {
                let r = ((x - min) / scale).max(1e-3) + 1.0;
                (r * r - 1.0).sqrt()
            }
            Transform::Upper { max, scale } => {
                let r = ((max - x) / scale).max(1e-3) + 1.0;
                (r * r - 1.0).sqrt()
            }
            Transform::Both { min, max } => {
                let t = (2.0 * (x - min) / (max - min) - 1.0).clamp(-0.999, 0.999);
                t.asin()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_free_and_fixed() {
        let p = parse_free("mu=1e5:0:1e6").unwrap();
        assert_eq!((p.start, p.min, p.max), (1e5, 0.0, 1e6));
        let p = parse_free("mu=3").unwrap();
        assert_eq!((p.min, p.max), (f64::NEG_INFINITY, f64::INFINITY));
        let p = parse_free("c20=0::5").unwrap();
        assert_eq!((p.min, p.max), (f64::NEG_INFINITY, 5.0));
        for bad in ["mu", "=3", "mu=a", "mu=1:2", "mu=5:0:1", "mu=1:2:0"] {
            assert!(parse_free(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_fixed("kappa=1e9").unwrap(), ("kappa".into(), 1e9));
        assert!(parse_fixed("kappa").is_err());
    }

    #[test]
    fn transforms_invert_and_stay_inside() {
        for t in [
            Transform::new(0.0, 10.0, 3.0),
            Transform::new(0.0, f64::INFINITY, 3.0),
            Transform::new(f64::NEG_INFINITY, 5.0, 3.0),
            Transform::new(f64::NEG_INFINITY, f64::INFINITY, 3.0),
        ] {
            let u = t.internal(3.0);
            assert!((t.external(u) - 3.0).abs() < 1e-12, "{t:?}");
            let h = 1e-6;
            let fd = (t.external(u + h) - t.external(u - h)) / (2.0 * h);
            assert!((fd - t.derivative(u)).abs() < 1e-6, "{t:?}");
            for u in [-1e6, -3.0, 0.0, 2.0, 1e6] {
                let x = t.external(u);
                match t {
                    Transform::Both { min, max } => assert!(x >= min && x <= max),
                    Transform::Lower { min, .. } => assert!(x >= min),
                    Transform::Upper { max, .. } => assert!(x <= max),
                    Transform::Free { .. } => {}
                }
            }
        }
    }
}
