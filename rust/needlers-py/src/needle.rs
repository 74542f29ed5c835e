//! `needlers._core.Needle`, `quaternion_from_wxyz`, `quaternion_from_matrix` and `rcm_orientation`:
//! the co-rotational Timoshenko needle clamped to a robot-driven base.
//!
//! Quaternions cross the boundary as `[w, x, y, z]`. Core errors that name a core argument
//! (`dt`, `base_position`, ...) are renamed to the Python parameter (`dt_s`, `base_position_m`).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use needlers_core::needle::{self, Needle, NeedleParams, NodalLoads};
use needlers_core::NeedlersError;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;

use crate::arrays::from_vectors;
use crate::errors::{to_py_err, IntoPyResult};

/// Renames the parameter of an `InvalidParameter` error; other errors pass through.
fn renamed(error: NeedlersError, from: &str, to: &str) -> NeedlersError {
    match error {
        NeedlersError::InvalidParameter {
            name,
            got,
            expected,
        } if name == from => NeedlersError::InvalidParameter {
            name: to.to_string(),
            got,
            expected,
        },
        other => other,
    }
}

fn to_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    let c = q.quaternion().coords;
    [c.w, c.x, c.y, c.z]
}

/// A checked unit quaternion whose errors name `name`.
fn unit_quaternion(name: &str, value: [f64; 4]) -> PyResult<UnitQuaternion<f64>> {
    needle::quaternion_from_wxyz(value).map_err(|e| to_py_err(renamed(e, "quaternion", name)))
}

fn vector(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// The unit quaternion `[w, x, y, z]` of `wxyz` after the core's unit-norm check (within 1e-9),
/// renormalised to full precision.
#[pyfunction]
pub fn quaternion_from_wxyz(wxyz: [f64; 4]) -> PyResult<[f64; 4]> {
    Ok(to_wxyz(&unit_quaternion("quaternion", wxyz)?))
}

/// The unit quaternion `[w, x, y, z]` of a rotation matrix (rows). Orthonormality and `det = +1`
/// are checked in Python; the conversion is the nearest rotation for slightly perturbed input.
#[pyfunction]
pub fn quaternion_from_matrix(rows: [[f64; 3]; 3]) -> [f64; 4] {
    let m = Matrix3::from_fn(|i, j| rows[i][j]);
    to_wxyz(&UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix(&m),
    ))
}

/// Orientation `[w, x, y, z]` (no roll) carrying the rest axis `+z` from `base_position_m` towards
/// `rcm_point_m`.
#[pyfunction]
pub fn rcm_orientation(base_position_m: [f64; 3], rcm_point_m: [f64; 3]) -> PyResult<[f64; 4]> {
    let q = needle::rcm_orientation(&vector(base_position_m), &vector(rcm_point_m))
        .map_err(|e| {
            renamed(
                renamed(e, "base_position", "base_position_m"),
                "rcm_point",
                "rcm_point_m",
            )
        })
        .py_err()?;
    Ok(to_wxyz(&q))
}

/// The needle model; see `needlers.Needle` for the documented Python API.
#[pyclass(name = "Needle", module = "needlers._core")]
pub struct PyNeedle {
    inner: Needle,
}

#[pymethods]
impl PyNeedle {
    #[new]
    #[pyo3(signature = (*, length_m, radius_m, young_pa, poisson, elements, inner_radius_m=0.0, density_kg_m3=7850.0, rayleigh_mass=0.0, rayleigh_stiffness=0.0))]
    fn new(
        length_m: f64,
        radius_m: f64,
        young_pa: f64,
        poisson: f64,
        elements: usize,
        inner_radius_m: f64,
        density_kg_m3: f64,
        rayleigh_mass: f64,
        rayleigh_stiffness: f64,
    ) -> PyResult<Self> {
        let params = NeedleParams {
            length_m,
            radius_m,
            inner_radius_m,
            young_pa,
            poisson,
            density_kg_m3,
            elements,
            rayleigh_mass,
            rayleigh_stiffness,
        };
        Ok(Self {
            inner: Needle::new(params).py_err()?,
        })
    }

    /// Prescribe the base pose: position [m] and orientation `[w, x, y, z]` (unit).
    fn set_base_pose(&mut self, position_m: [f64; 3], rotation_wxyz: [f64; 4]) -> PyResult<()> {
        let q = unit_quaternion("rotation", rotation_wxyz)?;
        self.inner
            .set_base_pose(vector(position_m), q)
            .map_err(|e| renamed(e, "base_position", "position_m"))
            .py_err()
    }

    /// Put every node on the straight rest shape carried by the current base pose, at rest.
    fn reset_to_base(&mut self) -> PyResult<()> {
        let base = self.inner.positions()[0];
        let q = self.inner.orientations()[0];
        let axis = q * Vector3::z();
        let le = self.inner.params().element_length_m();
        for node in 1..self.inner.node_count() {
            self.inner
                .set_node_pose(node, base + axis * (node as f64 * le), q)
                .py_err()?;
        }
        self.inner.zero_velocities();
        Ok(())
    }

    /// Static equilibrium under a fixed-direction tip force [N] from the current state; returns
    /// `(positions (N, 3) [m], newton_iterations, load_steps, residual)`.
    #[pyo3(signature = (tip_force_n, *, max_iter=50, tol=1e-10))]
    #[allow(clippy::type_complexity)]
    fn solve_static_tip<'py>(
        &mut self,
        py: Python<'py>,
        tip_force_n: [f64; 3],
        max_iter: usize,
        tol: f64,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, usize, usize, f64)> {
        let inner = &mut self.inner;
        let solution = py
            .detach(|| inner.solve_static_tip(vector(tip_force_n), max_iter, tol))
            .py_err()?;
        Ok((
            from_vectors(py, &solution.positions),
            solution.iterations,
            solution.load_steps,
            solution.residual,
        ))
    }

    /// One backward-Euler step of `dt_s` [s] under a fixed-direction tip force [N].
    fn step(&mut self, py: Python<'_>, dt_s: f64, tip_force_n: [f64; 3]) -> PyResult<()> {
        let inner = &mut self.inner;
        let loads = NodalLoads::tip_force(inner.node_count(), vector(tip_force_n));
        py.detach(|| inner.step(dt_s, &loads))
            .map_err(|e| renamed(e, "dt", "dt_s"))
            .py_err()
    }

    /// Internal elastic forces (N, 6): per node force [N] then moment [N m], world, base first.
    fn internal_forces<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let forces = self.inner.internal_forces().py_err()?.to_vec();
        let rows = forces.len() / 6;
        // The length is 6 per node by construction.
        Ok(Array2::from_shape_vec((rows, 6), forces)
            .unwrap_or_else(|_| Array2::zeros((0, 6)))
            .into_pyarray(py))
    }

    /// Node positions (N, 3) [m], base first.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_vectors(py, self.inner.positions())
    }

    /// Node orientations (N, 4) as `[w, x, y, z]` (material frame to world), base first.
    #[getter]
    fn orientations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let flat: Vec<f64> = self.inner.orientations().iter().flat_map(to_wxyz).collect();
        let rows = flat.len() / 4;
        Array2::from_shape_vec((rows, 4), flat)
            .unwrap_or_else(|_| Array2::zeros((0, 4)))
            .into_pyarray(py)
    }

    /// Tip position [m].
    #[getter]
    fn tip_position(&self) -> [f64; 3] {
        self.inner.tip_position().into()
    }

    /// Unit tip direction (the tip node's rest axis in the world frame).
    #[getter]
    fn tip_direction(&self) -> [f64; 3] {
        self.inner.tip_direction().into_inner().into()
    }

    /// Number of nodes, `elements + 1`.
    #[getter]
    fn node_count(&self) -> usize {
        self.inner.node_count()
    }
}
