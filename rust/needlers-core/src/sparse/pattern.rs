//! Lower-triangular CSC pattern of a symmetric matrix with 3x3 node blocks.

use std::collections::BTreeSet;

/// The lower triangle (row >= column) of a symmetric `3 n x 3 n` matrix whose non-zeros come in
/// dense 3x3 blocks between coupled nodes, stored column-major (CSC). Node `i` owns DOFs
/// `3 i .. 3 i + 3`.
///
/// Built once from the node couplings; values live in a separate `Vec<f64>` of length
/// [`BlockPattern::nnz`] so that re-assembly only writes numbers.
#[derive(Debug, Clone)]
pub struct BlockPattern {
    dim: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl BlockPattern {
    /// Builds the pattern for `node_count` block nodes from a list of coupled node groups (for
    /// finite elements: the reduced node indices of each element). Every node always gets its own
    /// diagonal block, so the pattern has a full diagonal.
    pub fn from_groups<'a>(
        node_count: usize,
        groups: impl IntoIterator<Item = &'a [usize]>,
    ) -> BlockPattern {
        // Lower block-neighbours of each column node (rows >= column).
        let mut below: Vec<BTreeSet<usize>> =
            (0..node_count).map(|i| BTreeSet::from([i])).collect();
        for g in groups {
            for &a in g {
                for &b in g {
                    if a >= b {
                        below[b].insert(a);
                    }
                }
            }
        }
        let dim = 3 * node_count;
        let mut col_ptr = Vec::with_capacity(dim + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for (j, rows) in below.iter().enumerate() {
            for c in 0..3 {
                for &i in rows {
                    // The diagonal block contributes only its lower part.
                    let r0 = if i == j { c } else { 0 };
                    for r in r0..3 {
                        row_idx.push(3 * i + r);
                    }
                }
                col_ptr.push(row_idx.len());
            }
        }
        BlockPattern {
            dim,
            col_ptr,
            row_idx,
        }
    }

    /// Matrix dimension (number of scalar DOFs, `3 n`).
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of stored entries of the lower triangle.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// CSC column pointers (length `dim + 1`).
    pub fn col_ptr(&self) -> &[usize] {
        &self.col_ptr
    }

    /// CSC row indices (sorted within each column).
    pub fn row_idx(&self) -> &[usize] {
        &self.row_idx
    }

    /// Slot of the entry `(row, col)` with `row >= col`, or `None` when not in the pattern.
    pub fn slot(&self, row: usize, col: usize) -> Option<usize> {
        if col >= self.dim || row < col {
            return None;
        }
        let (start, end) = (self.col_ptr[col], self.col_ptr[col + 1]);
        self.row_idx[start..end]
            .binary_search(&row)
            .ok()
            .map(|k| start + k)
    }

    /// `y += A x` for the full symmetric matrix whose lower triangle has values `values`.
    pub fn symmetric_mul_add(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        for j in 0..self.dim {
            for s in self.col_ptr[j]..self.col_ptr[j + 1] {
                let i = self.row_idx[s];
                y[i] += values[s] * x[j];
                if i != j {
                    y[j] += values[s] * x[i];
                }
            }
        }
    }
}
