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
//! `lambda` is a **force** in N, `delta` a gap in m and `W` a compliance in m/N. The insertion
//! steps in velocity unknowns with backward Euler over a step `h`: with the bodies' step matrices
//! `A` (mass-like, kg), a force `lambda` held over the step moves a row by
//! `h^2 H A^-1 H^T lambda`, so `W = h^2 H A^-1 H^T` (plus the interface's compliance on its
//! diagonal) is in m/N. SOFA's impulse `lambda_sofa = lambda h` (N s) pairs with
//! `W_sofa = W / h` (m/(N s)). Thresholds (puncture, cutting, friction) are therefore compared
//! directly with forces in N.
//!
//! # Method
//!
//! Exact where possible ([`SolverSettings::exact_where_possible`]): a problem whose every block is
//! bilateral is a linear system, solved by a dense Cholesky factorisation of `W`; one whose laws
//! are all force bounds (everything but Coulomb friction, which the insertion does not use) by a
//! primal-dual active-set method. Otherwise (Coulomb friction, a singular `W`, an active set that
//! does not settle) projected block Gauss-Seidel: per sweep, each block solves its law exactly
//! against the current forces of the others (its diagonal block inverted once per solve), until
//! the largest `|W_ii d lambda_i|` (m) of a sweep is below the tolerance.

mod active_set;
mod block;
mod dense;
mod direct;
mod gauss_seidel;
mod law;
mod report;
mod settings;
mod solver;

pub(crate) use dense::{cholesky_factor, cholesky_substitute};
pub use law::Law;
pub use report::{SolveMethod, SolveReport};
pub use settings::SolverSettings;
pub use solver::ConstraintSolver;
