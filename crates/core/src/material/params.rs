//! Material parameters by name, as a TOML table or `--param k=v` gives them, with
//! schema-driven validation.

use std::collections::BTreeMap;

use super::MaterialError;

/// One parameter value: a number, or text (e.g. `plasticity = "von-mises"`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    /// A number (integers are widened to `f64`).
    Number(f64),
    /// A text value.
    Text(String),
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Number(x) => write!(f, "{x}"),
            ParamValue::Text(s) => write!(f, "\"{s}\""),
        }
    }
}

/// A parameter table being consumed by a model factory.
///
/// Factories `take_*` what they understand; [`Params::finish`] then reports any key
/// left over as an unknown parameter, so a typo never passes silently.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Params {
    values: BTreeMap<String, ParamValue>,
}

impl Params {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Inserts (or replaces) a value; builder style.
    pub fn with(mut self, name: &str, value: impl Into<ParamValue>) -> Self {
        self.insert(name, value);
        self
    }

    /// Inserts (or replaces) a value.
    pub fn insert(&mut self, name: &str, value: impl Into<ParamValue>) {
        self.values.insert(name.to_string(), value.into());
    }

    /// Parses `name=value` (value a number, else text), as `--param` gives it.
    pub fn parse_assignment(s: &str) -> Result<(String, ParamValue), String> {
        let (k, v) = s
            .split_once('=')
            .ok_or_else(|| format!("expected NAME=VALUE, got `{s}`"))?;
        let k = k.trim();
        let v = v.trim();
        if k.is_empty() {
            return Err(format!("expected NAME=VALUE, got `{s}` (empty name)"));
        }
        if v.is_empty() {
            return Err(format!("expected NAME=VALUE, got `{s}` (empty value)"));
        }
        let value = match v.parse::<f64>() {
            Ok(x) => ParamValue::Number(x),
            Err(_) => ParamValue::Text(v.trim_matches('"').to_string()),
        };
        Ok((k.to_string(), value))
    }

    /// Whether a key is present.
    pub fn contains(&self, name: &str) -> bool {
        self.values.contains_key(name)
    }

    /// Iterates over the remaining entries.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &ParamValue)> {
        self.values.iter().map(|(k, v)| (k.as_str(), v))
    }

    /// Removes and returns a number; an error if the value is text or not finite.
    pub fn take_number(&mut self, name: &str) -> Result<Option<f64>, MaterialError> {
        match self.values.remove(name) {
            None => Ok(None),
            Some(ParamValue::Number(x)) if x.is_finite() => Ok(Some(x)),
            Some(ParamValue::Number(_)) => Err(MaterialError::WrongType {
                param: name.into(),
                expected: "a finite number".into(),
            }),
            Some(ParamValue::Text(_)) => Err(MaterialError::WrongType {
                param: name.into(),
                expected: "a number".into(),
            }),
        }
    }

    /// Removes and returns a text value; an error if the value is a number.
    pub fn take_text(&mut self, name: &str) -> Result<Option<String>, MaterialError> {
        match self.values.remove(name) {
            None => Ok(None),
            Some(ParamValue::Text(s)) => Ok(Some(s)),
            Some(ParamValue::Number(_)) => Err(MaterialError::WrongType {
                param: name.into(),
                expected: "a text value".into(),
            }),
        }
    }

    /// Takes a number described by `spec`: its default when absent (an error when the
    /// spec has none), validated against the spec's range.
    pub fn take_spec(&mut self, model: &str, spec: &ParamSpec) -> Result<f64, MaterialError> {
        let value = match self.take_number(spec.name)? {
            Some(x) => x,
            None => spec
                .default
                .ok_or_else(|| MaterialError::MissingParameter {
                    model: model.into(),
                    what: format!("`{}`", spec.name),
                })?,
        };
        spec.check(value)?;
        Ok(value)
    }

    /// Ends consumption: any key left is an unknown parameter of `model`.
    pub fn finish(self, model: &str, accepted: &[&str]) -> Result<(), MaterialError> {
        match self.values.into_keys().next() {
            None => Ok(()),
            Some(param) => Err(MaterialError::UnknownParameter {
                model: model.into(),
                param,
                accepted: accepted.join(", "),
            }),
        }
    }
}

impl From<f64> for ParamValue {
    fn from(x: f64) -> Self {
        ParamValue::Number(x)
    }
}

impl From<&str> for ParamValue {
    fn from(s: &str) -> Self {
        ParamValue::Text(s.to_string())
    }
}

impl FromIterator<(String, ParamValue)> for Params {
    fn from_iter<I: IntoIterator<Item = (String, ParamValue)>>(iter: I) -> Self {
        Self {
            values: iter.into_iter().collect(),
        }
    }
}

/// Description of one numeric parameter (strings are `'static`: a plugin's schema is
/// copied once at load and kept for the life of the process, like the library itself): what `deform materials` prints and what
/// validation enforces. Bounds are open (`min < x < max`) unless `*_inclusive`.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    /// Name users type.
    pub name: &'static str,
    /// SI unit, e.g. "Pa", "kg/m³", "1" for dimensionless.
    pub unit: &'static str,
    /// Default value, or `None` when required.
    pub default: Option<f64>,
    /// Lower bound.
    pub min: f64,
    /// Whether `min` itself is allowed.
    pub min_inclusive: bool,
    /// Upper bound.
    pub max: f64,
    /// Whether `max` itself is allowed.
    pub max_inclusive: bool,
    /// One-line description.
    pub doc: &'static str,
}

impl ParamSpec {
    /// A strictly positive parameter with no upper bound.
    pub const fn positive(name: &'static str, unit: &'static str, doc: &'static str) -> Self {
        Self {
            name,
            unit,
            default: None,
            min: 0.0,
            min_inclusive: false,
            max: f64::INFINITY,
            max_inclusive: false,
            doc,
        }
    }

    /// A non-negative parameter with no upper bound.
    pub const fn non_negative(name: &'static str, unit: &'static str, doc: &'static str) -> Self {
        Self::positive(name, unit, doc).with_min(0.0, true)
    }

    /// Same spec with a default value.
    pub const fn with_default(self, default: f64) -> Self {
        let ParamSpec {
            name,
            unit,
            default: _old,
            min,
            min_inclusive,
            max,
            max_inclusive,
            doc,
        } = self;
        ParamSpec {
            name,
            unit,
            default: Some(default),
            min,
            min_inclusive,
            max,
            max_inclusive,
            doc,
        }
    }

    /// Same spec with lower bound `min` (inclusive or not).
    pub const fn with_min(self, min: f64, min_inclusive: bool) -> Self {
        let ParamSpec {
            name,
            unit,
            default,
            min: _old,
            min_inclusive: _oldi,
            max,
            max_inclusive,
            doc,
        } = self;
        ParamSpec {
            name,
            unit,
            default,
            min,
            min_inclusive,
            max,
            max_inclusive,
            doc,
        }
    }

    /// Same spec with upper bound `max` (inclusive or not).
    pub const fn with_max(self, max: f64, max_inclusive: bool) -> Self {
        let ParamSpec {
            name,
            unit,
            default,
            min,
            min_inclusive,
            max: _old,
            max_inclusive: _oldi,
            doc,
        } = self;
        ParamSpec {
            name,
            unit,
            default,
            min,
            min_inclusive,
            max,
            max_inclusive,
            doc,
        }
    }

    /// Same spec with an open range `min < x < max`.
    pub const fn with_range(self, min: f64, max: f64) -> Self {
        self.with_min(min, false).with_max(max, false)
    }

    /// Human-readable allowed range, e.g. `0 < mu`.
    pub fn range_text(&self) -> String {
        let lo = if self.min.is_finite() {
            format!(
                "{} {} ",
                self.min,
                if self.min_inclusive { "<=" } else { "<" }
            )
        } else {
            String::new()
        };
        let hi = if self.max.is_finite() {
            format!(
                " {} {}",
                if self.max_inclusive { "<=" } else { "<" },
                self.max
            )
        } else {
            String::new()
        };
        format!("{lo}{}{hi}", self.name)
    }

    /// Checks a value against the range.
    pub fn check(&self, value: f64) -> Result<(), MaterialError> {
        let lo_ok = if self.min_inclusive {
            value >= self.min
        } else {
            value > self.min
        };
        let hi_ok = if self.max_inclusive {
            value <= self.max
        } else {
            value < self.max
        };
        if value.is_finite() && lo_ok && hi_ok {
            Ok(())
        } else {
            Err(MaterialError::OutOfRange {
                param: self.name.to_string(),
                value,
                allowed: self.range_text(),
            })
        }
    }
}

/// Young's modulus E, Pa.
pub const YOUNGS_MODULUS: ParamSpec =
    ParamSpec::positive("youngs_modulus", "Pa", "Young's modulus E");
/// Poisson's ratio ν.
pub const POISSON_RATIO: ParamSpec =
    ParamSpec::positive("poisson_ratio", "1", "Poisson's ratio ν").with_range(-1.0, 0.5);
/// Lamé's shear modulus μ, Pa.
pub const MU: ParamSpec = ParamSpec::positive("mu", "Pa", "shear modulus μ (Lamé)");
/// Lamé's first parameter λ, Pa (bulk modulus λ + 2μ/3 must stay positive).
pub const LAMBDA: ParamSpec = ParamSpec::positive("lambda", "Pa", "first Lamé parameter λ")
    .with_min(f64::NEG_INFINITY, false);

/// Reference mass density ρ, kg/m³ (every built-in accepts it; default 1000).
pub const DENSITY: ParamSpec =
    ParamSpec::positive("density", "kg/m³", "reference mass density ρ").with_default(1000.0);

/// Lamé parameters (μ, λ) from Young's modulus E (Pa) and Poisson's ratio ν:
/// μ = E / (2(1+ν)), λ = Eν / ((1+ν)(1−2ν)) (no validation: see [`lame_from_params`]).
pub fn lame(e: f64, nu: f64) -> (f64, f64) {
    (
        e / (2.0 * (1.0 + nu)),
        e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
    )
}

/// Reads isotropic elastic constants as (μ, λ) from either `youngs_modulus` and
/// `poisson_ratio` (μ = E / (2(1+ν)), λ = Eν / ((1+ν)(1−2ν))) or `mu` and `lambda`.
/// Mixing the two pairs, or giving half of one, is an error.
pub fn lame_from_params(model: &str, p: &mut Params) -> Result<(f64, f64), MaterialError> {
    let has_e = p.contains(YOUNGS_MODULUS.name) || p.contains(POISSON_RATIO.name);
    let has_lame = p.contains(MU.name) || p.contains(LAMBDA.name);
    let what = "`youngs_modulus` and `poisson_ratio`, or `mu` and `lambda`";
    if has_e && has_lame {
        return Err(MaterialError::Conflict {
            model: model.into(),
            why: format!("give either {what}, not both"),
        });
    }
    if has_e {
        let e = p.take_spec(model, &YOUNGS_MODULUS)?;
        let nu = p.take_spec(model, &POISSON_RATIO)?;
        Ok(lame(e, nu))
    } else if has_lame {
        let mu = p.take_spec(model, &MU)?;
        let lambda = p.take_spec(model, &LAMBDA)?;
        if lambda + 2.0 * mu / 3.0 <= 0.0 {
            return Err(MaterialError::OutOfRange {
                param: "lambda".into(),
                value: lambda,
                allowed: "lambda > -2 mu / 3 (positive bulk modulus)".into(),
            });
        }
        Ok((mu, lambda))
    } else {
        Err(MaterialError::MissingParameter {
            model: model.into(),
            what: what.into(),
        })
    }
}

/// The parameter specs of [`lame_from_params`], for schemas.
pub const ELASTIC_SPECS: [ParamSpec; 4] = [YOUNGS_MODULUS, POISSON_RATIO, MU, LAMBDA];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lame_from_e_nu_and_back() {
        let mut p = Params::new()
            .with("youngs_modulus", 100.0)
            .with("poisson_ratio", 0.25);
        let (mu, lambda) = lame_from_params("m", &mut p).unwrap();
        assert!((mu - 40.0).abs() < 1e-12);
        assert!((lambda - 40.0).abs() < 1e-12);
        p.finish("m", &[]).unwrap();
    }

    #[test]
    fn bad_poisson_ratio_names_parameter_value_and_range() {
        let mut p = Params::new()
            .with("youngs_modulus", 100.0)
            .with("poisson_ratio", 0.7);
        let err = lame_from_params("m", &mut p).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("poisson_ratio") && msg.contains("0.7") && msg.contains("0.5"),
            "{msg}"
        );
    }

    #[test]
    fn mixing_pairs_and_leftovers_are_errors() {
        let mut p = Params::new().with("youngs_modulus", 1.0).with("mu", 1.0);
        assert!(matches!(
            lame_from_params("m", &mut p),
            Err(MaterialError::Conflict { .. })
        ));
        let p = Params::new().with("mu_typo", 1.0);
        let err = p.finish("m", &["mu", "lambda"]).unwrap_err();
        assert!(err.to_string().contains("mu_typo"));
    }

    #[test]
    fn parse_assignment_numbers_and_text() {
        assert_eq!(
            Params::parse_assignment("mu=100").unwrap(),
            ("mu".into(), ParamValue::Number(100.0))
        );
        assert_eq!(
            Params::parse_assignment("plasticity=von-mises").unwrap().1,
            ParamValue::Text("von-mises".into())
        );
        assert!(Params::parse_assignment("mu").is_err());
        assert!(Params::parse_assignment("=3").is_err());
    }
}
