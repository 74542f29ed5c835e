//! The one dense Cholesky of the constraint code: `W` restricted to some rows (all of them for
//! the direct solve, the free rows for the active set, the held rows for the sensitivities),
//! row-major, factorised in place. A pivot at or below a fraction of the largest diagonal entry
//! marks its row as redundant (a linear combination of earlier rows up to round-off): the row is
//! dropped and its unknown set to zero, which gives the solution of the remaining rows instead of
//! forces blown up by round-off. Callers that need every row (the direct solve) refuse a
//! factorisation that dropped one.

use crate::dot::dot;

/// Pivot fraction below which the active set and the sensitivities drop a row as redundant.
pub(crate) const REDUNDANT_PIVOT: f64 = 1e-10;

/// In-place factorisation of the row-major `k x k` matrix `a` with pivot floor
/// `pivot_fraction` times its largest diagonal entry, then the solve of `a x = b` into `b`.
/// `false` only for a non-finite or negative matrix.
pub(crate) fn cholesky_solve(
    a: &mut [f64],
    b: &mut [f64],
    k: usize,
    pivot_fraction: f64,
    dropped: &mut Vec<bool>,
) -> bool {
    if !cholesky_factor_with(a, k, pivot_fraction, dropped) {
        return false;
    }
    if k > 0 {
        cholesky_substitute(a, b, k, dropped);
    }
    true
}

/// [`cholesky_factor_with`] at the [`REDUNDANT_PIVOT`] floor.
pub(crate) fn cholesky_factor(a: &mut [f64], k: usize, dropped: &mut Vec<bool>) -> bool {
    cholesky_factor_with(a, k, REDUNDANT_PIVOT, dropped)
}

/// The factorisation half of [`cholesky_solve`]: `a` becomes its lower factor, `dropped` marks
/// the rows whose pivot fell to `pivot_fraction` of the largest diagonal entry or below. `false`
/// for a non-finite or negative matrix (`true` for `k = 0`).
pub(crate) fn cholesky_factor_with(
    a: &mut [f64],
    k: usize,
    pivot_fraction: f64,
    dropped: &mut Vec<bool>,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::has_avx2_fma() {
        // SAFETY: the CPU has AVX2 and FMA (checked at run time).
        return unsafe { factor_avx2(a, k, pivot_fraction, dropped) };
    }
    factor_portable(a, k, pivot_fraction, dropped)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn factor_avx2(
    a: &mut [f64],
    k: usize,
    pivot_fraction: f64,
    dropped: &mut Vec<bool>,
) -> bool {
    factor_portable(a, k, pivot_fraction, dropped)
}

/// The factorisation, row by row: every entry is a dot product of two contiguous row prefixes,
/// summed in [`dot`]'s partial sums (one running sum would wait on each addition in turn).
#[inline(always)]
fn factor_portable(a: &mut [f64], k: usize, pivot_fraction: f64, dropped: &mut Vec<bool>) -> bool {
    let max_diag = (0..k).map(|i| a[i * k + i]).fold(0.0, f64::max);
    if !(max_diag.is_finite() && max_diag > 0.0) {
        return k == 0;
    }
    let floor = pivot_fraction * max_diag;
    dropped.clear();
    dropped.resize(k, false);
    for j in 0..k {
        let (row_j, after) = a[j * k..].split_at_mut(k);
        let d = row_j[j] - dot(&row_j[..j], &row_j[..j]);
        if !d.is_finite() {
            return false;
        }
        if d <= floor {
            dropped[j] = true;
            row_j[..=j].fill(0.0);
            for row_i in after.chunks_exact_mut(k) {
                row_i[j] = 0.0;
            }
            continue;
        }
        let ljj = d.sqrt();
        row_j[j] = ljj;
        for row_i in after.chunks_exact_mut(k) {
            row_i[j] = (row_i[j] - dot(&row_i[..j], &row_j[..j])) / ljj;
        }
    }
    true
}

/// The substitution half of [`cholesky_solve`] with the factor `l` of [`cholesky_factor_with`]:
/// `b <- a^-1 b`, zero on dropped rows.
pub(crate) fn cholesky_substitute(l: &[f64], b: &mut [f64], k: usize, dropped: &[bool]) {
    for i in 0..k {
        if dropped[i] {
            b[i] = 0.0;
            continue;
        }
        let mut s = b[i];
        for p in 0..i {
            s -= l[i * k + p] * b[p];
        }
        b[i] = s / l[i * k + i];
    }
    for i in (0..k).rev() {
        if dropped[i] {
            b[i] = 0.0;
            continue;
        }
        let mut s = b[i];
        for p in (i + 1)..k {
            s -= l[p * k + i] * b[p];
        }
        b[i] = s / l[i * k + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random symmetric positive-definite `k x k` matrix, row-major (`B B^T + k I / 10`).
    fn spd(k: usize, seed: u64) -> Vec<f64> {
        let mut state = seed;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let b: Vec<f64> = (0..k * k).map(|_| uniform()).collect();
        let mut a = vec![0.0; k * k];
        for i in 0..k {
            for j in 0..k {
                a[i * k + j] = (0..k).map(|p| b[i * k + p] * b[j * k + p]).sum::<f64>();
            }
            a[i * k + i] += 0.1 * k as f64;
        }
        a
    }

    #[test]
    fn the_factor_reproduces_the_matrix_and_solves_it() {
        // Sizes on both sides of the partial sums' width, up to the constraint blocks' 150 rows.
        for k in [1, 3, 4, 7, 33, 150] {
            let a = spd(k, k as u64);
            let scale = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            for dispatched in [true, false] {
                let mut l = a.clone();
                let mut dropped = Vec::new();
                let ok = if dispatched {
                    cholesky_factor(&mut l, k, &mut dropped)
                } else {
                    factor_portable(&mut l, k, REDUNDANT_PIVOT, &mut dropped)
                };
                assert!(ok && dropped.iter().all(|&d| !d), "k {k}");
                for i in 0..k {
                    for j in 0..=i {
                        let llt: f64 = (0..=j).map(|p| l[i * k + p] * l[j * k + p]).sum();
                        assert!(
                            (llt - a[i * k + j]).abs() < 1e-12 * scale,
                            "k {k}, ({i}, {j}): {llt} vs {}",
                            a[i * k + j]
                        );
                    }
                }
                // A x = b for a known x.
                let x: Vec<f64> = (0..k).map(|i| (i as f64 * 0.37).sin()).collect();
                let mut b: Vec<f64> = (0..k)
                    .map(|i| (0..k).map(|j| a[i * k + j] * x[j]).sum())
                    .collect();
                cholesky_substitute(&l, &mut b, k, &dropped);
                for (bi, xi) in b.iter().zip(&x) {
                    assert!((bi - xi).abs() < 1e-10, "k {k}: {bi} vs {xi}");
                }
            }
        }
    }

    #[test]
    fn a_redundant_row_is_dropped_and_a_negative_matrix_refused() {
        // A Gram matrix B B^T whose row 2 of B is the sum of rows 0 and 1: rank 3 of 4.
        let k = 4;
        let mut b = [
            [0.3, -1.0, 0.5, 2.0],
            [1.1, 0.2, -0.7, 0.4],
            [0.0; 4],
            [-0.6, 0.9, 1.3, 0.1],
        ];
        b[2] = std::array::from_fn(|p| b[0][p] + b[1][p]);
        let mut a: Vec<f64> = (0..k * k)
            .map(|e| (0..k).map(|p| b[e / k][p] * b[e % k][p]).sum())
            .collect();
        let mut dropped = Vec::new();
        assert!(cholesky_factor(&mut a, k, &mut dropped));
        assert_eq!(dropped, vec![false, false, true, false]);
        // A negative-definite matrix, and one with a NaN, are refused.
        let mut negative: Vec<f64> = spd(3, 5).iter().map(|v| -v).collect();
        assert!(!cholesky_factor(&mut negative, 3, &mut dropped));
        let mut nan = spd(3, 5);
        nan[3] = f64::NAN;
        nan[1] = f64::NAN;
        assert!(!cholesky_factor(&mut nan, 3, &mut dropped));
    }
}
