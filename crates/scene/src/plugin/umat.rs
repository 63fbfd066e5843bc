//! The Abaqus UMAT bridge: an existing user material routine (Fortran, or C with the
//! same calling convention) used as a deform law, `model = "umat"` with
//! `plugin = "libmy_umat.so"`, `props = [...]` and, for a routine with
//! solution-dependent state variables, `nstatv = N` (`docs/plugins.md`).
//!
//! The subset of the UMAT interface deform supports:
//! * 3D solids: NDI = 3, NSHR = 3, NTENS = 6, Voigt order 11, 22, 33, 12, 13, 23 for
//!   STRESS (Cauchy stress, the Abaqus convention with NLGEOM); STRAN = DSTRAN = 0,
//!   TEMP = DTEMP = 0, PREDEF = DPRED = 0, DROT = I, COORDS = 0, CELENT = 0,
//!   SPD = SCD = RPL = 0 on entry, NPT = LAYER = KSPT = KSTEP = 1, CMNAME = "DEFORM"
//!   (blank-padded to 80 characters): routines that work from DFGRD0/DFGRD1 are
//!   supported, routines that integrate STRAN/DSTRAN (small-strain hypoelastic ones) or
//!   need temperatures are not;
//! * **`nstatv = 0` (the default): a stress function of F.** For each evaluation deform
//!   passes DFGRD0 = DFGRD1 = F, STRESS = 0 and SSE = 0 on entry, DTIME = 0,
//!   TIME = (0, 0), NOEL = the particle's index in its batch (from 1), KINC = 1, and
//!   reads back STRESS and SSE; hyperelastic routines work unchanged;
//! * **`nstatv = N > 0`: a history-dependent stress update** (the law has a
//!   [`HistoryLaw`], `material/history.rs`). Each particle carries a row of
//!   [`ROW_STATEV`] + N scalars: DFGRD at the end of its last increment (F_n, nine,
//!   column-major), STRESS (σ_n, six), SSE, then STATEV(1..N). At construction deform
//!   calls the routine once per particle with DFGRD0 = DFGRD1 = F₀ (the body's initial
//!   gradient), STRESS = 0, SSE = 0, STATEV = 0, DTIME = 0, TIME = (0, 0), KINC = 0, and
//!   keeps what it returns (a routine initialises its state there: an all-zero STATEV is
//!   the virgin state); in every step (MPM, explicit SPH) it calls it with DFGRD0 = F_n, DFGRD1 = F_{n+1},
//!   STRESS = σ_n, SSE = SSE_n, STATEV = STATEV_n, DTIME = dt, TIME = (t_n, t_n),
//!   KINC = the step number, NOEL = the particle's id + 1, and stores σ_{n+1}, SSE and
//!   STATEV_{n+1}. The rows move with the particles and are written into checkpoints;
//!   `plastic_strain_statev = k` names STATEV(k) as the equivalent plastic strain, which
//!   frames then carry as `plastic_strain`.
//!   The MPM solver in `f64` and the explicit SPH solver run such a law (f32 MPM and
//!   the implicit SPH integrators refuse it with a located error);
//!   its point-wise [`Material`] methods give the response from the virgin state in one
//!   increment (STATEV = 0, DFGRD0 = DFGRD1 = F), which is what the CFL estimate and the
//!   conformance checks see;
//! * STATEV is handed to the routine with 8 guard entries after STATEV(N), set to a NaN
//!   pattern: a routine that writes past STATEV(N) (it needs more state variables than
//!   the scene's `nstatv`) is an error naming NSTATV, as is a non-finite STATEV;
//! * P = J σ F⁻ᵀ (τ = J σ for the MPM scatter, J = det DFGRD1); Ψ = SSE (read as the
//!   stored energy per unit reference volume); the tangent dP[dF] of the point-wise
//!   law is assembled from central differences of P along the nine components of F
//!   (step 1e−6 max(‖F‖, 1)), because DDSDDE is a rate tangent of the Kirchhoff stress
//!   in Abaqus' own convention; the P-wave modulus is DDSDDE(1,1) at F = I (the
//!   creation call, which also checks that the routine accepts NPROPS and NSTATV: a
//!   routine that checks its sizes says no by returning a non-finite DDSDDE or STRESS,
//!   or PNEWDT < 1);
//! * PNEWDT < 1 (the routine asks for a smaller increment) is **reported, not
//!   honoured**: deform's explicit MPM step cannot be redone for one particle, so the
//!   step stops with an error naming the routine, the particle, the increment and the
//!   largest dt the routine would accept (PNEWDT × dt); the scene's `dt` (or `cfl`) is
//!   the remedy. A non-finite STRESS, SSE or STATEV is reported the same way; the
//!   particle's outputs (its row) become NaN, so the step stops.
//!
//! Fortran calling convention (gfortran, and ifort/ifx on Linux): the symbol is
//! `umat_` (`umat` is tried too), every argument is passed by reference, INTEGER is 4
//! bytes, REAL*8 is `f64`, and the CHARACTER*80 CMNAME is followed by its length as a
//! hidden `size_t` argument after the last explicit one.
//!
//! The routine is called from several threads at once: a UMAT with `SAVE`d or COMMON
//! state must be made thread-safe (or deform run with one thread). Only `f64` runs.

use std::ffi::c_char;
use std::path::Path;
use std::sync::{Arc, Mutex};

use deform_core::material::{
    HistoryLaw, Increment, Material, MaterialError, MaterialFactory, MaterialInfo,
    MaterialRegistry, ParamSpec, Params,
};
use deform_core::math::Mat3;

/// Name of the model users type (`model = "umat"`).
pub const UMAT_MODEL: &str = "umat";

/// Offset of STATEV(1) in a particle's history row (module docs): F_n (9), σ_n (6),
/// SSE (1) come first.
pub const ROW_STATEV: usize = 16;

/// The most state variables a scene may ask for.
pub const MAX_NSTATV: usize = 100_000;

/// Guard entries after STATEV(NSTATV), and their bit pattern (a quiet NaN no routine
/// computes by accident).
const GUARD: usize = 8;
const GUARD_BITS: u64 = 0x7ff8_dead_beef_5a7e;

/// STATEV buffers up to this size live on the stack.
const STACK_STATEV: usize = 256;

/// Registry name of the UMAT in library `path` (one registered model per library).
pub fn umat_model_name(path: &Path) -> String {
    format!("{UMAT_MODEL}:{}", path.display())
}

/// The Abaqus UMAT signature (every argument by reference, then CMNAME's length).
type UmatFn = unsafe extern "C" fn(
    stress: *mut f64,
    statev: *mut f64,
    ddsdde: *mut f64,
    sse: *mut f64,
    spd: *mut f64,
    scd: *mut f64,
    rpl: *mut f64,
    ddsddt: *mut f64,
    drplde: *mut f64,
    drpldt: *mut f64,
    stran: *const f64,
    dstran: *const f64,
    time: *const f64,
    dtime: *const f64,
    temp: *const f64,
    dtemp: *const f64,
    predef: *const f64,
    dpred: *const f64,
    cmname: *const c_char,
    ndi: *const i32,
    nshr: *const i32,
    ntens: *const i32,
    nstatv: *const i32,
    props: *const f64,
    nprops: *const i32,
    coords: *const f64,
    drot: *const f64,
    pnewdt: *mut f64,
    celent: *const f64,
    dfgrd0: *const f64,
    dfgrd1: *const f64,
    noel: *const i32,
    npt: *const i32,
    layer: *const i32,
    kspt: *const i32,
    kstep: *const i32,
    kinc: *const i32,
    cmname_len: usize,
);

/// A loaded UMAT library.
struct UmatLibrary {
    routine: UmatFn,
    symbol: &'static str,
    path: String,
    // Keeps the code of `routine` mapped; dropped last.
    _lib: libloading::Library,
}

/// The in/out data of one UMAT call that deform varies (everything else is fixed by
/// the supported subset, module docs).
struct Call<'a> {
    dfgrd0: &'a Mat3<f64>,
    dfgrd1: &'a Mat3<f64>,
    /// STRESS, in and out.
    stress: [f64; 6],
    /// SSE, in and out.
    sse: f64,
    /// STATEV(1..NSTATV) followed by the [`GUARD`] entries; at least one entry.
    statev: &'a mut [f64],
    nstatv: i32,
    time: f64,
    dtime: f64,
    noel: i32,
    kinc: i32,
}

/// What a call returned besides STRESS, SSE and STATEV.
struct Returned {
    pnewdt: f64,
    ddsdde11: f64,
}

fn column_major(f: &Mat3<f64>) -> [f64; 9] {
    std::array::from_fn(|i| f[(i % 3, i / 3)])
}

impl UmatLibrary {
    fn load(path: &Path) -> Result<Self, MaterialError> {
        let err = |why: String| MaterialError::Plugin {
            plugin: path.display().to_string(),
            why,
        };
        if !path.is_file() {
            return Err(err("no such file".into()));
        }
        // Absolute, so that dlopen opens this file and never searches the library path
        // for a bare name (docs/plugins.md).
        let absolute = std::path::absolute(path)
            .map_err(|e| err(format!("cannot make the path absolute: {e}")))?;
        // SAFETY: loading runs the library's initialisers; the user named this file as
        // their UMAT (trusted code, docs/plugins.md).
        let lib = unsafe { libloading::Library::new(&absolute) }
            .map_err(|e| err(format!("cannot load as a shared library: {e}")))?;
        for symbol in ["umat_", "umat"] {
            let name = format!("{symbol}\0");
            // SAFETY: a symbol named `umat_`/`umat` is taken to be an Abaqus UMAT, whose
            // signature is `UmatFn` (the documented contract of `model = "umat"`).
            if let Ok(f) = unsafe { lib.get::<UmatFn>(name.as_bytes()) } {
                let routine = *f;
                return Ok(Self {
                    routine,
                    symbol,
                    path: path.display().to_string(),
                    _lib: lib,
                });
            }
        }
        Err(err(
            "not an Abaqus UMAT library: no symbol `umat_` (Fortran) or `umat` (C)".into(),
        ))
    }

    /// One UMAT call.
    fn call(&self, c: &mut Call<'_>, props: &[f64]) -> Returned {
        assert!(
            !c.statev.is_empty() && c.statev.len() >= c.nstatv.max(0) as usize,
            "STATEV buffer shorter than NSTATV"
        );
        let mut ddsdde = [0.0f64; 36];
        let (mut spd, mut scd, mut rpl) = (0.0, 0.0, 0.0);
        let mut ddsddt = [0.0f64; 6];
        let mut drplde = [0.0f64; 6];
        let mut drpldt = 0.0;
        let zeros6 = [0.0f64; 6];
        let time = [c.time; 2];
        let (temp, dtemp) = (0.0f64, 0.0f64);
        let predef = [0.0f64; 1];
        let dpred = [0.0f64; 1];
        let mut cmname = [b' ' as c_char; 80];
        for (ch, b) in cmname.iter_mut().zip(b"DEFORM") {
            *ch = *b as c_char;
        }
        let (ndi, nshr, ntens) = (3i32, 3i32, 6i32);
        let nprops = props.len() as i32;
        let coords = [0.0f64; 3];
        let drot = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0f64];
        let mut pnewdt = 1.0f64;
        let celent = 0.0f64;
        // Column-major 3×3, the Fortran layout of DFGRD(3,3).
        let dfgrd0 = column_major(c.dfgrd0);
        let dfgrd1 = column_major(c.dfgrd1);
        let (npt, layer, kspt, kstep) = (1i32, 1i32, 1i32, 1i32);
        let props_ptr = if props.is_empty() {
            [0.0f64].as_ptr()
        } else {
            props.as_ptr()
        };
        // SAFETY: every pointer is to a live local of the size the UMAT interface
        // declares for NTENS = 6, NPROPS = props.len(), and STATEV has at least
        // max(NSTATV, 1) entries (asserted above; a 1-element STATEV keeps it non-null
        // for NSTATV = 0); CMNAME has 80 characters and its length follows.
        unsafe {
            (self.routine)(
                c.stress.as_mut_ptr(),
                c.statev.as_mut_ptr(),
                ddsdde.as_mut_ptr(),
                &mut c.sse,
                &mut spd,
                &mut scd,
                &mut rpl,
                ddsddt.as_mut_ptr(),
                drplde.as_mut_ptr(),
                &mut drpldt,
                zeros6.as_ptr(),
                zeros6.as_ptr(),
                time.as_ptr(),
                &c.dtime,
                &temp,
                &dtemp,
                predef.as_ptr(),
                dpred.as_ptr(),
                cmname.as_ptr(),
                &ndi,
                &nshr,
                &ntens,
                &c.nstatv,
                props_ptr,
                &nprops,
                coords.as_ptr(),
                drot.as_ptr(),
                &mut pnewdt,
                &celent,
                dfgrd0.as_ptr(),
                dfgrd1.as_ptr(),
                &c.noel,
                &npt,
                &layer,
                &kspt,
                &kstep,
                &c.kinc,
                cmname.len(),
            )
        };
        Returned {
            pnewdt,
            ddsdde11: ddsdde[0],
        }
    }
}

/// Runs `body` with a STATEV buffer of `nstatv` entries followed by the guard entries.
/// The buffer starts as a copy of `state` (zeros when `None`); `body` returns its result
/// and whether to keep the buffer, which is then copied back into `state`.
fn with_statev<R>(
    nstatv: usize,
    state: Option<&mut [f64]>,
    body: impl FnOnce(&mut [f64]) -> (R, bool),
) -> R {
    let len = nstatv.max(1) + GUARD;
    let mut stack = [0.0f64; STACK_STATEV];
    let mut heap = Vec::new();
    let buf: &mut [f64] = if len <= STACK_STATEV {
        &mut stack[..len]
    } else {
        heap.resize(len, 0.0);
        &mut heap
    };
    if let Some(s) = &state {
        buf[..nstatv].copy_from_slice(&s[..nstatv]);
    }
    for g in &mut buf[nstatv.max(1)..] {
        *g = f64::from_bits(GUARD_BITS);
    }
    let (out, keep) = body(buf);
    if let (true, Some(s)) = (keep, state) {
        s[..nstatv].copy_from_slice(&buf[..nstatv]);
    }
    out
}

/// Whether the guard entries after STATEV(NSTATV) are untouched.
fn guard_intact(buf: &[f64], nstatv: usize) -> bool {
    buf[nstatv.max(1)..]
        .iter()
        .all(|g| g.to_bits() == GUARD_BITS)
}

/// Registers the UMAT of library `path` (once per file) under
/// [`umat_model_name`]`(path)`; returns that name.
pub fn load_umat(registry: &mut MaterialRegistry, path: &Path) -> Result<String, MaterialError> {
    let name = umat_model_name(path);
    if registry.get(&name).is_ok() {
        return Ok(name);
    }
    let lib = Arc::new(UmatLibrary::load(path)?);
    let info = MaterialInfo {
        name: name.clone(),
        summary: format!("Abaqus UMAT `{}` of {}", lib.symbol, lib.path),
        energy: "SSE as returned by the routine".into(),
        source: lib.path.clone(),
        params: vec![
            ParamSpec::non_negative(
                "nstatv",
                "1",
                "number of solution-dependent state variables STATEV (0: a stress function of F)",
            )
            .with_default(0.0),
            ParamSpec::non_negative(
                "plastic_strain_statev",
                "1",
                "k: STATEV(k) is the equivalent plastic strain, written as the frames' \
                 `plastic_strain` (0: none)",
            )
            .with_default(0.0),
        ],
        origin: lib.path.clone(),
    };
    registry.register(Arc::new(UmatFactory { lib, info }))?;
    Ok(name)
}

struct UmatFactory {
    lib: Arc<UmatLibrary>,
    info: MaterialInfo,
}

/// Scene key of the k-th property (1-based, as PROPS(k) in Fortran).
pub fn prop_key(k: usize) -> String {
    format!("props[{k}]")
}

impl MaterialFactory for UmatFactory {
    fn info(&self) -> &MaterialInfo {
        &self.info
    }

    fn create_f64(&self, mut params: Params) -> Result<Arc<dyn Material<f64>>, MaterialError> {
        let model = UMAT_MODEL;
        let nstatv = params.take_spec(model, &self.info.params[0])?;
        if nstatv.fract() != 0.0 || nstatv > MAX_NSTATV as f64 {
            return Err(MaterialError::OutOfRange {
                param: "nstatv".into(),
                value: nstatv,
                allowed: format!("a whole number of state variables, 0 to {MAX_NSTATV}"),
            });
        }
        let nstatv = nstatv as usize;
        let k = params.take_spec(model, &self.info.params[1])?;
        if k.fract() != 0.0 || k > nstatv as f64 {
            return Err(MaterialError::OutOfRange {
                param: "plastic_strain_statev".into(),
                value: k,
                allowed: format!(
                    "0 (none) or the index of a state variable, 1 to nstatv = {nstatv}"
                ),
            });
        }
        let plastic_strain_statev = (k > 0.0).then(|| k as usize - 1);
        let mut props = Vec::new();
        let mut keys = Vec::new();
        while params.contains(&prop_key(props.len() + 1)) {
            let key = prop_key(props.len() + 1);
            props.push(params.take_number(&key)?.unwrap_or(0.0));
            keys.push(key);
        }
        let mut accepted: Vec<&str> = keys.iter().map(String::as_str).collect();
        accepted.push("nstatv");
        accepted.push("plastic_strain_statev");
        params.finish(model, &accepted)?;
        let law = UmatMaterial {
            lib: self.lib.clone(),
            props,
            nstatv,
            plastic_strain_statev,
            p_wave: 0.0,
            error: Mutex::new(None),
        };
        // The creation call: the P-wave modulus, and whether the routine accepts these
        // sizes.
        let id = Mat3::identity();
        let (ret, stress, statev_ok, guard_ok) = with_statev(nstatv, None, |statev| {
            let mut c = Call {
                dfgrd0: &id,
                dfgrd1: &id,
                stress: [0.0; 6],
                sse: 0.0,
                statev,
                nstatv: nstatv as i32,
                time: 0.0,
                dtime: 0.0,
                noel: 1,
                kinc: 1,
            };
            let ret = law.lib.call(&mut c, &law.props);
            let ok = c.statev[..nstatv].iter().all(|x| x.is_finite());
            ((ret, c.stress, ok, guard_intact(c.statev, nstatv)), false)
        });
        let c11 = ret.ddsdde11;
        let sym = law.lib.symbol;
        let sizes = format!("NPROPS = {}, NSTATV = {nstatv}", law.props.len());
        if !guard_ok {
            return Err(law.plugin_error(format!(
                "UMAT `{sym}` at F = I with {sizes} wrote past STATEV({nstatv}): it needs more \
                 state variables than nstatv = {nstatv} (set nstatv to the number the routine uses)"
            )));
        }
        let finite = stress.iter().all(|x| x.is_finite()) && statev_ok;
        let accepted = c11.is_finite() && c11 > 0.0 && ret.pnewdt >= 1.0 && finite;
        if !accepted {
            return Err(law.plugin_error(format!(
                "UMAT `{sym}` at F = I with {sizes} gives DDSDDE(1,1) = {c11:e} (the P-wave \
                 modulus must be finite and > 0), PNEWDT = {} and {} STRESS and STATEV: \
                 the routine rejects these sizes (check `props` and `nstatv` against what \
                 it expects) or misbehaves",
                ret.pnewdt,
                if finite { "finite" } else { "non-finite" }
            )));
        }
        Ok(Arc::new(UmatMaterial { p_wave: c11, ..law }))
    }

    fn create_f32(&self, _params: Params) -> Result<Arc<dyn Material<f32>>, MaterialError> {
        Err(MaterialError::Plugin {
            plugin: self.lib.path.clone(),
            why: "an Abaqus UMAT runs in double precision only: set precision = \"f64\"".into(),
        })
    }
}

/// A UMAT as a law (see the module docs for what is passed).
struct UmatMaterial {
    lib: Arc<UmatLibrary>,
    props: Vec<f64>,
    nstatv: usize,
    /// 0-based index of the STATEV that is the equivalent plastic strain, if any.
    plastic_strain_statev: Option<usize>,
    p_wave: f64,
    error: Mutex<Option<MaterialError>>,
}

/// Why a call's results cannot be used, if they cannot.
fn check_returned(
    ret: &Returned,
    stress: &[f64; 6],
    sse: f64,
    statev: &[f64],
    nstatv: usize,
) -> Option<String> {
    if !guard_intact(statev, nstatv) {
        return Some(format!(
            "wrote past STATEV({nstatv}): it needs more state variables than nstatv = {nstatv}"
        ));
    }
    if !(stress.iter().all(|x| x.is_finite()) && sse.is_finite()) {
        return Some("returned a non-finite STRESS or SSE".into());
    }
    if !statev[..nstatv].iter().all(|x| x.is_finite()) {
        return Some("returned a non-finite STATEV".into());
    }
    if ret.pnewdt < 1.0 {
        return Some(format!("asked for PNEWDT = {} < 1", ret.pnewdt));
    }
    None
}

impl UmatMaterial {
    fn plugin_error(&self, why: String) -> MaterialError {
        MaterialError::Plugin {
            plugin: self.lib.path.clone(),
            why,
        }
    }

    fn fail(&self, why: String) {
        let mut e = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if e.is_none() {
            *e = Some(self.plugin_error(why));
        }
    }

    /// (P, Ψ) at F for the particle with batch index `particle`, from the virgin state
    /// (module docs); NaN and a recorded error when the routine misbehaves.
    fn eval(&self, f: &Mat3<f64>, particle: usize) -> (Mat3<f64>, f64) {
        let nan = (Mat3::repeat(f64::NAN), f64::NAN);
        let j = f.determinant();
        if j.is_nan() || j <= 0.0 {
            // Not invertible: outside the domain, as the Material contract allows.
            return (Mat3::repeat(f64::NAN), f64::INFINITY);
        }
        let noel = i32::try_from(particle + 1).unwrap_or(i32::MAX);
        let nstatv = self.nstatv;
        let (ret, s, sse, bad) = with_statev(nstatv, None, |statev| {
            let mut c = Call {
                dfgrd0: f,
                dfgrd1: f,
                stress: [0.0; 6],
                sse: 0.0,
                statev,
                nstatv: nstatv as i32,
                time: 0.0,
                dtime: 0.0,
                noel,
                kinc: 1,
            };
            let ret = self.lib.call(&mut c, &self.props);
            let bad = check_returned(&ret, &c.stress, c.sse, c.statev, nstatv);
            ((ret, c.stress, c.sse, bad), false)
        });
        let sym = self.lib.symbol;
        if let Some(why) = bad {
            let why = if why.starts_with("asked for PNEWDT") {
                format!(
                    "UMAT `{sym}` asked for PNEWDT = {} < 1 at particle {noel} (NOEL) of its \
                     batch, F = {:?}: deform evaluates the routine as a stress function and \
                     cannot cut the increment; lower dt or the load",
                    ret.pnewdt,
                    f.as_slice()
                )
            } else {
                format!(
                    "UMAT `{sym}` {why} at particle {noel} (NOEL) of its batch, F = {:?} \
                     (det F = {j:e})",
                    f.as_slice()
                )
            };
            self.fail(why);
            return nan;
        }
        let sigma = voigt_to_mat(&s);
        let finv_t = f
            .try_inverse()
            .unwrap_or(Mat3::repeat(f64::NAN))
            .transpose();
        (sigma * finv_t * j, sse)
    }

    /// Scalars per history row.
    fn row_len(&self) -> usize {
        ROW_STATEV + self.nstatv
    }

    /// One increment of one particle's row (module docs); `Err` names the failure.
    fn advance_row(
        &self,
        f1: &Mat3<f64>,
        row: &mut [f64],
        id: u32,
        time: f64,
        dtime: f64,
        kinc: i32,
    ) -> Result<(), String> {
        let nstatv = self.nstatv;
        let f0 = Mat3::from_column_slice(&row[..9]);
        let noel = i32::try_from(id as u64 + 1).unwrap_or(i32::MAX);
        let stress_in: [f64; 6] = std::array::from_fn(|k| row[9 + k]);
        let sse_in = row[15];
        let (head, statev_row) = row.split_at_mut(ROW_STATEV);
        let (ret, stress, sse, bad) = with_statev(nstatv, Some(statev_row), |statev| {
            let mut c = Call {
                dfgrd0: &f0,
                dfgrd1: f1,
                stress: stress_in,
                sse: sse_in,
                statev,
                nstatv: nstatv as i32,
                time,
                dtime,
                noel,
                kinc,
            };
            let ret = self.lib.call(&mut c, &self.props);
            let bad = check_returned(&ret, &c.stress, c.sse, c.statev, nstatv);
            let keep = bad.is_none();
            ((ret, c.stress, c.sse, bad), keep)
        });
        let sym = self.lib.symbol;
        if let Some(why) = bad {
            let extra = if ret.pnewdt < 1.0 {
                format!(
                    ": deform does not cut MPM steps, so set the scene's dt (or cfl) to at most \
                     PNEWDT × dt = {:e} s",
                    ret.pnewdt * dtime
                )
            } else {
                String::new()
            };
            return Err(format!(
                "UMAT `{sym}` {why} at particle {noel} (NOEL = particle id + 1) in increment \
                 {kinc} (t = {time} s, dt = {dtime:e} s), DFGRD1 = {:?}{extra}",
                f1.as_slice()
            ));
        }
        head[..9].copy_from_slice(f1.as_slice());
        head[9..15].copy_from_slice(&stress);
        head[15] = sse;
        Ok(())
    }
}

/// σ from Voigt order 11, 22, 33, 12, 13, 23.
fn voigt_to_mat(s: &[f64]) -> Mat3<f64> {
    Mat3::new(s[0], s[3], s[4], s[3], s[1], s[5], s[4], s[5], s[2])
}

impl Material<f64> for UmatMaterial {
    fn energy_density(&self, f: &Mat3<f64>) -> f64 {
        self.eval(f, 0).1
    }

    fn first_piola(&self, f: &Mat3<f64>) -> Mat3<f64> {
        self.eval(f, 0).0
    }

    /// dP[dF] = Σ_ab dF_ab ∂P/∂F_ab, each partial a central difference with step
    /// h = 1e−6 max(‖F‖, 1): linear in dF, so it equals the assembled tangent.
    fn first_piola_differential(&self, f: &Mat3<f64>, df: &Mat3<f64>) -> Mat3<f64> {
        let h = 1e-6 * f.norm().max(1.0);
        let mut out = Mat3::zeros();
        for (k, d) in df.iter().enumerate() {
            if *d == 0.0 {
                continue;
            }
            let mut e = Mat3::zeros();
            e[k] = h;
            out += (self.first_piola(&(f + e)) - self.first_piola(&(f - e))) * (*d / (2.0 * h));
        }
        out
    }

    fn p_wave_modulus(&self) -> f64 {
        self.p_wave
    }

    fn invertible(&self) -> bool {
        false
    }

    fn history(&self) -> Option<&dyn HistoryLaw<f64>> {
        (self.nstatv > 0).then_some(self as &dyn HistoryLaw<f64>)
    }

    fn take_error(&self) -> Option<MaterialError> {
        self.error.lock().unwrap_or_else(|p| p.into_inner()).take()
    }

    fn energy_density_batch(&self, f: &[Mat3<f64>], out: &mut [f64]) {
        for (i, (fi, o)) in f.iter().zip(out.iter_mut()).enumerate() {
            *o = self.eval(fi, i).1;
        }
    }

    fn first_piola_batch(&self, f: &[Mat3<f64>], out: &mut [Mat3<f64>]) {
        for (i, (fi, o)) in f.iter().zip(out.iter_mut()).enumerate() {
            *o = self.eval(fi, i).0;
        }
    }
}

/// The history of a UMAT with NSTATV > 0: rows of F_n, σ_n, SSE, STATEV (module docs).
impl HistoryLaw<f64> for UmatMaterial {
    fn len(&self) -> usize {
        self.row_len()
    }

    /// The initialising call (KINC = 0, DTIME = 0, DFGRD0 = DFGRD1 = F₀, all zero in).
    fn init(&self, f: &Mat3<f64>, id: u32, h: &mut [f64]) {
        h.fill(0.0);
        h[..9].copy_from_slice(f.as_slice());
        if let Err(why) = self.advance_row(f, h, id, 0.0, 0.0, 0) {
            self.fail(why);
            h.fill(f64::NAN);
        }
    }

    fn advance_batch(&self, f: &[Mat3<f64>], h: &mut [f64], ids: &[u32], inc: &Increment) {
        let w = self.row_len();
        debug_assert_eq!(h.len(), f.len() * w);
        debug_assert_eq!(ids.len(), f.len());
        let kinc = i32::try_from(inc.number).unwrap_or(i32::MAX);
        for ((fi, row), &id) in f.iter().zip(h.chunks_exact_mut(w)).zip(ids) {
            let j = fi.determinant();
            if !(j > 0.0 && j.is_finite()) {
                // Inverted: the law is not invertible; the solver reports the particle.
                row.fill(f64::NAN);
                continue;
            }
            if let Err(why) = self.advance_row(fi, row, id, inc.time, inc.dt, kinc) {
                self.fail(why);
                row.fill(f64::NAN);
            }
        }
    }

    /// τ = J σ_{n+1} with J = det F_{n+1}.
    fn kirchhoff_batch(&self, f: &[Mat3<f64>], h: &[f64], out: &mut [Mat3<f64>]) {
        let w = self.row_len();
        for ((fi, row), o) in f.iter().zip(h.chunks_exact(w)).zip(out.iter_mut()) {
            *o = voigt_to_mat(&row[9..15]) * fi.determinant();
        }
    }

    /// SSE of the last increment.
    fn energy_density_batch(&self, _f: &[Mat3<f64>], h: &[f64], out: &mut [f64]) {
        let w = self.row_len();
        for (row, o) in h.chunks_exact(w).zip(out.iter_mut()) {
            *o = row[15];
        }
    }

    fn state_variables<'a>(&self, h: &'a [f64]) -> &'a [f64] {
        &h[ROW_STATEV..]
    }

    /// STATEV(`plastic_strain_statev`), when the scene names one.
    fn plastic_strain(&self, h: &[f64]) -> Option<f64> {
        self.plastic_strain_statev.map(|k| h[ROW_STATEV + k])
    }
}
