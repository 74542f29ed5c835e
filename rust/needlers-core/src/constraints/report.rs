//! What a constraint solve did and how well it converged.

use crate::error::{NeedlersError, Result};

/// How a constraint problem was solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveMethod {
    /// Dense Cholesky factorisation of `W` (every block bilateral).
    DirectCholesky,
    /// Primal-dual active-set iterations on the bounded problem (every law a force bound).
    ActiveSet,
    /// Projected block Gauss-Seidel sweeps.
    GaussSeidel,
}

/// Outcome of [`super::ConstraintSolver::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveReport {
    /// The method that produced the forces.
    pub method: SolveMethod,
    /// Gauss-Seidel sweeps performed (0 for the direct solve).
    pub iterations: usize,
    /// Whether the stopping tolerance was reached within the iteration limit.
    pub converged: bool,
    /// Final convergence measure (m): for Gauss-Seidel the last sweep's largest
    /// `|W_ii d lambda_i|`; for the direct solve the largest `|delta|`.
    pub residual_m: f64,
    /// Largest `|delta|` (m) over the rows held exactly (bilateral rows, lateral rows of
    /// [`super::Law::AxialThreshold`]), evaluated from the returned forces; 0 if there are none.
    pub max_bilateral_residual_m: f64,
}

impl SolveReport {
    /// Turns a non-converged report into [`NeedlersError::Solver`] naming `step` (for example
    /// `"step 412"`), the sweeps done and the residual reached.
    pub fn ensure_converged(&self, step: &str) -> Result<()> {
        if self.converged {
            Ok(())
        } else {
            Err(NeedlersError::Solver(format!(
                "constraint solver did not converge at {step}: residual {:.3e} m after {} \
                 iterations (largest bilateral residual {:.3e} m)",
                self.residual_m, self.iterations, self.max_bilateral_residual_m
            )))
        }
    }
}
