//! One right-hand side through a supernodal factor's forward half, `L x = b`, as column sweeps
//! over each supernode's dense column-major block.
//!
//! faer's supernodal solves serve any number of right-hand sides through its general triangular
//! solve and matrix-product kernels, whose set-up per supernode weighs on one vector over the small
//! supernodes of a 3D foam. The step's free motion solves one vector forward, so this loop does the
//! same arithmetic directly (two column updates per column, which vectorise). Compiled a second
//! time for AVX2 and FMA, chosen at run time (the wheel's baseline is SSE2). The backward half
//! stays faer's: the same sweep written as dot products per column measured slower than it.

use faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef;

/// `x <- L^-1 x` for one vector in the factor's order.
pub(super) fn forward(llt: SupernodalLltRef<'_, usize, f64>, x: &mut [f64], tmp: &mut Vec<f64>) {
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::has_avx2_fma() {
        // SAFETY: the CPU has AVX2 and FMA (checked at run time).
        return unsafe { forward_avx2(llt, x, tmp) };
    }
    forward_portable(llt, x, tmp)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn forward_avx2(llt: SupernodalLltRef<'_, usize, f64>, x: &mut [f64], tmp: &mut Vec<f64>) {
    forward_portable(llt, x, tmp)
}

/// Column `j` of a supernode's block (its diagonal block's column, then the rows below).
#[inline(always)]
fn column<'a>(values: faer::MatRef<'a, f64>, j: usize) -> &'a [f64] {
    values
        .col(j)
        .try_as_col_major()
        .expect("supernode values are stored column-major")
        .as_slice()
}

#[inline(always)]
fn forward_portable(llt: SupernodalLltRef<'_, usize, f64>, x: &mut [f64], tmp: &mut Vec<f64>) {
    for s in 0..llt.symbolic().n_supernodes() {
        let sn = llt.supernode(s);
        let (start, pattern, values) = (sn.start(), sn.pattern(), sn.val());
        let size = values.ncols();
        tmp.clear();
        tmp.resize(pattern.len(), 0.0);
        let top = &mut x[start..start + size];
        for j in 0..size {
            let col = column(values, j);
            let xj = top[j] / col[j];
            top[j] = xj;
            for (xi, l) in top[j + 1..].iter_mut().zip(&col[j + 1..size]) {
                *xi -= l * xj;
            }
            for (t, l) in tmp.iter_mut().zip(&col[size..]) {
                *t += l * xj;
            }
        }
        for (&row, t) in pattern.iter().zip(tmp.iter()) {
            x[row] -= t;
        }
    }
}
