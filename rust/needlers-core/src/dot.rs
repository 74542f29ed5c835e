//! The dot product of the vectorised loops (the factor's sweeps, the constraint Cholesky): eight
//! partial sums, so that it vectorises and no addition waits on the one before it. It is
//! `#[inline(always)]`, so it takes the instruction set of the kernel that calls it (AVX2 in the
//! kernels compiled a second time for it).

/// `sum_i a_i b_i` with eight partial sums; `a`'s values read as `f64` (`f64` or `f32`).
#[inline(always)]
pub(crate) fn dot<V: Copy + Into<f64>>(a: &[V], b: &[f64]) -> f64 {
    const LANES: usize = 8;
    let mut acc = [0.0; LANES];
    let (a_chunks, b_chunks) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f64 = a_chunks
        .remainder()
        .iter()
        .zip(b_chunks.remainder())
        .map(|(&a, b)| a.into() * b)
        .sum();
    for (a, b) in a_chunks.zip(b_chunks) {
        for k in 0..LANES {
            acc[k] += a[k].into() * b[k];
        }
    }
    acc.iter().sum::<f64>() + tail
}
