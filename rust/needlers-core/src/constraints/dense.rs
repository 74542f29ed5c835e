//! The one dense Cholesky of the constraint code: `W` restricted to some rows (all of them for
//! the direct solve, the free rows for the active set, the held rows for the sensitivities),
//! row-major, factorised in place. A pivot at or below a fraction of the largest diagonal entry
//! marks its row as redundant (a linear combination of earlier rows up to round-off): the row is
//! dropped and its unknown set to zero, which gives the solution of the remaining rows instead of
//! forces blown up by round-off. Callers that need every row (the direct solve) refuse a
//! factorisation that dropped one.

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
    let max_diag = (0..k).map(|i| a[i * k + i]).fold(0.0, f64::max);
    if !(max_diag.is_finite() && max_diag > 0.0) {
        return k == 0;
    }
    let floor = pivot_fraction * max_diag;
    dropped.clear();
    dropped.resize(k, false);
    for j in 0..k {
        let mut d = a[j * k + j];
        for p in 0..j {
            d -= a[j * k + p] * a[j * k + p];
        }
        if !d.is_finite() {
            return false;
        }
        if d <= floor {
            dropped[j] = true;
            for p in 0..=j {
                a[j * k + p] = 0.0;
            }
            for i in (j + 1)..k {
                a[i * k + j] = 0.0;
            }
            continue;
        }
        let ljj = d.sqrt();
        a[j * k + j] = ljj;
        for i in (j + 1)..k {
            let mut s = a[i * k + j];
            for p in 0..j {
                s -= a[i * k + p] * a[j * k + p];
            }
            a[i * k + j] = s / ljj;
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
