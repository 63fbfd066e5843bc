//! Name → constitutive law. Built-ins and plugins register a [`MaterialFactory`]; the
//! scene loader and `deform curves` create laws by name from a [`Params`] table.
//!
//! This is the one place with dynamic dispatch on materials: a created law is an
//! `Arc<dyn Material<T>>`, and solvers call its batched methods once per group of
//! particles, so the per-particle loop runs monomorphised inside the law.

use std::collections::BTreeMap;
use std::sync::Arc;

use super::{Material, MaterialError, ParamSpec, Params};
use crate::math::Real;

/// What `deform materials` prints about a model.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialInfo {
    /// Name users type (`neo-hookean`, `mooney-rivlin`, …).
    pub name: String,
    /// One-line summary.
    pub summary: String,
    /// Energy density formula in plain text, e.g. `μ/2 (I1 − 3) − μ ln J + λ/2 (ln J)²`.
    pub energy: String,
    /// Literature source (paper, equation).
    pub source: String,
    /// Parameter schema (elastic constants, model-specific ones, plastic ones).
    pub params: Vec<ParamSpec>,
    /// Where the model comes from: `built-in`, or the plugin's file path.
    pub origin: String,
}

/// Creates laws of one model from parameter tables, in `f64` and `f32`.
pub trait MaterialFactory: Send + Sync {
    /// Description and parameter schema.
    fn info(&self) -> &MaterialInfo;
    /// Creates an `f64` law. Consumes the table; leftover keys are errors.
    fn create_f64(&self, params: Params) -> Result<Arc<dyn Material<f64>>, MaterialError>;
    /// Creates an `f32` law. Consumes the table; leftover keys are errors.
    fn create_f32(&self, params: Params) -> Result<Arc<dyn Material<f32>>, MaterialError>;
    /// WGSL source of the law's P(F) for the GPU solver, where the model ships one (a
    /// plugin's `gpu_wgsl`, ABI 1.1; `docs/plugins.md`). `None` (the default): no GPU
    /// kernel from the model itself.
    fn gpu_wgsl(&self) -> Option<&str> {
        None
    }
}

/// Constructor of a law in a given precision.
pub type Constructor<T> = fn(Params) -> Result<Arc<dyn Material<T>>, MaterialError>;

/// A factory from a description and two constructor function pointers, typically the
/// `f64` and `f32` instances of one generic function: `make::<f64>`, `make::<f32>`.
pub struct FnFactory {
    info: MaterialInfo,
    f64: Constructor<f64>,
    f32: Constructor<f32>,
}

impl FnFactory {
    /// Bundles a description with its constructors.
    pub fn new(info: MaterialInfo, f64: Constructor<f64>, f32: Constructor<f32>) -> Self {
        Self { info, f64, f32 }
    }
}

impl MaterialFactory for FnFactory {
    fn info(&self) -> &MaterialInfo {
        &self.info
    }
    fn create_f64(&self, params: Params) -> Result<Arc<dyn Material<f64>>, MaterialError> {
        (self.f64)(params)
    }
    fn create_f32(&self, params: Params) -> Result<Arc<dyn Material<f32>>, MaterialError> {
        (self.f32)(params)
    }
}

/// Scalars a law can be created in (`f32`, `f64`): lets generic code call
/// [`MaterialRegistry::create`].
pub trait FactoryScalar: Real {
    /// Calls the factory's constructor for this precision.
    fn create(
        factory: &dyn MaterialFactory,
        params: Params,
    ) -> Result<Arc<dyn Material<Self>>, MaterialError>;
}

impl FactoryScalar for f64 {
    fn create(
        factory: &dyn MaterialFactory,
        params: Params,
    ) -> Result<Arc<dyn Material<f64>>, MaterialError> {
        factory.create_f64(params)
    }
}

impl FactoryScalar for f32 {
    fn create(
        factory: &dyn MaterialFactory,
        params: Params,
    ) -> Result<Arc<dyn Material<f32>>, MaterialError> {
        factory.create_f32(params)
    }
}

/// The set of known material models, by name.
#[derive(Clone, Default)]
pub struct MaterialRegistry {
    factories: BTreeMap<String, Arc<dyn MaterialFactory>>,
}

impl MaterialRegistry {
    /// An empty registry (see `deform_materials::registry()` for the built-ins).
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a model. A name already taken is an error (a plugin cannot shadow a
    /// built-in silently).
    pub fn register(&mut self, factory: Arc<dyn MaterialFactory>) -> Result<(), MaterialError> {
        let name = factory.info().name.clone();
        if let Some(existing) = self.factories.get(&name) {
            return Err(MaterialError::Conflict {
                model: name,
                why: format!(
                    "a model of this name is already registered ({})",
                    existing.info().origin
                ),
            });
        }
        self.factories.insert(name, factory);
        Ok(())
    }

    /// Removes a model, returning its factory (used when a plugin loaded explicitly
    /// replaces the statically linked copy of the same plugin crate).
    pub fn remove(&mut self, name: &str) -> Option<Arc<dyn MaterialFactory>> {
        self.factories.remove(name)
    }

    /// The factory of a model.
    pub fn get(&self, name: &str) -> Result<&Arc<dyn MaterialFactory>, MaterialError> {
        self.factories
            .get(name)
            .ok_or_else(|| MaterialError::UnknownModel {
                name: name.into(),
                known: self.names().collect::<Vec<_>>().join(", "),
            })
    }

    /// Registered names, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.factories.keys().map(String::as_str)
    }

    /// Descriptions of all models, sorted by name.
    pub fn infos(&self) -> impl Iterator<Item = &MaterialInfo> {
        self.factories.values().map(|f| f.info())
    }

    /// Creates a law of model `name` in precision `T`.
    pub fn create<T: FactoryScalar>(
        &self,
        name: &str,
        params: Params,
    ) -> Result<Arc<dyn Material<T>>, MaterialError> {
        T::create(self.get(name)?.as_ref(), params)
    }
}

impl std::fmt::Debug for MaterialRegistry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.names()).finish()
    }
}
