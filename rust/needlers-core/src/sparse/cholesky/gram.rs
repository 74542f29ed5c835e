//! `B^T A^-1 B` for a few sparse columns `B` (constraint rows): the forward half of the solve,
//! restricted to the supernodes each column reaches, and the Gram matrix accumulated per
//! supernode.
//!
//! With `A = P^T L L^T P` and `Y = L^-1 P B`, `B^T A^-1 B = Y^T Y`. Column `c` of `Y` is non-zero
//! only on the supernodes that are ancestors, in the supernodal elimination tree, of those
//! holding the non-zeros of `P b_c` (the reach of a sparse triangular solve). For constraint rows
//! (12 non-zeros each) under a nested-dissection ordering that is a few separators per column,
//! so each supernode solves only the columns that reach it, and
//! `Y^T Y = sum_s Y_s^T Y_s` over the supernodes' row blocks adds only the pairs that share it.

use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef;
use faer::sparse::linalg::cholesky::SymbolicCholeskyRaw;
use faer::{Accum, MatMut, MatRef, Par};

use super::SparseCholesky;
use crate::error::{NeedlersError, Result};

/// Reused buffers of [`SparseCholesky::forward_gram_sparse`].
#[derive(Debug, Default)]
pub(super) struct GramWork {
    /// Supernode of each (permuted) row, and each supernode's parent (`usize::MAX` at a root).
    super_of_row: Vec<usize>,
    parent: Vec<usize>,
    /// Columns reaching each supernode, in CSR form (`start[s]..start[s + 1]` of `columns`).
    start: Vec<usize>,
    columns: Vec<usize>,
    /// Last column that marked each supernode.
    stamp: Vec<usize>,
    /// Dense blocks: the supernode's rows of its columns, the update below it, a Gram block.
    block: Vec<f64>,
    update: Vec<f64>,
    gram: Vec<f64>,
}

impl SparseCholesky {
    /// `Y = L^-1 P B` into `y` (`dim x m`, column-major, overwritten) and `gram = Y^T Y =
    /// B^T A^-1 B` (`m x m`, column-major, overwritten) for the `m` sparse columns of `B` given
    /// in CSC form (`col_ptr` of length `m + 1`, `row_idx`, `values`; repeated rows add up).
    /// On a supernodal factor only the supernodes each column reaches are visited; `y` then holds
    /// the same `Y` as [`SparseCholesky::forward_columns_in_place`].
    pub fn forward_gram_sparse(
        &mut self,
        col_ptr: &[usize],
        row_idx: &[usize],
        values: &[f64],
        y: &mut [f64],
        gram: &mut [f64],
    ) -> Result<()> {
        let m = col_ptr.len().saturating_sub(1);
        let n = self.dim();
        if row_idx.len() != values.len()
            || col_ptr.first() != Some(&0)
            || col_ptr.last() != Some(&row_idx.len())
            || col_ptr.windows(2).any(|w| w[0] > w[1])
        {
            return Err(NeedlersError::invalid(
                "col_ptr",
                format!("{} pointers for {} entries", col_ptr.len(), row_idx.len()),
                "non-decreasing CSC column pointers from 0 to the entry count",
            ));
        }
        if let Some(&bad) = row_idx.iter().find(|&&i| i >= n) {
            return Err(NeedlersError::invalid(
                "row_idx",
                bad,
                &format!("row indices < the dimension {n}"),
            ));
        }
        if gram.len() != m * m {
            return Err(NeedlersError::invalid(
                "gram.len()",
                gram.len(),
                &format!("m * m = {m} * {m}"),
            ));
        }
        self.check_half_solve(y.len(), m)?;
        y.fill(0.0);
        let inv = super::vector_perm(&self.pre, &self.symbolic).map(|(_, inv)| inv);
        for c in 0..m {
            for s in col_ptr[c]..col_ptr[c + 1] {
                let i = inv.map_or(row_idx[s], |inv| inv[row_idx[s]]);
                y[c * n + i] += values[s];
            }
        }
        let SymbolicCholeskyRaw::Supernodal(symbolic) = self.symbolic.raw() else {
            // Simplicial factor: dense forward solve and Gram product.
            self.forward_permuted_in_place(y, m)?;
            gram_product(y, n, m, gram);
            return Ok(());
        };
        if m == 0 {
            return Ok(());
        }
        let llt = SupernodalLltRef::new(symbolic, &self.l_values);
        let ns = symbolic.n_supernodes();
        let w = &mut self.gram_work;
        if w.parent.len() != ns {
            w.super_of_row = vec![0; n];
            w.parent = vec![usize::MAX; ns];
            for s in 0..ns {
                let sn = llt.supernode(s);
                let size = sn.val().ncols();
                w.super_of_row[sn.start()..sn.start() + size].fill(s);
            }
            for s in 0..ns {
                if let Some(&first) = llt.supernode(s).pattern().first() {
                    w.parent[s] = w.super_of_row[first];
                }
            }
        }
        // Reach of each column: count per supernode, then fill (in increasing column order, so each
        // supernode's list is sorted).
        w.stamp.clear();
        w.stamp.resize(ns, usize::MAX);
        w.start.clear();
        w.start.resize(ns + 1, 0);
        for pass in 0..2 {
            if pass == 1 {
                for s in 0..ns {
                    w.start[s + 1] += w.start[s];
                }
                w.columns.resize(w.start[ns], 0);
                w.stamp.fill(usize::MAX);
            }
            for c in 0..m {
                for e in col_ptr[c]..col_ptr[c + 1] {
                    let i = inv.map_or(row_idx[e], |inv| inv[row_idx[e]]);
                    let mut s = w.super_of_row[i];
                    while s != usize::MAX && w.stamp[s] != c {
                        w.stamp[s] = c;
                        if pass == 0 {
                            w.start[s + 1] += 1;
                        } else {
                            // start[s] runs ahead as the slot of the next column of s.
                            w.columns[w.start[s]] = c;
                            w.start[s] += 1;
                        }
                        s = w.parent[s];
                    }
                }
            }
        }
        // After the fill pass start[s] is the end of s's list: shift back to the starts.
        for s in (1..=ns).rev() {
            w.start[s] = w.start[s - 1];
        }
        w.start[0] = 0;
        gram.fill(0.0);
        for s in 0..ns {
            let cols = &w.columns[w.start[s]..w.start[s + 1]];
            let k = cols.len();
            if k == 0 {
                continue;
            }
            let sn = llt.supernode(s);
            let (start, pattern) = (sn.start(), sn.pattern());
            let ls = sn.val();
            let size = ls.ncols();
            let (top, bottom) = ls.split_at_row(size);
            w.block.resize(size * k, 0.0);
            for (j, &c) in cols.iter().enumerate() {
                w.block[j * size..(j + 1) * size]
                    .copy_from_slice(&y[c * n + start..c * n + start + size]);
            }
            let x = MatMut::from_column_major_slice_mut(&mut w.block[..size * k], size, k);
            solve_lower_triangular_in_place(top, x, Par::Seq);
            for (j, &c) in cols.iter().enumerate() {
                y[c * n + start..c * n + start + size]
                    .copy_from_slice(&w.block[j * size..(j + 1) * size]);
            }
            let x = MatRef::from_column_major_slice(&w.block[..size * k], size, k);
            let q = pattern.len();
            if q > 0 {
                w.update.resize(q * k, 0.0);
                let u = MatMut::from_column_major_slice_mut(&mut w.update[..q * k], q, k);
                matmul(u, Accum::Replace, bottom, x, 1.0, Par::Seq);
                for (j, &c) in cols.iter().enumerate() {
                    let col = &mut y[c * n..(c + 1) * n];
                    for (&row, &d) in pattern.iter().zip(&w.update[j * q..(j + 1) * q]) {
                        col[row] -= d;
                    }
                }
            }
            w.gram.resize(k * k, 0.0);
            let g = MatMut::from_column_major_slice_mut(&mut w.gram[..k * k], k, k);
            matmul(g, Accum::Replace, x.transpose(), x, 1.0, Par::Seq);
            for (j, &cj) in cols.iter().enumerate() {
                for (i, &ci) in cols.iter().enumerate() {
                    gram[cj * m + ci] += w.gram[j * k + i];
                }
            }
        }
        Ok(())
    }
}

/// `gram = Y^T Y` for the dense `n x m` column-major `y`.
fn gram_product(y: &[f64], n: usize, m: usize, gram: &mut [f64]) {
    if m == 0 {
        return;
    }
    let y = MatRef::from_column_major_slice(y, n, m);
    matmul(
        MatMut::from_column_major_slice_mut(gram, m, m),
        Accum::Replace,
        y.transpose(),
        y,
        1.0,
        Par::Seq,
    );
}
