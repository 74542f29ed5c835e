//! Python bindings: thin adapters from NumPy arrays to `needlers_core`, errors mapped onto the
//! `needlers.errors` classes. No physics lives here.

mod arrays;
mod elm;
mod errors;
mod needle;
mod reports;
mod scenes;
mod simulation;
mod tissue;

use pyo3::prelude::*;

#[pymodule]
mod _core {
    #[pymodule_export]
    const VERSION: &str = env!("CARGO_PKG_VERSION");

    /// Largest number of nodes of a box mesh (uniform or graded).
    #[pymodule_export]
    const MAX_BOX_NODES: usize = needlers_core::mesh::MAX_BOX_NODES;

    /// Most trajectories of one grid of trajectories.
    #[pymodule_export]
    const MAX_GRID_TRAJECTORIES: usize = needlers_core::scene::MAX_GRID_TRAJECTORIES;

    /// Largest number of beam elements of a needle.
    #[pymodule_export]
    const MAX_NEEDLE_ELEMENTS: usize = needlers_core::needle::MAX_NEEDLE_ELEMENTS;

    #[pymodule_export]
    use super::elm::PyElmPolicy;

    #[pymodule_export]
    use super::needle::{quaternion_from_matrix, quaternion_from_wxyz, rcm_orientation, PyNeedle};

    #[pymodule_export]
    use super::reports::{PyCommand, PyStageTimings, PyStepReport};

    #[pymodule_export]
    use super::scenes::{packaged_scenes, resolve_scene, PyResolvedScene, PyTrajectorySection};

    #[pymodule_export]
    use super::simulation::PySimulator;

    #[pymodule_export]
    use super::tissue::{box_mesh, graded_box_mesh, PyTissue};
}
