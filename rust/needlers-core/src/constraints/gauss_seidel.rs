//! Projected block Gauss-Seidel sweeps (SOFA `GenericConstraintSolver`).

use nalgebra::{DMatrix, Vector3};

use super::block::Block;

/// Result of [`sweep_until_converged`].
pub(crate) struct SweepOutcome {
    /// Sweeps performed.
    pub iterations: usize,
    /// Last sweep's largest `|W_ii d lambda_i|` (m).
    pub residual_m: f64,
    /// Whether `residual_m <= tolerance_m` was reached.
    pub converged: bool,
}

/// Runs sweeps over `blocks` until no row's force changes by more than `tolerance_m` worth of
/// displacement, or `max_iterations` sweeps. `delta` (m) must equal `delta_free + W lambda` on
/// entry and is kept equal to it (incrementally, one column of `W` per changed force).
pub(crate) fn sweep_until_converged(
    w: &DMatrix<f64>,
    blocks: &[Block],
    lambda: &mut [f64],
    delta: &mut [f64],
    tolerance_m: f64,
    max_iterations: usize,
) -> SweepOutcome {
    let mut residual_m = f64::INFINITY;
    for iteration in 1..=max_iterations {
        residual_m = 0.0;
        for block in blocks {
            let (o, n) = (block.offset, block.law.rows());
            // Violation of the block's rows without their own forces.
            let mut r = Vector3::zeros();
            for i in 0..n {
                let mut own = 0.0;
                for j in 0..n {
                    own += w[(o + i, o + j)] * lambda[o + j];
                }
                r[i] = delta[o + i] - own;
            }
            let mut old = [0.0; 3];
            old[..n].copy_from_slice(&lambda[o..o + n]);
            block.project(&r, &mut lambda[o..o + n]);
            for k in 0..n {
                let change = lambda[o + k] - old[k];
                if change != 0.0 {
                    // W is symmetric, so column o+k (contiguous in column-major storage) is row o+k.
                    let column = w.column(o + k);
                    for (d, wik) in delta.iter_mut().zip(column.iter()) {
                        *d += wik * change;
                    }
                    residual_m = f64::max(residual_m, (w[(o + k, o + k)] * change).abs());
                }
            }
        }
        if residual_m <= tolerance_m {
            return SweepOutcome {
                iterations: iteration,
                residual_m,
                converged: true,
            };
        }
    }
    SweepOutcome {
        iterations: max_iterations,
        residual_m,
        converged: false,
    }
}
