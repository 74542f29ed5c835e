//! `needlers._core.Simulator`: the insertion scene with its inverse controller.

use std::time::Instant;

use nalgebra::Vector3;
use needlers_core::control::{InverseCommand, InverseController, QpStatus};
use needlers_core::insertion::{Insertion, StepReport};
use needlers_core::scene::SceneConfig;
use needlers_core::NeedlersError;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::from_vectors;
use crate::elm::PyElmPolicy;
use crate::errors::{to_py_err, IntoPyResult};

fn vec3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn array3<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    vec![v.x, v.y, v.z].into_pyarray(py)
}

fn status_name(status: QpStatus) -> &'static str {
    match status {
        QpStatus::Solved => "solved",
        QpStatus::FallbackScaled => "fallback_scaled",
        QpStatus::FallbackHold => "fallback_hold",
    }
}

/// The scene (tissue, needle, robot base, constraints) and the inverse controller.
#[pyclass(name = "Simulator", module = "needlers._core")]
pub struct PySimulator {
    config: SceneConfig,
    sim: Insertion,
    controller: InverseController,
    /// A step begun by `inverse_command` and not finished yet.
    pending: bool,
    /// The last base translation applied (m): the next linearisation point.
    last_dq: Vector3<f64>,
}

impl PySimulator {
    fn build(config: SceneConfig) -> PyResult<Self> {
        let sim = Insertion::new(config.clone()).py_err()?;
        let controller = InverseController::new(&config).py_err()?;
        Ok(Self {
            config,
            sim,
            controller,
            pending: false,
            last_dq: Vector3::zeros(),
        })
    }

    fn command_dict<'py>(
        &self,
        py: Python<'py>,
        c: &InverseCommand,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("displacement_m", array3(py, &c.displacement_m))?;
        d.set_item("status", status_name(c.status))?;
        d.set_item("time_s", c.time_s)?;
        d.set_item("qp_s", c.qp_s)?;
        d.set_item("sensitivity_s", c.sensitivities.time_s)?;
        d.set_item("tip_error_m", array3(py, &c.tip_error_m))?;
        d.set_item(
            "predicted_tip_m",
            array3(py, &c.sensitivities.predicted_tip_m),
        )?;
        let j = &c.sensitivities.tip_jacobian;
        let rows: Vec<Vec<f64>> = (0..3)
            .map(|r| (0..3).map(|k| j[(r, k)]).collect())
            .collect();
        d.set_item("tip_jacobian", PyArray2::from_vec2(py, &rows)?)?;
        let t = &c.sensitivities.tip_direction_jacobian;
        let rows: Vec<Vec<f64>> = (0..3)
            .map(|r| (0..3).map(|k| t[(r, k)]).collect())
            .collect();
        d.set_item("tip_direction_jacobian", PyArray2::from_vec2(py, &rows)?)?;
        let e = &c.sensitivities.entry_jacobian;
        let rows: Vec<Vec<f64>> = (0..2)
            .map(|r| (0..3).map(|k| e[(r, k)]).collect())
            .collect();
        d.set_item("entry_jacobian", PyArray2::from_vec2(py, &rows)?)?;
        let g = &c.sensitivities.entry_gap_m;
        d.set_item("entry_gap_m", vec![g.x, g.y].into_pyarray(py))?;
        d.set_item("active_rows", c.sensitivities.active_rows)?;
        Ok(d)
    }
}

fn report_dict<'py>(py: Python<'py>, r: &StepReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("step", r.step)?;
    d.set_item("time_s", r.time_s)?;
    d.set_item("tip_position_m", array3(py, &r.tip_position_m))?;
    d.set_item("tip_direction", array3(py, &r.tip_direction))?;
    d.set_item("base_position_m", array3(py, &r.base_position_m))?;
    let q = r.base_orientation;
    d.set_item(
        "base_rotation_wxyz",
        vec![q.w, q.i, q.j, q.k].into_pyarray(py),
    )?;
    d.set_item("base_displacement_m", array3(py, &r.base_displacement_m))?;
    d.set_item("punctured", r.punctured)?;
    d.set_item("punctured_this_step", r.punctured_this_step)?;
    d.set_item("contact_blocks", r.contact_blocks)?;
    d.set_item("cutting_blocks", r.cutting_blocks)?;
    d.set_item("shaft_blocks", r.shaft_blocks)?;
    d.set_item("coupling_points", r.coupling_points)?;
    d.set_item("rows", r.rows)?;
    d.set_item("contact_force_n", r.contact_force_n)?;
    d.set_item("tip_axial_force_n", r.tip_axial_force_n)?;
    d.set_item("tip_lateral_force_n", r.tip_lateral_force_n)?;
    d.set_item("shaft_axial_force_n", r.shaft_axial_force_n)?;
    d.set_item("shaft_lateral_force_n", r.shaft_lateral_force_n)?;
    d.set_item("lateral_force_n", array3(py, &r.lateral_force_n))?;
    d.set_item("max_bilateral_residual_m", r.max_bilateral_residual_m)?;
    d.set_item("interface_gap_m", r.interface_gap_m)?;
    d.set_item("solver_iterations", r.solver_iterations)?;
    let t = &r.timings;
    let timings = PyDict::new(py);
    timings.set_item("assembly_s", t.assembly_s)?;
    timings.set_item("factorization_s", t.factorization_s)?;
    timings.set_item("free_motion_s", t.free_motion_s)?;
    timings.set_item("compliance_s", t.compliance_s)?;
    timings.set_item("constraint_solve_s", t.constraint_solve_s)?;
    timings.set_item("sensitivity_s", t.sensitivity_s)?;
    timings.set_item("qp_s", t.qp_s)?;
    timings.set_item("correction_s", t.correction_s)?;
    timings.set_item("total_s", t.total_s())?;
    d.set_item("tissue_refactorized", r.tissue_refactorized)?;
    d.set_item("tissue_inverted_elements", r.tissue_inverted_elements)?;
    d.set_item("timings", timings)?;
    Ok(d)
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
        self.sim.align_needle(&vec3(direction)).py_err()
    }

    #[getter]
    fn dt_s(&self) -> f64 {
        self.sim.dt_s()
    }

    #[getter]
    fn step_limit_m(&self) -> f64 {
        self.sim.step_limit_m()
    }

    /// Look-ahead distance of the inverse controller (m); 0 when the term is off.
    #[getter]
    fn lookahead_m(&self) -> f64 {
        self.controller.lookahead_m()
    }

    #[getter]
    fn insertion_speed_m_s(&self) -> f64 {
        self.config.controller.insertion_speed_m_s
    }

    #[getter]
    fn step_index(&self) -> usize {
        self.sim.step_index()
    }

    #[getter]
    fn time_s(&self) -> f64 {
        self.sim.time_s()
    }

    #[getter]
    fn punctured(&self) -> bool {
        self.sim.punctured()
    }

    #[getter]
    fn coupling_points(&self) -> usize {
        self.sim.coupling_points().len()
    }

    #[getter]
    fn tip_position_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.sim.tip_position_m())
    }

    #[getter]
    fn tip_direction<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.sim.needle().tip_direction().into_inner())
    }

    #[getter]
    fn base_position_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.sim.base_position_m())
    }

    /// Current tissue position of the entry point (m), or None before puncture.
    #[getter]
    fn entry_point_m<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.sim.entry_point_m().map(|p| array3(py, &p))
    }

    /// Tissue node positions (N, 3) [m].
    fn tissue_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_vectors(py, self.sim.tissue().positions())
    }

    /// Tissue tetrahedra (M, 4) node indices.
    fn tissue_tets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let rows: Vec<Vec<i64>> = self
            .sim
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
        from_vectors(py, self.sim.needle().positions())
    }

    /// Needle internal elastic forces (elements + 1, 6): per node force [N] then moment [N m],
    /// world frame, base first.
    fn needle_internal_forces<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let forces = self.sim.needle_internal_forces().py_err()?;
        let rows = forces.len() / 6;
        // The length is 6 per node by construction.
        Ok(Array2::from_shape_vec((rows, 6), forces)
            .unwrap_or_else(|_| Array2::zeros((0, 6)))
            .into_pyarray(py))
    }

    /// Inverse command toward `target_m` for the next step (begins the step; it is finished by
    /// the next `step_command`); `ahead_m`, the trajectory's point `lookahead_m` further on,
    /// enables the look-ahead term.
    #[pyo3(signature = (target_m, ahead_m=None))]
    fn inverse_command<'py>(
        &mut self,
        py: Python<'py>,
        target_m: [f64; 3],
        ahead_m: Option<[f64; 3]>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let target = vec3(target_m);
        let ahead = ahead_m.map(vec3);
        let nominal = self.last_dq;
        let (sim, controller) = (&mut self.sim, &mut self.controller);
        let command = py
            .detach(|| -> needlers_core::Result<InverseCommand> {
                sim.begin_step_with(&nominal)?;
                controller.command_along(sim, &target, ahead.as_ref())
            })
            .py_err()?;
        self.pending = true;
        self.command_dict(py, &command)
    }

    /// One step with the base translated by `displacement_m` (m); finishes a step begun by
    /// `inverse_command`.
    fn step_command<'py>(
        &mut self,
        py: Python<'py>,
        displacement_m: [f64; 3],
    ) -> PyResult<Bound<'py, PyDict>> {
        let dq = vec3(displacement_m);
        let pending = std::mem::replace(&mut self.pending, false);
        let sim = &mut self.sim;
        let report = py
            .detach(|| {
                if pending {
                    sim.finish_step(&dq)
                } else {
                    sim.step(&dq)
                }
            })
            .py_err()?;
        self.last_dq = dq;
        report_dict(py, &report)
    }

    /// One step commanded by the learned controller `policy` toward `target_m` (m), evaluated
    /// natively: the network's displacement for (base position, target minus tip), clipped to the
    /// speed limit per axis. Finishes a step begun by `inverse_command`. Returns the step's report,
    /// the displacement applied (m) and the command's time (s: inputs, network and clip).
    #[allow(clippy::type_complexity)]
    fn step_elm<'py>(
        &mut self,
        py: Python<'py>,
        policy: PyRef<'py, PyElmPolicy>,
        target_m: [f64; 3],
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyArray1<f64>>, f64)> {
        let target = vec3(target_m);
        let pending = std::mem::replace(&mut self.pending, false);
        let limit = self.sim.step_limit_m();
        let network = &policy.inner;
        let sim = &mut self.sim;
        let (report, dq, command_s) = py
            .detach(
                || -> needlers_core::Result<(StepReport, Vector3<f64>, f64)> {
                    let started = Instant::now();
                    let error = target - sim.tip_position_m();
                    let command = network.command_m(&sim.base_position_m(), &error)?;
                    let dq = command.map(|v| v.clamp(-limit, limit));
                    let command_s = started.elapsed().as_secs_f64();
                    let report = if pending {
                        sim.finish_step(&dq)?
                    } else {
                        sim.step(&dq)?
                    };
                    Ok((report, dq, command_s))
                },
            )
            .py_err()?;
        self.last_dq = dq;
        Ok((report_dict(py, &report)?, array3(py, &dq), command_s))
    }

    /// Inverse command toward `target_m` (look-ahead target `ahead_m`) and the step it commands,
    /// in one call.
    #[allow(clippy::type_complexity)]
    #[pyo3(signature = (target_m, ahead_m=None))]
    fn step_inverse<'py>(
        &mut self,
        py: Python<'py>,
        target_m: [f64; 3],
        ahead_m: Option<[f64; 3]>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        let target = vec3(target_m);
        let ahead = ahead_m.map(vec3);
        let nominal = self.last_dq;
        self.pending = false;
        let (sim, controller) = (&mut self.sim, &mut self.controller);
        let (report, command) = py
            .detach(|| -> needlers_core::Result<(StepReport, InverseCommand)> {
                sim.begin_step_with(&nominal)?;
                let command = controller.command_along(sim, &target, ahead.as_ref())?;
                let mut report = sim.finish_step(&command.displacement_m)?;
                report.timings.sensitivity_s = command.sensitivities.time_s;
                report.timings.qp_s = command.qp_s;
                Ok((report, command))
            })
            .py_err()?;
        self.last_dq = command.displacement_m;
        Ok((report_dict(py, &report)?, self.command_dict(py, &command)?))
    }
}
