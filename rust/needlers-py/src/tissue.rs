//! `needlers._core.Tissue`, `box_mesh` and `graded_box_mesh`: the co-rotational tetrahedral
//! tissue model.

use needlers_core::mesh::{
    box_mesh as core_box_mesh, graded_box_mesh as core_graded_box_mesh, Grading, TetMesh,
};
use needlers_core::tissue::{Material, Prescribed, Rayleigh, StaticLoad, Tissue};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::arrays::{from_vectors, to_indices, to_tets, to_vectors};
use crate::errors::IntoPyResult;

/// Returns `(nodes (N, 3) float64 [m], tets (M, 4) int64)` of a structured box mesh.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn box_mesh<'py>(
    py: Python<'py>,
    size_m: [f64; 3],
    cells: [usize; 3],
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>)> {
    let mesh = core_box_mesh(size_m, cells).py_err()?;
    Ok(mesh_arrays(py, &mesh))
}

/// Returns `(nodes (N, 3) float64 [m], tets (M, 4) int64)` of a graded box mesh: cells of
/// `fine_spacing_m` within `fine_half_width_m` of the z axis and down to `fine_depth_m`, growing by
/// at most `growth_ratio` up to `coarse_spacing_m` toward the walls (all lengths in m).
#[pyfunction]
#[pyo3(signature = (size_m, *, fine_spacing_m, fine_half_width_m, fine_depth_m, growth_ratio, coarse_spacing_m))]
#[allow(clippy::type_complexity)]
pub fn graded_box_mesh<'py>(
    py: Python<'py>,
    size_m: [f64; 3],
    fine_spacing_m: f64,
    fine_half_width_m: f64,
    fine_depth_m: f64,
    growth_ratio: f64,
    coarse_spacing_m: f64,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>)> {
    let grading = Grading {
        fine_spacing_m,
        fine_half_width_m,
        fine_depth_m,
        growth_ratio,
        coarse_spacing_m,
    };
    let mesh = py
        .detach(|| core_graded_box_mesh(size_m, &grading))
        .py_err()?;
    Ok(mesh_arrays(py, &mesh))
}

/// `(nodes (N, 3) float64 [m], tets (M, 4) int64)` of `mesh`.
pub fn mesh_arrays<'py>(
    py: Python<'py>,
    mesh: &TetMesh,
) -> (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>) {
    (from_vectors(py, mesh.nodes()), tets_array(py, mesh.tets()))
}

fn tets_array<'py>(py: Python<'py>, tets: &[[usize; 4]]) -> Bound<'py, PyArray2<i64>> {
    let flat: Vec<i64> = tets.iter().flat_map(|t| t.map(|n| n as i64)).collect();
    Array2::from_shape_vec((tets.len(), 4), flat)
        .unwrap_or_else(|_| Array2::zeros((0, 4)))
        .into_pyarray(py)
}

/// The tissue model; see `needlers.Tissue` for the documented Python API.
#[pyclass(name = "Tissue", module = "needlers._core")]
pub struct PyTissue {
    inner: Tissue,
}

#[pymethods]
impl PyTissue {
    #[new]
    #[pyo3(signature = (nodes, tets, *, young_pa, poisson, density_kg_m3, fixed, rayleigh_mass=0.0, rayleigh_stiffness=0.0))]
    fn new(
        nodes: PyReadonlyArray2<'_, f64>,
        tets: PyReadonlyArray2<'_, i64>,
        young_pa: f64,
        poisson: f64,
        density_kg_m3: f64,
        fixed: PyReadonlyArray1<'_, i64>,
        rayleigh_mass: f64,
        rayleigh_stiffness: f64,
    ) -> PyResult<Self> {
        let mesh = TetMesh::new(to_vectors("nodes", &nodes)?, to_tets("tets", &tets)?).py_err()?;
        let material = Material {
            young_pa,
            poisson,
            density_kg_m3,
        };
        let rayleigh = Rayleigh {
            mass: rayleigh_mass,
            stiffness: rayleigh_stiffness,
        };
        let fixed = to_indices("fixed", &fixed)?;
        Ok(Self {
            inner: Tissue::new(mesh, material, &fixed, rayleigh).py_err()?,
        })
    }

    /// Static displacements (N, 3) [m] under nodal forces, optionally with prescribed components.
    #[pyo3(signature = (forces_n, *, corotational=false, prescribed_nodes=None, prescribed_displacements_m=None, prescribed_axes=None, tol=1e-10, max_iter=50))]
    fn solve_static<'py>(
        &mut self,
        py: Python<'py>,
        forces_n: PyReadonlyArray2<'py, f64>,
        corotational: bool,
        prescribed_nodes: Option<PyReadonlyArray1<'py, i64>>,
        prescribed_displacements_m: Option<PyReadonlyArray2<'py, f64>>,
        prescribed_axes: Option<PyReadonlyArray2<'py, bool>>,
        tol: f64,
        max_iter: usize,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, usize)> {
        let mut load = StaticLoad::forces(to_vectors("forces_n", &forces_n)?);
        if let (Some(nodes), Some(values)) = (prescribed_nodes, prescribed_displacements_m) {
            let nodes = to_indices("prescribed_nodes", &nodes)?;
            let values = to_vectors("prescribed_displacements_m", &values)?;
            let axes: Vec<[bool; 3]> = match prescribed_axes {
                Some(mask) => mask
                    .as_array()
                    .rows()
                    .into_iter()
                    .map(|r| [r[0], r[1], r[2]])
                    .collect(),
                None => vec![[true; 3]; nodes.len()],
            };
            load.prescribed = nodes
                .iter()
                .zip(values.iter().zip(axes.iter()))
                .map(|(&node, (&displacement_m, &axes))| Prescribed {
                    node,
                    displacement_m,
                    axes,
                })
                .collect();
        }
        let inner = &mut self.inner;
        let solution = py
            .detach(|| {
                if corotational {
                    inner.solve_static_corotational(&load, tol, max_iter)
                } else {
                    inner.solve_static_linear(&load).map(|d| {
                        needlers_core::tissue::StaticSolution {
                            displacements: d,
                            iterations: 1,
                            relative_increment: 0.0,
                        }
                    })
                }
            })
            .py_err()?;
        Ok((
            from_vectors(py, &solution.displacements),
            solution.iterations,
        ))
    }

    /// One backward-Euler step of `dt_s` seconds under external nodal forces (N, 3) [N].
    fn step(
        &mut self,
        py: Python<'_>,
        dt_s: f64,
        forces_n: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<()> {
        let forces = to_vectors("forces_n", &forces_n)?;
        let inner = &mut self.inner;
        py.detach(|| inner.step(dt_s, &forces)).py_err()
    }

    /// One quasi-static step (`K dx = f`, no inertia) under external nodal forces (N, 3) [N].
    fn quasi_static_step(
        &mut self,
        py: Python<'_>,
        forces_n: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<()> {
        let forces = to_vectors("forces_n", &forces_n)?;
        let inner = &mut self.inner;
        py.detach(|| inner.quasi_static_step(&forces)).py_err()
    }

    /// Internal elastic forces (N, 3) [N] at the current positions.
    #[pyo3(signature = (corotational=true))]
    fn internal_forces<'py>(
        &mut self,
        py: Python<'py>,
        corotational: bool,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let forces = self.inner.internal_forces(corotational).py_err()?;
        Ok(from_vectors(py, &forces))
    }

    /// Current node positions (N, 3) [m].
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_vectors(py, self.inner.positions())
    }

    #[setter(positions)]
    fn set_positions(&mut self, positions: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        self.inner
            .set_positions(&to_vectors("positions", &positions)?)
            .py_err()
    }

    /// Current node velocities (N, 3) [m/s].
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_vectors(py, self.inner.velocities())
    }

    #[setter(velocities)]
    fn set_velocities(&mut self, velocities: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        self.inner
            .set_velocities(&to_vectors("velocities", &velocities)?)
            .py_err()
    }

    /// Lumped nodal masses (N,) [kg].
    #[getter]
    fn masses(&self) -> Vec<f64> {
        self.inner.masses().to_vec()
    }

    /// Rest node positions (N, 3) [m].
    #[getter]
    fn rest_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_vectors(py, self.inner.mesh().nodes())
    }

    /// Number of free (unknown) degrees of freedom.
    #[getter]
    fn dof_count(&self) -> usize {
        self.inner.dof_count()
    }
}
