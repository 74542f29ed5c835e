//! One right-hand side through a supernodal factor, `L x = b` and `L^T x = y`, as sweeps over its
//! values (faer's `f64` factor, or a packed `f32` copy, [`Packed`], for a factor kept in single
//! precision), computing in `f64`.
//!
//! faer's supernodal solves serve any number of right-hand sides through its general triangular
//! solve and matrix-product kernels, whose set-up per supernode weighs on one vector over the small
//! supernodes of a 3D foam. The step's free motion solves one vector, so these loops do the same
//! arithmetic directly: the forward half as two column updates per column; the backward half as
//! dot products with eight partial sums (so they vectorise), first those of the rows below each
//! supernode's triangle, which are independent and so run in memory order, then the triangle's,
//! last column first (with a cold cache this order measured 10-25 % faster than one pass from the
//! last column). Both halves stream the whole factor from memory once, so their time follows its
//! bytes: the single-precision copy keeps only each column's entries from the diagonal down
//! (faer's layout also stores the diagonal blocks' upper triangles, 18 % of the default scene's
//! factor; the double factor is read in place, since a copy would cost the exact solver, which
//! factorises every step, more than it saves), and the sweeps prefetch [`PREFETCH_BYTES`] ahead
//! of their reads.
//! Compiled a second time for AVX2 and FMA, chosen at run time (the wheel's baseline is SSE2).

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

use crate::dot::dot;

/// How far ahead of its reads a sweep prefetches the factor (bytes). Without it the sweeps kept
/// too few lines in flight over the many small supernodes: with the factor out of cache, 4 KiB
/// ahead made the forward half 5-13 % and the backward half 10-23 % faster (isolated sweeps on the
/// default scene, four alternating rounds); 8 KiB measured the same, 1 KiB gained less.
const PREFETCH_BYTES: usize = 4096;

/// Cache line (bytes): one prefetch per line.
const LINE_BYTES: usize = 64;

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

/// The values of a supernodal factor, packed for the sweeps: supernode after supernode, each
/// column `j` of a supernode of `size` columns and `below` rows under its diagonal block holds its
/// `size - j` entries from the diagonal down in the block, then its `below` entries under it.
#[derive(Debug, Clone, Default)]
pub(super) struct Packed<V> {
    values: Vec<V>,
    /// Start of each supernode's columns in `values`, and the end of the last.
    starts: Vec<usize>,
}

impl<V: Copy> Packed<V> {
    /// Packs the values of the factor `symbolic` in faer's layout (each supernode a dense
    /// column-major block of `size + below` rows), converting each with `convert`; reuses the
    /// storage.
    pub(super) fn pack_from<W: Copy>(
        &mut self,
        symbolic: &SymbolicSupernodalCholesky<usize>,
        faer_values: &[W],
        convert: impl Fn(W) -> V,
    ) {
        self.values.clear();
        self.starts.clear();
        let val = symbolic.col_ptr_for_val();
        for s in 0..symbolic.n_supernodes() {
            self.starts.push(self.values.len());
            let size = symbolic.supernode_end()[s] - symbolic.supernode_begin()[s];
            let block = &faer_values[val[s]..val[s + 1]];
            let rows = block.len() / size.max(1);
            for (j, column) in block.chunks_exact(rows).enumerate() {
                self.values.extend(column[j..].iter().map(|&v| convert(v)));
            }
        }
        self.starts.push(self.values.len());
    }
}

/// A supernodal factor's values with its structure, in faer's layout or packed.
#[derive(Clone, Copy)]
pub(super) struct Factor<'a, V> {
    symbolic: &'a SymbolicSupernodalCholesky<usize>,
    values: &'a [V],
    /// Where each supernode's values start in `values`, and the end of the last.
    starts: &'a [usize],
    packed: bool,
}

impl<'a, V> Factor<'a, V> {
    /// The factor in faer's layout (`values` as faer stores them).
    pub(super) fn faer(symbolic: &'a SymbolicSupernodalCholesky<usize>, values: &'a [V]) -> Self {
        Factor {
            symbolic,
            values,
            starts: symbolic.col_ptr_for_val(),
            packed: false,
        }
    }

    /// The factor packed by [`Packed::pack_from`] from `symbolic`'s values.
    pub(super) fn packed(
        symbolic: &'a SymbolicSupernodalCholesky<usize>,
        packed: &'a Packed<V>,
    ) -> Self {
        Factor {
            symbolic,
            values: &packed.values,
            starts: &packed.starts,
            packed: true,
        }
    }

    fn supernode(&self, s: usize) -> Supernode<'a, V> {
        let sym = self.symbolic;
        let start = sym.supernode_begin()[s];
        Supernode {
            start,
            size: sym.supernode_end()[s] - start,
            pattern: sym.supernode(s).pattern(),
            values: &self.values[self.starts[s]..self.starts[s + 1]],
            packed: self.packed,
        }
    }
}

/// One supernode: its first column, its rows below the diagonal block, and its values.
struct Supernode<'a, V> {
    start: usize,
    size: usize,
    pattern: &'a [usize],
    values: &'a [V],
    packed: bool,
}

impl<'a, V> Supernode<'a, V> {
    /// Column `j`'s entries from the diagonal down: `size - j + below` values, after the `j`
    /// longer columns before it, each preceded by its upper-triangle entries in faer's layout.
    #[inline(always)]
    fn column(&self, j: usize) -> &'a [V] {
        let rows = self.size + self.pattern.len();
        let start = if self.packed {
            j * rows - j * j.saturating_sub(1) / 2
        } else {
            j * rows + j
        };
        &self.values[start..start + rows - j]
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
        let size = sn.size;
        tmp.clear();
        tmp.resize(sn.pattern.len(), 0.0);
        let top = &mut x[sn.start..sn.start + size];
        for j in 0..size {
            let col = sn.column(j);
            // The sweep reads the values in memory order.
            prefetch_lines(col, PREFETCH_BYTES);
            let xj = top[j] / col[0].get();
            top[j] = xj;
            let (triangle, below) = col[1..].split_at(size - j - 1);
            for (xi, l) in top[j + 1..].iter_mut().zip(triangle) {
                *xi -= l.get() * xj;
            }
            for (t, l) in tmp.iter_mut().zip(below) {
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
    let mut ahead = Ahead::new(l);
    for s in (0..l.symbolic.n_supernodes()).rev() {
        let sn = l.supernode(s);
        let size = sn.size;
        tmp.clear();
        tmp.extend(sn.pattern.iter().map(|&row| x[row]));
        let top = &mut x[sn.start..sn.start + size];
        // The rows below the diagonal block first, `top -= B^T tmp`: every column's dot product
        // is independent, so they run in memory order.
        for (j, t) in top.iter_mut().enumerate() {
            let col = sn.column(j);
            ahead.advance(col.len());
            *t -= dot(&col[size - j..], tmp);
        }
        // Then the triangle, last column first.
        for j in (0..size).rev() {
            let col = sn.column(j);
            let below = dot(&col[1..size - j], &top[j + 1..]);
            top[j] = (top[j] - below) / col[0].get();
        }
    }
}

/// The backward sweep's prefetch cursor, [`PREFETCH_BYTES`] ahead of its reads: that sweep reads
/// the supernodes last first, each in memory order, so the stream it prefetches runs down the
/// supernodes.
struct Ahead<'a, V> {
    l: Factor<'a, V>,
    /// The supernode the cursor is in, `None` past the first; the offset (values) within it.
    supernode: Option<usize>,
    offset: usize,
}

impl<'a, V> Ahead<'a, V> {
    fn new(l: Factor<'a, V>) -> Ahead<'a, V> {
        let supernode = l.symbolic.n_supernodes().checked_sub(1);
        let mut ahead = Ahead {
            l,
            supernode,
            offset: 0,
        };
        ahead.advance(PREFETCH_BYTES / std::mem::size_of::<V>().max(1));
        ahead
    }

    /// Moves the cursor `count` values along the sweep's stream, prefetching what it passes.
    #[inline(always)]
    fn advance(&mut self, mut count: usize) {
        let starts = self.l.starts;
        while let (Some(s), true) = (self.supernode, count > 0) {
            let (begin, end) = (starts[s] + self.offset, starts[s + 1]);
            let take = count.min(end - begin);
            prefetch_lines(&self.l.values[begin..begin + take], 0);
            count -= take;
            self.offset += take;
            if begin + take == end {
                self.supernode = s.checked_sub(1);
                self.offset = 0;
            }
        }
    }
}

/// Prefetches the lines of the bytes of `values` moved `distance` bytes on (past their end when
/// `distance > 0`: a hint, never a read).
#[inline(always)]
fn prefetch_lines<V>(values: &[V], distance: usize) {
    let start = values.as_ptr().cast::<u8>().wrapping_add(distance);
    let bytes = std::mem::size_of_val(values);
    let mut offset = 0;
    while offset < bytes {
        prefetch(start.wrapping_add(offset));
        offset += LINE_BYTES;
    }
}

#[inline(always)]
fn prefetch(address: *const u8) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch only hints at the cache; it does not access memory and never faults,
    // whatever the address.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(address.cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = address;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_start_at_their_diagonal_in_both_layouts() {
        // The sweeps against faer's solves are the integration tests (`tissue_half_solves.rs`);
        // this is the column arithmetic of a supernode of 3 columns with 2 rows below: packed,
        // 5, 4 and 3 values; in faer's layout, 5 rows each, the first j of column j above the
        // diagonal.
        let pattern = [7, 9];
        let packed: Vec<f64> = (0..5 + 4 + 3).map(f64::from).collect();
        let faer: Vec<f64> = (0..15).map(f64::from).collect();
        let supernode = |values, packed| Supernode {
            start: 0,
            size: 3,
            pattern: &pattern,
            values,
            packed,
        };
        let (p, f) = (supernode(&packed, true), supernode(&faer, false));
        assert_eq!(p.column(0), &[0.0, 1.0, 2.0, 3.0, 4.0]);
        assert_eq!(p.column(1), &[5.0, 6.0, 7.0, 8.0]);
        assert_eq!(p.column(2), &[9.0, 10.0, 11.0]);
        assert_eq!(f.column(0), &[0.0, 1.0, 2.0, 3.0, 4.0]);
        assert_eq!(f.column(1), &[6.0, 7.0, 8.0, 9.0]);
        assert_eq!(f.column(2), &[12.0, 13.0, 14.0]);
    }
}
