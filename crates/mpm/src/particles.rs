//! Struct-of-arrays particle storage: position, velocity, affine velocity C, elastic
//! deformation gradient Fe (the total F for a law with a history), plastic state (only
//! when some material is plastic), the history rows of laws with a history (only when
//! some material has one: `history_width` scalars per particle, the row of the widest
//! such law, unused by the particles of other laws), rest volume V⁰, mass, material id
//! and the particle's original index (particles are physically re-ordered by grid
//! block now and then; `id` is how they are reported).

use deform_core::{Mat3, PlasticState, Real, Vec3};

/// The particle columns. All have the same length except `plastic`, which is empty
/// when no material is plastic, and `history`, which has `history_width` entries per
/// particle (none when no material has a history).
#[derive(Clone, Debug, Default)]
pub struct Particles<T: Real> {
    pub(crate) x: Vec<Vec3<T>>,
    pub(crate) v: Vec<Vec3<T>>,
    pub(crate) c: Vec<Mat3<T>>,
    pub(crate) f: Vec<Mat3<T>>,
    pub(crate) plastic: Vec<PlasticState<T>>,
    /// History rows, `history_width` scalars per particle, back to back.
    pub(crate) history: Vec<T>,
    /// Scalars per history row (0: no history column).
    pub(crate) history_width: usize,
    pub(crate) vol0: Vec<T>,
    pub(crate) mass: Vec<T>,
    pub(crate) material: Vec<u32>,
    pub(crate) id: Vec<u32>,
    /// slot_of[id] = current index of particle `id`.
    pub(crate) slot_of: Vec<u32>,
    scratch: Scratch<T>,
}

#[derive(Clone, Debug, Default)]
struct Scratch<T: Real> {
    v3: Vec<Vec3<T>>,
    m3: Vec<Mat3<T>>,
    s: Vec<T>,
    u: Vec<u32>,
    ps: Vec<PlasticState<T>>,
    h: Vec<T>,
}

impl<T: Real> Particles<T> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends one particle; keeps the columns in step.
    pub(crate) fn push(
        &mut self,
        x: Vec3<T>,
        v: Vec3<T>,
        c: Mat3<T>,
        f: Mat3<T>,
        vol0: T,
        mass: T,
        material: u32,
    ) {
        let id = self.x.len() as u32;
        self.x.push(x);
        self.v.push(v);
        self.c.push(c);
        self.f.push(f);
        self.vol0.push(vol0);
        self.mass.push(mass);
        self.material.push(material);
        self.id.push(id);
        self.slot_of.push(id);
    }

    /// Positions, m (current storage order).
    pub fn positions(&self) -> &[Vec3<T>] {
        &self.x
    }
    /// Velocities, m/s.
    pub fn velocities(&self) -> &[Vec3<T>] {
        &self.v
    }
    /// Mutable velocities, m/s (for tests and drivers that perturb the state).
    pub fn velocities_mut(&mut self) -> &mut [Vec3<T>] {
        &mut self.v
    }
    /// Affine velocity fields C, 1/s.
    pub fn affine(&self) -> &[Mat3<T>] {
        &self.c
    }
    /// Mutable affine velocity fields C, 1/s.
    pub fn affine_mut(&mut self) -> &mut [Mat3<T>] {
        &mut self.c
    }
    /// Mutable positions, m (a driver that moves particles must keep them in the domain).
    pub fn positions_mut(&mut self) -> &mut [Vec3<T>] {
        &mut self.x
    }
    /// Mutable deformation gradients.
    pub fn deformation_gradients_mut(&mut self) -> &mut [Mat3<T>] {
        &mut self.f
    }
    /// Plastic states (empty when no material is plastic).
    pub fn plastic_states(&self) -> &[PlasticState<T>] {
        &self.plastic
    }
    /// History rows of the laws with a history, [`Particles::history_width`] scalars
    /// per particle in storage order (empty when no law has one).
    pub fn history(&self) -> &[T] {
        &self.history
    }
    /// Scalars per history row (0 when no law has a history).
    pub fn history_width(&self) -> usize {
        self.history_width
    }
    /// The history row of the particle in storage slot `slot` (empty when no law has a
    /// history).
    pub fn history_row(&self, slot: usize) -> &[T] {
        let w = self.history_width;
        self.history.get(slot * w..(slot + 1) * w).unwrap_or(&[])
    }
    /// Elastic deformation gradients Fe (the total F for a law with a history).
    pub fn deformation_gradients(&self) -> &[Mat3<T>] {
        &self.f
    }
    /// Masses, kg.
    pub fn masses(&self) -> &[T] {
        &self.mass
    }
    /// Rest volumes V⁰, m³.
    pub fn rest_volumes(&self) -> &[T] {
        &self.vol0
    }
    /// Material ids.
    pub fn materials(&self) -> &[u32] {
        &self.material
    }
    /// Original index of each stored particle.
    pub fn ids(&self) -> &[u32] {
        &self.id
    }

    /// Re-orders every column so that new slot k holds old slot `order[k]`.
    pub(crate) fn permute(&mut self, order: &[u32]) {
        fn apply<X: Copy>(col: &mut Vec<X>, tmp: &mut Vec<X>, order: &[u32]) {
            if col.is_empty() {
                return;
            }
            tmp.clear();
            tmp.extend(order.iter().map(|&o| col[o as usize]));
            std::mem::swap(col, tmp);
        }
        let s = &mut self.scratch;
        apply(&mut self.x, &mut s.v3, order);
        apply(&mut self.v, &mut s.v3, order);
        apply(&mut self.c, &mut s.m3, order);
        apply(&mut self.f, &mut s.m3, order);
        apply(&mut self.vol0, &mut s.s, order);
        apply(&mut self.mass, &mut s.s, order);
        apply(&mut self.material, &mut s.u, order);
        apply(&mut self.id, &mut s.u, order);
        apply(&mut self.plastic, &mut s.ps, order);
        let w = self.history_width;
        if w > 0 && !self.history.is_empty() {
            s.h.clear();
            for &o in order {
                let o = o as usize;
                s.h.extend_from_slice(&self.history[o * w..(o + 1) * w]);
            }
            std::mem::swap(&mut self.history, &mut s.h);
        }
        for (slot, &id) in self.id.iter().enumerate() {
            self.slot_of[id as usize] = slot as u32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The history rows move with their particles when the columns are re-ordered.
    #[test]
    fn permute_moves_history_rows_with_their_particles() {
        let mut p = Particles::<f64>::default();
        for k in 0..5 {
            let x = Vec3::new(k as f64, 0.0, 0.0);
            p.push(x, x, Mat3::zeros(), Mat3::identity(), 1.0, 1.0, 0);
        }
        p.history_width = 3;
        p.history = (0..15).map(|q| q as f64).collect();
        p.permute(&[3, 0, 4, 1, 2]);
        for slot in 0..5 {
            let id = p.id[slot] as usize;
            assert_eq!(p.x[slot].x, id as f64);
            let want: Vec<f64> = (0..3).map(|q| (3 * id + q) as f64).collect();
            assert_eq!(p.history_row(slot), want.as_slice());
            assert_eq!(p.slot_of[id] as usize, slot);
        }
    }
}
