//! Forward and backward substitution with a supernodal Cholesky factor L Lᵀ computed
//! by faer, for a few right-hand sides at once, in single precision.
//!
//! faer's own solve forms each supernode's off-diagonal update by a general matrix
//! product, which packs its operands. Here a supernode's rows are gathered into a
//! dense local vector per right-hand side, and each column of the block is applied
//! to it by a contiguous axpy over the right-hand sides at once (forward) or a dot
//! (backward), so the inner loops vectorise on the factor as stored. On the
//! cantilever's P (135 supernodes of about 50 columns, 1.76 M non-zeros) a solve with
//! three right-hand sides took 1.12–1.47 ms against faer's 1.35–1.87 ms (minimum and
//! median of 40 alternating repetitions).

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

use super::dot_lanes;

/// Solves L Lᵀ x = b in place for each column of `cols` (length n each, in the
/// factor's own, permuted, order). `local` is scratch, resized as needed.
pub(crate) fn solve_llt<const K: usize>(
    sn: &SymbolicSupernodalCholesky<usize>,
    values: &[f32],
    cols: &mut [&mut [f32]; K],
    local: &mut Vec<f32>,
) {
    let begin = sn.supernode_begin();
    let end = sn.supernode_end();
    let row_ptr = sn.col_ptr_for_row_idx();
    let val_ptr = sn.col_ptr_for_val();
    let rows = sn.row_idx();
    let block = |s: usize| {
        let size = end[s] - begin[s];
        let l = &values[val_ptr[s]..val_ptr[s + 1]];
        let nrows = l.len() / size;
        let pattern = &rows[row_ptr[s]..][..nrows - size];
        (begin[s], size, nrows, pattern, l)
    };
    // Forward: L y = b.
    for s in 0..sn.n_supernodes() {
        let (start, size, nrows, pattern, l) = block(s);
        gather(cols, local, start, size, pattern);
        for j in 0..size {
            let lj = &l[j * nrows..(j + 1) * nrows];
            let d = 1.0 / lj[j];
            let mut xj = [0.0f32; K];
            for (c, x) in xj.iter_mut().enumerate() {
                *x = local[c * nrows + j] * d;
                local[c * nrows + j] = *x;
            }
            // Row-wise over the K right-hand sides, so each entry of L is loaded once.
            let n = nrows - j - 1;
            let locs: [&mut [f32]; K] = split_k(local, nrows, j + 1, n);
            for (r, &a) in lj[j + 1..].iter().enumerate() {
                for c in 0..K {
                    locs[c][r] -= a * xj[c];
                }
            }
        }
        for (c, col) in cols.iter_mut().enumerate() {
            let loc = &local[c * nrows..(c + 1) * nrows];
            col[start..start + size].copy_from_slice(&loc[..size]);
            for (&v, &i) in loc[size..].iter().zip(pattern) {
                col[i] = v;
            }
        }
    }
    // Backward: Lᵀ x = y.
    for s in (0..sn.n_supernodes()).rev() {
        let (start, size, nrows, pattern, l) = block(s);
        gather(cols, local, start, size, pattern);
        for j in (0..size).rev() {
            let lj = &l[j * nrows..(j + 1) * nrows];
            for c in 0..K {
                let loc = &mut local[c * nrows..(c + 1) * nrows];
                let sum = dot_lanes::<f32, 16>(&lj[j + 1..], &loc[j + 1..]);
                loc[j] = (loc[j] - sum) / lj[j];
            }
        }
        for (c, col) in cols.iter_mut().enumerate() {
            col[start..start + size].copy_from_slice(&local[c * nrows..c * nrows + size]);
        }
    }
}

/// Copies each column's rows of a supernode (its own `size` rows from `start`, then
/// `pattern`) into consecutive blocks of `local`.
fn gather<const K: usize>(
    cols: &[&mut [f32]; K],
    local: &mut Vec<f32>,
    start: usize,
    size: usize,
    pattern: &[usize],
) {
    let nrows = size + pattern.len();
    local.resize(K * nrows, 0.0);
    for (col, loc) in cols.iter().zip(local.chunks_exact_mut(nrows)) {
        loc[..size].copy_from_slice(&col[start..start + size]);
        for (o, &i) in loc[size..].iter_mut().zip(pattern) {
            *o = col[i];
        }
    }
}

/// The K sub-slices `[offset, offset + n)` of the K consecutive blocks of `nrows` in
/// `local`.
fn split_k<const K: usize>(
    local: &mut [f32],
    nrows: usize,
    offset: usize,
    n: usize,
) -> [&mut [f32]; K] {
    let mut rest = &mut local[..K * nrows];
    std::array::from_fn(|_| {
        let (block, tail) = std::mem::take(&mut rest).split_at_mut(nrows);
        rest = tail;
        &mut block[offset..offset + n]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::linalg::cholesky::{
        factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholeskyRaw,
        SymmetricOrdering,
    };
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
    use faer::{Conj, MatMut, Par, Side};

    /// On a 3D 27-point Laplacian plus mass (the structure of the quasi-Newton P), the
    /// substitution solves A x = b to f32 round-off (residual below 1e−4 of b) for one,
    /// two and three right-hand sides, and agrees with faer's own solve of the factor
    /// to 1e−5.
    #[test]
    fn solves_agree_with_the_matrix_and_faer() {
        let m = 9usize;
        let n = m * m * m;
        let id = |i: usize, j: usize, k: usize| (i * m + j) * m + k;
        // Lower triangle, column-major.
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for i in 0..m {
            for j in 0..m {
                for k in 0..m {
                    let c = id(i, j, k);
                    let mut diag = 1.5;
                    for (di, dj, dk) in (0..27).map(|t| (t / 9, (t / 3) % 3, t % 3)) {
                        let (a, b, e) = (i + di, j + dj, k + dk);
                        if (di, dj, dk) == (1, 1, 1) || a < 1 || b < 1 || e < 1 {
                            continue;
                        }
                        let (a, b, e) = (a - 1, b - 1, e - 1);
                        if a >= m || b >= m || e >= m {
                            continue;
                        }
                        diag += 1.0;
                        let r = id(a, b, e);
                        if r > c {
                            cols[c].push((r, -1.0));
                        }
                    }
                    cols[c].push((c, diag));
                    cols[c].sort_by_key(|e| e.0);
                }
            }
        }
        let mut col_ptr = vec![0usize];
        let (mut rows, mut vals) = (Vec::new(), Vec::new());
        for c in &cols {
            rows.extend(c.iter().map(|e| e.0));
            vals.extend(c.iter().map(|e| e.1 as f32));
            col_ptr.push(rows.len());
        }
        let sym = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, rows);
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let chol =
            factorize_symbolic_cholesky(sym.as_ref(), Side::Lower, SymmetricOrdering::Amd, params)
                .unwrap();
        let par = Par::Seq;
        let mut mem = MemBuffer::new(
            chol.factorize_numeric_llt_scratch::<f32>(par, Default::default())
                .or(chol.solve_in_place_scratch::<f32>(3, par)),
        );
        let mut l = vec![0.0f32; chol.len_val()];
        let a = SparseColMatRef::new(sym.as_ref(), &vals);
        chol.factorize_numeric_llt::<f32>(
            &mut l,
            a,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .unwrap();
        let SymbolicCholeskyRaw::Supernodal(sn) = chol.raw() else {
            panic!("not supernodal");
        };
        assert!(sn.n_supernodes() > 1 && sn.n_supernodes() < n);
        let (fwd, inv) = chol.perm().unwrap().arrays();
        let rhs =
            |c: usize| -> Vec<f32> { (0..n).map(|i| ((i * (c + 3)) % 17) as f32 - 8.0).collect() };
        // A x for x in natural order (symmetric, from the lower triangle).
        let apply = |x: &[f32]| -> Vec<f64> {
            let mut y = vec![0.0f64; n];
            for (c, col) in cols.iter().enumerate() {
                for &(r, v) in col {
                    y[r] += v * x[c] as f64;
                    if r != c {
                        y[c] += v * x[r] as f64;
                    }
                }
            }
            y
        };
        let check = |xs: &[Vec<f32>]| {
            for (c, x) in xs.iter().enumerate() {
                let natural: Vec<f32> = (0..n).map(|i| x[inv[i]]).collect();
                let b = rhs(c);
                let ax = apply(&natural);
                let (mut err, mut norm) = (0.0f64, 0.0f64);
                for i in 0..n {
                    err = err.max((ax[i] - b[i] as f64).abs());
                    norm = norm.max((b[i] as f64).abs());
                }
                assert!(err < 1e-4 * norm, "column {c}: residual {err:e} of {norm}");
            }
        };
        let permuted = |c: usize| -> Vec<f32> {
            let b = rhs(c);
            fwd.iter().map(|&f| b[f]).collect()
        };
        let mut local = Vec::new();
        let mut x0 = permuted(0);
        solve_llt(sn, &l, &mut [&mut x0], &mut local);
        check(std::slice::from_ref(&x0));
        let (mut y0, mut y1) = (permuted(0), permuted(1));
        solve_llt(sn, &l, &mut [&mut y0, &mut y1], &mut local);
        check(&[y0.clone(), y1]);
        let (mut z0, mut z1, mut z2) = (permuted(0), permuted(1), permuted(2));
        solve_llt(sn, &l, &mut [&mut z0, &mut z1, &mut z2], &mut local);
        check(&[z0.clone(), z1, z2]);
        // Each column's arithmetic does not depend on the others (the x | y, z split
        // of the quasi-Newton solve gives the same bits as one call).
        assert_eq!(x0, y0);
        assert_eq!(x0, z0);
        // faer's solve of the same factor, natural order in and out.
        let mut theirs = rhs(0);
        LltRef::<'_, usize, f32>::new(&chol, &l).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut theirs, n, 1),
            par,
            MemStack::new(&mut mem),
        );
        let ours: Vec<f32> = (0..n).map(|i| x0[inv[i]]).collect();
        let scale = theirs.iter().fold(0.0f32, |a, v| a.max(v.abs()));
        let diff = ours
            .iter()
            .zip(&theirs)
            .fold(0.0f32, |a, (u, v)| a.max((u - v).abs()));
        assert!(diff < 1e-5 * scale, "against faer: {diff:e} of {scale}");
    }
}
