//! `RawVecEnv`: `sim_core::env::VecEnv` on NumPy arrays, the engine under the Python `tqw.VecEnv`
//! (`tqw/vec_env.py` builds gymnasium's spaces and infos around it).

use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyIOError, PyValueError};
use pyo3::prelude::*;
use sim_core::env::{EnvConfig, EpisodeEnd, StepResult, VecEnv};
use sim_core::render::SceneRenderer;
use sim_core::robot::RobotModel;
use sim_core::terrain::SubTerrain;

/// The repository's robot, built into the module so that an installed package needs no checkout.
const FIXTURE_URDF: &str = include_str!("../../fixtures/quadruped_wheelchair.urdf");

/// What one step gives Python: `(observations, rewards, terminated, truncated, ended)`, with
/// `ended` the episodes that ended this step ([`Ended`]).
type StepArrays<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f32>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Ended<'py>,
);

/// The episodes that ended in a step, one row each: `(env index, final observation, return, length
/// in steps, curriculum level, end cause, sub-terrain, RMS velocity tracking error m/s, RMS yaw-rate
/// tracking error rad/s)`.
type Ended<'py> = (
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f32>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    Vec<String>,
    Vec<String>,
    Bound<'py, PyArray1<f32>>,
    Bound<'py, PyArray1<f32>>,
);

/// The training environments of one mode: `num_envs` robots stepped in parallel (rayon, without the
/// GIL), reset inside `step` when their episode ends.
#[pyclass(module = "tqw._tqw")]
pub struct RawVecEnv {
    env: VecEnv,
    /// Each environment's renderer, built at its first `render` (its terrain meshed once) and
    /// dropped when `reset` rebuilds the environments.
    renderers: Vec<Option<SceneRenderer>>,
}

/// The environment configuration of `mode` for the `policy` kind ("teacher" or "student").
fn config(mode: &str, policy: &str, num_envs: usize, seed: u64) -> PyResult<EnvConfig> {
    use controller::layout::ActionKind;
    let cfg = match mode {
        "walking" => EnvConfig::walking(num_envs, seed),
        "wheeled" => EnvConfig::wheeled(num_envs, seed),
        other => {
            return Err(PyValueError::new_err(format!(
                "mode {other:?}: walking or wheeled"
            )));
        }
    };
    match policy {
        "teacher" => Ok(cfg),
        "student" => Ok(EnvConfig {
            kind: ActionKind::Student,
            ..cfg
        }),
        other => Err(PyValueError::new_err(format!(
            "policy {other:?}: teacher or student"
        ))),
    }
}

#[pymethods]
impl RawVecEnv {
    /// `num_envs` environments of `mode` ("walking" or "wheeled") for a `policy` ("teacher": the
    /// mode's own layout, or "student": the mode-conditioned one), seeded with `seed`; the robot
    /// from `urdf_path` (default: the repository's fixture, built in); episodes of `episode_s` seconds
    /// (default: the reference's 20). `levels = (lo, hi)` fixes every environment at a level drawn
    /// from `lo..=hi` instead of the curriculum (what an evaluation measures on); `terrains` (names
    /// as `final_info` reports them, `"PyramidStairs"`, ...) replaces the mode's sub-terrains,
    /// environment `i` on the `i % n`-th.
    #[new]
    #[pyo3(signature = (
        mode, num_envs, seed, policy = "teacher", urdf_path = None, episode_s = None, levels = None,
        terrains = None
    ))]
    #[allow(clippy::too_many_arguments)] // reason: Python keyword arguments, each optional
    fn new(
        mode: &str,
        num_envs: usize,
        seed: u64,
        policy: &str,
        urdf_path: Option<&str>,
        episode_s: Option<f32>,
        levels: Option<(u32, u32)>,
        terrains: Option<Vec<String>>,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1"));
        }
        let mut cfg = config(mode, policy, num_envs, seed)?;
        if let Some(s) = episode_s {
            if !(s.is_finite() && s > 0.0) {
                return Err(PyValueError::new_err(format!(
                    "episode_s {s}: a positive number of seconds"
                )));
            }
            cfg.episode_s = s;
        }
        if let Some((lo, hi)) = levels {
            cfg = cfg.at_levels(lo, hi);
        }
        if let Some(names) = terrains {
            let kinds = names
                .iter()
                .map(|n| sub_terrain(n))
                .collect::<PyResult<Vec<_>>>()?;
            cfg = cfg.on_terrains(&kinds);
        }
        let model = match urdf_path {
            Some(path) => RobotModel::from_urdf_file(std::path::Path::new(path))
                .map_err(|e| PyIOError::new_err(format!("{path}: {e}")))?,
            None => RobotModel::from_urdf_str(FIXTURE_URDF)
                .map_err(|e| PyIOError::new_err(format!("the built-in URDF: {e}")))?,
        };
        Ok(Self {
            renderers: (0..num_envs).map(|_| None).collect(),
            env: VecEnv::new(model, cfg),
        })
    }

    /// A `height x width x 3` RGB frame (uint8) of environment `index`, drawn by the software
    /// rasteriser (`sim_core::render`): the robot's collision primitives and the terrain, from a
    /// camera that follows the base.
    #[pyo3(signature = (index, width = 320, height = 240))]
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        index: usize,
        width: usize,
        height: usize,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if index >= self.env.num_envs() {
            return Err(PyValueError::new_err(format!(
                "environment {index}: there are {}",
                self.env.num_envs()
            )));
        }
        if !(1..=4096).contains(&width) || !(1..=4096).contains(&height) {
            return Err(PyValueError::new_err(format!(
                "{width} x {height}: a frame is 1-4096 pixels a side"
            )));
        }
        let world = self.env.world(index);
        let renderer = self.renderers[index]
            .get_or_insert_with(|| SceneRenderer::new(self.env.model(), world));
        let rgb = py.allow_threads(|| renderer.render(world, width, height));
        rgb.into_pyarray(py)
            .reshape([height, width, 3])
            .map_err(|e| PyValueError::new_err(format!("frame: {e}")))
    }

    /// Rebuilds every environment from `seed`: the same seed gives the same episodes.
    fn reset(&mut self, py: Python<'_>, seed: u64) {
        let cfg = EnvConfig {
            seed,
            ..self.env.config().clone()
        };
        let model = self.env.model().clone();
        self.env = py.allow_threads(|| VecEnv::new(model, cfg));
        self.renderers.iter_mut().for_each(|r| *r = None);
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.env.num_envs()
    }

    /// Episode length, s.
    #[getter]
    fn episode_s(&self) -> f32 {
        self.env.config().episode_s
    }

    /// Control period, s (one `step`).
    #[getter]
    fn dt_s(&self) -> f32 {
        let p = self.env.config().physics;
        p.dt_s * p.substeps as f32
    }

    /// Observation size.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    /// Action size.
    #[getter]
    fn action_dim(&self) -> usize {
        self.env.action_dim()
    }

    /// The policy's raw outputs are clipped to `[-action_clip, action_clip]` before use.
    #[getter]
    fn action_clip(&self) -> f32 {
        controller::layout::ACTION_CLIP
    }

    /// The observation terms in order, `[(name, size)]`.
    #[getter]
    fn obs_terms(&self) -> Vec<(&'static str, usize)> {
        self.env
            .config()
            .kind
            .terms()
            .iter()
            .map(|t| (t.name, t.dim))
            .collect()
    }

    /// The current observations, `num_envs x obs_dim` (a new array: one copy from the environments'
    /// buffer).
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        rows(py, self.env.observations(), self.env.obs_dim())
    }

    /// Curriculum level per environment.
    fn levels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.env
            .levels()
            .into_iter()
            .map(i64::from)
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    /// One control tick of every environment under `actions` (`num_envs x action_dim`, float32, read
    /// in place). Returns `(observations, rewards, terminated, truncated, ended)`; see the module's
    /// `Ended` for `ended`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<StepArrays<'py>> {
        let (n, adim) = (self.env.num_envs(), self.env.action_dim());
        if actions.shape() != [n, adim] {
            return Err(PyValueError::new_err(format!(
                "actions of shape {:?}; this environment takes ({n}, {adim})",
                actions.shape()
            )));
        }
        let owned;
        let slice = match actions.as_slice() {
            Ok(s) => s,
            Err(_) => {
                owned = actions.as_array().iter().copied().collect::<Vec<f32>>();
                &owned
            }
        };
        let env = &mut self.env;
        let r: StepResult = py.allow_threads(|| env.step(slice));
        let terminated: Vec<bool> = r.terminated();
        let odim = self.env.obs_dim();
        let e = &r.episodes;
        let ended = (
            column(py, e, |e| e.env as i64),
            rows(py, &r.final_observations, odim)?,
            column(py, e, |e| e.return_),
            column(py, e, |e| i64::from(e.steps)),
            column(py, e, |e| i64::from(e.level)),
            e.iter().map(|e| format!("{:?}", e.cause)).collect(),
            e.iter().map(|e| format!("{:?}", e.terrain)).collect(),
            column(py, e, |e| e.tracking_rms_m_s),
            column(py, e, |e| e.yaw_rate_rms_rad_s),
        );
        Ok((
            rows(py, self.env.observations(), odim)?,
            r.rewards.into_pyarray(py),
            terminated.into_pyarray(py),
            r.timeouts.into_pyarray(py),
            ended,
        ))
    }
}

/// The sub-terrain named `name` as `final_info` reports it (its Rust name).
fn sub_terrain(name: &str) -> PyResult<SubTerrain> {
    let all = SubTerrain::TRAINING.into_iter().chain([SubTerrain::Flat]);
    all.clone()
        .find(|t| format!("{t:?}") == name)
        .ok_or_else(|| {
            let names: Vec<String> = all.map(|t| format!("{t:?}")).collect();
            PyValueError::new_err(format!("terrain {name:?}: one of {}", names.join(", ")))
        })
}

/// One number of each ended episode, as a new array.
fn column<'py, T: numpy::Element>(
    py: Python<'py>,
    episodes: &[EpisodeEnd],
    f: impl Fn(&EpisodeEnd) -> T,
) -> Bound<'py, PyArray1<T>> {
    episodes.iter().map(f).collect::<Vec<T>>().into_pyarray(py)
}

/// `data` as a new `len / width x width` array (one copy).
fn rows<'py>(py: Python<'py>, data: &[f32], width: usize) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let n = data.len().checked_div(width).unwrap_or(0);
    PyArray1::from_slice(py, data).reshape([n, width])
}
