//! The plugin host: material laws loaded at run time from files the user names.
//!
//! * [`host`]: the loader (libloading) of libraries built against
//!   `deform_core::plugin` (the ABI and the export macro live there, so a plugin crate
//!   compiles deform-core alone), and [`PluginMaterial`], the safe wrapper that
//!   implements `Material<f64>` (and `Material<f32>` through
//!   `deform_core::material::ViaF64`) with one FFI call per batch, checks
//!   every result for NaN/∞ and names the plugin file in errors. [`LoadPlugins`] adds
//!   `load_plugin` and `resolve` (search on `DEFORM_PLUGIN_PATH`) to the registry.
//! * [`umat`]: the Abaqus UMAT bridge (`model = "umat"`): an existing Fortran user
//!   material routine used as a law.

pub mod host;
pub mod umat;

pub use host::{
    find_plugin, plugin_file_name, plugin_search_path, LoadPlugins, PluginFactory, PluginLibrary,
    PluginMaterial, PLUGIN_PATH_VAR,
};
