//! Exact solve of an all-bilateral problem: `W lambda = -delta_free` by the dense Cholesky of
//! [`super::dense`], factorised in place into a buffer the solver keeps between calls.

use nalgebra::DMatrix;

use super::dense::{cholesky_factor_with, cholesky_substitute};

/// Pivot fraction at or below which the direct solve gives up (the rows are redundant up to
/// round-off) and the solver iterates instead.
const DIRECT_PIVOT: f64 = 1e-13;

/// Factorises the symmetric positive definite `w` (m x m) as `L L^T` into `l` (row-major, m*m,
/// lower triangle used) and solves `W lambda = -delta_free` into `lambda`. Returns `false`, leaving
/// `lambda` untouched, when a pivot falls to [`DIRECT_PIVOT`] times the largest diagonal entry or
/// below, or the matrix is not finite: the caller then iterates instead.
pub(crate) fn solve_cholesky(
    w: &DMatrix<f64>,
    delta_free: &[f64],
    l: &mut Vec<f64>,
    lambda: &mut [f64],
    scratch: &mut Vec<f64>,
    dropped: &mut Vec<bool>,
) -> bool {
    let m = delta_free.len();
    l.clear();
    l.extend((0..m * m).map(|rc| w[(rc / m, rc % m)]));
    if m == 0 {
        return true;
    }
    if !cholesky_factor_with(l, m, DIRECT_PIVOT, dropped) || dropped.iter().any(|&d| d) {
        return false;
    }
    scratch.clear();
    scratch.extend(delta_free.iter().map(|d| -d));
    cholesky_substitute(l, scratch, m, dropped);
    lambda.copy_from_slice(scratch);
    true
}
