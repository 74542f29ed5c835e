//! Sparse symmetric positive-definite systems on top of faer: a block pattern computed once and a
//! Cholesky factorisation whose symbolic analysis is reused across numeric refactorisations.

mod cholesky;
mod ordering;
mod pattern;

pub use cholesky::{FactorKind, FactorPrecision, SparseCholesky};
pub use ordering::{nested_dissection, FactorOrdering};
pub use pattern::BlockPattern;
