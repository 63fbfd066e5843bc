//! The host side: loading a plugin library, checking its descriptor, and the safe
//! wrapper [`PluginMaterial`] that implements [`Material`] like any built-in law.
//!
//! Lifetimes: a [`PluginLibrary`] owns the `libloading::Library`; every factory and every
//! instance holds an `Arc` to it, so the code stays mapped as long as anything from it
//! is alive. The schema's strings are copied once at load into interned, leaked
//! (`'static`) storage kept for the life of the process (the registry's
//! [`ParamSpec`] has `&'static str` fields); loading the same plugin again reuses them.

use std::collections::HashSet;
use std::ffi::c_void;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use deform_core::material::{
    Material, MaterialError, MaterialFactory, MaterialInfo, MaterialRegistry, ParamSpec,
    ParamValue, Params, PlasticState, ViaF64,
};
use deform_core::math::{Mat3, Mat9, Real};
use deform_core::plugin::abi::{
    DescriptorHeader, EntryFn, ErrorBuffer, ParamSpecAbi, PluginDescriptor, Status, StrRef,
    ABI_MINOR, ABI_VERSION, DESCRIPTOR_SIZE_V1_0, DESCRIPTOR_SIZE_V1_1, ENTRY_SYMBOL,
};

/// Environment variable listing directories (colon separated) searched for plugins of
/// model names that are not registered.
pub const PLUGIN_PATH_VAR: &str = "DEFORM_PLUGIN_PATH";

/// Capacity of the error buffer handed to plugins, bytes.
const ERROR_CAPACITY: usize = 1024;

/// Longest string accepted from a descriptor, bytes.
const MAX_STR: usize = 64 * 1024;
/// Longest WGSL source a plugin may ship, bytes.
const MAX_WGSL: usize = 1024 * 1024;

fn intern(s: &str) -> &'static str {
    static POOL: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let mut pool = POOL
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if let Some(&k) = pool.get(s) {
        return k;
    }
    let leaked: &'static str = Box::leak(s.to_owned().into_boxed_str());
    pool.insert(leaked);
    leaked
}

/// A loaded plugin library with its checked, copied description.
pub struct PluginLibrary {
    path: String,
    info: MaterialInfo,
    desc: PluginDescriptor,
    /// ABI 1.1 `gpu_wgsl`, copied (none for a 1.0 plugin or an empty string).
    gpu_wgsl: Option<String>,
    // Last: dropped after everything that could point into it.
    _lib: libloading::Library,
}

impl std::fmt::Debug for PluginLibrary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PluginLibrary")
            .field("path", &self.path)
            .field("model", &self.info.name)
            .finish()
    }
}

struct Err2 {
    plugin: String,
}

impl Err2 {
    fn e(&self, why: impl Into<String>) -> MaterialError {
        MaterialError::Plugin {
            plugin: self.plugin.clone(),
            why: why.into(),
        }
    }
}

/// Host-owned error buffer.
struct ErrBuf {
    bytes: [u8; ERROR_CAPACITY],
    buf: ErrorBuffer,
}

impl ErrBuf {
    fn new() -> Box<Self> {
        let mut b = Box::new(Self {
            bytes: [0; ERROR_CAPACITY],
            buf: ErrorBuffer {
                ptr: std::ptr::null_mut(),
                capacity: ERROR_CAPACITY,
                len: 0,
            },
        });
        b.buf.ptr = b.bytes.as_mut_ptr();
        b
    }
    /// The buffer for the next call: its data pointer re-derived from the bytes now
    /// (a pointer taken once and kept across later `&mut` borrows of the bytes would
    /// not be valid for the plugin's writes), its length reset.
    fn ptr(&mut self) -> *mut ErrorBuffer {
        self.buf.ptr = self.bytes.as_mut_ptr();
        self.buf.capacity = ERROR_CAPACITY;
        self.buf.len = 0;
        &mut self.buf
    }
    fn message(&self) -> String {
        let n = self.buf.len.min(ERROR_CAPACITY);
        let s = String::from_utf8_lossy(&self.bytes[..n]).into_owned();
        if s.is_empty() {
            "(no message)".into()
        } else {
            s
        }
    }
}

fn status_text(s: Status) -> &'static str {
    match s {
        Status::INVALID_PARAMS => "invalid parameters",
        Status::FAILED => "failed",
        Status::PANICKED => "the law panicked",
        Status::BAD_ARGUMENT => "bad argument",
        _ => "unknown status code",
    }
}

impl PluginLibrary {
    /// Loads the library at `path`, finds [`ENTRY_SYMBOL`], checks the descriptor's ABI
    /// version and size and its required entry points, and copies its description.
    pub fn load(path: impl AsRef<Path>) -> Result<Arc<Self>, MaterialError> {
        let path = path.as_ref();
        let ctx = Err2 {
            plugin: path.display().to_string(),
        };
        if !path.exists() {
            return Err(ctx.e("no such file"));
        }
        // The file the user named, never a search: `dlopen` looks a name without a `/`
        // (a bare `libfoo.so`, as a scene in the current directory gives) up on the
        // library path, where a library of the same name would be loaded instead.
        let absolute = std::path::absolute(path)
            .map_err(|e| ctx.e(format!("cannot make the path absolute: {e}")))?;
        // SAFETY: loading a library runs its initialisers; a deform plugin is trusted
        // code the user asked for (documented in docs/plugins.md).
        let lib = unsafe { libloading::Library::new(&absolute) }
            .map_err(|e| ctx.e(format!("cannot load as a shared library: {e}")))?;
        let symbol = format!("{ENTRY_SYMBOL}\0");
        // SAFETY: the symbol, if present, has the documented type (that is what the
        // versioned name promises).
        let entry: Result<libloading::Symbol<EntryFn>, _> = unsafe { lib.get(symbol.as_bytes()) };
        let entry = match entry {
            Ok(f) => *f,
            Err(_) => {
                let other = (0..10u32).filter(|&v| v != ABI_VERSION).find(|v| {
                    let s = format!("deform_material_plugin_v{v}\0");
                    // SAFETY: only probing for presence; the pointer is not used.
                    unsafe { lib.get::<*const c_void>(s.as_bytes()) }.is_ok()
                });
                return Err(ctx.e(match other {
                    Some(v) => format!(
                        "built for plugin ABI {v} (exports `deform_material_plugin_v{v}`), this deform loads ABI {ABI_VERSION}: rebuild the plugin against this deform-core"
                    ),
                    None => format!(
                        "not a deform material plugin: no symbol `{ENTRY_SYMBOL}` (was it built with `--features dynamic`?)"
                    ),
                }));
            }
        };
        // SAFETY: calling the entry point of ABI 1; it must not unwind (the macro's
        // entry catches panics).
        let ptr = unsafe { entry() };
        if ptr.is_null() {
            return Err(ctx.e(format!("`{ENTRY_SYMBOL}` returned a null descriptor")));
        }
        // SAFETY: every version's descriptor starts with the header. Read unaligned: the
        // plugin's static need not have this build's alignment.
        let header: DescriptorHeader =
            unsafe { std::ptr::read_unaligned(ptr as *const DescriptorHeader) };
        if header.abi_version != ABI_VERSION {
            return Err(ctx.e(format!(
                "descriptor declares ABI version {}.{}, this deform loads ABI {ABI_VERSION} (up to {ABI_VERSION}.{ABI_MINOR})",
                header.abi_version, header.abi_minor
            )));
        }
        if header.size < DESCRIPTOR_SIZE_V1_0
            || (header.abi_minor == 0 && header.size != DESCRIPTOR_SIZE_V1_0)
            || (header.abi_minor >= 1 && header.size < DESCRIPTOR_SIZE_V1_1)
        {
            return Err(ctx.e(format!(
                "descriptor size {} bytes does not match ABI {}.{} ({} bytes for 1.0, at least {} for 1.1; later minors only append)",
                header.size, header.abi_version, header.abi_minor, DESCRIPTOR_SIZE_V1_0, DESCRIPTOR_SIZE_V1_1
            )));
        }
        // The prefix the plugin has (1.0: up to `plastic_return`), over a zeroed table:
        // the fields of later minors stay empty (null pointers, empty strings).
        // SAFETY: every field of the descriptor is valid all-zero (integers, raw
        // pointers, nullable function pointers, `StrRef`s of length 0).
        let mut desc: PluginDescriptor = unsafe { std::mem::zeroed() };
        let known = if header.abi_minor == 0 {
            DESCRIPTOR_SIZE_V1_0
        } else {
            DESCRIPTOR_SIZE_V1_1
        };
        // SAFETY: the plugin's descriptor has `header.size` ≥ `known` readable bytes (checked
        // above); the destination is a local of `DESCRIPTOR_SIZE_V1_1` ≥ `known` bytes.
        unsafe {
            std::ptr::copy_nonoverlapping(
                ptr as *const u8,
                &mut desc as *mut PluginDescriptor as *mut u8,
                known,
            )
        };
        let info = Self::read_info(&ctx, &desc)?;
        // SAFETY: descriptor strings live as long as the library (ABI contract).
        let gpu_wgsl = unsafe { desc.gpu_wgsl.to_str(MAX_WGSL) }
            .map_err(|e| ctx.e(format!("descriptor field `gpu_wgsl`: {e}")))?;
        let gpu_wgsl = (!gpu_wgsl.is_empty()).then(|| gpu_wgsl.to_owned());
        let required = [
            ("create", desc.create.is_some()),
            ("destroy", desc.destroy.is_some()),
            ("energy_density", desc.energy_density.is_some()),
            ("first_piola", desc.first_piola.is_some()),
            (
                "first_piola_differential",
                desc.first_piola_differential.is_some(),
            ),
            ("p_wave_modulus", desc.p_wave_modulus.is_some()),
            ("invertible", desc.invertible.is_some()),
        ];
        if let Some((name, _)) = required.iter().find(|(_, ok)| !ok) {
            return Err(ctx.e(format!(
                "descriptor of `{}` lacks the required entry point `{name}`",
                info.name
            )));
        }
        Ok(Arc::new(Self {
            path: ctx.plugin,
            info,
            desc,
            gpu_wgsl,
            _lib: lib,
        }))
    }

    fn read_info(ctx: &Err2, d: &PluginDescriptor) -> Result<MaterialInfo, MaterialError> {
        let s = |r: StrRef, what: &str| -> Result<String, MaterialError> {
            // SAFETY: descriptor strings live as long as the library (ABI contract).
            unsafe { r.to_str(MAX_STR) }
                .map(str::to_owned)
                .map_err(|e| ctx.e(format!("descriptor field `{what}`: {e}")))
        };
        let name = s(d.name, "name")?;
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_')
        {
            return Err(ctx.e(format!(
                "model name `{name}` must be non-empty lowercase letters, digits, `-` or `_`"
            )));
        }
        if d.n_params > 1024 || (d.n_params > 0 && d.params.is_null()) {
            return Err(ctx.e(format!(
                "descriptor of `{name}` has an invalid parameter schema"
            )));
        }
        let mut params = Vec::with_capacity(d.n_params);
        for i in 0..d.n_params {
            // SAFETY: `params` has `n_params` entries (ABI contract).
            let p: ParamSpecAbi = unsafe { d.params.add(i).read_unaligned() };
            let pname = s(p.name, "params.name")?;
            if pname.is_empty() || p.min.is_nan() || p.max.is_nan() || p.min > p.max {
                return Err(ctx.e(format!(
                    "descriptor of `{name}`: parameter #{i} `{pname}` has an invalid name or range"
                )));
            }
            let spec = ParamSpec {
                name: intern(&pname),
                unit: intern(&s(p.unit, "params.unit")?),
                default: (p.has_default != 0).then_some(p.default),
                min: p.min,
                min_inclusive: p.min_inclusive != 0,
                max: p.max,
                max_inclusive: p.max_inclusive != 0,
                doc: intern(&s(p.doc, "params.doc")?),
            };
            // A default passes the check a user's value passes.
            if let Some(d) = spec.default {
                spec.check(d).map_err(|e| {
                    ctx.e(format!(
                        "descriptor of `{name}`: the default of parameter `{pname}` fails its own range: {e}"
                    ))
                })?;
            }
            params.push(spec);
        }
        Ok(MaterialInfo {
            summary: s(d.summary, "summary")?,
            energy: s(d.energy, "energy")?,
            source: s(d.source, "source")?,
            params,
            origin: ctx.plugin.clone(),
            name,
        })
    }

    /// The library's file path as given.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Description and schema (origin = the file path).
    pub fn info(&self) -> &MaterialInfo {
        &self.info
    }

    /// The law's WGSL for the GPU solver (ABI 1.1 `gpu_wgsl`), if the plugin ships one.
    pub fn gpu_wgsl(&self) -> Option<&str> {
        self.gpu_wgsl.as_deref()
    }

    fn err(&self, why: impl std::fmt::Display) -> MaterialError {
        MaterialError::Plugin {
            plugin: self.path.clone(),
            why: format!("material `{}`: {why}", self.info.name),
        }
    }

    /// The registry factory of this library.
    pub fn factory(self: &Arc<Self>) -> Arc<dyn MaterialFactory> {
        Arc::new(PluginFactory { lib: self.clone() })
    }
}

/// [`MaterialFactory`] of a loaded plugin: creates [`PluginMaterial`]s.
pub struct PluginFactory {
    lib: Arc<PluginLibrary>,
}

impl MaterialFactory for PluginFactory {
    fn info(&self) -> &MaterialInfo {
        &self.lib.info
    }
    fn create_f64(&self, params: Params) -> Result<Arc<dyn Material<f64>>, MaterialError> {
        Ok(Arc::new(PluginMaterial::new(&self.lib, params)?))
    }
    fn create_f32(&self, params: Params) -> Result<Arc<dyn Material<f32>>, MaterialError> {
        Ok(Arc::new(ViaF64(PluginMaterial::new(&self.lib, params)?)))
    }
    fn gpu_wgsl(&self) -> Option<&str> {
        self.lib.gpu_wgsl()
    }
}

/// One instance of a plugin law, usable as `Material<f64>` (one FFI call per batch, no
/// copy) and, through `deform_core::material::ViaF64`, as `Material<f32>` (the batch
/// converted to `f64` in a per-thread scratch).
///
/// The trait's methods cannot return errors (hot kernels), so a failed call (the law
/// panicked, or returned NaN/∞ for a finite F in its domain) writes NaN to the outputs,
/// which the solver's non-finite guard catches, and keeps the first error for
/// [`Material::take_error`]. The `try_*` methods
/// return the error directly.
///
/// A non-finite result is a plugin failure when the input F is finite and either the
/// law is invertible or det F > 0 (a non-invertible law may return +∞ / NaN for J ≤ 0,
/// as the [`Material`] contract allows).
pub struct PluginMaterial {
    lib: Arc<PluginLibrary>,
    instance: *mut c_void,
    p_wave: f64,
    invertible: bool,
    stress_bound: Option<f64>,
    plastic: bool,
    error: Mutex<Option<MaterialError>>,
}

// SAFETY: ABI rule: an instance is immutable after `create` and its entry points may be
// called from several threads at once (the export macro requires `Material<f64>`, which
// is `Send + Sync`). The library stays loaded through `lib`.
unsafe impl Send for PluginMaterial {}
// SAFETY: as above.
unsafe impl Sync for PluginMaterial {}

impl std::fmt::Debug for PluginMaterial {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PluginMaterial")
            .field("plugin", &self.lib.path)
            .field("model", &self.lib.info.name)
            .finish()
    }
}

impl Drop for PluginMaterial {
    fn drop(&mut self) {
        if let Some(destroy) = self.lib.desc.destroy {
            // SAFETY: made by this library's `create`, destroyed once.
            unsafe { destroy(self.instance) };
        }
    }
}

impl PluginMaterial {
    /// Creates an instance from a parameter table: names and ranges are checked against
    /// the copied schema (defaults filled in), then the plugin's `create` validates.
    pub fn new(lib: &Arc<PluginLibrary>, params: Params) -> Result<Self, MaterialError> {
        let model = lib.info.name.as_str();
        let accepted: Vec<&str> = lib.info.params.iter().map(|p| p.name).collect();
        let mut names = Vec::new();
        let mut values = Vec::new();
        for (k, v) in params.iter() {
            let Some(spec) = lib.info.params.iter().find(|p| p.name == k) else {
                return Err(lib.err(MaterialError::UnknownParameter {
                    model: model.into(),
                    param: k.into(),
                    accepted: accepted.join(", "),
                }));
            };
            let x = match v {
                ParamValue::Number(x) => *x,
                ParamValue::Text(_) => {
                    return Err(lib.err(MaterialError::WrongType {
                        param: k.into(),
                        expected: "a number (plugin parameters are numbers)".into(),
                    }))
                }
            };
            spec.check(x).map_err(|e| lib.err(e))?;
            names.push(spec.name);
            values.push(x);
        }
        for spec in &lib.info.params {
            if !names.contains(&spec.name) {
                match spec.default {
                    Some(d) => {
                        names.push(spec.name);
                        values.push(d);
                    }
                    None => {
                        return Err(lib.err(MaterialError::MissingParameter {
                            model: model.into(),
                            what: format!("`{}`", spec.name),
                        }))
                    }
                }
            }
        }
        let refs: Vec<StrRef> = names.iter().map(|n| StrRef::new(n)).collect();
        let create = lib
            .desc
            .create
            .ok_or_else(|| lib.err("no create entry point"))?;
        let mut eb = ErrBuf::new();
        let mut instance: *mut c_void = std::ptr::null_mut();
        // SAFETY: arrays of `refs.len()` entries, live for the call; ABI contract.
        let st = unsafe {
            create(
                refs.as_ptr(),
                values.as_ptr(),
                refs.len(),
                &mut instance,
                eb.ptr(),
            )
        };
        if st != Status::OK {
            return Err(lib.err(format!("create: {}", eb.message())));
        }
        if instance.is_null() {
            return Err(lib.err("create returned a null instance"));
        }
        let mut m = Self {
            lib: lib.clone(),
            instance,
            p_wave: f64::NAN,
            invertible: false,
            stress_bound: None,
            plastic: false,
            error: Mutex::new(None),
        };
        // From here on, `m`'s Drop destroys the instance on error.
        m.p_wave = m.scalar("p_wave_modulus", lib.desc.p_wave_modulus)?;
        if !(m.p_wave.is_finite() && m.p_wave > 0.0) {
            return Err(lib.err(format!(
                "p_wave_modulus returned {} (expected a finite positive modulus)",
                m.p_wave
            )));
        }
        m.invertible = m.flag("invertible", lib.desc.invertible)?;
        if lib.desc.stress_bound.is_some() {
            let b = m.scalar("stress_bound", lib.desc.stress_bound)?;
            if b.is_nan() || b <= 0.0 {
                return Err(lib.err(format!(
                    "stress_bound returned {b} (expected > 0, or +inf for none)"
                )));
            }
            m.stress_bound = b.is_finite().then_some(b);
        }
        m.plastic = lib.desc.plastic_return.is_some()
            && lib.desc.has_plasticity.is_some()
            && m.flag("has_plasticity", lib.desc.has_plasticity)?;
        Ok(m)
    }

    fn scalar(
        &self,
        what: &str,
        f: deform_core::plugin::abi::ScalarFn,
    ) -> Result<f64, MaterialError> {
        let f = f.ok_or_else(|| self.lib.err(format!("no `{what}` entry point")))?;
        let mut eb = ErrBuf::new();
        let mut out = f64::NAN;
        // SAFETY: live instance, valid out pointer and buffer.
        let st = unsafe { f(self.instance, &mut out, eb.ptr()) };
        if st != Status::OK {
            return Err(self
                .lib
                .err(format!("{what}: {} ({})", eb.message(), status_text(st))));
        }
        Ok(out)
    }

    fn flag(&self, what: &str, f: deform_core::plugin::abi::FlagFn) -> Result<bool, MaterialError> {
        let f = f.ok_or_else(|| self.lib.err(format!("no `{what}` entry point")))?;
        let mut eb = ErrBuf::new();
        let mut out = 0u8;
        // SAFETY: live instance, valid out pointer and buffer.
        let st = unsafe { f(self.instance, &mut out, eb.ptr()) };
        if st != Status::OK {
            return Err(self
                .lib
                .err(format!("{what}: {} ({})", eb.message(), status_text(st))));
        }
        Ok(out != 0)
    }

    /// The plugin's file path.
    pub fn plugin_path(&self) -> &str {
        &self.lib.path
    }

    /// The model name.
    pub fn model(&self) -> &str {
        &self.lib.info.name
    }

    fn take_recorded(&self) -> Option<MaterialError> {
        self.error.lock().unwrap_or_else(|e| e.into_inner()).take()
    }

    fn record(&self, e: MaterialError) {
        let mut slot = self.error.lock().unwrap_or_else(|e| e.into_inner());
        if slot.is_none() {
            *slot = Some(e);
        }
    }

    fn call_failed(&self, what: &str, st: Status, eb: &ErrBuf) -> MaterialError {
        self.lib
            .err(format!("{what}: {} ({})", eb.message(), status_text(st)))
    }

    fn in_domain(&self, f: &Mat3<f64>) -> bool {
        f.iter().all(|x| x.is_finite()) && (self.invertible || f.determinant() > 0.0)
    }

    fn check_finite<'a>(
        &self,
        what: &str,
        f: &[Mat3<f64>],
        mut bad: impl FnMut(usize) -> bool + 'a,
    ) -> Result<(), MaterialError> {
        for (i, fi) in f.iter().enumerate() {
            if bad(i) && self.in_domain(fi) {
                return Err(self.lib.err(format!(
                    "{what} returned a non-finite value for particle {i} of a batch of {}, at finite F = {:?} (det F = {:e})",
                    f.len(),
                    fi.as_slice(),
                    fi.determinant()
                )));
            }
        }
        Ok(())
    }

    /// Ψ over a batch, checked: a failed call or a non-finite energy for a finite F in
    /// the domain is an error naming the plugin file and the material.
    pub fn try_energy_density_batch(
        &self,
        f: &[Mat3<f64>],
        out: &mut [f64],
    ) -> Result<(), MaterialError> {
        let n = f.len().min(out.len());
        let e = self
            .lib
            .desc
            .energy_density
            .ok_or_else(|| self.lib.err("no energy_density"))?;
        let mut eb = ErrBuf::new();
        // SAFETY: `n` matrices readable, `n` outputs writable; live instance.
        let st = unsafe {
            e(
                self.instance,
                f.as_ptr() as *const f64,
                n,
                out.as_mut_ptr(),
                eb.ptr(),
            )
        };
        if st != Status::OK {
            return Err(self.call_failed("energy_density", st, &eb));
        }
        // +∞ is allowed only out of the domain (handled by `in_domain`).
        self.check_finite("energy_density", &f[..n], |i| !out[i].is_finite())
    }

    /// P over a batch, checked (see [`Self::try_energy_density_batch`]).
    pub fn try_first_piola_batch(
        &self,
        f: &[Mat3<f64>],
        out: &mut [Mat3<f64>],
    ) -> Result<(), MaterialError> {
        let n = f.len().min(out.len());
        let p = self
            .lib
            .desc
            .first_piola
            .ok_or_else(|| self.lib.err("no first_piola"))?;
        let mut eb = ErrBuf::new();
        // SAFETY: as above; Mat3<f64> is 9 contiguous f64.
        let st = unsafe {
            p(
                self.instance,
                f.as_ptr() as *const f64,
                n,
                out.as_mut_ptr() as *mut f64,
                eb.ptr(),
            )
        };
        if st != Status::OK {
            return Err(self.call_failed("first_piola", st, &eb));
        }
        self.check_finite("first_piola", &f[..n], |i| {
            !out[i].iter().all(|x| x.is_finite())
        })
    }

    /// dP over a batch, checked (see [`Self::try_energy_density_batch`]).
    pub fn try_first_piola_differential_batch(
        &self,
        f: &[Mat3<f64>],
        df: &[Mat3<f64>],
        out: &mut [Mat3<f64>],
    ) -> Result<(), MaterialError> {
        let n = f.len().min(df.len()).min(out.len());
        let d = self
            .lib
            .desc
            .first_piola_differential
            .ok_or_else(|| self.lib.err("no first_piola_differential"))?;
        let mut eb = ErrBuf::new();
        // SAFETY: as above.
        let st = unsafe {
            d(
                self.instance,
                f.as_ptr() as *const f64,
                df.as_ptr() as *const f64,
                n,
                out.as_mut_ptr() as *mut f64,
                eb.ptr(),
            )
        };
        if st != Status::OK {
            return Err(self.call_failed("first_piola_differential", st, &eb));
        }
        self.check_finite("first_piola_differential", &f[..n], |i| {
            !(out[i].iter().all(|x| x.is_finite()) && df[i].iter().all(|x| x.is_finite()))
        })
    }

    /// Plastic return over a batch, in place, checked; returns how many flowed.
    pub fn try_plastic_return_batch(
        &self,
        fe: &mut [Mat3<f64>],
        state: &mut [PlasticState<f64>],
    ) -> Result<usize, MaterialError> {
        if !self.plastic {
            return Ok(0);
        }
        let n = fe.len().min(state.len());
        let r = self
            .lib
            .desc
            .plastic_return
            .ok_or_else(|| self.lib.err("no plastic_return"))?;
        let mut eb = ErrBuf::new();
        let mut flowed = 0usize;
        // SAFETY: as above; PlasticState<f64> is repr(C).
        let st = unsafe {
            r(
                self.instance,
                fe.as_mut_ptr() as *mut f64,
                state.as_mut_ptr(),
                n,
                &mut flowed,
                eb.ptr(),
            )
        };
        if st != Status::OK {
            return Err(self.call_failed("plastic_return", st, &eb));
        }
        for (i, (f, s)) in fe.iter().zip(state.iter()).enumerate().take(n) {
            if !(f.iter().all(|x| x.is_finite())
                && s.plastic_strain.is_finite()
                && s.volume_ratio.is_finite())
            {
                return Err(self.lib.err(format!(
                    "plastic_return produced a non-finite state for particle {i}"
                )));
            }
        }
        Ok(flowed.min(n))
    }
}

fn nan_mat<T: Real>() -> Mat3<T> {
    Mat3::from_element(T::lit(f64::NAN))
}

impl Material<f64> for PluginMaterial {
    fn energy_density(&self, f: &Mat3<f64>) -> f64 {
        let mut o = [0.0];
        self.energy_density_batch(std::slice::from_ref(f), &mut o);
        o[0]
    }
    fn first_piola(&self, f: &Mat3<f64>) -> Mat3<f64> {
        let mut o = [Mat3::zeros()];
        self.first_piola_batch(std::slice::from_ref(f), &mut o);
        o[0]
    }
    fn first_piola_differential(&self, f: &Mat3<f64>, df: &Mat3<f64>) -> Mat3<f64> {
        let mut o = [Mat3::zeros()];
        self.first_piola_differential_batch(
            std::slice::from_ref(f),
            std::slice::from_ref(df),
            &mut o,
        );
        o[0]
    }
    fn tangent(&self, f: &Mat3<f64>) -> Mat9<f64> {
        // One call for the nine directional derivatives.
        let fs = [*f; 9];
        let dfs: [Mat3<f64>; 9] = std::array::from_fn(|c| {
            let mut d = Mat3::zeros();
            d[(c % 3, c / 3)] = 1.0;
            d
        });
        let mut out = [Mat3::zeros(); 9];
        self.first_piola_differential_batch(&fs, &dfs, &mut out);
        Mat9::from_fn(|r, c| out[c][(r % 3, r / 3)])
    }
    fn p_wave_modulus(&self) -> f64 {
        self.p_wave
    }
    fn take_error(&self) -> Option<MaterialError> {
        self.take_recorded()
    }
    fn stress_bound(&self) -> Option<f64> {
        self.stress_bound
    }
    fn invertible(&self) -> bool {
        self.invertible
    }
    fn has_plasticity(&self) -> bool {
        self.plastic
    }
    fn plastic_return(
        &self,
        fe_trial: &Mat3<f64>,
        state: &PlasticState<f64>,
    ) -> Option<(Mat3<f64>, PlasticState<f64>)> {
        let mut f = [*fe_trial];
        let mut s = [*state];
        (self.plastic_return_batch(&mut f, &mut s) > 0).then_some((f[0], s[0]))
    }
    fn energy_density_batch(&self, f: &[Mat3<f64>], out: &mut [f64]) {
        if let Err(e) = self.try_energy_density_batch(f, out) {
            out.iter_mut().for_each(|o| *o = f64::NAN);
            self.record(e);
        }
    }
    fn first_piola_batch(&self, f: &[Mat3<f64>], out: &mut [Mat3<f64>]) {
        if let Err(e) = self.try_first_piola_batch(f, out) {
            out.iter_mut().for_each(|o| *o = nan_mat());
            self.record(e);
        }
    }
    fn first_piola_differential_batch(
        &self,
        f: &[Mat3<f64>],
        df: &[Mat3<f64>],
        out: &mut [Mat3<f64>],
    ) {
        if let Err(e) = self.try_first_piola_differential_batch(f, df, out) {
            out.iter_mut().for_each(|o| *o = nan_mat());
            self.record(e);
        }
    }
    fn plastic_return_batch(&self, fe: &mut [Mat3<f64>], state: &mut [PlasticState<f64>]) -> usize {
        match self.try_plastic_return_batch(fe, state) {
            Ok(n) => n,
            Err(e) => {
                fe.iter_mut().for_each(|o| *o = nan_mat());
                self.record(e);
                0
            }
        }
    }
}

/// Directories of [`PLUGIN_PATH_VAR`] (`DEFORM_PLUGIN_PATH`, colon separated; empty
/// entries ignored).
pub fn plugin_search_path() -> Vec<PathBuf> {
    std::env::var_os(PLUGIN_PATH_VAR)
        .map(|v| {
            std::env::split_paths(&v)
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        })
        .unwrap_or_default()
}

/// The file name a plugin of model `name` has: `lib` + name with `-` → `_` + `.so` on
/// Linux (`.dylib` on macOS, no `lib` and `.dll` on Windows), which is what Cargo
/// produces for a crate named like the model.
pub fn plugin_file_name(name: &str) -> String {
    format!(
        "{}{}{}",
        std::env::consts::DLL_PREFIX,
        name.replace('-', "_"),
        std::env::consts::DLL_SUFFIX
    )
}

/// The first `dir/plugin_file_name(name)` that exists.
pub fn find_plugin(name: &str, dirs: &[PathBuf]) -> Option<PathBuf> {
    let file = plugin_file_name(name);
    dirs.iter().map(|d| d.join(&file)).find(|p| p.is_file())
}

/// Plugin loading for the material registry (`deform_core::material::MaterialRegistry`
/// knows no files; this crate's host adds them).
pub trait LoadPlugins {
    /// Loads a plugin library and registers its model; returns the model name.
    ///
    /// Loading a file whose model is already registered from that same file is a no-op.
    /// A model registered by the statically linked copy of a plugin crate (origin
    /// `linked: crate …`) is replaced: the file the user names wins. A name taken by a
    /// built-in or by another loaded plugin is an error.
    fn load_plugin(&mut self, path: impl AsRef<Path>) -> Result<String, MaterialError>;

    /// The factory of model `name`: a registered one, else a plugin found on
    /// `DEFORM_PLUGIN_PATH` (loaded and registered). The error of an unknown name
    /// lists the known models and the directories searched.
    fn resolve(&mut self, name: &str) -> Result<Arc<dyn MaterialFactory>, MaterialError>;

    /// [`Self::resolve`] with an explicit list of directories instead of the environment.
    fn resolve_in(
        &mut self,
        name: &str,
        dirs: &[PathBuf],
    ) -> Result<Arc<dyn MaterialFactory>, MaterialError>;
}

impl LoadPlugins for MaterialRegistry {
    fn load_plugin(&mut self, path: impl AsRef<Path>) -> Result<String, MaterialError> {
        let lib = PluginLibrary::load(path)?;
        let name = lib.info().name.clone();
        if let Ok(existing) = self.get(&name) {
            let origin = &existing.info().origin;
            if origin == lib.path() {
                return Ok(name);
            }
            if origin.starts_with(deform_core::plugin::export::LINKED_ORIGIN) {
                self.remove(&name);
            }
        }
        self.register(lib.factory())
            .map_err(|e| MaterialError::Plugin {
                plugin: lib.path().into(),
                why: e.to_string(),
            })?;
        Ok(name)
    }

    fn resolve(&mut self, name: &str) -> Result<Arc<dyn MaterialFactory>, MaterialError> {
        self.resolve_in(name, &plugin_search_path())
    }

    fn resolve_in(
        &mut self,
        name: &str,
        dirs: &[PathBuf],
    ) -> Result<Arc<dyn MaterialFactory>, MaterialError> {
        if let Ok(f) = self.get(name) {
            return Ok(f.clone());
        }
        match find_plugin(name, dirs) {
            Some(path) => {
                let loaded = self.load_plugin(&path)?;
                if loaded != name {
                    return Err(MaterialError::Plugin {
                        plugin: path.display().to_string(),
                        why: format!("found for model `{name}` but it provides model `{loaded}`"),
                    });
                }
                Ok(self.get(name)?.clone())
            }
            None => {
                let mut known = self.names().collect::<Vec<_>>().join(", ");
                known.push_str(&format!(
                    "; no {} in {PLUGIN_PATH_VAR} ({})",
                    plugin_file_name(name),
                    if dirs.is_empty() {
                        "unset".to_string()
                    } else {
                        dirs.iter()
                            .map(|d| d.display().to_string())
                            .collect::<Vec<_>>()
                            .join(":")
                    }
                ));
                Err(MaterialError::UnknownModel {
                    name: name.into(),
                    known,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use deform_core::material::ParamSpec;
    use deform_core::plugin::{descriptor, MaterialPlugin};

    struct Toy;
    impl<T: Real> Material<T> for Toy {
        fn energy_density(&self, _f: &Mat3<T>) -> T {
            T::zero()
        }
        fn first_piola(&self, _f: &Mat3<T>) -> Mat3<T> {
            Mat3::zeros()
        }
        fn first_piola_differential(&self, _f: &Mat3<T>, _df: &Mat3<T>) -> Mat3<T> {
            Mat3::zeros()
        }
        fn p_wave_modulus(&self) -> T {
            T::one()
        }
    }

    /// A schema whose default (−1) fails its own range (> 0).
    struct BadDefault;
    impl MaterialPlugin for BadDefault {
        type Law<T: Real> = Toy;
        const NAME: &'static str = "bad-default";
        const SUMMARY: &'static str = "";
        const ENERGY: &'static str = "";
        const SOURCE: &'static str = "";
        const PARAMS: &'static [ParamSpec] =
            &[ParamSpec::positive("mu", "Pa", "modulus").with_default(-1.0)];
        fn create<T: Real>(_p: Params) -> Result<Toy, MaterialError> {
            Ok(Toy)
        }
    }

    #[test]
    fn a_schema_default_outside_its_range_is_refused_at_load() {
        let d = descriptor::<BadDefault>();
        let ctx = Err2 {
            plugin: "libbad.so".into(),
        };
        let e = PluginLibrary::read_info(&ctx, d.get())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("libbad.so") && e.contains("default of parameter `mu`"),
            "{e}"
        );
    }
}
