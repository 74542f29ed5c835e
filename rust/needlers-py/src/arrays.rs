//! Conversions between NumPy arrays and the core's `Vector3` lists. Shapes and dtypes are checked in
//! Python (`needlers._arrays`) before they get here; these checks are the last line of defence.

use nalgebra::Vector3;
use needlers_core::NeedlersError;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::errors::to_py_err;

/// Reads an `(N, 3)` float64 array into vectors.
pub fn to_vectors(name: &str, array: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Vector3<f64>>> {
    let view = array.as_array();
    if view.ncols() != 3 {
        return Err(to_py_err(NeedlersError::invalid(
            name,
            format!("shape {:?}", view.shape()),
            "shape (N, 3)",
        )));
    }
    Ok(view
        .rows()
        .into_iter()
        .map(|r| Vector3::new(r[0], r[1], r[2]))
        .collect())
}

/// Reads an `(M, 4)` int64 array of node indices.
pub fn to_tets(name: &str, array: &PyReadonlyArray2<'_, i64>) -> PyResult<Vec<[usize; 4]>> {
    let view = array.as_array();
    if view.ncols() != 4 {
        return Err(to_py_err(NeedlersError::invalid(
            name,
            format!("shape {:?}", view.shape()),
            "shape (M, 4)",
        )));
    }
    view.rows()
        .into_iter()
        .enumerate()
        .map(|(e, r)| {
            let mut tet = [0usize; 4];
            for k in 0..4 {
                tet[k] = usize::try_from(r[k]).map_err(|_| {
                    to_py_err(NeedlersError::InvalidMesh(format!(
                        "tetrahedron {e} has a negative node index {}",
                        r[k]
                    )))
                })?;
            }
            Ok(tet)
        })
        .collect()
}

/// Reads a 1-D int64 array of non-negative indices.
pub fn to_indices(name: &str, array: &PyReadonlyArray1<'_, i64>) -> PyResult<Vec<usize>> {
    array
        .as_array()
        .iter()
        .map(|&i| {
            usize::try_from(i)
                .map_err(|_| to_py_err(NeedlersError::invalid(name, i, "node indices >= 0")))
        })
        .collect()
}

/// Writes vectors as a new `(N, 3)` float64 array.
pub fn from_vectors<'py>(py: Python<'py>, vectors: &[Vector3<f64>]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = vectors.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    // The shape matches the data by construction.
    Array2::from_shape_vec((vectors.len(), 3), flat)
        .unwrap_or_else(|_| Array2::zeros((0, 3)))
        .into_pyarray(py)
}
