//! The one module with `unsafe`: shared mutable access to a slice from several rayon
//! tasks that touch provably disjoint elements.
//!
//! # Safety
//!
//! [`DisjointSlice`] hands out `&mut` to elements of a slice it borrows mutably for its
//! whole lifetime `'a`, so nothing outside can observe the elements meanwhile. Its two
//! users guarantee that no element is reached by two tasks at the same time:
//!
//! * **P2G flush** (`p2g.rs`): the tasks of one parallel pass handle particle blocks of
//!   one colour. A particle block with coordinates B writes only into the grid blocks
//!   B + {0,1}³ (its neighbourhood, see `grid.rs`: a stencil starting in block B ends at
//!   most 3 nodes later, inside B + 1). Two distinct blocks of the same colour have
//!   the same parity in every coordinate and differ in at least one, so they differ by
//!   at least 2 there and their neighbourhoods are disjoint. Block ids map one-to-one to
//!   coordinates (`BlockMap`), so disjoint neighbourhoods are disjoint node ranges. The
//!   passes of different colours are separated by rayon's join (happens-before).
//! * **G2P write-back** (`g2p.rs`): each task handles one particle block and writes
//!   only the particles `order[start[b] .. start[b+1]]`. `order` is a permutation
//!   (counting sort in `Grid::bin`), so the particle sets of distinct blocks are
//!   disjoint.
//!
//! Indices are bounds-checked with `assert!` in every build (one compare per call: per
//! grid block in P2G, per particle in G2P, against hundreds of flops of work), besides
//! holding by construction (every index comes from `order` or a block id below the
//! slice length divided by 64): a broken invariant panics instead of writing out of
//! bounds.

use std::marker::PhantomData;

/// A slice that several tasks may write to at disjoint indices.
pub(crate) struct DisjointSlice<'a, X> {
    ptr: *mut X,
    len: usize,
    _borrow: PhantomData<&'a mut [X]>,
}

// SAFETY: sending/sharing the wrapper only lets other threads reach elements through
// `get_mut`, whose contract (disjoint indices) is upheld by the callers listed in the
// module docs; `X: Send` is what moving element access across threads requires.
unsafe impl<X: Send> Send for DisjointSlice<'_, X> {}
// SAFETY: as above.
unsafe impl<X: Send> Sync for DisjointSlice<'_, X> {}

impl<'a, X> DisjointSlice<'a, X> {
    /// Borrows `s` for the lifetime of the wrapper.
    pub(crate) fn new(s: &'a mut [X]) -> Self {
        Self {
            ptr: s.as_mut_ptr(),
            len: s.len(),
            _borrow: PhantomData,
        }
    }

    /// Mutable access to element `i`.
    ///
    /// # Safety
    /// `i < len`, and no other task accesses element `i` while the returned reference
    /// lives (see the module docs for how the callers ensure it).
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn get_mut(&self, i: usize) -> &mut X {
        assert!(i < self.len, "index {i} out of a slice of {}", self.len);
        // SAFETY: in bounds and exclusive by the caller's contract.
        unsafe { &mut *self.ptr.add(i) }
    }

    /// Mutable access to elements `start .. start + n`.
    ///
    /// # Safety
    /// `start + n ≤ len`, and no other task accesses these elements meanwhile.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn range_mut(&self, start: usize, n: usize) -> &mut [X] {
        assert!(
            start <= self.len && n <= self.len - start,
            "range {start}..{start}+{n} out of a slice of {}",
            self.len
        );
        // SAFETY: in bounds and exclusive by the caller's contract.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(start), n) }
    }
}
