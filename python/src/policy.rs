//! `Policy`: a policy file's network through the controller's own inference, on NumPy batches.

use controller::layout::MAX_ACTION_DIM;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyIOError, PyValueError};
use pyo3::prelude::*;
use sim_core::policy_io::PolicyData;

/// Reads and checks the policy file at `path`; an error names the file.
pub fn load(path: &str) -> PyResult<PolicyData> {
    PolicyData::load(std::path::Path::new(path))
        .map_err(|e| PyIOError::new_err(format!("{path}: {e}")))
}

/// A checked policy file whose `__call__` runs the controller's inference (`Policy::infer`, the
/// firmware's arithmetic, bit for bit) on each row of a batch of observations, without the GIL.
#[pyclass(module = "tqw._tqw")]
pub struct Policy {
    data: PolicyData,
}

#[pymethods]
impl Policy {
    /// Loads and checks the policy file at `path`.
    #[new]
    fn new(path: &str) -> PyResult<Self> {
        Ok(Self { data: load(path)? })
    }

    /// "walking", "wheeled" or "student".
    #[getter]
    fn kind(&self) -> String {
        format!("{:?}", self.data.policy().kind()).to_lowercase()
    }

    /// Observation size.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.data.policy().kind().obs_dim()
    }

    /// Action size.
    #[getter]
    fn action_dim(&self) -> usize {
        self.data.policy().kind().action_dim()
    }

    /// The raw actions (before the clip and scales) for `obs`, `batch x obs_dim` float32; a row
    /// whose outputs are not finite is NaN, as the controller would reject it.
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (odim, adim) = (self.obs_dim(), self.action_dim());
        let batch = obs.shape()[0];
        if obs.shape()[1] != odim {
            return Err(PyValueError::new_err(format!(
                "observations of shape {:?}; this policy takes (batch, {odim})",
                obs.shape()
            )));
        }
        let rows: Vec<f32> = obs.as_array().iter().copied().collect();
        let policy = self.data.policy();
        let actions: Vec<f32> = py.allow_threads(|| {
            rows.chunks(odim)
                .flat_map(|row| {
                    let mut a = [0.0; MAX_ACTION_DIM];
                    if !policy.infer(row, &mut a) {
                        a = [f32::NAN; MAX_ACTION_DIM];
                    }
                    a.into_iter().take(adim)
                })
                .collect()
        });
        PyArray1::from_vec(py, actions).reshape([batch, adim])
    }
}
