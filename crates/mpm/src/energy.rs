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
//! from it. Anything else (the first call, a law without the fused evaluation, a state
//! changed through `particles_mut` or a restored checkpoint) computes them as before,
//! so results are the same bits with or without the pass.

use std::sync::atomic::{AtomicBool, Ordering};

use deform_core::{Mat3, Material, Real};
use rayon::prelude::*;

use crate::particles::Particles;
use crate::MaterialGroup;

const CHUNK: usize = 1024;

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

    /// The pass at the end of step number `steps` (when wanted and some law is fused).
    pub(crate) fn end_of_step(
        &mut self,
        parts: &Particles<T>,
        materials: &[MaterialGroup<T>],
        steps: u64,
    ) {
        self.valid_at = None;
        if !self.wanted.load(Ordering::Relaxed) || !self.fused.iter().any(|&f| f) {
            return;
        }
        let n = parts.len();
        self.tau.resize(n, Mat3::zeros());
        self.psi.resize(n, T::zero());
        let fused = &self.fused;
        parts
            .f
            .par_chunks(CHUNK)
            .zip(parts.material.par_chunks(CHUNK))
            .zip(self.tau.par_chunks_mut(CHUNK))
            .zip(self.psi.par_chunks_mut(CHUNK))
            .for_each(|(((f, m), tau), psi)| {
                let mut k = 0;
                while k < m.len() {
                    let id = m[k] as usize;
                    let mut e = k + 1;
                    while e < m.len() && m[e] as usize == id {
                        e += 1;
                    }
                    if fused[id] {
                        let law: &dyn Material<T> = &*materials[id].law;
                        law.kirchhoff_energy_batch(&f[k..e], &mut tau[k..e], &mut psi[k..e]);
                    }
                    k = e;
                }
            });
        self.valid_at = Some(steps);
    }
}
