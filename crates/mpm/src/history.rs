//! The history pass and the stress of laws with a history
//! (`deform_core::material::history`, e.g. an Abaqus UMAT with state variables).
//!
//! After G2P has advanced every particle's (total) F from F_n to F_{n+1}, the pass
//! advances the history row of each particle of such a law (the state at t_n → the
//! state at t_{n+1}: stress, energy, the routine's state variables), through the law's
//! batched method on contiguous runs of particles of that material, in parallel chunks.
//! The next P2G then scatters the stress of the row ([`kirchhoff_one`]). Rows are
//! `Particles::history_width` scalars apart; a law whose row is shorter (two history
//! laws of different widths in one scene) is called one particle at a time. Skipped
//! entirely when no material has a history.

use deform_core::material::{HistoryLaw, Increment};
use deform_core::{Mat3, Real};
use rayon::prelude::*;

use crate::particles::Particles;
use crate::MaterialGroup;

const CHUNK: usize = 1024;

/// Advances the history rows of every particle of a law with a history over `inc`.
pub(crate) fn history_pass<T: Real>(
    parts: &mut Particles<T>,
    materials: &[MaterialGroup<T>],
    inc: &Increment,
) {
    let w = parts.history_width;
    if w == 0 {
        return;
    }
    let Particles {
        f,
        history,
        material,
        id,
        ..
    } = parts;
    f.par_chunks(CHUNK)
        .zip(history.par_chunks_mut(CHUNK * w))
        .zip(material.par_chunks(CHUNK))
        .zip(id.par_chunks(CHUNK))
        .for_each(|(((f, h), m), ids)| {
            let mut k = 0;
            while k < m.len() {
                let mat = m[k];
                let mut e = k + 1;
                while e < m.len() && m[e] == mat {
                    e += 1;
                }
                if let Some(law) = materials[mat as usize].law.history() {
                    let n = law.len();
                    if n == w {
                        law.advance_batch(&f[k..e], &mut h[k * w..e * w], &ids[k..e], inc);
                    } else {
                        for i in k..e {
                            law.advance_batch(
                                &f[i..i + 1],
                                &mut h[i * w..i * w + n],
                                &ids[i..i + 1],
                                inc,
                            );
                        }
                    }
                }
                k = e;
            }
        });
}

/// The history row of `law` for the particle in storage slot `slot`.
#[inline]
pub(crate) fn row<'a, T: Real>(
    parts: &'a Particles<T>,
    law: &dyn HistoryLaw<T>,
    slot: usize,
) -> &'a [T] {
    let w = parts.history_width;
    &parts.history[slot * w..slot * w + law.len()]
}

/// τ of the particle in `slot` from its F and history row, Pa.
#[inline]
pub(crate) fn kirchhoff_one<T: Real>(
    parts: &Particles<T>,
    law: &dyn HistoryLaw<T>,
    slot: usize,
) -> Mat3<T> {
    let mut out = [Mat3::zeros()];
    law.kirchhoff_batch(&parts.f[slot..slot + 1], row(parts, law, slot), &mut out);
    out[0]
}

/// Stored energy density of the particle in `slot` from its F and history row, J/m³.
#[inline]
pub(crate) fn energy_one<T: Real>(parts: &Particles<T>, law: &dyn HistoryLaw<T>, slot: usize) -> T {
    let mut out = [T::zero()];
    law.energy_density_batch(&parts.f[slot..slot + 1], row(parts, law, slot), &mut out);
    out[0]
}
