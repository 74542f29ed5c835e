//! Python bindings: thin adapters from NumPy arrays to `needlers_core`, errors mapped to Python classes.

use pyo3::prelude::*;

#[pymodule]
mod _core {
    #[pymodule_export]
    const VERSION: &str = env!("CARGO_PKG_VERSION");
}
