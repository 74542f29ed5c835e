//! The constraint problem of needle-tissue interaction (SOFA `FreeMotionAnimationLoop` +
//! `GenericConstraintSolver`): given the compliance `W` and the free violations `delta_free`,
//! find forces `lambda` such that
//!
//! ```text
//! delta = delta_free + W lambda
//! ```
//!
//! obeys a [`Law`] on every block of rows (blocks of 1 or 3 rows; three-row blocks are ordered
//! normal/axial, lateral 1, lateral 2).
//!
//! # Units
//!
//! `lambda` is a **force** in N, `delta` a gap in m and `W` a compliance in m/N. With an implicit
//! step in displacement unknowns the system matrix `A = M/dt^2 + C/dt + K` is a stiffness (N/m),
//! so `W = H A^-1 H^T` is in m/N and `dx = A^-1 H^T lambda` is the correction in m. This folds the
//! time step into `W`: SOFA's impulse `lambda_sofa = lambda dt` (N s) pairs with
//! `W_sofa = W / dt` (m/(N s)). Thresholds (puncture, cutting, friction) are therefore compared
//! directly with forces in N.
//!
//! # Method
//!
//! Projected block Gauss-Seidel: per sweep, each block solves its law exactly against the current
//! forces of the others (its 3x3 diagonal block is inverted once per solve). Convergence is
//! measured as the largest `|W_ii d lambda_i|` (m) of a sweep. When every block is bilateral the
//! problem is a linear system and is solved directly by dense Cholesky.

mod active_set;
mod block;
mod direct;
mod gauss_seidel;
mod law;
mod report;
mod settings;
mod solver;

pub(crate) use active_set::{cholesky_factor, cholesky_substitute};
pub use law::Law;
pub use report::{SolveMethod, SolveReport};
pub use settings::SolverSettings;
pub use solver::ConstraintSolver;
