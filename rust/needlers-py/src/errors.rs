//! Maps `NeedlersError` onto the Python exception tree defined in `needlers.errors`.

use needlers_core::NeedlersError;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// The `needlers.errors` class name for each core error.
fn class_name(error: &NeedlersError) -> &'static str {
    match error {
        NeedlersError::InvalidParameter { .. } => "InvalidParameterError",
        NeedlersError::InvalidMesh(_) => "InvalidMeshError",
        NeedlersError::Solver(_) => "SolverError",
        NeedlersError::Diverged(_) => "DivergenceError",
        NeedlersError::Config(_) => "ConfigError",
    }
}

/// Builds the Python exception for a core error; falls back to `RuntimeError` if the package is unimportable.
pub fn to_py_err(error: NeedlersError) -> PyErr {
    let message = error.to_string();
    Python::attach(|py| {
        let class = py
            .import("needlers.errors")
            .and_then(|module| module.getattr(class_name(&error)));
        match class.and_then(|class| class.call1((message.clone(),))) {
            Ok(instance) => PyErr::from_value(instance),
            Err(_) => PyRuntimeError::new_err(message),
        }
    })
}

/// Extension so call sites read `core_call().py_err()?`.
pub trait IntoPyResult<T> {
    fn py_err(self) -> PyResult<T>;
}

impl<T> IntoPyResult<T> for needlers_core::Result<T> {
    fn py_err(self) -> PyResult<T> {
        self.map_err(to_py_err)
    }
}
