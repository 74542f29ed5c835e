//! The scenes packaged with the core crate, by name.

use needlers_core::scene::PACKAGED_SCENES;
use pyo3::prelude::*;

/// Every packaged scene as `{name: TOML over the default scene}`, in the crate's order.
#[pyfunction]
pub fn packaged_scenes() -> Vec<(&'static str, &'static str)> {
    PACKAGED_SCENES.to_vec()
}
