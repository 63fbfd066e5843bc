//! The plastic pass: for the materials that have a plastic return, project the trial
//! elastic gradients (after G2P's F update) and update the plastic state, through the
//! material's batched method on contiguous runs of particles of that material. Skipped
//! entirely when no material is plastic.

use deform_core::{Mat3, PlasticState, Real};
use rayon::prelude::*;

use crate::energy::{fill_run, PassOut};
use crate::MaterialGroup;

pub(crate) const CHUNK: usize = 1024;

/// Runs the plastic return for every particle of a plastic material; returns how many
/// particles flowed. With `pre`, each run of particles then gets its τ and Ψ from the
/// returned state (`energy.rs`), in the same chunk.
pub(crate) fn plastic_pass<T: Real>(
    f: &mut [Mat3<T>],
    state: &mut [PlasticState<T>],
    material: &[u32],
    materials: &[MaterialGroup<T>],
    plastic: &[bool],
    pre: Option<PassOut<'_, T>>,
) -> usize {
    let chunk = |f: &mut [Mat3<T>],
                 s: &mut [PlasticState<T>],
                 m: &[u32],
                 mut out: Option<PassOut<'_, T>>| {
        let mut flowed = 0;
        let mut k = 0;
        while k < m.len() {
            let id = m[k];
            let mut e = k + 1;
            while e < m.len() && m[e] == id {
                e += 1;
            }
            if plastic[id as usize] {
                flowed += materials[id as usize]
                    .law
                    .plastic_return_batch(&mut f[k..e], &mut s[k..e]);
            }
            if let Some(o) = out.as_mut() {
                fill_run(
                    materials,
                    o.fused,
                    id as usize,
                    &f[k..e],
                    &mut o.tau[k..e],
                    &mut o.psi[k..e],
                );
            }
            k = e;
        }
        flowed
    };
    match pre {
        None => f
            .par_chunks_mut(CHUNK)
            .zip(state.par_chunks_mut(CHUNK))
            .zip(material.par_chunks(CHUNK))
            .map(|((f, s), m)| chunk(f, s, m, None))
            .sum(),
        Some(out) => {
            let fused = out.fused;
            f.par_chunks_mut(CHUNK)
                .zip(state.par_chunks_mut(CHUNK))
                .zip(material.par_chunks(CHUNK))
                .zip(out.tau.par_chunks_mut(CHUNK))
                .zip(out.psi.par_chunks_mut(CHUNK))
                .map(|((((f, s), m), tau), psi)| chunk(f, s, m, Some(PassOut { tau, psi, fused })))
                .sum()
        }
    }
}
