//! The Abaqus UMAT bridge: an existing user material routine (Fortran, or C with the
//! same calling convention) used as a deform law, `model = "umat"` with
//! `plugin = "libmy_umat.so"`, `props = [...]` (`docs/plugins.md`).
//!
//! The subset of the UMAT interface deform supports:
//! * 3D solids: NDI = 3, NSHR = 3, NTENS = 6, Voigt order 11, 22, 33, 12, 13, 23 for
//!   STRESS (Cauchy stress, the Abaqus convention with NLGEOM) and tensorial-engineering
//!   shear for strains;
//! * the routine is evaluated as a **stress function of the deformation gradient**: for
//!   each particle deform passes DFGRD1 = F and DFGRD0 = F, STRESS = 0 on entry,
//!   STRAN = DSTRAN = 0, DTIME = 0, TIME = (0, 0), TEMP = DTEMP = 0, DROT = I,
//!   NOEL = the particle's index in its batch (from 1), NPT = 1, KSTEP = KINC = 1,
//!   CMNAME = "DEFORM" (blank-padded to 80 characters), and reads back STRESS and SSE;
//! * so hyperelastic routines work unchanged; routines with state variables
//!   (NSTATV > 0) or rate dependence do not yet: deform's solvers carry no per-particle
//!   STATEV array, and a scene asking for `nstatv > 0` is refused with that reason;
//! * P = J σ F⁻ᵀ; Ψ = SSE (read as the elastic energy per unit reference volume); the
//!   tangent dP[dF] is assembled from central differences of P along the nine
//!   components of F (step 1e−6 max(‖F‖, 1)), because DDSDDE is a
//!   rate tangent of the Kirchhoff stress in Abaqus' own convention; the P-wave modulus
//!   is DDSDDE(1,1) at F = I;
//! * PNEWDT < 1 (the routine asks for a smaller increment) cannot be honoured by a law
//!   evaluation and is reported as an error naming the routine and the particle, as is a
//!   non-finite STRESS or SSE; the particle's outputs become NaN, so the step stops.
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

use crate::material::{
    Material, MaterialError, MaterialFactory, MaterialInfo, MaterialRegistry, ParamSpec, Params,
};
use crate::math::Mat3;

/// Name of the model users type (`model = "umat"`).
pub const UMAT_MODEL: &str = "umat";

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

    /// One UMAT call at F; returns (σ in Voigt order, SSE, PNEWDT, DDSDDE(1,1)).
    fn call(&self, f: &Mat3<f64>, props: &[f64], noel: i32) -> ([f64; 6], f64, f64, f64) {
        let mut stress = [0.0f64; 6];
        let mut statev = [0.0f64; 1];
        let mut ddsdde = [0.0f64; 36];
        let (mut sse, mut spd, mut scd, mut rpl) = (0.0, 0.0, 0.0, 0.0);
        let mut ddsddt = [0.0f64; 6];
        let mut drplde = [0.0f64; 6];
        let mut drpldt = 0.0;
        let zeros6 = [0.0f64; 6];
        let time = [0.0f64; 2];
        let (dtime, temp, dtemp) = (0.0f64, 0.0f64, 0.0f64);
        let predef = [0.0f64; 1];
        let dpred = [0.0f64; 1];
        let mut cmname = [b' ' as c_char; 80];
        for (c, b) in cmname.iter_mut().zip(b"DEFORM") {
            *c = *b as c_char;
        }
        let (ndi, nshr, ntens, nstatv) = (3i32, 3i32, 6i32, 0i32);
        let nprops = props.len() as i32;
        let coords = [0.0f64; 3];
        let drot = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0f64];
        let mut pnewdt = 1.0f64;
        let celent = 0.0f64;
        // Column-major 3×3, the Fortran layout of DFGRD(3,3).
        let dfgrd: [f64; 9] = std::array::from_fn(|i| f[(i % 3, i / 3)]);
        let (npt, layer, kspt, kstep, kinc) = (1i32, 1i32, 1i32, 1i32, 1i32);
        let props_ptr = if props.is_empty() {
            [0.0f64].as_ptr()
        } else {
            props.as_ptr()
        };
        // SAFETY: every pointer is to a live local of the size the UMAT interface
        // declares for NTENS = 6, NSTATV = 0 (a 1-element STATEV keeps it non-null),
        // NPROPS = props.len(); CMNAME has 80 characters and its length follows.
        unsafe {
            (self.routine)(
                stress.as_mut_ptr(),
                statev.as_mut_ptr(),
                ddsdde.as_mut_ptr(),
                &mut sse,
                &mut spd,
                &mut scd,
                &mut rpl,
                ddsddt.as_mut_ptr(),
                drplde.as_mut_ptr(),
                &mut drpldt,
                zeros6.as_ptr(),
                zeros6.as_ptr(),
                time.as_ptr(),
                &dtime,
                &temp,
                &dtemp,
                predef.as_ptr(),
                dpred.as_ptr(),
                cmname.as_ptr(),
                &ndi,
                &nshr,
                &ntens,
                &nstatv,
                props_ptr,
                &nprops,
                coords.as_ptr(),
                drot.as_ptr(),
                &mut pnewdt,
                &celent,
                dfgrd.as_ptr(),
                dfgrd.as_ptr(),
                &noel,
                &npt,
                &layer,
                &kspt,
                &kstep,
                &kinc,
                cmname.len(),
            )
        };
        (stress, sse, pnewdt, ddsdde[0])
    }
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
        params: vec![ParamSpec::non_negative(
            "nstatv",
            "1",
            "number of solution-dependent state variables (only 0 is supported)",
        )
        .with_default(0.0)],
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
        if nstatv != 0.0 {
            return Err(MaterialError::OutOfRange {
                param: "nstatv".into(),
                value: nstatv,
                allowed: "nstatv = 0: deform's solvers carry no per-particle UMAT state \
                          variables yet, so only stateless (hyperelastic) UMATs run"
                    .into(),
            });
        }
        let mut props = Vec::new();
        let mut keys = Vec::new();
        while params.contains(&prop_key(props.len() + 1)) {
            let key = prop_key(props.len() + 1);
            props.push(params.take_number(&key)?.unwrap_or(0.0));
            keys.push(key);
        }
        let mut accepted: Vec<&str> = keys.iter().map(String::as_str).collect();
        accepted.push("nstatv");
        params.finish(model, &accepted)?;
        let law = UmatMaterial {
            lib: self.lib.clone(),
            props,
            p_wave: 0.0,
            error: Mutex::new(None),
        };
        let (_, _, pnewdt, c11) = law.lib.call(&Mat3::identity(), &law.props, 1);
        if !(c11.is_finite() && c11 > 0.0) || pnewdt < 1.0 {
            return Err(MaterialError::Plugin {
                plugin: law.lib.path.clone(),
                why: format!(
                    "UMAT `{}` at F = I gives DDSDDE(1,1) = {c11:e} (the P-wave modulus \
                     must be finite and > 0) and PNEWDT = {pnewdt}",
                    law.lib.symbol
                ),
            });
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

/// A stateless UMAT as a law (see the module docs for what is passed).
struct UmatMaterial {
    lib: Arc<UmatLibrary>,
    props: Vec<f64>,
    p_wave: f64,
    error: Mutex<Option<MaterialError>>,
}

impl UmatMaterial {
    fn fail(&self, why: String) {
        let mut e = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if e.is_none() {
            *e = Some(MaterialError::Plugin {
                plugin: self.lib.path.clone(),
                why,
            });
        }
    }

    /// (P, Ψ) at F for the particle with batch index `particle`; NaN and a recorded
    /// error when the routine misbehaves.
    fn eval(&self, f: &Mat3<f64>, particle: usize) -> (Mat3<f64>, f64) {
        let nan = (Mat3::repeat(f64::NAN), f64::NAN);
        let j = f.determinant();
        if j.is_nan() || j <= 0.0 {
            // Not invertible: outside the domain, as the Material contract allows.
            return (Mat3::repeat(f64::NAN), f64::INFINITY);
        }
        let noel = i32::try_from(particle + 1).unwrap_or(i32::MAX);
        let (s, sse, pnewdt, _) = self.lib.call(f, &self.props, noel);
        let sym = self.lib.symbol;
        if pnewdt < 1.0 {
            self.fail(format!(
                "UMAT `{sym}` asked for PNEWDT = {pnewdt} < 1 at particle {noel} (NOEL) of its batch, \
                 F = {:?}: deform evaluates the routine as a stress function and cannot cut \
                 the increment; lower dt or the load",
                f.as_slice()
            ));
            return nan;
        }
        if !(s.iter().all(|x| x.is_finite()) && sse.is_finite()) {
            self.fail(format!(
                "UMAT `{sym}` returned a non-finite STRESS or SSE at particle {noel} (NOEL) of its batch, \
                 F = {:?} (det F = {j:e})",
                f.as_slice()
            ));
            return nan;
        }
        let sigma = Mat3::new(s[0], s[3], s[4], s[3], s[1], s[5], s[4], s[5], s[2]);
        let finv_t = f
            .try_inverse()
            .unwrap_or(Mat3::repeat(f64::NAN))
            .transpose();
        (sigma * finv_t * j, sse)
    }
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
