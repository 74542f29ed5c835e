//! Sparse symmetric positive-definite systems on top of faer: a block pattern computed once and a
//! Cholesky factorisation whose symbolic analysis is reused across numeric refactorisations.

mod cholesky;
mod pattern;

pub use cholesky::{FactorKind, SparseCholesky};
pub use pattern::BlockPattern;
