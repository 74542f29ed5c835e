//! Control of the robot base: the inverse controller (the quadratic programme that turns linearised
//! tip and entry-point sensitivities into a base command, run every step), the native evaluation
//! of a trained learned controller, and the controlled insertion that steps with either.

mod controlled;
mod elm;
mod inverse;
mod qp;

pub use controlled::{ControlledInsertion, PolicyStep};
pub use elm::{ElmActivation, ElmPolicy, ELM_INPUTS, ELM_OUTPUTS};
pub use inverse::{InverseCommand, InverseController};
pub use qp::{CommandQp, QpInput, QpOutcome, QpStatus, QpWeights};
