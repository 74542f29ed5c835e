//! `needlers._core.StepReport`, `StageTimings` and `Command`: what a step did and what the inverse
//! controller commanded, as frozen Python objects with one typed attribute per field (vectors and
//! matrices as new NumPy arrays on each access). Field meanings and units are the core's
//! (`needlers_core::insertion::StepReport`, `needlers_core::control::InverseCommand`).

use nalgebra::{Matrix3, Vector3};
use needlers_core::control::{InverseCommand, QpStatus};
use needlers_core::insertion::{StageTimings, StepReport};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

pub fn array3<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    vec![v.x, v.y, v.z].into_pyarray(py)
}

fn matrix<'py, const R: usize>(
    py: Python<'py>,
    rows: &[[f64; 3]; R],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<Vec<f64>> = rows.iter().map(|r| r.to_vec()).collect();
    Ok(PyArray2::from_vec2(py, &rows)?)
}

fn rows_of(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
}

fn status_name(status: QpStatus) -> &'static str {
    match status {
        QpStatus::Solved => "solved",
        QpStatus::FallbackScaled => "fallback_scaled",
        QpStatus::FallbackHold => "fallback_hold",
    }
}

/// Wall time of each stage of one step (s).
#[pyclass(name = "StageTimings", module = "needlers._core", frozen, get_all)]
#[derive(Clone)]
pub struct PyStageTimings {
    assembly_s: f64,
    factorization_s: f64,
    free_motion_s: f64,
    compliance_s: f64,
    constraint_solve_s: f64,
    sensitivity_s: f64,
    qp_s: f64,
    correction_s: f64,
    total_s: f64,
}

impl From<&StageTimings> for PyStageTimings {
    fn from(t: &StageTimings) -> Self {
        Self {
            assembly_s: t.assembly_s,
            factorization_s: t.factorization_s,
            free_motion_s: t.free_motion_s,
            compliance_s: t.compliance_s,
            constraint_solve_s: t.constraint_solve_s,
            sensitivity_s: t.sensitivity_s,
            qp_s: t.qp_s,
            correction_s: t.correction_s,
            total_s: t.total_s(),
        }
    }
}

#[pymethods]
impl PyStageTimings {
    /// The stages by name (`"assembly_s"`, ..., `"total_s"`), in the order of the step.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, value) in [
            ("assembly_s", self.assembly_s),
            ("factorization_s", self.factorization_s),
            ("free_motion_s", self.free_motion_s),
            ("compliance_s", self.compliance_s),
            ("constraint_solve_s", self.constraint_solve_s),
            ("sensitivity_s", self.sensitivity_s),
            ("qp_s", self.qp_s),
            ("correction_s", self.correction_s),
            ("total_s", self.total_s),
        ] {
            d.set_item(name, value)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("StageTimings(total_s={:e})", self.total_s)
    }
}

/// One committed step: the state at its end, the active constraints, the forces (N), the
/// largest bilateral residual (m) and the stage times.
#[pyclass(name = "StepReport", module = "needlers._core", frozen)]
pub struct PyStepReport {
    inner: StepReport,
}

impl From<StepReport> for PyStepReport {
    fn from(inner: StepReport) -> Self {
        Self { inner }
    }
}

#[pymethods]
impl PyStepReport {
    #[getter]
    fn step(&self) -> usize {
        self.inner.step
    }
    #[getter]
    fn time_s(&self) -> f64 {
        self.inner.time_s
    }
    #[getter]
    fn tip_position_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.tip_position_m)
    }
    #[getter]
    fn tip_direction<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.tip_direction)
    }
    #[getter]
    fn base_position_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.base_position_m)
    }
    /// The base orientation as a unit quaternion `(w, x, y, z)`.
    #[getter]
    fn base_rotation_wxyz<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let q = self.inner.base_orientation;
        vec![q.w, q.i, q.j, q.k].into_pyarray(py)
    }
    #[getter]
    fn base_displacement_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.base_displacement_m)
    }
    #[getter]
    fn punctured(&self) -> bool {
        self.inner.punctured
    }
    #[getter]
    fn punctured_this_step(&self) -> bool {
        self.inner.punctured_this_step
    }
    #[getter]
    fn contact_blocks(&self) -> usize {
        self.inner.contact_blocks
    }
    #[getter]
    fn cutting_blocks(&self) -> usize {
        self.inner.cutting_blocks
    }
    #[getter]
    fn shaft_blocks(&self) -> usize {
        self.inner.shaft_blocks
    }
    #[getter]
    fn coupling_points(&self) -> usize {
        self.inner.coupling_points
    }
    #[getter]
    fn rows(&self) -> usize {
        self.inner.rows
    }
    #[getter]
    fn contact_force_n(&self) -> f64 {
        self.inner.contact_force_n
    }
    #[getter]
    fn tip_axial_force_n(&self) -> f64 {
        self.inner.tip_axial_force_n
    }
    #[getter]
    fn tip_lateral_force_n(&self) -> f64 {
        self.inner.tip_lateral_force_n
    }
    #[getter]
    fn shaft_axial_force_n(&self) -> f64 {
        self.inner.shaft_axial_force_n
    }
    #[getter]
    fn shaft_lateral_force_n(&self) -> f64 {
        self.inner.shaft_lateral_force_n
    }
    /// The tissue's net lateral force on the needle (N, world): the signed sum of the forces
    /// whose magnitudes `tip_lateral_force_n` and `shaft_lateral_force_n` add up.
    #[getter]
    fn lateral_force_n<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.lateral_force_n)
    }
    #[getter]
    fn max_bilateral_residual_m(&self) -> f64 {
        self.inner.max_bilateral_residual_m
    }
    #[getter]
    fn interface_gap_m(&self) -> f64 {
        self.inner.interface_gap_m
    }
    #[getter]
    fn solver_iterations(&self) -> usize {
        self.inner.solver_iterations
    }
    #[getter]
    fn tissue_refactorized(&self) -> bool {
        self.inner.tissue_refactorized
    }
    #[getter]
    fn tissue_inverted_elements(&self) -> usize {
        self.inner.tissue_inverted_elements
    }
    #[getter]
    fn timings(&self) -> PyStageTimings {
        PyStageTimings::from(&self.inner.timings)
    }

    fn __repr__(&self) -> String {
        let t = self.inner.tip_position_m;
        format!(
            "StepReport(step={}, tip_position_m=[{:e}, {:e}, {:e}], punctured={})",
            self.inner.step,
            t.x,
            t.y,
            t.z,
            if self.inner.punctured {
                "True"
            } else {
                "False"
            }
        )
    }
}

/// One command of the inverse controller and the linearisation it used.
#[pyclass(name = "Command", module = "needlers._core", frozen)]
pub struct PyCommand {
    inner: InverseCommand,
}

impl From<InverseCommand> for PyCommand {
    fn from(inner: InverseCommand) -> Self {
        Self { inner }
    }
}

#[pymethods]
impl PyCommand {
    #[getter]
    fn displacement_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.displacement_m)
    }
    /// How the QP ended: `"solved"`, `"fallback_scaled"` or `"fallback_hold"`.
    #[getter]
    fn status(&self) -> &'static str {
        status_name(self.inner.status)
    }
    #[getter]
    fn time_s(&self) -> f64 {
        self.inner.time_s
    }
    #[getter]
    fn qp_s(&self) -> f64 {
        self.inner.qp_s
    }
    #[getter]
    fn sensitivity_s(&self) -> f64 {
        self.inner.sensitivities.time_s
    }
    #[getter]
    fn tip_error_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.tip_error_m)
    }
    #[getter]
    fn predicted_tip_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.sensitivities.predicted_tip_m)
    }
    #[getter]
    fn tip_jacobian<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &rows_of(&self.inner.sensitivities.tip_jacobian))
    }
    #[getter]
    fn tip_direction_jacobian<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(
            py,
            &rows_of(&self.inner.sensitivities.tip_direction_jacobian),
        )
    }
    #[getter]
    fn entry_jacobian<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let e = &self.inner.sensitivities.entry_jacobian;
        let rows: [[f64; 3]; 2] = std::array::from_fn(|r| std::array::from_fn(|c| e[(r, c)]));
        matrix(py, &rows)
    }
    #[getter]
    fn entry_gap_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let g = &self.inner.sensitivities.entry_gap_m;
        vec![g.x, g.y].into_pyarray(py)
    }
    #[getter]
    fn active_rows(&self) -> usize {
        self.inner.sensitivities.active_rows
    }

    fn __repr__(&self) -> String {
        let d = self.inner.displacement_m;
        format!(
            "Command(displacement_m=[{:e}, {:e}, {:e}], status={:?})",
            d.x,
            d.y,
            d.z,
            status_name(self.inner.status)
        )
    }
}
