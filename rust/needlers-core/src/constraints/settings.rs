//! Stopping rules and options of the constraint solver.

use crate::error::{NeedlersError, Result};

/// Options of [`super::ConstraintSolver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Convergence tolerance (m): the Gauss-Seidel loop stops once no row's force changed by more
    /// than the equivalent of this displacement in one sweep (`max_i |W_ii d lambda_i|`).
    /// Default `1e-9` m, far below the micrometre scale of the needle-tissue gaps.
    pub tolerance_m: f64,
    /// Largest number of Gauss-Seidel sweeps (`>= 1`). Default 1000, as SOFA's
    /// `GenericConstraintSolver`.
    pub max_iterations: usize,
    /// Solve exactly instead of iterating where possible: problems whose every block is
    /// [`super::Law::Bilateral`] by a dense Cholesky factorisation of `W`, problems whose laws
    /// are all force bounds (everything but Coulomb friction) by a primal-dual active-set
    /// method. Default `true`. A singular `W` or unsettled active set falls back to Gauss-Seidel.
    pub exact_where_possible: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            tolerance_m: 1e-9,
            max_iterations: 1000,
            exact_where_possible: true,
        }
    }
}

impl SolverSettings {
    /// Checks `tolerance_m > 0` (finite) and `max_iterations >= 1`.
    pub fn validate(&self) -> Result<()> {
        if !(self.tolerance_m.is_finite() && self.tolerance_m > 0.0) {
            return Err(NeedlersError::invalid(
                "tolerance_m",
                self.tolerance_m,
                "a finite tolerance > 0 (m)",
            ));
        }
        if self.max_iterations == 0 {
            return Err(NeedlersError::invalid("max_iterations", 0, ">= 1"));
        }
        Ok(())
    }
}
