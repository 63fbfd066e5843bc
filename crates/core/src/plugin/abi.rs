//! The plugin ABI, version 1 (minor 1): plain C types only.
//!
//! A plugin library exports one function, [`ENTRY_SYMBOL`] (`deform_material_plugin_v1`;
//! the name carries the *major* version), of type [`EntryFn`]. It returns a pointer to a
//! [`PluginDescriptor`] that stays valid and unchanged for as long as the library is
//! loaded. The descriptor starts with a fixed header (`abi_version`, `abi_minor`,
//! `size`) that the host reads and checks before it reads anything else.
//!
//! Rules (see `docs/plugins.md`):
//! * fields are only ever appended to [`PluginDescriptor`]; an appended field raises
//!   [`ABI_MINOR`] and `size`, and a host reads only the prefix it knows;
//! * removing, reordering or retyping a field, or changing the meaning of a status code
//!   or of the matrix layout, raises [`ABI_VERSION`] and with it the symbol name;
//! * nothing Rust-specific crosses: no `String`, `Vec`, `dyn`, `Option<&T>` of Rust
//!   types; strings are [`StrRef`] (UTF-8 pointer + length, not NUL-terminated),
//!   arrays are pointer + length, optional entry points are nullable function pointers;
//! * a 3×3 matrix is 9 `f64` in column-major order (nalgebra's layout), a batch of `n`
//!   matrices is `9 n` consecutive `f64`;
//! * every entry point returns a [`Status`] and never unwinds (the generated shims catch
//!   panics); error text goes into a host-owned [`ErrorBuffer`];
//! * an instance is immutable after `create`: the host may call any entry point on it
//!   from several threads at once, and calls `destroy` exactly once.
//!
//! Minors: 1.0 the table up to `plastic_return`; 1.1 appends `gpu_wgsl`, optional WGSL
//! source of the law's P(F) for the GPU solver (`docs/plugins.md`, "A GPU kernel"). A
//! 1.0 descriptor still loads (the host reads its 1.0 prefix and sees no WGSL).

use std::ffi::c_void;

use crate::material::PlasticState;

/// Major ABI version: part of the entry symbol's name; a host loads only its own major.
pub const ABI_VERSION: u32 = 1;

/// Minor ABI version: raised when a field is appended to the descriptor (1: `gpu_wgsl`).
pub const ABI_MINOR: u32 = 1;

/// Name of the exported entry point (major version [`ABI_VERSION`]).
pub const ENTRY_SYMBOL: &str = "deform_material_plugin_v1";

/// Signature of the exported entry point: returns the descriptor, or null on failure.
pub type EntryFn = unsafe extern "C" fn() -> *const PluginDescriptor;

/// A borrowed UTF-8 string: pointer + length in bytes (no NUL terminator).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct StrRef {
    /// First byte (may dangle when `len == 0`, must not be null otherwise).
    pub ptr: *const u8,
    /// Length in bytes.
    pub len: usize,
}

impl StrRef {
    /// Borrows a string (the caller keeps it alive as long as the `StrRef` is used).
    pub const fn new(s: &str) -> Self {
        Self {
            ptr: s.as_ptr(),
            len: s.len(),
        }
    }

    /// The string, if `ptr`/`len` are non-null and valid UTF-8 of at most `max` bytes.
    ///
    /// # Safety
    /// `ptr` must point to `len` readable bytes that live for `'a`.
    pub unsafe fn to_str<'a>(self, max: usize) -> Result<&'a str, String> {
        if self.len == 0 {
            return Ok("");
        }
        if self.ptr.is_null() {
            return Err("null string pointer".into());
        }
        if self.len > max {
            return Err(format!("string of {} bytes (more than {max})", self.len));
        }
        // SAFETY: non-null, `len` bytes readable by the caller's contract.
        let bytes = unsafe { std::slice::from_raw_parts(self.ptr, self.len) };
        std::str::from_utf8(bytes).map_err(|e| format!("string is not UTF-8: {e}"))
    }
}

/// One parameter of the schema (mirrors [`crate::material::ParamSpec`]).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct ParamSpecAbi {
    /// Default value; meaningful only when `has_default != 0`.
    pub default: f64,
    /// Lower bound (may be −∞).
    pub min: f64,
    /// Upper bound (may be +∞).
    pub max: f64,
    /// Name users type.
    pub name: StrRef,
    /// SI unit ("Pa", "1", …).
    pub unit: StrRef,
    /// One-line description.
    pub doc: StrRef,
    /// Whether `default` applies (1) or the parameter is required (0).
    pub has_default: u8,
    /// Whether `min` itself is allowed (1).
    pub min_inclusive: u8,
    /// Whether `max` itself is allowed (1).
    pub max_inclusive: u8,
}

/// Result of an entry point. A transparent `i32` (not a Rust enum) so an unknown value
/// from a newer plugin is not undefined behaviour; the host treats any value it does not
/// know as a failure.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Status(pub i32);

impl Status {
    /// Success; outputs are written.
    pub const OK: Status = Status(0);
    /// `create` rejected the parameters; the message says why.
    pub const INVALID_PARAMS: Status = Status(1);
    /// The call failed; the message says why.
    pub const FAILED: Status = Status(2);
    /// The law panicked; the shim caught it, the message carries the panic text.
    pub const PANICKED: Status = Status(3);
    /// A required pointer was null or a length inconsistent.
    pub const BAD_ARGUMENT: Status = Status(4);
}

/// A host-owned buffer the plugin writes an error message into (UTF-8, truncated at a
/// character boundary to `capacity`). The plugin sets `len`; the host reads `len` bytes.
#[repr(C)]
#[derive(Debug)]
pub struct ErrorBuffer {
    /// Start of the buffer (host memory).
    pub ptr: *mut u8,
    /// Capacity in bytes.
    pub capacity: usize,
    /// Bytes written by the plugin.
    pub len: usize,
}

impl ErrorBuffer {
    /// Writes `msg` (truncated) into the buffer `buf` points to; does nothing when
    /// `buf` or its storage is null.
    ///
    /// # Safety
    /// `buf` is null or points to a valid `ErrorBuffer` whose `ptr` has `capacity`
    /// writable bytes.
    pub unsafe fn write(buf: *mut ErrorBuffer, msg: &str) {
        // SAFETY: null checked; validity by the caller's contract.
        let Some(b) = (unsafe { buf.as_mut() }) else {
            return;
        };
        if b.ptr.is_null() {
            return;
        }
        let mut n = msg.len().min(b.capacity);
        while !msg.is_char_boundary(n) {
            n -= 1;
        }
        // SAFETY: n ≤ capacity bytes writable; the source is a live &str.
        unsafe { std::ptr::copy_nonoverlapping(msg.as_ptr(), b.ptr, n) };
        b.len = n;
    }
}

/// Creates an instance from `n` parameters (`names[i]` = `values[i]`); on success writes
/// the instance pointer to `*out` and returns [`Status::OK`].
pub type CreateFn = Option<
    unsafe extern "C" fn(
        names: *const StrRef,
        values: *const f64,
        n: usize,
        out: *mut *mut c_void,
        err: *mut ErrorBuffer,
    ) -> Status,
>;

/// Destroys an instance made by `create`.
pub type DestroyFn = Option<unsafe extern "C" fn(instance: *mut c_void)>;

/// Ψ over a batch: `f` has `9 n` values, `out` `n`.
pub type EnergyBatchFn = Option<
    unsafe extern "C" fn(
        instance: *const c_void,
        f: *const f64,
        n: usize,
        out: *mut f64,
        err: *mut ErrorBuffer,
    ) -> Status,
>;

/// P over a batch: `f` and `out` have `9 n` values.
pub type StressBatchFn = Option<
    unsafe extern "C" fn(
        instance: *const c_void,
        f: *const f64,
        n: usize,
        out: *mut f64,
        err: *mut ErrorBuffer,
    ) -> Status,
>;

/// dP(F)[dF] over a batch: `f`, `df` and `out` have `9 n` values.
pub type DifferentialBatchFn = Option<
    unsafe extern "C" fn(
        instance: *const c_void,
        f: *const f64,
        df: *const f64,
        n: usize,
        out: *mut f64,
        err: *mut ErrorBuffer,
    ) -> Status,
>;

/// A scalar property of an instance (P-wave modulus in Pa; stress bound in Pa, where
/// +∞ means "no bound").
pub type ScalarFn = Option<
    unsafe extern "C" fn(instance: *const c_void, out: *mut f64, err: *mut ErrorBuffer) -> Status,
>;

/// A yes/no property of an instance (0 = no, 1 = yes).
pub type FlagFn = Option<
    unsafe extern "C" fn(instance: *const c_void, out: *mut u8, err: *mut ErrorBuffer) -> Status,
>;

/// Plastic return over a batch, in place: `fe` has `9 n` values, `state` `n`; writes
/// the number of particles that flowed to `*flowed`.
pub type PlasticReturnBatchFn = Option<
    unsafe extern "C" fn(
        instance: *const c_void,
        fe: *mut f64,
        state: *mut PlasticState<f64>,
        n: usize,
        flowed: *mut usize,
        err: *mut ErrorBuffer,
    ) -> Status,
>;

/// The first three fields of every descriptor of every version: read and checked first.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct DescriptorHeader {
    /// Major ABI version the plugin was built for (must equal [`ABI_VERSION`]).
    pub abi_version: u32,
    /// Minor ABI version (fields appended since 1.0).
    pub abi_minor: u32,
    /// `size_of` the plugin's descriptor, bytes.
    pub size: usize,
}

/// The table a plugin exports (ABI 1.1). Entry points are nullable; the required ones
/// are checked on load.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct PluginDescriptor {
    /// Header: version and size (never moves).
    pub header: DescriptorHeader,
    /// Model name users type (`mooney-rivlin`).
    pub name: StrRef,
    /// One-line summary.
    pub summary: StrRef,
    /// Energy density formula in plain text.
    pub energy: StrRef,
    /// Literature source.
    pub source: StrRef,
    /// Parameter schema: `n_params` entries.
    pub params: *const ParamSpecAbi,
    /// Number of schema entries.
    pub n_params: usize,
    /// Required: create an instance.
    pub create: CreateFn,
    /// Required: destroy an instance.
    pub destroy: DestroyFn,
    /// Required: Ψ batch.
    pub energy_density: EnergyBatchFn,
    /// Required: P batch.
    pub first_piola: StressBatchFn,
    /// Required: dP batch.
    pub first_piola_differential: DifferentialBatchFn,
    /// Required: P-wave modulus at rest, Pa.
    pub p_wave_modulus: ScalarFn,
    /// Required: whether J ≤ 0 gets a restoring force.
    pub invertible: FlagFn,
    /// Optional: bound on principal stresses, Pa (+∞: none). Null: no bound.
    pub stress_bound: ScalarFn,
    /// Optional: whether the instance is plastic. Null: elastic.
    pub has_plasticity: FlagFn,
    /// Optional: plastic return batch. Null: elastic.
    pub plastic_return: PlasticReturnBatchFn,
    /// ABI 1.1, optional: WGSL source of the law's first Piola–Kirchhoff stress for the
    /// GPU solver (`fn plugin_first_piola(f: mat3x3<f32>, k: array<f32, 8>) ->
    /// mat3x3<f32>`, `k` the parameters in schema order; every top-level name starts
    /// with `plugin_`). Empty: the law has no GPU kernel.
    pub gpu_wgsl: StrRef,
}

// SAFETY: a descriptor holds pointers to immutable data and functions of a loaded
// library; sharing it between threads reads only.
unsafe impl Send for PluginDescriptor {}
// SAFETY: as above.
unsafe impl Sync for PluginDescriptor {}

/// Size of the ABI 1.0 descriptor, bytes: what `size` must be for `abi_minor == 0` (the
/// offset of the first 1.1 field).
pub const DESCRIPTOR_SIZE_V1_0: usize = std::mem::offset_of!(PluginDescriptor, gpu_wgsl);

/// Size of the ABI 1.1 descriptor, bytes: the least `size` for `abi_minor >= 1`.
pub const DESCRIPTOR_SIZE_V1_1: usize = std::mem::size_of::<PluginDescriptor>();

const _: () = {
    // A batch of nalgebra matrices is 9 n contiguous f64, column-major.
    assert!(std::mem::size_of::<crate::math::Mat3<f64>>() == 9 * std::mem::size_of::<f64>());
    assert!(std::mem::align_of::<crate::math::Mat3<f64>>() == std::mem::align_of::<f64>());
    assert!(std::mem::size_of::<PlasticState<f64>>() == 16);
};
