//! Checkpoints of the explicit SPH solver: every bit a later step depends on, so that a
//! solver restored from a checkpoint continues **bit-identically** to one that never
//! stopped (`deform run --checkpoint-every` / `--resume`, through
//! `deform_core::solver::Solver::save_state`).
//!
//! What is state: positions, velocities, the Newmark accelerations, the internal forces
//! of the last evaluation (the next step starts from them; recomputing them from F Fp⁻¹
//! would round differently from the return that produced them), the external and
//! collider forces the observers report, Fp⁻¹ and the plastic state, the history rows of
//! laws with a history, time and the step counters. The neighbours, gradients, weights,
//! kinematics, materials and colliders come from the scene the solver is rebuilt from
//! (the driver checks the scene's physics hash); the particle count, the history width
//! and whether there is plasticity are checked here.
//!
//! Only the explicit integrator writes checkpoints: an implicit step also carries solver
//! state between steps (a reused factor, the quasi-Newton pairs), which is not saved, so
//! [`SphSolver::save_state`] declines and `deform run --checkpoint-every` says the
//! solver cannot write checkpoints.
//!
//! Layout (little-endian): magic `DFMSPHCK`, version (u32), particle count (u64),
//! collider count (u64), history width (u64), plasticity flag (u8), then the sections in
//! the order of [`SphSolver::save_state`] as raw `f64`s, and a trailing FNV-1a 64 digest
//! of all preceding bytes. A checkpoint file puts the header of `deform_scene::checkpoint`
//! (the scene's physics hash) before this blob.

use deform_core::{Mat3, PlasticState, Vec3};
use deform_scene::checkpoint::fnv1a;

use crate::solver::SphSolver;

/// First bytes of an SPH state blob.
pub const MAGIC: [u8; 8] = *b"DFMSPHCK";
/// Format version written and read by this build.
pub const VERSION: u32 = 1;

struct Writer<'a>(&'a mut Vec<u8>);

impl Writer<'_> {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn vecs(&mut self, v: &[Vec3<f64>]) {
        for a in v {
            a.iter().for_each(|x| self.f64(*x));
        }
    }
    fn mats(&mut self, m: &[Mat3<f64>]) {
        for a in m {
            a.iter().for_each(|x| self.f64(*x));
        }
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let s = self
            .b
            .get(self.at..self.at + n)
            .ok_or("truncated SPH checkpoint")?;
        self.at += n;
        Ok(s)
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn vecs(&mut self, n: usize) -> Result<Vec<Vec3<f64>>, String> {
        (0..n)
            .map(|_| Ok(Vec3::new(self.f64()?, self.f64()?, self.f64()?)))
            .collect()
    }
    fn mats(&mut self, n: usize) -> Result<Vec<Mat3<f64>>, String> {
        (0..n)
            .map(|_| {
                let mut m = Mat3::zeros();
                for x in m.iter_mut() {
                    *x = self.f64()?;
                }
                Ok(m)
            })
            .collect()
    }
}

impl SphSolver {
    /// Appends the solver's state to `out` (module docs); returns false, writing
    /// nothing, for an implicit integrator.
    pub fn save_state(&self, out: &mut Vec<u8>) -> bool {
        if self.params.integrator.is_implicit() {
            return false;
        }
        let start = out.len();
        let n = self.x.len();
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        let mut w = Writer(out);
        w.u64(n as u64);
        w.u64(self.collider_force.len() as u64);
        w.u64(self.history.as_ref().map_or(0, |h| h.width()) as u64);
        w.0.push(u8::from(self.plastic.is_some()));
        w.f64(self.time);
        w.f64(self.time_next);
        w.u64(self.stats.steps);
        w.u64(self.stats.total_newton_iterations);
        w.u64(self.stats.plastic_flowed as u64);
        w.vecs(&self.x);
        w.vecs(&self.v);
        w.vecs(&self.a);
        w.vecs(&self.fields.force);
        w.vecs(&self.f_ext);
        w.vecs(&self.collider_force);
        if let Some(p) = &self.plastic {
            w.mats(&p.fp_inv);
            for s in &p.state {
                w.f64(s.plastic_strain);
                w.f64(s.volume_ratio);
            }
        }
        if let Some(h) = &self.history {
            h.rows().iter().for_each(|x| w.f64(*x));
        }
        let digest = fnv1a(&out[start..]);
        out.extend_from_slice(&digest.to_le_bytes());
        true
    }

    /// Restores a state written by [`SphSolver::save_state`] of a solver built from the
    /// same scene; on error the solver is unchanged.
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        if bytes.len() < 8 + 4 + 8 || bytes[..8] != MAGIC {
            return Err("not an SPH checkpoint (bad magic)".into());
        }
        let (body, tail) = bytes.split_at(bytes.len() - 8);
        if fnv1a(body).to_le_bytes() != tail {
            return Err("SPH checkpoint digest mismatch (the file is damaged)".into());
        }
        let version = u32::from_le_bytes(body[8..12].try_into().unwrap());
        if version != VERSION {
            return Err(format!(
                "SPH checkpoint format version {version}, this build reads {VERSION}"
            ));
        }
        if self.params.integrator.is_implicit() {
            return Err("the implicit SPH integrators do not restore checkpoints".into());
        }
        let mut r = Reader { b: body, at: 12 };
        let n = r.u64()? as usize;
        let colliders = r.u64()? as usize;
        let width = r.u64()? as usize;
        let plastic = r.take(1)?[0] != 0;
        let mine = (
            self.x.len(),
            self.collider_force.len(),
            self.history.as_ref().map_or(0, |h| h.width()),
            self.plastic.is_some(),
        );
        if (n, colliders, width, plastic) != mine {
            return Err(format!(
                "SPH checkpoint of {n} particles, {colliders} colliders, history rows {width} wide, plasticity {plastic}; this solver has {}, {}, {}, {}",
                mine.0, mine.1, mine.2, mine.3
            ));
        }
        let time = r.f64()?;
        let time_next = r.f64()?;
        let steps = r.u64()?;
        let newton = r.u64()?;
        let flowed = r.u64()? as usize;
        let x = r.vecs(n)?;
        let v = r.vecs(n)?;
        let a = r.vecs(n)?;
        let force = r.vecs(n)?;
        let f_ext = r.vecs(n)?;
        let collider_force = r.vecs(colliders)?;
        let plastic = if plastic {
            let fp_inv = r.mats(n)?;
            let state = (0..n)
                .map(|_| {
                    Ok(PlasticState {
                        plastic_strain: r.f64()?,
                        volume_ratio: r.f64()?,
                    })
                })
                .collect::<Result<Vec<_>, String>>()?;
            Some((fp_inv, state))
        } else {
            None
        };
        let rows = (0..n * width)
            .map(|_| r.f64())
            .collect::<Result<Vec<_>, String>>()?;
        if r.at != body.len() {
            return Err("SPH checkpoint has trailing bytes".into());
        }
        // All read: now change the solver.
        self.time = time;
        self.time_next = time_next;
        self.stats.steps = steps;
        self.stats.total_newton_iterations = newton;
        self.stats.plastic_flowed = flowed;
        self.x = x;
        self.v = v;
        self.a = a;
        self.f_ext = f_ext;
        self.collider_force = collider_force;
        if let (Some(p), Some((fp_inv, state))) = (self.plastic.as_mut(), plastic) {
            p.fp_inv = fp_inv;
            p.state = state;
        }
        if let Some(h) = self.history.as_mut() {
            h.set_rows(rows);
        }
        // F, Fe and the stress of the frames from the restored state; then the forces
        // the next step starts from, exactly as they were.
        self.refresh_forces();
        self.fields.force = force;
        Ok(())
    }
}
