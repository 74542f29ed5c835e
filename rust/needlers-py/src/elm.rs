//! `needlers._core.ElmPolicy`: a trained ELM's folded arrays, evaluated natively
//! (`needlers_core::control::ElmPolicy`).

use needlers_core::control::{ElmActivation, ElmPolicy, ELM_INPUTS};
use needlers_core::NeedlersError;
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;

use crate::errors::{to_py_err, IntoPyResult};

/// A learned controller's network, built once from `ELMRegressor.native_policy()`.
#[pyclass(name = "ElmPolicy", module = "needlers._core", frozen)]
pub struct PyElmPolicy {
    pub(crate) inner: ElmPolicy,
}

fn values(array: &PyReadonlyArray1<'_, f64>) -> Vec<f64> {
    array.as_array().iter().copied().collect()
}

#[pymethods]
impl PyElmPolicy {
    /// Row-major folded arrays: `input_weights` (6 x hidden), `biases` (hidden), `output_weights`
    /// (hidden x 3), `offset` (3); `activation` "tanh" or "relu"; optional clip bounds (6 each).
    #[new]
    #[pyo3(signature = (input_weights, biases, output_weights, offset, activation, clip_lower=None, clip_upper=None))]
    fn new(
        input_weights: PyReadonlyArray1<'_, f64>,
        biases: PyReadonlyArray1<'_, f64>,
        output_weights: PyReadonlyArray1<'_, f64>,
        offset: PyReadonlyArray1<'_, f64>,
        activation: &str,
        clip_lower: Option<PyReadonlyArray1<'_, f64>>,
        clip_upper: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<Self> {
        let activation = match activation {
            "tanh" => ElmActivation::Tanh,
            "relu" => ElmActivation::Relu,
            other => {
                return Err(to_py_err(NeedlersError::invalid(
                    "activation",
                    format!("{other:?}"),
                    "\"tanh\" or \"relu\" (a sigmoid network is folded to tanh)",
                )))
            }
        };
        let clip = match (clip_lower, clip_upper) {
            (None, None) => None,
            (Some(lo), Some(hi)) => Some((values(&lo), values(&hi))),
            _ => {
                return Err(to_py_err(NeedlersError::invalid(
                    "clip_lower, clip_upper",
                    "one of the two",
                    "both bounds or neither",
                )))
            }
        };
        let inner = ElmPolicy::new(
            &values(&input_weights),
            &values(&biases),
            &values(&output_weights),
            &values(&offset),
            clip.as_ref().map(|(lo, hi)| (lo.as_slice(), hi.as_slice())),
            activation,
        )
        .py_err()?;
        Ok(Self { inner })
    }

    /// Hidden neurons.
    #[getter]
    fn hidden(&self) -> usize {
        self.inner.hidden()
    }

    /// The network's output (mm) for one input (effector mm, error mm).
    fn predict(&self, x: [f64; ELM_INPUTS]) -> PyResult<[f64; 3]> {
        self.inner.predict(&x).py_err()
    }
}
