//! Material plugins: constitutive laws in their own crates, linked statically or loaded
//! at run time through a versioned C ABI.
//!
//! * [`abi`]: the `#[repr(C)]` descriptor behind the symbol `deform_material_plugin_v1`,
//!   status codes, error buffers. Plain C: pointer + length slices of `f64`, no Rust
//!   types across.
//! * [`export`]: the plugin side, the [`MaterialPlugin`] trait and the
//!   [`export_material_plugin!`](crate::export_material_plugin) macro that generates the
//!   panic-catching C shims.
//!
//! The host side (loading a library with libloading, the safe `PluginMaterial` wrapper,
//! the Abaqus UMAT bridge) is `deform_scene::plugin`: a plugin crate compiles this crate
//! alone.
//!
//! A new law in ~30 lines (a complete plugin crate's `src/lib.rs`; its `Cargo.toml` has
//! `crate-type = ["rlib", "cdylib"]`, depends on `deform-core` and declares
//! `[features] dynamic = []`):
//!
//! ```
//! use deform_core::material::{isotropic, MaterialError, ParamSpec, Params};
//! use deform_core::math::{Mat3, Real, Vec3};
//! use deform_core::plugin::MaterialPlugin;
//! use deform_core::Material;
//!
//! /// Ψ = μ Σ (σ_i − 1)² + λ/2 (J − 1)², in principal stretches.
//! pub struct Corot<T> { mu: T, lambda: T }
//!
//! impl<T: Real> isotropic::PrincipalEnergy<T> for Corot<T> {
//!     fn psi(&self, s: &Vec3<T>) -> T {
//!         let j1 = s.product() - T::one();
//!         self.mu * (s - Vec3::repeat(T::one())).norm_squared() + T::lit(0.5) * self.lambda * j1 * j1
//!     }
//!     fn dpsi(&self, s: &Vec3<T>) -> Vec3<T> {
//!         let c = Vec3::new(s[1] * s[2], s[0] * s[2], s[0] * s[1]);
//!         (s - Vec3::repeat(T::one())) * (T::lit(2.0) * self.mu) + c * (self.lambda * (s.product() - T::one()))
//!     }
//!     fn d2psi(&self, s: &Vec3<T>) -> Mat3<T> {
//!         let c = Vec3::new(s[1] * s[2], s[0] * s[2], s[0] * s[1]);
//!         let j1 = s.product() - T::one();
//!         Mat3::from_fn(|a, b| self.lambda * c[a] * c[b]
//!             + if a == b { T::lit(2.0) * self.mu } else { self.lambda * j1 * s[3 - a - b] })
//!     }
//! }
//!
//! impl<T: Real> Material<T> for Corot<T> {
//!     fn energy_density(&self, f: &Mat3<T>) -> T { isotropic::energy_density(self, f) }
//!     fn first_piola(&self, f: &Mat3<T>) -> Mat3<T> { isotropic::first_piola(self, f) }
//!     fn first_piola_differential(&self, f: &Mat3<T>, df: &Mat3<T>) -> Mat3<T> {
//!         isotropic::first_piola_differential(self, f, df)
//!     }
//!     fn p_wave_modulus(&self) -> T { self.lambda + T::lit(2.0) * self.mu }
//!     fn invertible(&self) -> bool { true }
//! }
//!
//! pub struct Plugin;
//! impl MaterialPlugin for Plugin {
//!     type Law<T: Real> = Corot<T>;
//!     const NAME: &'static str = "my-corotated";
//!     const SUMMARY: &'static str = "fixed corotated, as a plugin";
//!     const ENERGY: &'static str = "μ Σ (σ_i − 1)² + λ/2 (J − 1)²";
//!     const SOURCE: &'static str = "Stomakhin et al. 2012, eq. 2";
//!     const PARAMS: &'static [ParamSpec] = &[
//!         ParamSpec::positive("mu", "Pa", "shear modulus μ"),
//!         ParamSpec::positive("lambda", "Pa", "first Lamé parameter λ"),
//!     ];
//!     fn create<T: Real>(mut p: Params) -> Result<Corot<T>, MaterialError> {
//!         let mu = p.take_spec(Self::NAME, &Self::PARAMS[0])?;
//!         let lambda = p.take_spec(Self::NAME, &Self::PARAMS[1])?;
//!         p.finish(Self::NAME, &Self::accepted())?;
//!         Ok(Corot { mu: T::lit(mu), lambda: T::lit(lambda) })
//!     }
//! }
//!
//! // In the plugin crate (which declares the `dynamic` feature):
//! // deform_core::export_material_plugin!(Plugin);
//! # let law = Plugin::create::<f64>(Params::new().with("mu", 1.0).with("lambda", 2.0)).unwrap();
//! # assert_eq!(law.p_wave_modulus(), 4.0);
//! ```

pub mod abi;
pub mod export;

pub use export::{descriptor, entry, MaterialPlugin, OwnedDescriptor, StaticFactory};
