//! Errors of reading, checking and writing a scene configuration.

use thiserror::Error;

use crate::error::NeedlersError;

/// What is wrong with a scene configuration; every variant names the full key
/// (`section.key`) it concerns.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// The text is not valid TOML; the message gives line and column.
    #[error("TOML syntax error in {source_name}: {message}")]
    Syntax {
        /// Which document: `"user configuration"`, a file path, or `"built-in default scene"`.
        source_name: String,
        /// The parser's message, with location.
        message: String,
    },
    /// A key or section that the scene does not have.
    #[error("unknown key `{key}` (expected one of: {expected})")]
    UnknownKey {
        /// Full key, for example `tissue.young`.
        key: String,
        /// The keys allowed at that level.
        expected: String,
    },
    /// A key that a complete configuration must set.
    #[error("missing key `{key}`")]
    MissingKey {
        /// Full key.
        key: String,
    },
    /// A value of the wrong type or shape.
    #[error("wrong type for `{key}`: {message}")]
    WrongType {
        /// Full key.
        key: String,
        /// What was found and what was expected.
        message: String,
    },
    /// A value outside its valid range.
    #[error("`{key}` = {value} is out of range: expected {expected}")]
    OutOfRange {
        /// Full key.
        key: String,
        /// The offending value, as written.
        value: String,
        /// The valid range.
        expected: String,
    },
    /// A configuration file could not be read.
    #[error("cannot read configuration file {path}: {message}")]
    Io {
        /// The file's path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A packaged scene name that the crate does not ship.
    #[error("no packaged scene named `{name}` (packaged scenes: {expected})")]
    UnknownScene {
        /// The name asked for.
        name: String,
        /// The packaged scenes' names.
        expected: String,
    },
    /// The configuration could not be written as TOML.
    #[error("cannot write the configuration as TOML: {0}")]
    Serialize(String),
}

impl From<ConfigError> for NeedlersError {
    fn from(e: ConfigError) -> Self {
        NeedlersError::Config(e.to_string())
    }
}
