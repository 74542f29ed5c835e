//! Sparse Cholesky `A = L L^T` with the symbolic analysis (AMD ordering, elimination tree,
//! supernodes) done once and the numeric factor recomputed into a reused buffer.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};

use super::pattern::BlockPattern;
use crate::error::{NeedlersError, Result};

/// Which numeric kernel faer uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FactorKind {
    /// faer decides from the estimated flop count (its default; supernodal for 3D FE meshes
    /// above a few hundred DOFs).
    #[default]
    Auto,
    /// Column-by-column (up-looking) factorisation.
    Simplicial,
    /// Dense-block (supernodal) factorisation.
    Supernodal,
}

/// A Cholesky factorisation of a symmetric positive-definite matrix with a fixed [`BlockPattern`].
///
/// The AMD ordering and the symbolic factor are computed once in [`SparseCholesky::new`]; each
/// [`SparseCholesky::factorize`] recomputes only the numeric values, into buffers allocated once.
pub struct SparseCholesky {
    pattern: SymbolicSparseColMat<usize>,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    factor_mem: MemBuffer,
    solve_mem: MemBuffer,
    /// Columns the solve workspace is sized for (grown on demand by multi-column solves).
    solve_columns: usize,
    factorized: bool,
}

impl std::fmt::Debug for SparseCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseCholesky")
            .field("dim", &self.dim())
            .field("factor_nnz", &self.factor_nnz())
            .field("supernodal", &self.is_supernodal())
            .field("factorized", &self.factorized)
            .finish()
    }
}

impl SparseCholesky {
    /// Symbolic analysis of the lower-triangular `pattern`.
    pub fn new(pattern: &BlockPattern, kind: FactorKind) -> Result<SparseCholesky> {
        let n = pattern.dim();
        let symbolic_pattern = SymbolicSparseColMat::new_checked(
            n,
            n,
            pattern.col_ptr().to_vec(),
            None,
            pattern.row_idx().to_vec(),
        );
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: match kind {
                FactorKind::Auto => SupernodalThreshold::AUTO,
                FactorKind::Simplicial => SupernodalThreshold::FORCE_SIMPLICIAL,
                FactorKind::Supernodal => SupernodalThreshold::FORCE_SUPERNODAL,
            },
            ..Default::default()
        };
        let symbolic = factorize_symbolic_cholesky(
            symbolic_pattern.as_ref(),
            Side::Lower,
            SymmetricOrdering::Amd,
            params,
        )
        .map_err(|e| NeedlersError::Solver(format!("symbolic Cholesky analysis failed: {e:?}")))?;
        let factor_req =
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
        let solve_req = symbolic.solve_in_place_scratch::<f64>(1, Par::Seq);
        let alloc = |req: StackReq| {
            MemBuffer::try_new(req)
                .map_err(|_| NeedlersError::Solver("out of memory for Cholesky workspace".into()))
        };
        Ok(SparseCholesky {
            l_values: vec![0.0; symbolic.len_val()],
            factor_mem: alloc(factor_req)?,
            solve_mem: alloc(solve_req)?,
            solve_columns: 1,
            pattern: symbolic_pattern,
            symbolic,
            factorized: false,
        })
    }

    /// Matrix dimension.
    pub fn dim(&self) -> usize {
        self.symbolic.nrows()
    }

    /// Number of stored entries of the factor `L`.
    pub fn factor_nnz(&self) -> usize {
        self.l_values.len()
    }

    /// Whether the symbolic analysis chose the supernodal kernel.
    pub fn is_supernodal(&self) -> bool {
        matches!(
            self.symbolic.raw(),
            faer::sparse::linalg::cholesky::SymbolicCholeskyRaw::Supernodal(_)
        )
    }

    /// Numeric factorisation of the matrix whose lower triangle, in the pattern's slot order, is
    /// `values`. Errors with [`NeedlersError::Solver`] when the matrix is not positive definite
    /// (the pivot index is reported in the permuted order).
    pub fn factorize(&mut self, values: &[f64]) -> Result<()> {
        if values.len() != self.pattern.row_idx().len() {
            return Err(NeedlersError::invalid(
                "values.len()",
                values.len(),
                "one value per pattern entry",
            ));
        }
        self.factorized = false;
        let a = SparseColMatRef::new(self.pattern.as_ref(), values);
        self.symbolic
            .factorize_numeric_llt(
                &mut self.l_values,
                a,
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.factor_mem),
                Default::default(),
            )
            .map_err(|e| {
                NeedlersError::Solver(format!(
                    "sparse Cholesky factorisation failed ({e:?}): the matrix is not positive definite"
                ))
            })?;
        self.factorized = true;
        Ok(())
    }

    /// Solves `A x = b` in place (`rhs` holds `b` on entry and `x` on exit) with the current factor.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<()> {
        if !self.factorized {
            return Err(NeedlersError::Solver(
                "no valid factorisation: factorize a matrix first".into(),
            ));
        }
        if rhs.len() != self.dim() {
            return Err(NeedlersError::invalid(
                "rhs.len()",
                rhs.len(),
                &format!("the system dimension {}", self.dim()),
            ));
        }
        let n = rhs.len();
        let llt = LltRef::new(&self.symbolic, &self.l_values);
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            Par::Seq,
            MemStack::new(&mut self.solve_mem),
        );
        Ok(())
    }

    /// Solves `A X = B` in place for `columns` right-hand sides stored column-major in `rhs`
    /// (`dim * columns` values). One blocked pass is much cheaper than `columns` single solves on
    /// supernodal factors. The workspace grows on first use of a larger `columns` only.
    pub fn solve_columns_in_place(&mut self, rhs: &mut [f64], columns: usize) -> Result<()> {
        if !self.factorized {
            return Err(NeedlersError::Solver(
                "no valid factorisation: factorize a matrix first".into(),
            ));
        }
        let n = self.dim();
        if rhs.len() != n * columns {
            return Err(NeedlersError::invalid(
                "rhs.len()",
                rhs.len(),
                &format!("dim * columns = {n} * {columns}"),
            ));
        }
        if columns == 0 {
            return Ok(());
        }
        if columns > self.solve_columns {
            let req = self
                .symbolic
                .solve_in_place_scratch::<f64>(columns, Par::Seq);
            self.solve_mem = MemBuffer::try_new(req).map_err(|_| {
                NeedlersError::Solver("out of memory for Cholesky workspace".into())
            })?;
            self.solve_columns = columns;
        }
        let llt = LltRef::new(&self.symbolic, &self.l_values);
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, n, columns),
            Par::Seq,
            MemStack::new(&mut self.solve_mem),
        );
        Ok(())
    }
}
