//! The scenes packaged with the core crate, by name, and a resolved scene's facts without a
//! simulator.

use needlers_core::scene::{SceneConfig, TrajectoryConfig, PACKAGED_SCENES};
use needlers_core::NeedlersError;
use numpy::PyArray2;
use pyo3::prelude::*;

use crate::errors::{to_py_err, IntoPyResult};
use crate::tissue::mesh_arrays;

/// Every packaged scene as `{name: TOML over the default scene}`, in the crate's order.
#[pyfunction]
pub fn packaged_scenes() -> Vec<(&'static str, &'static str)> {
    PACKAGED_SCENES.to_vec()
}

/// The `[trajectory]` section of a resolved scene (m, counts).
#[pyclass(name = "TrajectorySection", module = "needlers._core", frozen, get_all)]
pub struct PyTrajectorySection {
    depth_m: f64,
    grid_x_m: (f64, f64),
    grid_y_m: (f64, f64),
    grid_counts: (usize, usize),
    target_noise_m: f64,
    curve_amplitude_m: f64,
    curved_grid_counts: (usize, usize),
}

impl From<&TrajectoryConfig> for PyTrajectorySection {
    fn from(t: &TrajectoryConfig) -> Self {
        Self {
            depth_m: t.depth_m,
            grid_x_m: (t.grid_x_m[0], t.grid_x_m[1]),
            grid_y_m: (t.grid_y_m[0], t.grid_y_m[1]),
            grid_counts: (t.grid_counts[0], t.grid_counts[1]),
            target_noise_m: t.target_noise_m,
            curve_amplitude_m: t.curve_amplitude_m,
            curved_grid_counts: (t.curved_grid_counts[0], t.curved_grid_counts[1]),
        }
    }
}

/// A scene merged over the default scene and validated: the facts the Python layer reads from it.
#[pyclass(name = "ResolvedScene", module = "needlers._core", frozen)]
pub struct PyResolvedScene {
    config: SceneConfig,
    /// The resolved scene as a complete TOML document.
    #[pyo3(get)]
    scene_toml: String,
}

#[pymethods]
impl PyResolvedScene {
    /// Foam block extent along x, y, z (m): x, y in `[-size/2, size/2]`, z in `[0, size_z]`.
    #[getter]
    fn foam_size_m(&self) -> (f64, f64, f64) {
        let s = self.config.tissue.size_m;
        (s[0], s[1], s[2])
    }
    #[getter]
    fn dt_s(&self) -> f64 {
        self.config.simulation.dt_s
    }
    #[getter]
    fn insertion_speed_m_s(&self) -> f64 {
        self.config.controller.insertion_speed_m_s
    }
    /// Largest base translation per step and axis (m).
    #[getter]
    fn step_limit_m(&self) -> f64 {
        self.config.step_limit_m()
    }
    #[getter]
    fn lookahead_m(&self) -> f64 {
        self.config.controller.lookahead_m
    }
    #[getter]
    fn needle_radius_m(&self) -> f64 {
        self.config.needle.radius_m
    }
    #[getter]
    fn needle_length_m(&self) -> f64 {
        self.config.needle.length_m
    }
    #[getter]
    fn coupling_spacing_m(&self) -> f64 {
        self.config.interaction.coupling_spacing_m
    }
    #[getter]
    fn trajectory(&self) -> PyTrajectorySection {
        PyTrajectorySection::from(&self.config.trajectory)
    }
    /// The foam's Young's modulus (Pa).
    #[getter]
    fn foam_young_pa(&self) -> f64 {
        self.config.tissue.young_pa
    }
    /// The foam's Poisson's ratio.
    #[getter]
    fn foam_poisson(&self) -> f64 {
        self.config.tissue.poisson
    }
    /// The foam's density (kg/m^3).
    #[getter]
    fn foam_density_kg_m3(&self) -> f64 {
        self.config.tissue.density_kg_m3
    }
    /// `(nodes (N, 3) float64 [m], tets (M, 4) int64)` of the foam's grid (graded or uniform, as
    /// the scene says).
    #[allow(clippy::type_complexity)]
    fn foam_mesh<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>)> {
        let mesh = py.detach(|| self.config.tissue.mesh()).py_err()?;
        Ok(mesh_arrays(py, &mesh))
    }
}

impl PyResolvedScene {
    /// The facts of an already resolved and validated `config`.
    pub fn of(config: &SceneConfig) -> PyResult<Self> {
        let scene_toml = config
            .to_toml()
            .map_err(|e| to_py_err(NeedlersError::from(e)))?;
        Ok(Self {
            config: config.clone(),
            scene_toml,
        })
    }
}

/// `scene_toml` (None: the default scene) merged over the default scene and validated, without
/// building a simulator. Errors name the key, as `Simulator` does.
#[pyfunction]
#[pyo3(signature = (scene_toml=None))]
pub fn resolve_scene(scene_toml: Option<&str>) -> PyResult<PyResolvedScene> {
    let config = match scene_toml {
        Some(text) => SceneConfig::from_toml_with_defaults(text),
        None => SceneConfig::default_scene(),
    }
    .map_err(|e| to_py_err(NeedlersError::from(e)))?;
    PyResolvedScene::of(&config)
}
