//! Checkpoints of the MPM solver state: every bit a later step depends on, so that a
//! solver restored from a checkpoint continues **bit-identically** to one that never
//! stopped.
//!
//! What is state and what is not: the particle columns in their current storage order
//! (position, velocity, affine C, Fe, plastic state, the history rows of laws with a
//! history such as a UMAT's STATEV, V⁰, mass, material, id — the storage order fixes
//! every summation order), time, step count (the periodic
//! re-sort), the last |v|max (the next `stable_dt`), each collider's motion, contact
//! rule, friction, torque reference point and shape, the last wrenches and probe
//! forces (what the observers report before the next step). The grid is rebuilt from
//! the particles at the start of every step and carries nothing over; materials,
//! probes' particle sets and parameters come from the scene the solver is rebuilt from,
//! and are checked against the checkpoint (parameters field by field, counts, a probe
//! membership digest, mesh fields by digest).
//!
//! Layout (all little-endian): magic `DFMMPMCK`, format version (u32), scalar size in
//! bytes (u32, 4 or 8), then the sections in the order of [`MpmSolver::save_state`],
//! scalars of the solver's precision written raw, `f64` for everything the solver keeps
//! in `f64`, and a trailing FNV-1a 64 digest of all preceding bytes. A checkpoint file
//! puts the header of `deform_scene::checkpoint` (the scene's physics hash) before this
//! blob.
//!
//! Versions: 1 has no history rows; 2 adds, after the count of plastic states, the
//! history row width (u64) and, after the plastic states, the rows (width scalars per
//! particle). A solver without a law with a history writes version 1, byte for byte
//! what builds before version 2 wrote; one with such a law writes version 2. Both are
//! read; restoring one into a solver whose history width differs is a mismatch error
//! naming the width.

use deform_core::collider::{Boundary, Collider, Keyframe, Motion, Pose, Shape};
use deform_core::solver::Wrench;
use deform_core::{Mat3, PlasticState, Real, Vec3};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::params::{Kernel, MpmParams, Transfer, Wall};
use crate::solver::MpmSolver;

/// First bytes of an MPM state blob.
pub const MAGIC: [u8; 8] = *b"DFMMPMCK";
/// Newest format version written by this build (module docs: version 1 is written
/// when no law has a history; restore accepts 1 and 2).
pub const VERSION: u32 = 2;

/// The format version of a solver whose history rows are `width` wide.
fn version_for(width: usize) -> u32 {
    if width == 0 {
        1
    } else {
        2
    }
}

/// Why a checkpoint could not be restored. The solver is left unchanged.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CheckpointError {
    /// The data does not start with [`MAGIC`].
    #[error("not an MPM checkpoint (bad magic)")]
    BadMagic,
    /// Written by another format version.
    #[error("checkpoint format version {found}, this build reads {expected}")]
    Version {
        /// Version in the file.
        found: u32,
        /// [`VERSION`] (the newest this build reads; version 1 is read too).
        expected: u32,
    },
    /// Truncated or otherwise malformed data.
    #[error("corrupt checkpoint: {0}")]
    Corrupt(String),
    /// The checkpoint belongs to a different setup than the solver restoring it.
    #[error(
        "checkpoint does not match this solver: {what} (checkpoint {found}, solver {expected})"
    )]
    Mismatch {
        /// Which quantity differs.
        what: String,
        /// Value in the checkpoint.
        found: String,
        /// Value in the solver.
        expected: String,
    },
}

/// FNV-1a, 64 bit (the digest of `deform_scene::checkpoint`).
pub use deform_scene::checkpoint::fnv1a;

struct W<'a>(&'a mut Vec<u8>);

impl W<'_> {
    fn u8(&mut self, x: u8) {
        self.0.push(x);
    }
    fn u32(&mut self, x: u32) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn u64(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn f64(&mut self, x: f64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn f64s(&mut self, x: &[f64]) {
        for &v in x {
            self.f64(v);
        }
    }
    fn t<T: Real>(&mut self, x: T) {
        if std::mem::size_of::<T>() == 4 {
            self.0.extend_from_slice(&(x.to_f64() as f32).to_le_bytes());
        } else {
            self.f64(x.to_f64());
        }
    }
    fn pose(&mut self, p: &Pose) {
        self.f64s(p.position.as_slice());
        let q = p.orientation.quaternion();
        self.f64s(&[q.w, q.i, q.j, q.k]);
    }
}

struct R<'a> {
    b: &'a [u8],
    at: usize,
}

type Res<X> = Result<X, CheckpointError>;

impl<'a> R<'a> {
    fn take(&mut self, n: usize) -> Res<&'a [u8]> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or_else(|| CheckpointError::Corrupt(format!("truncated at byte {}", self.at)))?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u8(&mut self) -> Res<u8> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Res<u32> {
        let s = self.take(4)?;
        Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }
    fn u64(&mut self) -> Res<u64> {
        let s = self.take(8)?;
        Ok(u64::from_le_bytes(std::array::from_fn(|i| s[i])))
    }
    fn len(&mut self, what: &str, limit: usize) -> Res<usize> {
        let n = self.u64()?;
        if n > limit as u64 {
            return Err(CheckpointError::Corrupt(format!(
                "{what}: count {n} exceeds the remaining data"
            )));
        }
        Ok(n as usize)
    }
    fn f64(&mut self) -> Res<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn f3(&mut self) -> Res<[f64; 3]> {
        Ok([self.f64()?, self.f64()?, self.f64()?])
    }
    fn t<T: Real>(&mut self) -> Res<T> {
        if std::mem::size_of::<T>() == 4 {
            let s = self.take(4)?;
            Ok(T::lit(f32::from_le_bytes([s[0], s[1], s[2], s[3]]) as f64))
        } else {
            Ok(T::lit(self.f64()?))
        }
    }
    fn pose(&mut self) -> Res<Pose> {
        let position = Vector3::from(self.f3()?);
        let (w, i, j, k) = (self.f64()?, self.f64()?, self.f64()?, self.f64()?);
        Ok(Pose {
            position,
            orientation: UnitQuaternion::new_unchecked(Quaternion::new(w, i, j, k)),
        })
    }
    fn remaining(&self) -> usize {
        self.b.len() - self.at
    }
}

fn write_params(w: &mut W<'_>, p: &MpmParams) {
    w.f64s(&p.domain_min);
    w.f64s(&p.domain_max);
    w.f64(p.dx);
    w.u8(p.kernel as u8);
    w.u8(p.transfer as u8);
    w.f64(p.flip_ratio);
    w.f64s(&p.gravity);
    w.f64(p.cfl);
    w.u8(p.wall as u8);
    w.f64(p.wall_thickness);
    w.f64(p.wall_friction);
    w.u64(p.sort_every as u64);
    w.u8(p.particle_pushout as u8);
    // Written only when not the default, so grid-contact checkpoints keep their bytes.
    if p.tool_contact != crate::params::ToolContact::Grid {
        w.u8(p.tool_contact as u8);
    }
}

fn write_motion(w: &mut W<'_>, m: &Motion) {
    match m {
        Motion::Static { pose } => {
            w.u8(0);
            w.pose(pose);
        }
        Motion::Constant {
            pose,
            linear_velocity,
            angular_velocity,
        } => {
            w.u8(1);
            w.pose(pose);
            w.f64s(linear_velocity);
            w.f64s(angular_velocity);
        }
        Motion::Keyframed { keyframes } => {
            w.u8(2);
            w.u64(keyframes.len() as u64);
            for k in keyframes {
                w.f64(k.time);
                w.f64s(&k.position);
                w.f64s(&k.orientation);
            }
        }
    }
}

fn read_motion(r: &mut R<'_>) -> Res<Motion> {
    Ok(match r.u8()? {
        0 => Motion::Static { pose: r.pose()? },
        1 => Motion::Constant {
            pose: r.pose()?,
            linear_velocity: r.f3()?,
            angular_velocity: r.f3()?,
        },
        2 => {
            let n = r.len("keyframes", r.remaining() / 64)?;
            let mut keyframes = Vec::with_capacity(n);
            for _ in 0..n {
                keyframes.push(Keyframe {
                    time: r.f64()?,
                    position: r.f3()?,
                    orientation: [r.f64()?, r.f64()?, r.f64()?, r.f64()?],
                });
            }
            Motion::Keyframed { keyframes }
        }
        t => return Err(CheckpointError::Corrupt(format!("unknown motion tag {t}"))),
    })
}

/// Shapes: primitives are stored exactly; a mesh field by its dimensions and digest
/// (it must come from the scene again).
fn write_shape(w: &mut W<'_>, s: &Shape) {
    match s {
        Shape::HalfSpace { normal } => {
            w.u8(0);
            w.f64s(normal);
        }
        Shape::Box { half_extents } => {
            w.u8(1);
            w.f64s(half_extents);
        }
        Shape::Sphere { radius } => {
            w.u8(2);
            w.f64(*radius);
        }
        Shape::Cylinder {
            radius,
            half_height,
            axis,
        } => {
            w.u8(3);
            w.f64(*radius);
            w.f64(*half_height);
            w.f64s(axis);
        }
        Shape::Mesh { sdf } => {
            w.u8(4);
            w.u64(mesh_digest(s).unwrap_or(0));
            w.f64s(&sdf.origin());
            w.f64(sdf.spacing());
        }
    }
}

fn mesh_digest(s: &Shape) -> Option<u64> {
    match s {
        Shape::Mesh { sdf } => {
            let mut bytes = Vec::with_capacity(sdf.values().len() * 8 + 64);
            for d in sdf.dims() {
                bytes.extend_from_slice(&(d as u64).to_le_bytes());
            }
            for v in sdf.values() {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
            Some(fnv1a(&bytes))
        }
        _ => None,
    }
}

/// Reads a shape; a mesh is taken from `current` after checking its digest.
fn read_shape(r: &mut R<'_>, current: &Shape, name: &str) -> Res<Shape> {
    Ok(match r.u8()? {
        0 => Shape::HalfSpace { normal: r.f3()? },
        1 => Shape::Box {
            half_extents: r.f3()?,
        },
        2 => Shape::Sphere { radius: r.f64()? },
        3 => Shape::Cylinder {
            radius: r.f64()?,
            half_height: r.f64()?,
            axis: r.f3()?,
        },
        4 => {
            let digest = r.u64()?;
            let _origin = r.f3()?;
            let _spacing = r.f64()?;
            let have = mesh_digest(current);
            if have != Some(digest) {
                return Err(CheckpointError::Mismatch {
                    what: format!("mesh of collider `{name}`"),
                    found: format!("{digest:016x}"),
                    expected: have.map_or("not a mesh".into(), |h| format!("{h:016x}")),
                });
            }
            current.clone()
        }
        t => return Err(CheckpointError::Corrupt(format!("unknown shape tag {t}"))),
    })
}

fn boundary_tag(b: Boundary) -> u8 {
    match b {
        Boundary::Sticky => 0,
        Boundary::Slip => 1,
        Boundary::Separate => 2,
    }
}

fn write_wrench(w: &mut W<'_>, x: &Wrench) {
    w.f64s(&x.force);
    w.f64s(&x.torque);
}

fn read_wrench(r: &mut R<'_>) -> Res<Wrench> {
    Ok(Wrench {
        force: r.f3()?,
        torque: r.f3()?,
    })
}

fn mismatch(what: &str, found: impl ToString, expected: impl ToString) -> CheckpointError {
    CheckpointError::Mismatch {
        what: what.into(),
        found: found.to_string(),
        expected: expected.to_string(),
    }
}

impl<T: Real> MpmSolver<T> {
    /// Appends the complete state to `out` (see the module docs for the layout).
    pub fn save_state(&self, out: &mut Vec<u8>) {
        let start = out.len();
        let mut w = W(out);
        let hw = self.parts.history_width;
        w.0.extend_from_slice(&MAGIC);
        w.u32(version_for(hw));
        w.u32(std::mem::size_of::<T>() as u32);
        let mut pbytes = Vec::new();
        write_params(&mut W(&mut pbytes), &self.params);
        w.u64(pbytes.len() as u64);
        w.0.extend_from_slice(&pbytes);
        let pa = &self.parts;
        w.u64(pa.len() as u64);
        w.u64(pa.plastic.len() as u64);
        if hw > 0 {
            w.u64(hw as u64);
        }
        w.u64(self.materials.len() as u64);
        w.u64(self.colliders.len() as u64);
        w.u64(self.probes.len() as u64);
        w.f64(self.time);
        w.u64(self.steps);
        w.f64(self.vmax);
        w.u64(self.flowed as u64);
        for c in &self.colliders {
            write_motion(&mut w, &c.motion);
            write_shape(&mut w, &c.shape);
            w.u8(boundary_tag(c.boundary));
            w.f64(c.friction);
            w.f64s(&c.reference_point);
        }
        for x in &self.wrenches {
            write_wrench(&mut w, x);
        }
        write_wrench(&mut w, &self.wall_wrench);
        for pr in &self.probes {
            w.u64(probe_digest(&pr.ids));
            w.f64s(&pr.momentum_before);
            w.f64s(&pr.force);
        }
        for x in &pa.x {
            x.iter().for_each(|&q| w.t(q));
        }
        for v in &pa.v {
            v.iter().for_each(|&q| w.t(q));
        }
        for c in &pa.c {
            c.iter().for_each(|&q| w.t(q));
        }
        for f in &pa.f {
            f.iter().for_each(|&q| w.t(q));
        }
        for p in &pa.plastic {
            w.t(p.plastic_strain);
            w.t(p.volume_ratio);
        }
        for &q in &pa.history {
            w.t(q);
        }
        for &q in &pa.vol0 {
            w.t(q);
        }
        for &q in &pa.mass {
            w.t(q);
        }
        for &m in &pa.material {
            w.u32(m);
        }
        for &i in &pa.id {
            w.u32(i);
        }
        let digest = fnv1a(&w.0[start..]);
        w.u64(digest);
    }

    /// Restores a state written by [`MpmSolver::save_state`] into a solver built from
    /// the same setup (same parameters, materials, particle count, colliders, probes).
    /// On error the solver is unchanged.
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<(), CheckpointError> {
        self.pre.invalidate();
        if bytes.len() < 8 || bytes[..8] != MAGIC {
            return Err(CheckpointError::BadMagic);
        }
        if bytes.len() < 24 {
            return Err(CheckpointError::Corrupt("too short".into()));
        }
        let (body, tail) = bytes.split_at(bytes.len() - 8);
        let mut r = R { b: body, at: 8 };
        let version = r.u32()?;
        if !(1..=VERSION).contains(&version) {
            return Err(CheckpointError::Version {
                found: version,
                expected: VERSION,
            });
        }
        let want = u64::from_le_bytes(std::array::from_fn(|i| tail[i]));
        if fnv1a(body) != want {
            return Err(CheckpointError::Corrupt("digest mismatch".into()));
        }
        let size = r.u32()?;
        if size as usize != std::mem::size_of::<T>() {
            return Err(mismatch(
                "scalar size (bytes)",
                size,
                std::mem::size_of::<T>(),
            ));
        }
        let plen = r.len("parameters", r.remaining())?;
        let pbytes = r.take(plen)?;
        let mut mine = Vec::new();
        write_params(&mut W(&mut mine), &self.params);
        if pbytes != mine.as_slice() {
            return Err(mismatch(
                "solver parameters (domain, dx, kernel, transfer, gravity, cfl, walls, sort_every, particle_pushout, tool_contact)",
                format!("digest {:016x}", fnv1a(pbytes)),
                format!("digest {:016x}", fnv1a(&mine)),
            ));
        }
        let n = r.u64()? as usize;
        let np = r.u64()? as usize;
        let hw = if version >= 2 { r.u64()? as usize } else { 0 };
        let nm = r.u64()? as usize;
        let nc = r.u64()? as usize;
        let npr = r.u64()? as usize;
        let checks = [
            ("particle count", n, self.parts.len()),
            ("plastic state count", np, self.parts.plastic.len()),
            (
                "history row width (scalars per particle of laws with a history, e.g. a UMAT's STATEV)",
                hw,
                self.parts.history_width,
            ),
            ("material count", nm, self.materials.len()),
            ("collider count", nc, self.colliders.len()),
            ("probe count", npr, self.probes.len()),
        ];
        for (what, found, expected) in checks {
            if found != expected {
                return Err(mismatch(what, found, expected));
            }
        }
        let time = r.f64()?;
        let steps = r.u64()?;
        let vmax = r.f64()?;
        let flowed = r.u64()? as usize;
        let mut colliders = Vec::with_capacity(nc);
        for c in &self.colliders {
            let motion = read_motion(&mut r)?;
            let shape = read_shape(&mut r, &c.shape, &c.name)?;
            let boundary = match r.u8()? {
                0 => Boundary::Sticky,
                1 => Boundary::Slip,
                2 => Boundary::Separate,
                t => return Err(CheckpointError::Corrupt(format!("unknown boundary {t}"))),
            };
            colliders.push(Collider {
                name: c.name.clone(),
                shape,
                motion,
                boundary,
                friction: r.f64()?,
                reference_point: r.f3()?,
            });
        }
        // What scene loading checks, checked again: a crafted or corrupt file is an
        // error here, never a panic later (a keyframed motion without keyframes or
        // with unsorted times, a non-unit quaternion, a bad shape).
        for c in &colliders {
            c.validate()
                .map_err(|e| CheckpointError::Corrupt(e.to_string()))?;
        }
        if !(time.is_finite() && time >= 0.0) {
            return Err(CheckpointError::Corrupt(format!("time {time} s")));
        }
        if !(vmax.is_finite() && vmax >= 0.0) {
            return Err(CheckpointError::Corrupt(format!("|v|max {vmax} m/s")));
        }
        let wrenches = (0..nc)
            .map(|_| read_wrench(&mut r))
            .collect::<Res<Vec<_>>>()?;
        let wall_wrench = read_wrench(&mut r)?;
        let mut probes = Vec::with_capacity(npr);
        for pr in &self.probes {
            let d = r.u64()?;
            if d != probe_digest(&pr.ids) {
                return Err(mismatch(
                    &format!("particles of probe `{}`", pr.probe.name),
                    format!("{d:016x}"),
                    format!("{:016x}", probe_digest(&pr.ids)),
                ));
            }
            probes.push((r.f3()?, r.f3()?));
        }
        let s = std::mem::size_of::<T>();
        let need = n * (26 * s + 8) + np * 2 * s + n * hw * s;
        if r.remaining() != need {
            return Err(CheckpointError::Corrupt(format!(
                "particle section is {} bytes, expected {need}",
                r.remaining()
            )));
        }
        let v3 = |r: &mut R<'_>| -> Res<Vec<Vec3<T>>> {
            (0..n)
                .map(|_| Ok(Vec3::new(r.t()?, r.t()?, r.t()?)))
                .collect()
        };
        let x = v3(&mut r)?;
        let v = v3(&mut r)?;
        let m3 = |r: &mut R<'_>| -> Res<Vec<Mat3<T>>> {
            (0..n)
                .map(|_| {
                    let mut m = Mat3::<T>::zeros();
                    for q in m.iter_mut() {
                        *q = r.t()?;
                    }
                    Ok(m)
                })
                .collect()
        };
        let c = m3(&mut r)?;
        let f = m3(&mut r)?;
        let plastic = (0..np)
            .map(|_| {
                Ok(PlasticState {
                    plastic_strain: r.t()?,
                    volume_ratio: r.t()?,
                })
            })
            .collect::<Res<Vec<PlasticState<T>>>>()?;
        let history = (0..n * hw).map(|_| r.t()).collect::<Res<Vec<T>>>()?;
        let vol0 = (0..n).map(|_| r.t()).collect::<Res<Vec<T>>>()?;
        let mass = (0..n).map(|_| r.t()).collect::<Res<Vec<T>>>()?;
        let material = (0..n).map(|_| r.u32()).collect::<Res<Vec<u32>>>()?;
        let id = (0..n).map(|_| r.u32()).collect::<Res<Vec<u32>>>()?;
        if let Some(&m) = material.iter().find(|&&m| m as usize >= nm) {
            return Err(CheckpointError::Corrupt(format!("material id {m} ≥ {nm}")));
        }
        let (lo, hi) = (self.params.domain_min, self.params.domain_max);
        for k in 0..n {
            let inside = (0..3).all(|d| {
                let q = x[k][d].to_f64();
                q.is_finite() && q >= lo[d] && q <= hi[d]
            });
            let finite = v[k]
                .iter()
                .chain(c[k].iter())
                .chain(f[k].iter())
                .all(|q| q.is_finite());
            let positive = vol0[k] > T::zero() && mass[k] > T::zero();
            if !(inside && finite && positive && vol0[k].is_finite() && mass[k].is_finite()) {
                return Err(CheckpointError::Corrupt(format!(
                    "particle in slot {k}: position outside the domain, or a non-finite velocity, C, F, or a non-positive volume or mass"
                )));
            }
        }
        if let Some(k) = plastic
            .iter()
            .position(|p| !(p.plastic_strain.is_finite() && p.volume_ratio.is_finite()))
        {
            return Err(CheckpointError::Corrupt(format!(
                "plastic state {k} is not finite"
            )));
        }
        if let Some(k) = history.iter().position(|q| !q.is_finite()) {
            return Err(CheckpointError::Corrupt(format!(
                "history row of slot {} is not finite",
                k / hw.max(1)
            )));
        }
        let mut slot_of = vec![u32::MAX; n];
        for (slot, &i) in id.iter().enumerate() {
            match slot_of.get_mut(i as usize) {
                Some(s) if *s == u32::MAX => *s = slot as u32,
                _ => {
                    return Err(CheckpointError::Corrupt(format!(
                        "particle ids are not a permutation (id {i})"
                    )))
                }
            }
        }
        // Everything parsed: commit.
        let pa = &mut self.parts;
        pa.x = x;
        pa.v = v;
        pa.c = c;
        pa.f = f;
        pa.plastic = plastic;
        pa.history = history;
        pa.vol0 = vol0;
        pa.mass = mass;
        pa.material = material;
        pa.id = id;
        pa.slot_of = slot_of;
        self.time = time;
        self.steps = steps;
        self.vmax = vmax;
        self.flowed = flowed;
        self.colliders = colliders;
        self.wrenches = wrenches;
        self.wall_wrench = wall_wrench;
        for (pr, (mb, force)) in self.probes.iter_mut().zip(probes) {
            pr.momentum_before = mb;
            pr.force = force;
        }
        self.update_wave_speed();
        Ok(())
    }
}

fn probe_digest(ids: &[u32]) -> u64 {
    let bytes: Vec<u8> = ids.iter().flat_map(|i| i.to_le_bytes()).collect();
    fnv1a(&bytes)
}

// Keep the enums' discriminants stable in the format.
const _: () = {
    assert!(Kernel::Quadratic as u8 == 0 && Kernel::Cubic as u8 == 1);
    assert!(Transfer::Apic as u8 == 0 && Transfer::PicFlip as u8 == 1);
    assert!(Wall::None as u8 == 0 && Wall::Separate as u8 == 3);
};
