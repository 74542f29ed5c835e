//! The error type shared by every module; each variant maps to one Python exception class.

use thiserror::Error;

/// Result alias used across the crate.
pub type Result<T> = std::result::Result<T, NeedlersError>;

/// Everything that can go wrong in the physics, with enough context to say what and where.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum NeedlersError {
    /// A parameter is out of its valid range or has the wrong size.
    #[error("invalid parameter `{name}`: got {got}, expected {expected}")]
    InvalidParameter {
        name: String,
        got: String,
        expected: String,
    },
    /// A mesh is malformed (index out of range, degenerate or inverted element).
    #[error("invalid mesh: {0}")]
    InvalidMesh(String),
    /// A linear system could not be factorised or solved (for example, no fixed nodes).
    #[error("linear solver failed: {0}")]
    Solver(String),
    /// A simulation produced non-finite values (inverted elements are reported, not an error).
    #[error("simulation diverged: {0}")]
    Diverged(String),
    /// A scene configuration file is malformed, names an unknown key or holds an out-of-range value;
    /// the message names the full key (for example `tissue.young_pa`).
    #[error("invalid configuration: {0}")]
    Config(String),
}

impl NeedlersError {
    /// Shorthand for [`NeedlersError::InvalidParameter`].
    pub fn invalid(name: &str, got: impl std::fmt::Display, expected: &str) -> Self {
        Self::InvalidParameter {
            name: name.to_string(),
            got: got.to_string(),
            expected: expected.to_string(),
        }
    }
}
