//! The plugin side: the [`MaterialPlugin`] trait a law's crate implements, the
//! generated C shims, and the [`export_material_plugin!`](crate::export_material_plugin)
//! macro.
//!
//! A plugin crate (crate-type `["rlib", "cdylib"]`) implements [`MaterialPlugin`] for a
//! marker type and invokes the macro once. The macro emits
//! * `pub fn factory() -> Arc<dyn MaterialFactory>`: the law linked statically (the
//!   rlib), for `deform_materials::registry()`;
//! * when the crate's `dynamic` feature is on, the C entry point
//!   `deform_material_plugin_v1`, so the cdylib can be loaded at run time. It is behind a
//!   feature because a `#[no_mangle]` symbol defined by two rlibs linked into one binary
//!   is a duplicate-symbol link error: the statically linked copies must not define it.

use std::any::Any;
use std::ffi::c_void;
use std::marker::PhantomData;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;

use super::abi::{
    DescriptorHeader, ErrorBuffer, ParamSpecAbi, PluginDescriptor, Status, StrRef, ABI_MINOR,
    ABI_VERSION, DESCRIPTOR_SIZE_V1_1,
};
use crate::material::{
    Material, MaterialError, MaterialFactory, MaterialInfo, ParamSpec, Params, PlasticState,
};
use crate::math::{Mat3, Real};

/// What a plugin crate implements: a description, a schema, and a constructor of its law
/// in any precision.
pub trait MaterialPlugin: 'static {
    /// The law, generic over the scalar.
    type Law<T: Real>: Material<T> + 'static;
    /// Name users type (`mooney-rivlin`); lowercase, digits and `-`.
    const NAME: &'static str;
    /// One-line summary.
    const SUMMARY: &'static str;
    /// Energy density formula in plain text.
    const ENERGY: &'static str;
    /// Literature source (paper, equation).
    const SOURCE: &'static str;
    /// Parameter schema (units, defaults, ranges). The host checks names and ranges
    /// against it before `create`; `create` validates again (and checks constraints
    /// between parameters).
    const PARAMS: &'static [ParamSpec];
    /// Builds the law from a parameter table (consume it with `take_spec`, end with
    /// `finish` so unknown keys are errors).
    fn create<T: Real>(params: Params) -> Result<Self::Law<T>, MaterialError>;

    /// WGSL source of the law's P(F) for the GPU solver (ABI 1.1 `gpu_wgsl`, contract in
    /// `docs/plugins.md`, "A GPU kernel"); empty (the default): no GPU kernel.
    const GPU_WGSL: &'static str = "";

    /// Registry description with the given origin.
    fn info(origin: &str) -> MaterialInfo {
        MaterialInfo {
            name: Self::NAME.into(),
            summary: Self::SUMMARY.into(),
            energy: Self::ENERGY.into(),
            source: Self::SOURCE.into(),
            params: Self::PARAMS.to_vec(),
            origin: origin.into(),
        }
    }

    /// Names of the schema's parameters (for `Params::finish`).
    fn accepted() -> Vec<&'static str> {
        Self::PARAMS.iter().map(|p| p.name).collect()
    }
}

/// Prefix of the `origin` of a statically linked plugin crate (`linked: crate NAME`).
pub const LINKED_ORIGIN: &str = "linked: crate ";

/// The statically linked factory of a plugin (what the macro's `factory()` returns).
pub struct StaticFactory<P> {
    info: MaterialInfo,
    _p: PhantomData<fn() -> P>,
}

impl<P: MaterialPlugin> StaticFactory<P> {
    /// A factory whose `origin` is `origin` (e.g. `linked: crate mooney-rivlin`).
    pub fn new(origin: &str) -> Self {
        Self {
            info: P::info(origin),
            _p: PhantomData,
        }
    }
}

impl<P: MaterialPlugin> MaterialFactory for StaticFactory<P> {
    fn info(&self) -> &MaterialInfo {
        &self.info
    }
    fn create_f64(&self, params: Params) -> Result<Arc<dyn Material<f64>>, MaterialError> {
        Ok(Arc::new(P::create::<f64>(params)?))
    }
    fn create_f32(&self, params: Params) -> Result<Arc<dyn Material<f32>>, MaterialError> {
        Ok(Arc::new(P::create::<f32>(params)?))
    }
    fn gpu_wgsl(&self) -> Option<&str> {
        (!P::GPU_WGSL.is_empty()).then_some(P::GPU_WGSL)
    }
}

fn panic_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-text panic payload)".to_string()
    }
}

/// Runs `body`, turning an `Err` into [`Status::FAILED`] and a panic into
/// [`Status::PANICKED`], with the message written to `err`.
fn guard(
    err: *mut ErrorBuffer,
    what: &str,
    body: impl FnOnce() -> Result<(), (Status, String)>,
) -> Status {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => Status::OK,
        Ok(Err((status, msg))) => {
            // SAFETY: `err` is null or the host's buffer (ABI contract).
            unsafe { ErrorBuffer::write(err, &msg) };
            status
        }
        Err(payload) => {
            let msg = format!("panicked in {what}: {}", panic_text(payload.as_ref()));
            // `format!` cannot unwind here in practice; guard the write anyway.
            let _ = catch_unwind(AssertUnwindSafe(|| {
                // SAFETY: as above.
                unsafe { ErrorBuffer::write(err, &msg) }
            }));
            Status::PANICKED
        }
    }
}

fn bad(msg: &str) -> (Status, String) {
    (Status::BAD_ARGUMENT, msg.to_string())
}

/// # Safety
/// `inst` is null or an instance made by [`create_shim::<P>`].
unsafe fn law<'a, P: MaterialPlugin>(
    inst: *const c_void,
) -> Result<&'a P::Law<f64>, (Status, String)> {
    // SAFETY: by the caller's contract.
    unsafe { (inst as *const P::Law<f64>).as_ref() }.ok_or_else(|| bad("null instance"))
}

/// # Safety
/// `p` is null (then `n` must be 0) or points to `9 n` readable f64.
unsafe fn mats<'a>(p: *const f64, n: usize) -> Result<&'a [Mat3<f64>], (Status, String)> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(bad("null matrix pointer"));
    }
    // SAFETY: Mat3<f64> is 9 column-major f64 (checked in abi.rs); caller's contract.
    Ok(unsafe { std::slice::from_raw_parts(p as *const Mat3<f64>, n) })
}

/// # Safety
/// As [`mats`], writable.
unsafe fn mats_mut<'a>(p: *mut f64, n: usize) -> Result<&'a mut [Mat3<f64>], (Status, String)> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(bad("null output pointer"));
    }
    // SAFETY: as in `mats`.
    Ok(unsafe { std::slice::from_raw_parts_mut(p as *mut Mat3<f64>, n) })
}

/// Shim: `create`.
///
/// # Safety
/// ABI contract of [`super::abi::CreateFn`].
pub unsafe extern "C" fn create_shim<P: MaterialPlugin>(
    names: *const StrRef,
    values: *const f64,
    n: usize,
    out: *mut *mut c_void,
    err: *mut ErrorBuffer,
) -> Status {
    guard(err, "create", || {
        if out.is_null() || (n > 0 && (names.is_null() || values.is_null())) {
            return Err(bad("null pointer passed to create"));
        }
        let mut params = Params::new();
        for i in 0..n {
            // SAFETY: `names` and `values` have `n` entries (ABI contract).
            let (name, value) = unsafe { (*names.add(i), *values.add(i)) };
            // SAFETY: the host's strings live for the call.
            let name = unsafe { name.to_str(4096) }.map_err(|e| bad(&e))?;
            params.insert(name, value);
        }
        let law = P::create::<f64>(params).map_err(|e| (Status::INVALID_PARAMS, e.to_string()))?;
        // SAFETY: `out` checked non-null.
        unsafe { *out = Box::into_raw(Box::new(law)) as *mut c_void };
        Ok(())
    })
}

/// Shim: `destroy`.
///
/// # Safety
/// `inst` is null or made by [`create_shim::<P>`] and not destroyed yet.
pub unsafe extern "C" fn destroy_shim<P: MaterialPlugin>(inst: *mut c_void) {
    if inst.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: made by Box::into_raw in create_shim, destroyed once (ABI contract).
        drop(unsafe { Box::from_raw(inst as *mut P::Law<f64>) });
    }));
}

/// Shim: Ψ batch.
///
/// # Safety
/// ABI contract of [`super::abi::EnergyBatchFn`].
pub unsafe extern "C" fn energy_shim<P: MaterialPlugin>(
    inst: *const c_void,
    f: *const f64,
    n: usize,
    out: *mut f64,
    err: *mut ErrorBuffer,
) -> Status {
    guard(err, "energy_density", || {
        // SAFETY: ABI contract (see the helpers).
        let (law, f) = unsafe { (law::<P>(inst)?, mats(f, n)?) };
        if n == 0 {
            return Ok(());
        }
        if out.is_null() {
            return Err(bad("null output pointer"));
        }
        // SAFETY: `out` has `n` writable f64.
        let out = unsafe { std::slice::from_raw_parts_mut(out, n) };
        law.energy_density_batch(f, out);
        Ok(())
    })
}

/// Shim: P batch.
///
/// # Safety
/// ABI contract of [`super::abi::StressBatchFn`].
pub unsafe extern "C" fn first_piola_shim<P: MaterialPlugin>(
    inst: *const c_void,
    f: *const f64,
    n: usize,
    out: *mut f64,
    err: *mut ErrorBuffer,
) -> Status {
    guard(err, "first_piola", || {
        // SAFETY: ABI contract.
        let (law, f, out) = unsafe { (law::<P>(inst)?, mats(f, n)?, mats_mut(out, n)?) };
        law.first_piola_batch(f, out);
        Ok(())
    })
}

/// Shim: dP batch.
///
/// # Safety
/// ABI contract of [`super::abi::DifferentialBatchFn`].
pub unsafe extern "C" fn differential_shim<P: MaterialPlugin>(
    inst: *const c_void,
    f: *const f64,
    df: *const f64,
    n: usize,
    out: *mut f64,
    err: *mut ErrorBuffer,
) -> Status {
    guard(err, "first_piola_differential", || {
        // SAFETY: ABI contract.
        let (law, f, df, out) = unsafe {
            (
                law::<P>(inst)?,
                mats(f, n)?,
                mats(df, n)?,
                mats_mut(out, n)?,
            )
        };
        law.first_piola_differential_batch(f, df, out);
        Ok(())
    })
}

/// Shim: P-wave modulus.
///
/// # Safety
/// ABI contract of [`super::abi::ScalarFn`].
pub unsafe extern "C" fn p_wave_modulus_shim<P: MaterialPlugin>(
    inst: *const c_void,
    out: *mut f64,
    err: *mut ErrorBuffer,
) -> Status {
    guard(err, "p_wave_modulus", || {
        // SAFETY: ABI contract.
        let law = unsafe { law::<P>(inst)? };
        let out = unsafe { out.as_mut() }.ok_or_else(|| bad("null output pointer"))?;
        *out = law.p_wave_modulus();
        Ok(())
    })
}

/// Shim: stress bound (+∞ when the law has none).
///
/// # Safety
/// ABI contract of [`super::abi::ScalarFn`].
pub unsafe extern "C" fn stress_bound_shim<P: MaterialPlugin>(
    inst: *const c_void,
    out: *mut f64,
    err: *mut ErrorBuffer,
) -> Status {
    guard(err, "stress_bound", || {
        // SAFETY: ABI contract.
        let law = unsafe { law::<P>(inst)? };
        let out = unsafe { out.as_mut() }.ok_or_else(|| bad("null output pointer"))?;
        *out = law.stress_bound().unwrap_or(f64::INFINITY);
        Ok(())
    })
}

/// Shim: invertible flag.
///
/// # Safety
/// ABI contract of [`super::abi::FlagFn`].
pub unsafe extern "C" fn invertible_shim<P: MaterialPlugin>(
    inst: *const c_void,
    out: *mut u8,
    err: *mut ErrorBuffer,
) -> Status {
    guard(err, "invertible", || {
        // SAFETY: ABI contract.
        let law = unsafe { law::<P>(inst)? };
        let out = unsafe { out.as_mut() }.ok_or_else(|| bad("null output pointer"))?;
        *out = law.invertible() as u8;
        Ok(())
    })
}

/// Shim: plasticity flag.
///
/// # Safety
/// ABI contract of [`super::abi::FlagFn`].
pub unsafe extern "C" fn has_plasticity_shim<P: MaterialPlugin>(
    inst: *const c_void,
    out: *mut u8,
    err: *mut ErrorBuffer,
) -> Status {
    guard(err, "has_plasticity", || {
        // SAFETY: ABI contract.
        let law = unsafe { law::<P>(inst)? };
        let out = unsafe { out.as_mut() }.ok_or_else(|| bad("null output pointer"))?;
        *out = law.has_plasticity() as u8;
        Ok(())
    })
}

/// Shim: plastic return batch.
///
/// # Safety
/// ABI contract of [`super::abi::PlasticReturnBatchFn`].
pub unsafe extern "C" fn plastic_return_shim<P: MaterialPlugin>(
    inst: *const c_void,
    fe: *mut f64,
    state: *mut PlasticState<f64>,
    n: usize,
    flowed: *mut usize,
    err: *mut ErrorBuffer,
) -> Status {
    guard(err, "plastic_return", || {
        // SAFETY: ABI contract.
        let (law, fe) = unsafe { (law::<P>(inst)?, mats_mut(fe, n)?) };
        let flowed = unsafe { flowed.as_mut() }.ok_or_else(|| bad("null output pointer"))?;
        if n == 0 {
            *flowed = 0;
            return Ok(());
        }
        if state.is_null() {
            return Err(bad("null state pointer"));
        }
        // SAFETY: `state` has `n` entries (ABI contract); PlasticState is repr(C).
        let state = unsafe { std::slice::from_raw_parts_mut(state, n) };
        *flowed = law.plastic_return_batch(fe, state);
        Ok(())
    })
}

/// The descriptor of plugin `P` with the schema it points to; owns the schema array.
pub struct OwnedDescriptor {
    descriptor: PluginDescriptor,
    _params: Box<[ParamSpecAbi]>,
}

impl OwnedDescriptor {
    /// The descriptor (its `params` point into this value's own storage).
    pub fn get(&self) -> &PluginDescriptor {
        &self.descriptor
    }

    /// Mutable access, for test fixtures that need a deliberately wrong descriptor.
    pub fn get_mut(&mut self) -> &mut PluginDescriptor {
        &mut self.descriptor
    }
}

/// Builds the ABI 1.1 descriptor of `P` (what the macro's entry point returns, built once
/// and kept in a `static`).
pub fn descriptor<P: MaterialPlugin>() -> OwnedDescriptor {
    let params: Box<[ParamSpecAbi]> = P::PARAMS
        .iter()
        .map(|s| ParamSpecAbi {
            default: s.default.unwrap_or(f64::NAN),
            min: s.min,
            max: s.max,
            name: StrRef::new(s.name),
            unit: StrRef::new(s.unit),
            doc: StrRef::new(s.doc),
            has_default: s.default.is_some() as u8,
            min_inclusive: s.min_inclusive as u8,
            max_inclusive: s.max_inclusive as u8,
        })
        .collect();
    let descriptor = PluginDescriptor {
        header: DescriptorHeader {
            abi_version: ABI_VERSION,
            abi_minor: ABI_MINOR,
            size: DESCRIPTOR_SIZE_V1_1,
        },
        name: StrRef::new(P::NAME),
        summary: StrRef::new(P::SUMMARY),
        energy: StrRef::new(P::ENERGY),
        source: StrRef::new(P::SOURCE),
        params: params.as_ptr(),
        n_params: params.len(),
        create: Some(create_shim::<P>),
        destroy: Some(destroy_shim::<P>),
        energy_density: Some(energy_shim::<P>),
        first_piola: Some(first_piola_shim::<P>),
        first_piola_differential: Some(differential_shim::<P>),
        p_wave_modulus: Some(p_wave_modulus_shim::<P>),
        invertible: Some(invertible_shim::<P>),
        stress_bound: Some(stress_bound_shim::<P>),
        has_plasticity: Some(has_plasticity_shim::<P>),
        plastic_return: Some(plastic_return_shim::<P>),
        gpu_wgsl: StrRef::new(P::GPU_WGSL),
    };
    OwnedDescriptor {
        descriptor,
        _params: params,
    }
}

// SAFETY: the descriptor points only into its own boxed schema and 'static strings.
unsafe impl Send for OwnedDescriptor {}
// SAFETY: read-only after construction.
unsafe impl Sync for OwnedDescriptor {}

/// Body of the generated entry point: builds the descriptor once (in the caller's
/// `static`) and returns a pointer to it, or null if building it panicked.
pub fn entry<P: MaterialPlugin>(
    cell: &'static std::sync::OnceLock<OwnedDescriptor>,
) -> *const PluginDescriptor {
    catch_unwind(|| cell.get_or_init(descriptor::<P>).get() as *const PluginDescriptor)
        .unwrap_or(std::ptr::null())
}

/// Exports a [`MaterialPlugin`](crate::plugin::MaterialPlugin) implementation: invoke once
/// at the root of the plugin crate.
///
/// Emits `pub fn factory() -> Arc<dyn MaterialFactory>` (static linking) and, when the
/// invoking crate's feature `dynamic` is enabled, the C entry point
/// `deform_material_plugin_v1` for loading the cdylib at run time. The plugin crate
/// must therefore declare `[features] dynamic = []` and is built for loading with
/// `cargo build --release -p <crate> --features dynamic`.
#[macro_export]
macro_rules! export_material_plugin {
    ($plugin:ty) => {
        /// The law linked statically: register it with `MaterialRegistry::register`.
        pub fn factory() -> ::std::sync::Arc<dyn $crate::material::MaterialFactory> {
            ::std::sync::Arc::new($crate::plugin::StaticFactory::<$plugin>::new(concat!(
                "linked: crate ",
                env!("CARGO_PKG_NAME")
            )))
        }

        /// The plugin's C entry point (ABI 1): returns its descriptor.
        #[cfg(feature = "dynamic")]
        #[unsafe(no_mangle)]
        pub extern "C" fn deform_material_plugin_v1() -> *const $crate::plugin::abi::PluginDescriptor {
            static DESCRIPTOR: ::std::sync::OnceLock<$crate::plugin::OwnedDescriptor> = ::std::sync::OnceLock::new();
            $crate::plugin::entry::<$plugin>(&DESCRIPTOR)
        }
    };
}
