//! The `tqw._tqw` extension module: the controller on the wire forms of its frames, the training
//! environments on NumPy arrays, a policy file's tensors, and the golden traces' ticks for tests.

mod policy;
mod vec_env;

use controller::frame::{ActuatorFrame, Command, MAX_ACTUATOR_WIRE_LEN, SensorFrame};
use controller::time::Instant;
use numpy::{IntoPyArray, PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyIOError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use sim_core::policy_io::PolicyData;

self_cell::self_cell!(
    /// A policy file's data and the controller that borrows its parameters.
    struct OwnedController {
        owner: PolicyData,
        #[covariant]
        dependent: BorrowingController,
    }
);

type BorrowingController<'w> = controller::Controller<'w>;

/// A controller over a policy file: `step(now_us, frame, command)` with postcard wire bytes in and
/// out, the same bits as `controller::Controller::step`.
#[pyclass(unsendable)]
struct Controller {
    // `None` only while `with_initial_mode` rebuilds it.
    inner: Option<OwnedController>,
}

#[pymethods]
impl Controller {
    /// Loads and checks the policy file at `policy_path`.
    #[new]
    fn new(policy_path: &str) -> PyResult<Self> {
        let policy = policy::load(policy_path)?;
        Ok(Self {
            inner: Some(OwnedController::new(policy, |p| {
                controller::Controller::new(p.policy())
            })),
        })
    }

    /// Starts the student in `mode` ("walking" or "wheeled") instead of wheeled.
    fn with_initial_mode(&mut self, mode: &str) -> PyResult<()> {
        let mode = match mode {
            "walking" => controller::layout::LocomotionMode::Walking,
            "wheeled" => controller::layout::LocomotionMode::Wheeled,
            other => {
                return Err(PyValueError::new_err(format!(
                    "mode {other:?}: walking or wheeled"
                )));
            }
        };
        let policy = self.take()?.into_owner();
        self.inner = Some(OwnedController::new(policy, |p| {
            controller::Controller::new(p.policy()).with_initial_mode(mode)
        }));
        Ok(())
    }

    /// One tick: the controller's clock in microseconds, the sensor frame's wire bytes (`None` when
    /// no frame arrived) and the command's; returns the actuator frame's wire bytes.
    #[pyo3(signature = (now_us, frame, command))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        now_us: u64,
        frame: Option<&[u8]>,
        command: &[u8],
    ) -> PyResult<Bound<'py, PyBytes>> {
        let frame = frame
            .map(SensorFrame::from_wire)
            .transpose()
            .map_err(|e| PyValueError::new_err(format!("sensor frame: {e}")))?;
        let command = Command::from_wire(command)
            .map_err(|e| PyValueError::new_err(format!("command: {e}")))?;
        let inner = self.inner.as_mut().ok_or_else(rebuilding)?;
        let out = inner.with_dependent_mut(|_, c| {
            c.step(Instant::from_micros(now_us), frame.as_ref(), &command)
        });
        Ok(PyBytes::new(py, &wire(&out)))
    }
}

impl Controller {
    fn take(&mut self) -> PyResult<OwnedController> {
        self.inner.take().ok_or_else(rebuilding)
    }
}

fn rebuilding() -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err("the controller is being rebuilt")
}

fn wire(out: &ActuatorFrame) -> Vec<u8> {
    let mut buf = [0u8; MAX_ACTUATOR_WIRE_LEN];
    out.to_wire(&mut buf)
        .map(|b| b.to_vec())
        .unwrap_or_default()
}

/// The ticks of the golden trace at `path`: `(initial_mode, [(now_us, frame bytes or None, command
/// bytes, output bytes)])`, for tests that replay it.
#[pyfunction]
#[allow(clippy::type_complexity)] // reason: a plain tuple list is what Python receives
fn golden_ticks(path: &str) -> PyResult<(String, Vec<(u64, Option<Vec<u8>>, Vec<u8>, Vec<u8>)>)> {
    let trace = sim_core::golden_trace::load(std::path::Path::new(path))
        .map_err(|e| PyIOError::new_err(e.to_string()))?;
    let mode = match trace.initial_mode {
        controller::layout::LocomotionMode::Walking => "walking",
        controller::layout::LocomotionMode::Wheeled => "wheeled",
    };
    let ticks = trace
        .ticks
        .iter()
        .map(|t| {
            let frame = t.frame.map(|f| {
                let mut buf = [0u8; controller::frame::MAX_SENSOR_WIRE_LEN];
                f.to_wire(&mut buf).map(|b| b.to_vec()).unwrap_or_default()
            });
            let mut buf = [0u8; controller::frame::MAX_COMMAND_WIRE_LEN];
            let command = t
                .command
                .to_wire(&mut buf)
                .map(|b| b.to_vec())
                .unwrap_or_default();
            (t.now_us, frame, command, wire(&t.output))
        })
        .collect();
    Ok((mode.into(), ticks))
}

/// The tensors of the policy file at `path`, for a NumPy forward pass: a dict with `kind`
/// ("walking", "wheeled" or "student"), `normaliser` (`(mean, std)` or `None`) and `layers`
/// (`[(weight n_out x n_in, bias n_out)]`, ELU between them, none after the last).
#[pyfunction]
fn policy_tensors<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyDict>> {
    let t = policy::load(path)?
        .tensors()
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    let out = PyDict::new(py);
    out.set_item("kind", format!("{:?}", t.kind).to_lowercase())?;
    let normaliser = t
        .normaliser
        .map(|(mean, std)| (mean.into_pyarray(py), std.into_pyarray(py)));
    out.set_item("normaliser", normaliser)?;
    let layers = t
        .layers
        .into_iter()
        .map(|l| {
            let w = PyArray1::from_vec(py, l.weight).reshape([l.n_out, l.n_in])?;
            Ok((w, l.bias.into_pyarray(py)))
        })
        .collect::<PyResult<Vec<_>>>()?;
    out.set_item("layers", layers)?;
    Ok(out)
}

/// The module.
#[pymodule]
fn _tqw(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Controller>()?;
    m.add_class::<policy::Policy>()?;
    m.add_class::<vec_env::RawVecEnv>()?;
    m.add_function(wrap_pyfunction!(policy_tensors, m)?)?;
    m.add_function(wrap_pyfunction!(golden_ticks, m)?)?;
    Ok(())
}
