//! Exact solve of an all-bilateral problem: `W lambda = -delta_free` by dense Cholesky,
//! factorised in place into a buffer the solver keeps between calls.

use nalgebra::DMatrix;

/// Factorises the symmetric positive definite `w` (m x m) as `L L^T` into `l` (row-major, m*m,
/// lower triangle used) and solves `W lambda = -delta_free` into `lambda`. Returns `false`, leaving
/// `lambda` untouched, when a pivot falls below `1e-13` times the largest diagonal entry (the rows
/// are redundant up to round-off): the caller then iterates instead.
pub(crate) fn solve_cholesky(
    w: &DMatrix<f64>,
    delta_free: &[f64],
    l: &mut Vec<f64>,
    lambda: &mut [f64],
    scratch: &mut Vec<f64>,
) -> bool {
    let m = delta_free.len();
    l.clear();
    l.resize(m * m, 0.0);
    let max_diag = (0..m).map(|i| w[(i, i)]).fold(0.0, f64::max);
    let floor = 1e-13 * max_diag;
    for j in 0..m {
        let mut d = w[(j, j)];
        for k in 0..j {
            d -= l[j * m + k] * l[j * m + k];
        }
        if d <= floor {
            return false;
        }
        let ljj = d.sqrt();
        l[j * m + j] = ljj;
        for i in (j + 1)..m {
            let mut s = w[(i, j)];
            for k in 0..j {
                s -= l[i * m + k] * l[j * m + k];
            }
            l[i * m + j] = s / ljj;
        }
    }
    // Forward substitution L y = -delta_free, then back substitution L^T lambda = y.
    scratch.clear();
    scratch.resize(m, 0.0);
    for i in 0..m {
        let mut s = -delta_free[i];
        for k in 0..i {
            s -= l[i * m + k] * scratch[k];
        }
        scratch[i] = s / l[i * m + i];
    }
    for i in (0..m).rev() {
        let mut s = scratch[i];
        for k in (i + 1)..m {
            s -= l[k * m + i] * lambda[k];
        }
        lambda[i] = s / l[i * m + i];
    }
    true
}
