//! Inverse control: the quadratic programme that turns linearised tip and entry-point
//! sensitivities into a robot base command, and the controller that runs it every step.

mod inverse;
mod qp;

pub use inverse::{InverseCommand, InverseController};
pub use qp::{CommandQp, QpInput, QpOutcome, QpStatus, QpWeights};
