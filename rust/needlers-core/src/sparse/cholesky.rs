//! Sparse Cholesky `A = L L^T` with the symbolic analysis (AMD ordering, elimination tree,
//! supernodes) done once and the numeric factor recomputed into a reused buffer.

use std::sync::atomic::{AtomicU64, Ordering};

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::simplicial::SimplicialLltRef;
use faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::triangular_solve;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};

mod gram;
mod single;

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

/// How a numeric factor is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FactorPrecision {
    /// The factor as computed, in double precision.
    #[default]
    Double,
    /// The factor computed in single precision (24-bit significands), from the matrix rounded to
    /// single precision, about twice as fast as in double; every solve uses that factor `L~`, so
    /// the matrix `L~ L~^T`, within about `1e-6` (relative) of the one given; solves still compute
    /// in double precision. The one-vector solves of a supernodal factor read the values as
    /// `f32`, half the bytes of the double factor: they are memory-bound at the default scene's
    /// size. A matrix that fails to factorise in single precision is factorised in double and the
    /// factor rounded to single.
    Single,
}

/// Source of [`SparseCholesky::generation`] (starts at 1: 0 means never factorised).
static NEXT_GENERATION: AtomicU64 = AtomicU64::new(1);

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
    /// Scratch for permuted right-hand sides of the half solves (grown on demand).
    permuted: Vec<f64>,
    /// The permutation `(forward, inverse)` of a pre-permuted pattern (see
    /// [`SparseCholesky::with_permuted_pattern`]); `None` when faer orders (AMD).
    pre: Option<(Vec<usize>, Vec<usize>)>,
    /// Buffers of the sparse forward solve and Gram product.
    gram_work: gram::GramWork,
    /// Scratch of the one-vector forward solve (a supernode's rows below its block).
    single_tmp: Vec<f64>,
    /// How the next factorisation is stored.
    precision: FactorPrecision,
    /// What the one-vector solves read: the values packed in single precision, or `l_values`.
    sweep: Sweep,
    /// The single-precision factorisation's values in faer's layout, and the matrix rounded to
    /// single precision (reused buffers: a fresh allocation of this size costs page faults).
    single_scratch: Vec<f32>,
    rounded_scratch: Vec<f32>,
    factorized: bool,
    /// Identifies the current factor among every factorisation of the process (see
    /// [`SparseCholesky::generation`]).
    generation: u64,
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
    /// Symbolic analysis of the lower-triangular `pattern` with faer's AMD ordering.
    pub fn new(pattern: &BlockPattern, kind: FactorKind) -> Result<SparseCholesky> {
        SparseCholesky::build(pattern, kind, None)
    }

    /// Symbolic analysis of a `pattern` that is already in elimination order: the stored matrix
    /// is `P A P^T`, whose row/column `i` is row/column `dof_of_index[i]` of `A` (a permutation
    /// of `0..dim`). The factorisation uses it as it is (no permutation of the values at each
    /// factorisation); the solves take and return vectors in the order of `A`.
    pub fn with_permuted_pattern(
        pattern: &BlockPattern,
        kind: FactorKind,
        dof_of_index: &[usize],
    ) -> Result<SparseCholesky> {
        let inv = inverse_permutation(dof_of_index, pattern.dim())?;
        SparseCholesky::build(pattern, kind, Some((dof_of_index.to_vec(), inv)))
    }

    fn build(
        pattern: &BlockPattern,
        kind: FactorKind,
        pre: Option<(Vec<usize>, Vec<usize>)>,
    ) -> Result<SparseCholesky> {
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
        // Without a permutation faer analyses the pattern as given and expects its upper
        // triangle; with one it permutes (and transposes) it itself.
        let upper;
        let (analysed, side, ordering) = match pre {
            Some(_) => {
                upper = transposed(pattern);
                (upper.as_ref(), Side::Upper, SymmetricOrdering::Identity)
            }
            None => (
                symbolic_pattern.as_ref(),
                Side::Lower,
                SymmetricOrdering::Amd,
            ),
        };
        let symbolic =
            factorize_symbolic_cholesky(analysed, side, ordering, params).map_err(|e| {
                NeedlersError::Solver(format!("symbolic Cholesky analysis failed: {e:?}"))
            })?;
        // The workspace serves the double and the single-precision factorisation.
        let factor_req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.factorize_numeric_llt_scratch::<f32>(Par::Seq, Default::default()),
        ]);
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
            permuted: Vec::new(),
            pre,
            gram_work: gram::GramWork::default(),
            single_tmp: Vec::new(),
            precision: FactorPrecision::Double,
            sweep: Sweep::None,
            single_scratch: Vec::new(),
            rounded_scratch: Vec::new(),
            pattern: symbolic_pattern,
            symbolic,
            factorized: false,
            generation: 0,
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

    /// Identifies the current numeric factorisation: unique among all factorisations of the
    /// process (0 before the first), so a solve's result stays valid while it is unchanged and the
    /// last factorisation succeeded, whichever factor it came from.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Sets how the factors of the next [`SparseCholesky::factorize`] calls are stored (the current
    /// factor keeps its own).
    pub fn set_precision(&mut self, precision: FactorPrecision) {
        self.precision = precision;
    }

    /// How the next factorisation is stored.
    pub fn precision(&self) -> FactorPrecision {
        self.precision
    }

    /// After a factorisation in double precision: stored in single (the fallback of
    /// [`SparseCholesky::factorize_single`]), rounds the factor's values in place, so that faer's
    /// solves use the same factor as the one-vector sweeps; then packs the values for those
    /// (supernodal factors; the simplicial one has no such sweeps).
    fn store_double(&mut self) {
        let SymbolicCholeskyRaw::Supernodal(symbolic) = self.symbolic.raw() else {
            self.sweep = Sweep::None;
            return;
        };
        match self.precision {
            FactorPrecision::Double => self.sweep = Sweep::Double,
            FactorPrecision::Single => {
                for v in self.l_values.iter_mut() {
                    *v = f64::from(*v as f32);
                }
                let mut packed = self.sweep.take_single();
                packed.pack_from(symbolic, &self.l_values, |v| v as f32);
                self.sweep = Sweep::Single(packed);
            }
        }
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
        self.generation = NEXT_GENERATION.fetch_add(1, Ordering::Relaxed);
        if self.precision == FactorPrecision::Single && self.factorize_single(values) {
            self.factorized = true;
            return Ok(());
        }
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
        self.store_double();
        self.factorized = true;
        Ok(())
    }

    /// The factorisation in single precision ([`FactorPrecision::Single`]): `false`, with nothing
    /// stored, when the rounded matrix is not positive definite in single precision.
    fn factorize_single(&mut self, values: &[f64]) -> bool {
        let mut single = std::mem::take(&mut self.single_scratch);
        single.clear();
        single.resize(self.l_values.len(), 0.0);
        let mut rounded = std::mem::take(&mut self.rounded_scratch);
        rounded.clear();
        rounded.extend(values.iter().map(|&v| v as f32));
        let a = SparseColMatRef::new(self.pattern.as_ref(), rounded.as_slice());
        let factorised = self.symbolic.factorize_numeric_llt(
            &mut single,
            a,
            Side::Lower,
            LltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut self.factor_mem),
            Default::default(),
        );
        self.rounded_scratch = rounded;
        if factorised.is_err() {
            self.single_scratch = single;
            return false;
        }
        for (d, &s) in self.l_values.iter_mut().zip(&single) {
            *d = f64::from(s);
        }
        // The simplicial factor has no one-vector sweeps to read the copy.
        self.sweep = match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(symbolic) => {
                let mut packed = self.sweep.take_single();
                packed.pack_from(symbolic, &single, |v| v);
                Sweep::Single(packed)
            }
            SymbolicCholeskyRaw::Simplicial(_) => Sweep::None,
        };
        self.single_scratch = single;
        true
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
        self.full_solve(rhs, 1);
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
        self.reserve_columns(columns)?;
        self.full_solve(rhs, columns);
        Ok(())
    }

    /// `rhs <- A^-1 rhs` for `columns` checked right-hand sides (workspace reserved).
    fn full_solve(&mut self, rhs: &mut [f64], columns: usize) {
        let n = self.dim();
        let llt = LltRef::new(&self.symbolic, &self.l_values);
        let stack = MemStack::new(&mut self.solve_mem);
        let Some((fwd, inv)) = &self.pre else {
            llt.solve_in_place_with_conj(
                Conj::No,
                MatMut::from_column_major_slice_mut(rhs, n, columns),
                Par::Seq,
                stack,
            );
            return;
        };
        self.permuted.resize(n * columns, 0.0);
        gather_columns(&mut self.permuted, rhs, fwd);
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut self.permuted, n, columns),
            Par::Seq,
            stack,
        );
        gather_columns(rhs, &self.permuted, inv);
    }

    /// Grows the solve workspace to `columns` right-hand sides.
    fn reserve_columns(&mut self, columns: usize) -> Result<()> {
        if columns > self.solve_columns {
            let req = self
                .symbolic
                .solve_in_place_scratch::<f64>(columns, Par::Seq);
            self.solve_mem = MemBuffer::try_new(req).map_err(|_| {
                NeedlersError::Solver("out of memory for Cholesky workspace".into())
            })?;
            self.solve_columns = columns;
        }
        Ok(())
    }

    fn check_half_solve(&self, len: usize, columns: usize) -> Result<()> {
        if !self.factorized {
            return Err(NeedlersError::Solver(
                "no valid factorisation: factorize a matrix first".into(),
            ));
        }
        let n = self.dim();
        if len != n * columns {
            return Err(NeedlersError::invalid(
                "rhs.len()",
                len,
                &format!("dim * columns = {n} * {columns}"),
            ));
        }
        Ok(())
    }

    /// The first half of a solve for `columns` column-major right-hand sides: `B <- L^-1 P B`,
    /// where `A = P^T L L^T P` (`P` the fill-reducing permutation). With `Y = L^-1 P B`,
    /// `B^T A^-1 B = Y^T Y` (a Gram matrix, no backward solve) and `A^-1 B z` is
    /// [`SparseCholesky::backward_in_place`] of `Y z`.
    pub fn forward_columns_in_place(&mut self, rhs: &mut [f64], columns: usize) -> Result<()> {
        self.check_half_solve(rhs.len(), columns)?;
        if columns == 0 {
            return Ok(());
        }
        self.reserve_columns(columns)?;
        let n = self.dim();
        self.permuted.resize(n * columns, 0.0);
        match vector_perm(&self.pre, &self.symbolic) {
            Some((fwd, _)) => gather_columns(&mut self.permuted, rhs, fwd),
            None => self.permuted.copy_from_slice(rhs),
        }
        let mut x = std::mem::take(&mut self.permuted);
        let solved = self.forward_permuted_in_place(&mut x, columns);
        self.permuted = x;
        solved?;
        rhs.copy_from_slice(&self.permuted);
        Ok(())
    }

    /// `x <- L^-1 x` for `columns` column-major vectors already in the factor's (permuted) order.
    fn forward_permuted_in_place(&mut self, x: &mut [f64], columns: usize) -> Result<()> {
        let n = self.dim();
        if let (SymbolicCholeskyRaw::Supernodal(symbolic), 1) = (self.symbolic.raw(), columns) {
            let tmp = &mut self.single_tmp;
            match &self.sweep {
                Sweep::Single(packed) => {
                    single::forward(single::Factor::packed(symbolic, packed), x, tmp)
                }
                Sweep::Double => {
                    single::forward(single::Factor::faer(symbolic, &self.l_values), x, tmp)
                }
                Sweep::None => return Err(unpacked()),
            }
            return Ok(());
        }
        self.reserve_columns(columns)?;
        let x = MatMut::from_column_major_slice_mut(x, n, columns);
        let stack = MemStack::new(&mut self.solve_mem);
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(symbolic) => {
                SupernodalLltRef::new(symbolic, &self.l_values).l_solve_with_conj(
                    Conj::No,
                    x,
                    Par::Seq,
                    stack,
                );
            }
            SymbolicCholeskyRaw::Simplicial(symbolic) => {
                let l = SimplicialLltRef::new(symbolic, &self.l_values);
                let l = SparseColMatRef::new(symbolic.factor(), l.values());
                triangular_solve::solve_lower_triangular_in_place(l, Conj::No, x, Par::Seq);
            }
        }
        Ok(())
    }

    /// The second half of a solve for one right-hand side in factor space: `y <- P^T L^-T y`, so
    /// that `backward_in_place(forward(b)) = A^-1 b`.
    pub fn backward_in_place(&mut self, rhs: &mut [f64]) -> Result<()> {
        self.check_half_solve(rhs.len(), 1)?;
        let n = self.dim();
        self.permuted.resize(n.max(self.permuted.len()), 0.0);
        let x = &mut self.permuted[..n];
        x.copy_from_slice(rhs);
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(symbolic) => {
                let tmp = &mut self.single_tmp;
                match &self.sweep {
                    Sweep::Single(packed) => {
                        single::backward(single::Factor::packed(symbolic, packed), x, tmp)
                    }
                    Sweep::Double => {
                        single::backward(single::Factor::faer(symbolic, &self.l_values), x, tmp)
                    }
                    Sweep::None => return Err(unpacked()),
                }
            }
            SymbolicCholeskyRaw::Simplicial(symbolic) => {
                let l = SimplicialLltRef::new(symbolic, &self.l_values);
                let l = SparseColMatRef::new(symbolic.factor(), l.values());
                let xm = MatMut::from_column_major_slice_mut(x, n, 1);
                triangular_solve::solve_lower_triangular_transpose_in_place(
                    l,
                    Conj::No,
                    xm,
                    Par::Seq,
                );
            }
        }
        match vector_perm(&self.pre, &self.symbolic) {
            Some((_, inv)) => gather_columns(rhs, x, inv),
            None => rhs.copy_from_slice(x),
        }
        Ok(())
    }
}

/// The one-vector sweeps' copy of a supernodal factor, in its storage precision.
#[derive(Debug, Default)]
enum Sweep {
    /// No supernodal factor yet (or a simplicial one).
    #[default]
    None,
    /// The factor kept in single precision, packed.
    Single(single::Packed<f32>),
    /// The factor in double precision: `l_values`, in faer's layout.
    Double,
}

impl Sweep {
    /// The single-precision copy's storage, for reuse (empty if the copy is not single).
    fn take_single(&mut self) -> single::Packed<f32> {
        match std::mem::take(self) {
            Sweep::Single(packed) => packed,
            _ => single::Packed::default(),
        }
    }
}

/// A one-vector sweep before any factorisation.
fn unpacked() -> NeedlersError {
    NeedlersError::Solver("a one-vector solve needs a factorisation first".into())
}

/// The inverse of the permutation `fwd` of `0..n`, or an error naming what is wrong with it.
fn inverse_permutation(fwd: &[usize], n: usize) -> Result<Vec<usize>> {
    if fwd.len() != n {
        return Err(NeedlersError::invalid(
            "order.len()",
            fwd.len(),
            &format!("the matrix dimension {n}"),
        ));
    }
    let mut inv = vec![usize::MAX; n];
    for (k, &i) in fwd.iter().enumerate() {
        if i >= n || inv[i] != usize::MAX {
            return Err(NeedlersError::invalid(
                &format!("order[{k}]"),
                i,
                &format!("a permutation of 0..{n} (each index once)"),
            ));
        }
        inv[i] = k;
    }
    Ok(inv)
}

/// The permutation `(forward, inverse)` between the order of `A` and the factor's: the
/// pre-permuted pattern's, or faer's own ordering.
pub(super) fn vector_perm<'a>(
    pre: &'a Option<(Vec<usize>, Vec<usize>)>,
    symbolic: &'a SymbolicCholesky<usize>,
) -> Option<(&'a [usize], &'a [usize])> {
    match pre {
        Some((fwd, inv)) => Some((fwd, inv)),
        None => symbolic.perm().map(|p| p.arrays()),
    }
}

/// The structure of the transpose (the upper triangle) of the lower-triangular `pattern`.
fn transposed(pattern: &BlockPattern) -> SymbolicSparseColMat<usize> {
    let n = pattern.dim();
    let (col_ptr, row_idx) = (pattern.col_ptr(), pattern.row_idx());
    let mut ptr = vec![0; n + 1];
    for &i in row_idx {
        ptr[i + 1] += 1;
    }
    for i in 0..n {
        ptr[i + 1] += ptr[i];
    }
    let mut next = ptr.clone();
    let mut idx = vec![0; row_idx.len()];
    // Columns in increasing order, so each transposed column's rows come out sorted.
    for j in 0..n {
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            idx[next[i]] = j;
            next[i] += 1;
        }
    }
    SymbolicSparseColMat::new_checked(n, n, ptr, None, idx)
}

/// `out[c][i] = src[c][index[i]]` for each column `c` of length `index.len()` (column-major):
/// applies a permutation to every column.
fn gather_columns(out: &mut [f64], src: &[f64], index: &[usize]) {
    let n = index.len();
    if n == 0 {
        return;
    }
    for (x, b) in out.chunks_exact_mut(n).zip(src.chunks_exact(n)) {
        for (xi, &j) in x.iter_mut().zip(index) {
            *xi = b[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_matrix_singular_in_single_precision_falls_back_to_the_double_factorisation() {
        // One node: [[1, a, 0], [a, 1, 0], [0, 0, 2]] with a = 1 - 1e-9 is positive definite,
        // but a rounds to 1 in single precision, where the matrix is singular.
        let pattern = BlockPattern::from_groups(1, [&[0_usize][..]]);
        let a = 1.0 - 1e-9;
        // Lower triangle column by column: (0,0) (1,0) (2,0) (1,1) (2,1) (2,2).
        let values = [1.0, a, 0.0, 1.0, 0.0, 2.0];
        for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
            let mut single = SparseCholesky::new(&pattern, kind).unwrap();
            single.set_precision(FactorPrecision::Single);
            assert!(!single.factorize_single(&values), "{kind:?}");
            single.factorize(&values).unwrap();
            // The double factor, rounded: the decoupled row solves within that rounding, the
            // others finitely.
            let mut x = [1.0 + a, a + 1.0, 2.0];
            single.solve_in_place(&mut x).unwrap();
            assert!((x[2] - 1.0).abs() < 1e-7, "{kind:?}: {}", x[2]);
            assert!(x.iter().all(|v| v.is_finite()), "{kind:?}: {x:?}");
            // A well-conditioned matrix factorises in single precision, within its rounding.
            let spd = [4.0, 1.0, 0.5, 3.0, 0.25, 2.0];
            assert!(single.factorize_single(&spd), "{kind:?}");
            let mut double = SparseCholesky::new(&pattern, kind).unwrap();
            double.factorize(&spd).unwrap();
            let (mut xs, mut xd) = ([1.0, -2.0, 0.5], [1.0, -2.0, 0.5]);
            single.solve_in_place(&mut xs).unwrap();
            double.solve_in_place(&mut xd).unwrap();
            let diff = xs
                .iter()
                .zip(&xd)
                .map(|(s, d)| (s - d).abs())
                .fold(0.0, f64::max);
            assert!(diff > 0.0 && diff < 1e-6, "{kind:?}: {diff:e}");
        }
    }
}
