//! Inverse control: the quadratic programme that turns linearised tip and entry-point sensitivities into a
//! robot base command.

mod qp;

pub use qp::{CommandQp, QpInput, QpOutcome, QpStatus, QpWeights};
