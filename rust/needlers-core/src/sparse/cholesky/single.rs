//! One right-hand side through a supernodal factor, `L x = b` and `L^T x = y`, as sweeps over each
//! supernode's dense column-major block, reading the factor's values as stored (`f64`, or `f32`
//! for a factor kept in single precision) and computing in `f64`.
//!
//! faer's supernodal solves serve any number of right-hand sides through its general triangular
//! solve and matrix-product kernels, whose set-up per supernode weighs on one vector over the small
//! supernodes of a 3D foam. The step's free motion solves one vector, so these loops do the same
//! arithmetic directly: the forward half as two column updates per column; the backward half as
//! dot products with eight partial sums (so they vectorise), first those of the rows below each
//! supernode's triangle, which are independent and so run in memory order, then the triangle's,
//! last column first (with a cold cache this order measured 10-25 % faster than one pass from the
//! last column). Both halves are memory-bound at the default scene's size, so their time follows
//! the bytes of the stored factor.
//! Compiled a second time for AVX2 and FMA, chosen at run time (the wheel's baseline is SSE2).

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

use crate::dot::dot;

/// A stored factor value, read as `f64`.
pub(super) trait Stored: Copy + Into<f64> {
    fn get(self) -> f64;
}

impl Stored for f64 {
    #[inline(always)]
    fn get(self) -> f64 {
        self
    }
}

impl Stored for f32 {
    #[inline(always)]
    fn get(self) -> f64 {
        f64::from(self)
    }
}

/// A supernodal factor: faer's symbolic structure and values in its layout.
#[derive(Clone, Copy)]
pub(super) struct Factor<'a, V> {
    pub symbolic: &'a SymbolicSupernodalCholesky<usize>,
    pub values: &'a [V],
}

/// One supernode: its first column, its rows below the diagonal block, and its block
/// (`rows = size + pattern.len()` by `size`, column-major).
struct Supernode<'a, V> {
    start: usize,
    size: usize,
    pattern: &'a [usize],
    block: &'a [V],
}

impl<'a, V> Factor<'a, V> {
    fn supernode(&self, s: usize) -> Supernode<'a, V> {
        let sym = self.symbolic;
        let start = sym.supernode_begin()[s];
        let size = sym.supernode_end()[s] - start;
        let pattern = sym.supernode(s).pattern();
        let val = sym.col_ptr_for_val();
        Supernode {
            start,
            size,
            pattern,
            block: &self.values[val[s]..val[s + 1]],
        }
    }
}

/// `x <- L^-1 x` for one vector in the factor's order.
pub(super) fn forward<V: Stored>(l: Factor<'_, V>, x: &mut [f64], tmp: &mut Vec<f64>) {
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::has_avx2_fma() {
        // SAFETY: the CPU has AVX2 and FMA (checked at run time).
        return unsafe { forward_avx2(l, x, tmp) };
    }
    forward_portable(l, x, tmp)
}

/// `x <- L^-T x` for one vector in the factor's order.
pub(super) fn backward<V: Stored>(l: Factor<'_, V>, x: &mut [f64], tmp: &mut Vec<f64>) {
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::has_avx2_fma() {
        // SAFETY: the CPU has AVX2 and FMA (checked at run time).
        return unsafe { backward_avx2(l, x, tmp) };
    }
    backward_portable(l, x, tmp)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn forward_avx2<V: Stored>(l: Factor<'_, V>, x: &mut [f64], tmp: &mut Vec<f64>) {
    forward_portable(l, x, tmp)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn backward_avx2<V: Stored>(l: Factor<'_, V>, x: &mut [f64], tmp: &mut Vec<f64>) {
    backward_portable(l, x, tmp)
}

#[inline(always)]
fn forward_portable<V: Stored>(l: Factor<'_, V>, x: &mut [f64], tmp: &mut Vec<f64>) {
    for s in 0..l.symbolic.n_supernodes() {
        let sn = l.supernode(s);
        let rows = sn.size + sn.pattern.len();
        tmp.clear();
        tmp.resize(sn.pattern.len(), 0.0);
        let top = &mut x[sn.start..sn.start + sn.size];
        for j in 0..sn.size {
            let col = &sn.block[j * rows..(j + 1) * rows];
            let xj = top[j] / col[j].get();
            top[j] = xj;
            for (xi, l) in top[j + 1..].iter_mut().zip(&col[j + 1..sn.size]) {
                *xi -= l.get() * xj;
            }
            for (t, l) in tmp.iter_mut().zip(&col[sn.size..]) {
                *t += l.get() * xj;
            }
        }
        for (&row, t) in sn.pattern.iter().zip(tmp.iter()) {
            x[row] -= t;
        }
    }
}

#[inline(always)]
fn backward_portable<V: Stored>(l: Factor<'_, V>, x: &mut [f64], tmp: &mut Vec<f64>) {
    for s in (0..l.symbolic.n_supernodes()).rev() {
        let sn = l.supernode(s);
        let rows = sn.size + sn.pattern.len();
        tmp.clear();
        tmp.extend(sn.pattern.iter().map(|&row| x[row]));
        let top = &mut x[sn.start..sn.start + sn.size];
        // The rows below the diagonal block first, `top -= B^T tmp`: every column's dot product
        // is independent, so they run in memory order.
        for (j, c) in sn.block.chunks_exact(rows).enumerate() {
            top[j] -= dot(&c[sn.size..], tmp);
        }
        // Then the triangle, last column first.
        for j in (0..sn.size).rev() {
            let c = &sn.block[j * rows..(j + 1) * rows];
            let below = dot(&c[j + 1..sn.size], &top[j + 1..]);
            top[j] = (top[j] - below) / c[j].get();
        }
    }
}
