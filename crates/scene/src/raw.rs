//! The scene file as deserialised, before validation: every value keeps its byte span
//! so validation errors can point at it.

use std::collections::BTreeMap;
use std::fmt;

use serde::de::{self, MapAccess, Visitor};
use serde::Deserialize;
use toml::Spanned;

use super::sph::SphSection;
use super::{Boundary, Device, Field, Kernel, Precision, SolverKind, ToolContact, Transfer, Wall};
use deform_core::material::ParamValue;

pub(crate) type S<T> = Spanned<T>;
pub(crate) type V3 = Spanned<[f64; 3]>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScene {
    pub simulation: S<RawSimulation>,
    pub mpm: Option<S<RawMpm>>,
    pub sph: Option<S<SphSection>>,
    #[serde(default)]
    pub material: Vec<S<RawMaterial>>,
    #[serde(default)]
    pub body: Vec<S<RawBody>>,
    #[serde(default)]
    pub collider: Vec<S<RawCollider>>,
    #[serde(default)]
    pub probe: Vec<S<RawProbe>>,
    pub output: Option<S<RawOutput>>,
}

/// `dt = 1e-4` or `dt = "auto"`.
pub(crate) enum RawDt {
    Fixed(f64),
    Auto,
}

impl<'de> Deserialize<'de> for RawDt {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = RawDt;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a time step in seconds or \"auto\"")
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<RawDt, E> {
                Ok(RawDt::Fixed(x))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<RawDt, E> {
                Ok(RawDt::Fixed(x as f64))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<RawDt, E> {
                Ok(RawDt::Fixed(x as f64))
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<RawDt, E> {
                if s == "auto" {
                    Ok(RawDt::Auto)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(s), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSimulation {
    pub solver: S<SolverKind>,
    pub end_time: S<f64>,
    pub dt: Option<S<RawDt>>,
    pub cfl: Option<S<f64>>,
    pub gravity: Option<V3>,
    pub threads: Option<S<i64>>,
    pub precision: Option<S<Precision>>,
    pub realtime: Option<S<bool>>,
    pub must_stay_whole: Option<S<bool>>,
    pub device: Option<S<Device>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMpm {
    pub domain_min: V3,
    pub domain_max: V3,
    pub dx: S<f64>,
    pub kernel: Option<S<Kernel>>,
    pub transfer: Option<S<Transfer>>,
    pub flip_ratio: Option<S<f64>>,
    pub wall: Option<S<Wall>>,
    pub wall_thickness: Option<S<f64>>,
    pub particle_pushout: Option<S<bool>>,
    pub tool_contact: Option<S<ToolContact>>,
}

/// `[[material]]`: fixed keys plus the law's parameters flattened into the same table
/// (serde's `flatten` would lose the spans, hence the hand-written visitor).
pub(crate) struct RawMaterial {
    pub name: Option<S<String>>,
    pub model: Option<S<String>>,
    pub plugin: Option<S<String>>,
    pub density: Option<S<f64>>,
    /// Parameter name (with the key's span) → value (with its span).
    pub params: BTreeMap<String, (std::ops::Range<usize>, S<ParamValue>)>,
}

impl<'de> Deserialize<'de> for RawMaterial {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawMaterial;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a [[material]] table")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawMaterial, A::Error> {
                let mut m = RawMaterial {
                    name: None,
                    model: None,
                    plugin: None,
                    density: None,
                    params: BTreeMap::new(),
                };
                while let Some(key) = map.next_key::<S<String>>()? {
                    let span = key.span();
                    let key = key.into_inner();
                    let dup = || de::Error::custom(format!("duplicate key `{key}`"));
                    match key.as_str() {
                        "name" => {
                            if m.name.replace(map.next_value()?).is_some() {
                                return Err(dup());
                            }
                        }
                        "model" => {
                            if m.model.replace(map.next_value()?).is_some() {
                                return Err(dup());
                            }
                        }
                        "plugin" => {
                            if m.plugin.replace(map.next_value()?).is_some() {
                                return Err(dup());
                            }
                        }
                        "density" => {
                            if m.density.replace(map.next_value()?).is_some() {
                                return Err(dup());
                            }
                        }
                        // An Abaqus UMAT's PROPS array (model = "umat"): one parameter
                        // per entry, `props[1]`, `props[2]`, … as PROPS(k) in Fortran.
                        "props" => {
                            let values: S<Vec<f64>> = map.next_value().map_err(|_: A::Error| {
                                de::Error::custom(
                                    "material parameter `props`: expected an array of numbers",
                                )
                            })?;
                            let at = values.span();
                            for (k, v) in values.into_inner().into_iter().enumerate() {
                                let name = crate::plugin::umat::prop_key(k + 1);
                                let value = S::new(at.clone(), ParamValue::Number(v));
                                if m.params.insert(name, (span.clone(), value)).is_some() {
                                    return Err(dup());
                                }
                            }
                        }
                        _ => {
                            let value: S<ParamValue> =
                                map.next_value().map_err(|_: A::Error| {
                                    de::Error::custom(format!(
                                    "material parameter `{key}`: expected a number or a text value"
                                ))
                                })?;
                            if m.params.insert(key.clone(), (span, value)).is_some() {
                                return Err(dup());
                            }
                        }
                    }
                }
                Ok(m)
            }
        }
        d.deserialize_map(V)
    }
}

/// Keys that describe a shape (bodies, colliders, probe regions). Which apply depends
/// on `shape`; validation rejects the others.
macro_rules! shape_struct {
    ($(#[$m:meta])* $name:ident { $($extra:ident : $ty:ty),* $(,)? }) => {
        $(#[$m])*
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        pub(crate) struct $name {
            pub shape: S<super::ShapeKind>,
            pub min: Option<V3>,
            pub max: Option<V3>,
            pub center: Option<V3>,
            pub radius: Option<S<f64>>,
            pub axis: Option<V3>,
            pub length: Option<S<f64>>,
            pub major_radius: Option<S<f64>>,
            pub minor_radius: Option<S<f64>>,
            pub point: Option<V3>,
            pub normal: Option<V3>,
            $(pub $extra: $ty,)*
        }

        impl $name {
            pub fn shape_fields(&self) -> ShapeFields<'_> {
                ShapeFields {
                    shape: &self.shape,
                    min: self.min.as_ref(),
                    max: self.max.as_ref(),
                    center: self.center.as_ref(),
                    radius: self.radius.as_ref(),
                    axis: self.axis.as_ref(),
                    length: self.length.as_ref(),
                    major_radius: self.major_radius.as_ref(),
                    minor_radius: self.minor_radius.as_ref(),
                    point: self.point.as_ref(),
                    normal: self.normal.as_ref(),
                }
            }
        }
    };
}

/// Borrowed view of the shape keys of any table.
pub(crate) struct ShapeFields<'a> {
    pub shape: &'a S<super::ShapeKind>,
    pub min: Option<&'a V3>,
    pub max: Option<&'a V3>,
    pub center: Option<&'a V3>,
    pub radius: Option<&'a S<f64>>,
    pub axis: Option<&'a V3>,
    pub length: Option<&'a S<f64>>,
    pub major_radius: Option<&'a S<f64>>,
    pub minor_radius: Option<&'a S<f64>>,
    pub point: Option<&'a V3>,
    pub normal: Option<&'a V3>,
}

shape_struct!(RawBody {
    material: S<String>,
    particles_per_cell: Option<S<RawPpc>>,
    velocity: Option<V3>,
    angular_velocity: Option<V3>,
    expected_stretch: Option<S<f64>>,
});

shape_struct!(RawCollider {
    name: S<String>,
    motion: Option<S<super::MotionKind>>,
    velocity: Option<V3>,
    angular_velocity: Option<V3>,
    keyframes: Option<S<Vec<S<RawKeyframe>>>>,
    boundary: Option<S<Boundary>>,
    friction: Option<S<f64>>,
    file: Option<S<String>>,
    scale: Option<S<RawScale>>,
    sdf_spacing: Option<S<f64>>,
    position: Option<V3>,
});

/// `scale = 0.001` or `[1, 2, 1]`.
#[derive(Deserialize)]
#[serde(
    untagged,
    expecting = "a positive number or an array of 3 positive numbers"
)]
pub(crate) enum RawScale {
    Same(f64),
    PerAxis([f64; 3]),
}

shape_struct!(RawRegion {});

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawProbe {
    pub name: S<String>,
    pub region: S<RawRegion>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawKeyframe {
    pub time: S<f64>,
    pub position: Option<V3>,
    pub rotation: Option<V3>,
}

/// `particles_per_cell = 2` or `[2, 2, 3]`.
#[derive(Deserialize)]
#[serde(
    untagged,
    expecting = "a positive integer or an array of 3 positive integers"
)]
pub(crate) enum RawPpc {
    Same(i64),
    PerAxis([i64; 3]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOutput {
    pub dir: Option<S<String>>,
    pub frame_every: Option<S<f64>>,
    pub fields: Option<S<Vec<Field>>>,
    pub series_every: Option<S<i64>>,
}
