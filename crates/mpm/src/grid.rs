//! The sparse block grid: 4×4×4-node blocks allocated only where particles are, a hash
//! map from block coordinates to block ids, and the per-step binning of particles into
//! blocks (a stable counting sort), with the blocks of particles split into 8 colours
//! by coordinate parity for the scatter.
//!
//! A particle belongs to the block of its kernel's first node (`base`). Its stencil,
//! base … base + 3 at most, lies in that block and the next one along each axis, so
//! the 2×2×2 *neighbourhoods* of two particle blocks of the same colour (same parity of
//! every block coordinate) are disjoint: their scatters can run in parallel.

use deform_core::{Real, Vec3};
use rayon::prelude::*;

use crate::kernel::Stencil;

/// Nodes per block side.
pub(crate) const BLOCK: i32 = 4;
/// Nodes per block.
pub(crate) const BLOCK_NODES: usize = 64;
/// Local scratch side: a particle block's neighbourhood is 8 nodes wide.
pub(crate) const LOCAL: usize = 8;
/// Nodes in a local scratch.
pub(crate) const LOCAL_NODES: usize = LOCAL * LOCAL * LOCAL;

const EMPTY: u32 = u32::MAX;
const KEY_BIAS: i64 = 1 << 20;

/// Particles per parallel task of the binning.
const BIN_CHUNK: usize = 4096;

#[inline(always)]
fn pack(c: [i32; 3]) -> u64 {
    let p = |x: i32| ((x as i64 + KEY_BIAS) as u64) & 0x1f_ffff;
    (p(c[0]) << 42) | (p(c[1]) << 21) | p(c[2])
}

/// Inverse of [`pack`] (block coordinates are within ±2²⁰ by the domain check).
#[inline(always)]
fn unpack(key: u64) -> [i32; 3] {
    let u = |s: u32| (((key >> s) & 0x1f_ffff) as i64 - KEY_BIAS) as i32;
    [u(42), u(21), u(0)]
}

/// Open-addressing hash map from packed block coordinates to block ids. Cleared in
/// O(1) per step by a generation stamp; grows (allocates) only when it gets fuller.
#[derive(Clone, Debug, Default)]
pub(crate) struct BlockMap {
    keys: Vec<u64>,
    vals: Vec<u32>,
    stamps: Vec<u32>,
    stamp: u32,
    len: usize,
}

impl BlockMap {
    fn reset(&mut self) {
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.stamps.iter_mut().for_each(|s| *s = 0);
            self.stamp = 1;
        }
        self.len = 0;
    }

    #[inline(always)]
    fn slot(&self, key: u64) -> usize {
        (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 20) as usize & (self.keys.len() - 1)
    }

    fn grow(&mut self) {
        let cap = (self.keys.len() * 2).max(1024);
        let old: Vec<(u64, u32)> = (0..self.keys.len())
            .filter(|&i| self.stamps[i] == self.stamp)
            .map(|i| (self.keys[i], self.vals[i]))
            .collect();
        self.keys = vec![0; cap];
        self.vals = vec![EMPTY; cap];
        self.stamps = vec![0; cap];
        if self.stamp == 0 {
            self.stamp = 1;
        }
        for (k, v) in old {
            let mut s = self.slot(k);
            while self.stamps[s] == self.stamp {
                s = (s + 1) & (cap - 1);
            }
            self.keys[s] = k;
            self.vals[s] = v;
            self.stamps[s] = self.stamp;
        }
    }

    /// The id of `key`, if present.
    #[inline]
    fn find(&self, key: u64) -> Option<u32> {
        if self.keys.is_empty() {
            return None;
        }
        let mask = self.keys.len() - 1;
        let mut s = self.slot(key);
        while self.stamps[s] == self.stamp {
            if self.keys[s] == key {
                return Some(self.vals[s]);
            }
            s = (s + 1) & mask;
        }
        None
    }

    /// The id of `key`, inserting `next` if absent. Returns (id, inserted).
    #[inline]
    fn get_or_insert(&mut self, key: u64, next: u32) -> (u32, bool) {
        if (self.len + 1) * 2 > self.keys.len() {
            self.grow();
        }
        let mask = self.keys.len() - 1;
        let mut s = self.slot(key);
        loop {
            if self.stamps[s] != self.stamp {
                self.keys[s] = key;
                self.vals[s] = next;
                self.stamps[s] = self.stamp;
                self.len += 1;
                return (next, true);
            }
            if self.keys[s] == key {
                return (self.vals[s], false);
            }
            s = (s + 1) & mask;
        }
    }
}

/// Node record: mass (kg) then momentum (kg m/s), replaced by the velocity (m/s) in the
/// grid update. 32 bytes in f64.
pub(crate) type Node<T> = [T; 4];

/// The sparse grid and the particle binning of the current step.
#[derive(Debug, Default)]
pub(crate) struct Grid<T> {
    map: BlockMap,
    /// Block coordinates (node index / 4) by block id.
    pub coords: Vec<[i32; 3]>,
    /// Node records, `BLOCK_NODES` per block, node (a, b, c) of a block at a·16 + b·4 + c.
    pub nodes: Vec<Node<T>>,
    /// FLIP only: the stress impulse per node, then the velocity change Δv.
    pub aux: Vec<Node<T>>,
    /// For each particle block: ids of the blocks at offsets (i, j, k) ∈ {0,1}³,
    /// index i·4 + j·2 + k.
    pub neighbors: Vec<[u32; 8]>,
    /// Block ids below this hold particles.
    pub particle_blocks: usize,
    /// Particle block b owns `order[start[b] .. start[b + 1]]`.
    pub start: Vec<u32>,
    /// Particle indices sorted by block (stable).
    pub order: Vec<u32>,
    /// Particle blocks by colour (parity of the block coordinates).
    pub colors: [Vec<u32>; 8],
    block_of: Vec<u32>,
    counts: Vec<u32>,
    /// Packed block coordinates per particle (computed in parallel).
    keys: Vec<u64>,
}

impl<T: Real> Grid<T> {
    /// Index into `nodes` of the node with global index `gi`, if its block is allocated.
    #[inline]
    pub fn node_index(&self, gi: [i32; 3]) -> Option<usize> {
        let b = std::array::from_fn(|d| gi[d].div_euclid(BLOCK));
        let l = std::array::from_fn::<usize, 3, _>(|d| gi[d].rem_euclid(BLOCK) as usize);
        let id = self.map.find(pack(b))? as usize;
        Some(id * BLOCK_NODES + l[0] * 16 + l[1] * 4 + l[2])
    }

    /// Number of allocated blocks (with particles or in their neighbourhoods).
    pub fn block_count(&self) -> usize {
        self.coords.len()
    }

    /// Bins particles into blocks, allocates the neighbourhoods, zeroes the node data.
    /// `origin` is domain_min, `inv_dx` = 1/dx.
    pub fn bin<K: Stencil>(&mut self, x: &[Vec3<T>], origin: &Vec3<T>, inv_dx: T, flip: bool) {
        self.map.reset();
        self.coords.clear();
        self.counts.clear();
        self.block_of.clear();
        // The block of every particle, in parallel (a fixed chunking: the keys are the
        // same whatever the thread count); the map insertions below stay serial and
        // cheap because particles are stored in block order (runs of equal keys).
        self.keys.resize(x.len(), 0);
        self.keys
            .par_chunks_mut(BIN_CHUNK)
            .zip(x.par_chunks(BIN_CHUNK))
            .for_each(|(k, x)| {
                for (k, p) in k.iter_mut().zip(x) {
                    *k = pack(block_of_particle::<T, K>(p, origin, inv_dx));
                }
            });
        let mut last_key = u64::MAX;
        let mut last_id = 0u32;
        for &key in &self.keys {
            if key != last_key {
                let (id, new) = self.map.get_or_insert(key, self.coords.len() as u32);
                if new {
                    self.coords.push(unpack(key));
                    self.counts.push(0);
                }
                last_key = key;
                last_id = id;
            }
            self.block_of.push(last_id);
            self.counts[last_id as usize] += 1;
        }
        let pb = self.coords.len();
        self.particle_blocks = pb;
        self.neighbors.clear();
        for b in 0..pb {
            let c = self.coords[b];
            let mut nb = [0u32; 8];
            for (o, slot) in nb.iter_mut().enumerate() {
                let cc = [
                    c[0] + (o as i32 >> 2),
                    c[1] + ((o as i32 >> 1) & 1),
                    c[2] + (o as i32 & 1),
                ];
                let (id, new) = self.map.get_or_insert(pack(cc), self.coords.len() as u32);
                if new {
                    self.coords.push(cc);
                }
                *slot = id;
            }
            self.neighbors.push(nb);
        }
        // Stable counting sort of particle indices by block.
        self.start.clear();
        let mut acc = 0u32;
        for &c in &self.counts {
            self.start.push(acc);
            acc += c;
        }
        self.start.push(acc);
        self.order.clear();
        self.order.resize(x.len(), 0);
        // counts becomes the insertion cursor
        for (c, s) in self.counts.iter_mut().zip(&self.start) {
            *c = *s;
        }
        for (p, &b) in self.block_of.iter().enumerate() {
            let cur = &mut self.counts[b as usize];
            self.order[*cur as usize] = p as u32;
            *cur += 1;
        }
        for c in self.colors.iter_mut() {
            c.clear();
        }
        for b in 0..pb {
            let c = self.coords[b];
            let color = ((c[0] & 1) << 2 | (c[1] & 1) << 1 | (c[2] & 1)) as usize;
            self.colors[color].push(b as u32);
        }
        let n = self.coords.len() * BLOCK_NODES;
        self.nodes.clear();
        self.nodes.resize(n, [T::zero(); 4]);
        self.aux.clear();
        if flip {
            self.aux.resize(n, [T::zero(); 4]);
        }
    }
}

/// The block of the particle at `x`: the block holding its kernel's first node.
#[inline(always)]
pub(crate) fn block_of_particle<T: Real, K: Stencil>(
    x: &Vec3<T>,
    origin: &Vec3<T>,
    inv_dx: T,
) -> [i32; 3] {
    std::array::from_fn(|d| K::base((x[d] - origin[d]) * inv_dx).div_euclid(BLOCK))
}

/// Index of local scratch node (a, b, c), each in 0..8.
#[inline(always)]
pub(crate) fn local_index(a: usize, b: usize, c: usize) -> usize {
    ((a * LOCAL + b) * LOCAL + c) & (LOCAL_NODES - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_keys_round_trip() {
        for c in [
            [0, 0, 0],
            [-1, -1, -1],
            [1_000_000, 3, -1],
            [17, 999_999, 42],
        ] {
            assert_eq!(unpack(pack(c)), c, "{c:?}");
        }
    }
}
