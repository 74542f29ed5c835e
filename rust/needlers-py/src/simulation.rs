//! `needlers._core.Simulator`: the insertion scene with its inverse controller, an adapter over
//! `needlers_core::control::ControlledInsertion`.

use nalgebra::Vector3;
use needlers_core::control::ControlledInsertion;
use needlers_core::insertion::MaterialPoint;
use needlers_core::scene::SceneConfig;
use needlers_core::NeedlersError;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::arrays::{from_vectors, to_vectors};
use crate::elm::PyElmPolicy;
use crate::errors::{to_py_err, IntoPyResult};
use crate::reports::{array3, PyCommand, PyStepReport};
use crate::scenes::PyResolvedScene;

fn vec3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// The scene (tissue, needle, robot base, constraints) and the inverse controller.
#[pyclass(name = "Simulator", module = "needlers._core")]
pub struct PySimulator {
    config: SceneConfig,
    inner: ControlledInsertion,
}

impl PySimulator {
    fn build(config: SceneConfig) -> PyResult<Self> {
        let inner = ControlledInsertion::new(&config).py_err()?;
        Ok(Self { config, inner })
    }
}

#[pymethods]
impl PySimulator {
    /// `scene_toml`: a user TOML document merged over the built-in default scene (None: default).
    #[new]
    #[pyo3(signature = (scene_toml=None))]
    fn new(scene_toml: Option<&str>) -> PyResult<Self> {
        let config = match scene_toml {
            Some(text) => SceneConfig::from_toml_with_defaults(text),
            None => SceneConfig::default_scene(),
        }
        .map_err(|e| to_py_err(NeedlersError::from(e)))?;
        Self::build(config)
    }

    /// The resolved scene's facts (foam size, time step, trajectory section, ...).
    #[getter]
    fn scene(&self) -> PyResult<PyResolvedScene> {
        PyResolvedScene::of(&self.config)
    }

    /// The exact resolved configuration as a complete TOML document.
    #[getter]
    fn scene_toml(&self) -> PyResult<String> {
        self.config
            .to_toml()
            .map_err(|e| to_py_err(NeedlersError::from(e)))
    }

    /// Rebuilds the scene in its initial state.
    fn reset(&mut self) -> PyResult<()> {
        *self = Self::build(self.config.clone())?;
        Ok(())
    }

    /// Aligns the needle with `direction` through the entry point (before the first step).
    fn align_needle(&mut self, direction: [f64; 3]) -> PyResult<()> {
        self.inner
            .insertion_mut()
            .align_needle(&vec3(direction))
            .py_err()
    }

    #[getter]
    fn dt_s(&self) -> f64 {
        self.inner.insertion().dt_s()
    }

    #[getter]
    fn step_limit_m(&self) -> f64 {
        self.inner.insertion().step_limit_m()
    }

    /// Look-ahead distance of the inverse controller (m); 0 when the term is off.
    #[getter]
    fn lookahead_m(&self) -> f64 {
        self.inner.inverse().lookahead_m()
    }

    #[getter]
    fn insertion_speed_m_s(&self) -> f64 {
        self.config.controller.insertion_speed_m_s
    }

    #[getter]
    fn step_index(&self) -> usize {
        self.inner.insertion().step_index()
    }

    #[getter]
    fn time_s(&self) -> f64 {
        self.inner.insertion().time_s()
    }

    #[getter]
    fn punctured(&self) -> bool {
        self.inner.insertion().punctured()
    }

    #[getter]
    fn coupling_points(&self) -> usize {
        self.inner.insertion().coupling_points().len()
    }

    #[getter]
    fn tip_position_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.insertion().tip_position_m())
    }

    #[getter]
    fn tip_direction<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(
            py,
            &self.inner.insertion().needle().tip_direction().into_inner(),
        )
    }

    #[getter]
    fn base_position_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.insertion().base_position_m())
    }

    /// Current tissue position of the entry point (m), or None before puncture.
    #[getter]
    fn entry_point_m<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner
            .insertion()
            .entry_point_m()
            .map(|p| array3(py, &p))
    }

    /// Whether the scene's targets are material points of the foam (`trajectory.targets_follow_tissue`).
    #[getter]
    fn targets_follow_tissue(&self) -> bool {
        self.config.trajectory.targets_follow_tissue
    }

    /// Displacement of the foam's fixed faces from their rest place now (m): zero without
    /// `[tissue.motion]`.
    #[getter]
    fn support_displacement_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let sim = self.inner.insertion();
        array3(py, &sim.support_displacement_m(sim.time_s()))
    }

    /// Material points at the rest positions `points_m` (K, 3) [m]: their elements (K,) int64, -1
    /// outside the foam, and barycentric weights (K, 4).
    #[allow(clippy::type_complexity)]
    fn locate_rest_points<'py>(
        &self,
        py: Python<'py>,
        points_m: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<i64>>, Bound<'py, PyArray2<f64>>)> {
        let points = to_vectors("points_m", &points_m)?;
        let found = self.inner.insertion().locate_rest_points(&points);
        let tets: Vec<i64> = found
            .iter()
            .map(|m| m.map_or(-1, |m| m.tet as i64))
            .collect();
        let weights: Vec<Vec<f64>> = found
            .iter()
            .map(|m| m.map_or(vec![0.0; 4], |m| m.weights.to_vec()))
            .collect();
        Ok((tets.into_pyarray(py), PyArray2::from_vec2(py, &weights)?))
    }

    /// Current positions (K, 3) [m] of the material points (`tets` (K,), `weights` (K, 4)), each
    /// moved on by `ahead_s` seconds at its current velocity.
    #[pyo3(signature = (tets, weights, ahead_s=0.0))]
    fn material_positions_m<'py>(
        &self,
        py: Python<'py>,
        tets: PyReadonlyArray1<'py, i64>,
        weights: PyReadonlyArray2<'py, f64>,
        ahead_s: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (tets, weights) = (tets.as_array(), weights.as_array());
        if weights.shape() != [tets.len(), 4] || !ahead_s.is_finite() {
            return Err(to_py_err(NeedlersError::invalid(
                "weights",
                format!(
                    "shape {:?} for {} elements, ahead_s {ahead_s}",
                    weights.shape(),
                    tets.len()
                ),
                "shape (K, 4) beside K elements, and a finite ahead_s (s)",
            )));
        }
        let points: Vec<MaterialPoint> = tets
            .iter()
            .zip(weights.rows())
            .map(|(&tet, w)| MaterialPoint {
                tet: usize::try_from(tet).unwrap_or(usize::MAX),
                weights: [w[0], w[1], w[2], w[3]],
            })
            .collect();
        let positions = self
            .inner
            .insertion()
            .material_positions_m(&points, ahead_s)
            .py_err()?;
        Ok(from_vectors(py, &positions))
    }

    /// Tissue node positions (N, 3) [m].
    fn tissue_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_vectors(py, self.inner.insertion().tissue().positions())
    }

    /// Tissue tetrahedra (M, 4) node indices.
    fn tissue_tets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let rows: Vec<Vec<i64>> = self
            .inner
            .insertion()
            .tissue()
            .mesh()
            .tets()
            .iter()
            .map(|t| t.iter().map(|&n| n as i64).collect())
            .collect();
        Ok(PyArray2::from_vec2(py, &rows)?)
    }

    /// Needle node positions (elements + 1, 3) [m], base first.
    fn needle_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_vectors(py, self.inner.insertion().needle().positions())
    }

    /// Needle internal elastic forces (elements + 1, 6): per node force [N] then moment [N m],
    /// world frame, base first.
    fn needle_internal_forces<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let forces = self
            .inner
            .insertion_mut()
            .needle_internal_forces()
            .py_err()?;
        let rows = forces.len() / 6;
        // The length is 6 per node by construction.
        Ok(Array2::from_shape_vec((rows, 6), forces)
            .unwrap_or_else(|_| Array2::zeros((0, 6)))
            .into_pyarray(py))
    }

    /// Inverse command toward `target_m` for the next step (begins the step; it is finished by
    /// the next `step_command` or `step_elm`); `ahead_m`, the trajectory's point `lookahead_m`
    /// further on, enables the look-ahead term.
    #[pyo3(signature = (target_m, ahead_m=None))]
    fn inverse_command(
        &mut self,
        py: Python<'_>,
        target_m: [f64; 3],
        ahead_m: Option<[f64; 3]>,
    ) -> PyResult<PyCommand> {
        let (target, ahead) = (vec3(target_m), ahead_m.map(vec3));
        let inner = &mut self.inner;
        let command = py
            .detach(|| inner.inverse_command(&target, ahead.as_ref()))
            .py_err()?;
        Ok(command.into())
    }

    /// One step with the base translated by `displacement_m` (m); finishes a step begun by
    /// `inverse_command`.
    fn step_command(&mut self, py: Python<'_>, displacement_m: [f64; 3]) -> PyResult<PyStepReport> {
        let dq = vec3(displacement_m);
        let inner = &mut self.inner;
        let report = py.detach(|| inner.step_command(&dq)).py_err()?;
        Ok(report.into())
    }

    /// One step commanded by the learned controller `policy` toward `target_m` (m), evaluated
    /// natively: the network's displacement for (base position, target minus tip), clipped to the
    /// speed limit per axis. Finishes a step begun by `inverse_command`. Returns the step's report,
    /// the displacement applied (m) and the command's time (s: inputs, network and clip).
    fn step_elm<'py>(
        &mut self,
        py: Python<'py>,
        policy: PyRef<'py, PyElmPolicy>,
        target_m: [f64; 3],
    ) -> PyResult<(PyStepReport, Bound<'py, PyArray1<f64>>, f64)> {
        let target = vec3(target_m);
        let network = &policy.inner;
        let inner = &mut self.inner;
        let step = py.detach(|| inner.step_elm(network, &target)).py_err()?;
        Ok((
            step.report.into(),
            array3(py, &step.displacement_m),
            step.command_s,
        ))
    }

    /// Inverse command toward `target_m` (look-ahead target `ahead_m`) and the step it commands,
    /// in one call.
    #[pyo3(signature = (target_m, ahead_m=None))]
    fn step_inverse(
        &mut self,
        py: Python<'_>,
        target_m: [f64; 3],
        ahead_m: Option<[f64; 3]>,
    ) -> PyResult<(PyStepReport, PyCommand)> {
        let (target, ahead) = (vec3(target_m), ahead_m.map(vec3));
        let inner = &mut self.inner;
        let (report, command) = py
            .detach(|| inner.step_inverse(&target, ahead.as_ref()))
            .py_err()?;
        Ok((report.into(), command.into()))
    }
}
