//! The stress and the elastic energy of the end-of-step state in one pass.
//!
//! A driver that writes a series row after every step (`deform run`) asks for the
//! elastic energy Σ V⁰ Ψ(F) of the state a step leaves, and the next step's P2G
//! evaluates τ(F) of the same state: for the fixed-corotated law both need the polar
//! decomposition of every F, so the row cost as much as the stress. Once a caller has
//! asked for [`Solver::diagnostics`](deform_core::solver::Solver::diagnostics), each
//! step therefore ends with one pass that writes τ and Ψ of every particle whose law
//! evaluates them together ([`Material::kirchhoff_energy_batch`], bit for bit the
//! separate calls) and has no history; the diagnostics read Ψ and the next P2G reads τ
//! from it. The pass runs inside the plastic pass's chunks (`plastic.rs`, right after
//! the return, so no extra parallel region per step), or on its own when no law is
//! plastic. Anything else (the first call, a law without the fused evaluation, a state
//! changed through `particles_mut` or a restored checkpoint) computes them as before,
//! so results are the same bits with or without the pass.

use std::sync::atomic::{AtomicBool, Ordering};

use deform_core::{Mat3, Material, Real};
use rayon::prelude::*;

use crate::MaterialGroup;

/// Particles per parallel task (the plastic pass's chunk).
pub(crate) const CHUNK: usize = crate::plastic::CHUNK;

/// τ and Ψ of the particles as a step left them (module docs).
pub(crate) struct Precomputed<T: Real> {
    /// Set by the first diagnostics call: from then on every step ends with the pass.
    wanted: AtomicBool,
    /// The step count at which `tau` and `psi` hold the particles' state (else stale).
    valid_at: Option<u64>,
    /// Per material: evaluated by the pass (a fused law without a history).
    fused: Vec<bool>,
    /// Kirchhoff stress per particle slot, Pa (only the `fused` materials' slots).
    tau: Vec<Mat3<T>>,
    /// Energy density per particle slot, J/m³ (the same slots).
    psi: Vec<T>,
    scratch_tau: Vec<Mat3<T>>,
    scratch_psi: Vec<T>,
}

impl<T: Real> Precomputed<T> {
    pub(crate) fn new(materials: &[MaterialGroup<T>]) -> Self {
        let fused = materials
            .iter()
            .map(|m| {
                m.law.history().is_none() && m.law.kirchhoff_energy_batch(&[], &mut [], &mut [])
            })
            .collect();
        Self {
            wanted: AtomicBool::new(false),
            valid_at: None,
            fused,
            tau: Vec::new(),
            psi: Vec::new(),
            scratch_tau: Vec::new(),
            scratch_psi: Vec::new(),
        }
    }

    /// A caller reads the diagnostics: precompute from the next step on.
    pub(crate) fn want(&self) {
        self.wanted.store(true, Ordering::Relaxed);
    }

    /// Forgets the precomputed values (the particles were changed from outside).
    pub(crate) fn invalidate(&mut self) {
        self.valid_at = None;
    }

    /// τ of every slot whose material is `fused`, if they hold the state at step
    /// `steps`, with the per-material flags.
    pub(crate) fn stress_at(&self, steps: u64) -> Option<(&[Mat3<T>], &[bool])> {
        (self.valid_at == Some(steps)).then_some((&self.tau[..], &self.fused[..]))
    }

    /// Ψ of every slot whose material is `fused`, as [`Self::stress_at`].
    pub(crate) fn energy_at(&self, steps: u64) -> Option<(&[T], &[bool])> {
        (self.valid_at == Some(steps)).then_some((&self.psi[..], &self.fused[..]))
    }

    /// Moves the values with their particles (`Particles::permute`'s `order`).
    pub(crate) fn permute(&mut self, order: &[u32]) {
        if self.valid_at.is_none() {
            return;
        }
        self.scratch_tau.clear();
        self.scratch_tau
            .extend(order.iter().map(|&o| self.tau[o as usize]));
        std::mem::swap(&mut self.tau, &mut self.scratch_tau);
        self.scratch_psi.clear();
        self.scratch_psi
            .extend(order.iter().map(|&o| self.psi[o as usize]));
        std::mem::swap(&mut self.psi, &mut self.scratch_psi);
    }

    /// Starts the pass of a step over `n` particles: `None` (and the values stale)
    /// unless a caller reads the diagnostics and some law is fused; else the buffers to
    /// fill ([`fill_run`], from the plastic pass's chunks or [`fill`]), after which
    /// [`Self::finish`] marks them valid.
    pub(crate) fn begin(&mut self, n: usize) -> Option<PassOut<'_, T>> {
        self.valid_at = None;
        if !self.wanted.load(Ordering::Relaxed) || !self.fused.iter().any(|&f| f) {
            return None;
        }
        self.tau.resize(n, Mat3::zeros());
        self.psi.resize(n, T::zero());
        Some(PassOut {
            tau: &mut self.tau,
            psi: &mut self.psi,
            fused: &self.fused,
        })
    }

    /// The buffers of [`Self::begin`] hold the state at step count `steps`.
    pub(crate) fn finish(&mut self, steps: u64) {
        self.valid_at = Some(steps);
    }
}

/// The buffers of one pass ([`Precomputed::begin`]).
pub(crate) struct PassOut<'a, T: Real> {
    pub tau: &'a mut [Mat3<T>],
    pub psi: &'a mut [T],
    pub fused: &'a [bool],
}

/// τ and Ψ of one run of particles of material `id` (`f`, `tau`, `psi` the run's
/// slots), if that material is fused.
#[inline]
pub(crate) fn fill_run<T: Real>(
    materials: &[MaterialGroup<T>],
    fused: &[bool],
    id: usize,
    f: &[Mat3<T>],
    tau: &mut [Mat3<T>],
    psi: &mut [T],
) {
    if fused[id] {
        let law: &dyn Material<T> = &*materials[id].law;
        law.kirchhoff_energy_batch(f, tau, psi);
    }
}

/// The pass on its own (when no plastic pass runs), in chunks of runs of one material.
pub(crate) fn fill<T: Real>(
    out: PassOut<'_, T>,
    f: &[Mat3<T>],
    material: &[u32],
    materials: &[MaterialGroup<T>],
) {
    let fused = out.fused;
    f.par_chunks(CHUNK)
        .zip(material.par_chunks(CHUNK))
        .zip(out.tau.par_chunks_mut(CHUNK))
        .zip(out.psi.par_chunks_mut(CHUNK))
        .for_each(|(((f, m), tau), psi)| {
            let mut k = 0;
            while k < m.len() {
                let id = m[k] as usize;
                let mut e = k + 1;
                while e < m.len() && m[e] as usize == id {
                    e += 1;
                }
                fill_run(
                    materials,
                    fused,
                    id,
                    &f[k..e],
                    &mut tau[k..e],
                    &mut psi[k..e],
                );
                k = e;
            }
        });
}
