//! Laws with a history (`deform_core::material::history`: the `viscoelastic` law's
//! Maxwell branches, an Abaqus UMAT with state variables) in the explicit SPH solver.
//!
//! Every particle of such a law carries a row of [`HistoryLaw::len`] scalars (rows are
//! `width` apart, the widest law's length; a particle of a law without a history has
//! an unused row). The solver keeps the contract of `material/history.rs`, as the MPM
//! solver does:
//!
//! * F is the total deformation gradient of the corrected gradients; the solver does no
//!   plastic return for these laws (the law does its own), so Fe = F;
//! * rows are initialised at construction from the initial F;
//! * the stress of a particle is P = τ(F, row) F⁻ᵀ ([`History::first_piola`]) and its
//!   energy Ψ(F, row) ([`History::energy_density`]): both read the row, neither changes
//!   it;
//! * in each explicit step, once the new positions have given F_{n+1}, the rows are
//!   advanced over [t_n, t_n + dt] ([`History::advance`]) before the forces at t_{n+1}
//!   are formed from them.
//!
//! Particle ids are the particles' indices (the order in which they were sampled, as in
//! SPH frames). Implicit integrators are refused for these laws
//! ([`crate::SphSolver::new`]): a Newton iteration evaluates trial states that must not
//! advance the history, and the energy its line search minimises is not the
//! incremental potential of a history law.

use deform_core::material::{HistoryLaw, Increment};
use deform_core::Mat3;
use rayon::prelude::*;

use crate::forces::Group;

const CHUNK: usize = 256;

/// The history rows of every particle.
#[derive(Clone, Debug)]
pub struct History {
    width: usize,
    rows: Vec<f64>,
    ids: Vec<u32>,
}

impl History {
    /// Rows for the particles of `groups` whose law has a history, initialised from
    /// their deformation gradients `f`; `None` when no law has one.
    pub(crate) fn new(groups: &[Group], f: &[Mat3<f64>]) -> Option<Self> {
        let width = groups
            .iter()
            .filter_map(|g| g.material.history().map(|h| h.len()))
            .max()?;
        let n = f.len();
        let mut h = Self {
            width,
            rows: vec![0.0; n * width],
            ids: (0..n as u32).collect(),
        };
        for g in groups {
            if let Some(law) = g.material.history() {
                for i in g.range.clone() {
                    let row = &mut h.rows[i * width..i * width + law.len()];
                    law.init(&f[i], i as u32, row);
                }
            }
        }
        Some(h)
    }

    /// Scalars between the starts of two rows.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Every row, back to back (`width` scalars per particle).
    pub fn rows(&self) -> &[f64] {
        &self.rows
    }

    /// Replaces every row (a restored checkpoint); `rows` has the length of
    /// [`Self::rows`].
    pub(crate) fn set_rows(&mut self, rows: Vec<f64>) {
        debug_assert_eq!(rows.len(), self.rows.len());
        self.rows = rows;
    }

    /// The row of particle `i` under `law`.
    pub fn row(&self, law: &dyn HistoryLaw<f64>, i: usize) -> &[f64] {
        &self.rows[i * self.width..i * self.width + law.len()]
    }

    /// Advances the rows of every particle of a law with a history over `inc`, at whose
    /// end the deformation gradients are `f`.
    pub(crate) fn advance(&mut self, groups: &[Group], f: &[Mat3<f64>], inc: &Increment) {
        let w = self.width;
        for g in groups {
            let Some(law) = g.material.history() else {
                continue;
            };
            let r = g.range.clone();
            let n = law.len();
            f[r.clone()]
                .par_chunks(CHUNK)
                .zip(self.rows[r.start * w..r.end * w].par_chunks_mut(CHUNK * w))
                .zip(self.ids[r].par_chunks(CHUNK))
                .for_each(|((f, h), ids)| {
                    if n == w {
                        law.advance_batch(f, h, ids, inc);
                    } else {
                        for k in 0..f.len() {
                            law.advance_batch(
                                &f[k..k + 1],
                                &mut h[k * w..k * w + n],
                                &ids[k..k + 1],
                                inc,
                            );
                        }
                    }
                });
        }
    }

    /// First Piola stress P = τ F⁻ᵀ of the particles `start..start + f.len()` of `law`
    /// into `p` (NaN where F is singular: the step's state check then stops the run).
    pub(crate) fn first_piola(
        &self,
        law: &dyn HistoryLaw<f64>,
        start: usize,
        f: &[Mat3<f64>],
        p: &mut [Mat3<f64>],
    ) {
        // τ of the run in one batch (rows are contiguous when the law's row is the
        // widest), else particle by particle; then P = τ F⁻ᵀ in place.
        let (w, n) = (self.width, law.len());
        if n == w {
            law.kirchhoff_batch(f, &self.rows[start * w..(start + f.len()) * w], p);
        } else {
            for (k, (f, p)) in f.iter().zip(p.iter_mut()).enumerate() {
                let i = start + k;
                law.kirchhoff_batch(
                    std::slice::from_ref(f),
                    &self.rows[i * w..i * w + n],
                    std::slice::from_mut(p),
                );
            }
        }
        for (f, p) in f.iter().zip(p.iter_mut()) {
            *p = match f.try_inverse() {
                Some(fi) => *p * fi.transpose(),
                None => Mat3::from_element(f64::NAN),
            };
        }
    }

    /// Stored energy density of the particles `start..start + f.len()` of `law` into
    /// `psi`, J/m³.
    pub(crate) fn energy_density(
        &self,
        law: &dyn HistoryLaw<f64>,
        start: usize,
        f: &[Mat3<f64>],
        psi: &mut [f64],
    ) {
        let (w, n) = (self.width, law.len());
        if n == w {
            law.energy_density_batch(f, &self.rows[start * w..(start + f.len()) * w], psi);
            return;
        }
        for (k, (f, psi)) in f.iter().zip(psi.iter_mut()).enumerate() {
            let i = start + k;
            law.energy_density_batch(
                std::slice::from_ref(f),
                &self.rows[i * w..i * w + n],
                std::slice::from_mut(psi),
            );
        }
    }
}
