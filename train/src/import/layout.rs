//! The import layout file: what a checkpoint's observation and action vectors are, against the
//! controller's contract (`controller::layout`).
//!
//! ```toml
//! kind = "walking"              # the controller's policy kind: walking | wheeled | student
//! activation = "elu"            # the actor's hidden activation (the controller runs ELU)
//! # The checkpoint's observation terms in its order; each a term of the controller's layout for the
//! # kind, with the factor it was scaled by (checkpoint value = scale x controller value; default 1).
//! obs = [{ term = "base_ang_vel", scale = 0.25 }, { term = "base_lin_vel" }, ...]
//! # A student's mode one-hot, in the checkpoint's entry order (default ["wheeled", "walking"]).
//! mode_one_hot = ["walking", "wheeled"]
//! # The checkpoint's actions in its order, by joint name (`controller::layout::JOINTS`).
//! action_joints = ["FR_hip", "FL_hip", ...]
//! action_scale = 1.0            # controller action = action_scale x checkpoint action
//! normaliser_eps = 0.01         # rsl_rl divides by (std + eps)
//! ```

use super::ImportError;
use controller::layout::{ActionKind, JOINTS};

use crate::onnx::action_joints;

/// One observation term of the checkpoint.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObsEntry {
    /// The controller term it is (`controller::layout::ObsTerm::name`).
    pub term: String,
    /// Checkpoint value = `scale` x controller value; positive.
    #[serde(default = "one")]
    pub scale: f32,
}

fn one() -> f32 {
    1.0
}

/// A layout file.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportLayout {
    /// `walking`, `wheeled` or `student`.
    pub kind: String,
    /// The hidden activation; only `elu` is accepted.
    #[serde(default = "elu")]
    pub activation: String,
    /// The checkpoint's observation terms, in its order.
    pub obs: Vec<ObsEntry>,
    /// A student's mode one-hot in the checkpoint's order.
    #[serde(default)]
    pub mode_one_hot: Option<Vec<String>>,
    /// The checkpoint's actions, in its order, by joint name.
    pub action_joints: Vec<String>,
    /// Controller action = `action_scale` x checkpoint action.
    #[serde(default = "one")]
    pub action_scale: f32,
    /// The normaliser's `eps`: rsl_rl's `EmpiricalNormalization` divides by `std + eps`.
    #[serde(default = "rsl_rl_eps")]
    pub normaliser_eps: f32,
}

/// rsl_rl's `EmpiricalNormalization` default `eps`.
pub const RSL_RL_NORMALISER_EPS: f32 = 1.0e-2;

fn rsl_rl_eps() -> f32 {
    RSL_RL_NORMALISER_EPS
}

fn elu() -> String {
    "elu".into()
}

/// A layout checked against the controller's contract: index maps between the two orders.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckedLayout {
    /// The controller's policy kind.
    pub kind: ActionKind,
    /// Per checkpoint observation entry: the controller observation index and the scale.
    pub obs_from: Vec<(usize, f32)>,
    /// Per checkpoint action: the controller action index.
    pub action_to: Vec<usize>,
    /// Controller action = this x checkpoint action.
    pub action_scale: f32,
    /// Added to the normaliser's standard deviation, as rsl_rl does.
    pub normaliser_eps: f32,
}

impl ImportLayout {
    /// Parses a layout file's text.
    pub fn parse(text: &str) -> Result<Self, ImportError> {
        toml::from_str(text).map_err(|e| ImportError::Layout(e.to_string()))
    }

    /// Checks the layout against the controller's contract; every mismatch is an error that names
    /// the term or joint.
    pub fn check(&self) -> Result<CheckedLayout, ImportError> {
        let kind = match self.kind.as_str() {
            "walking" => ActionKind::Walking,
            "wheeled" => ActionKind::Wheeled,
            "student" => ActionKind::Student,
            other => {
                return Err(ImportError::Layout(format!(
                    "kind {other:?}: expected walking, wheeled or student"
                )));
            }
        };
        if self.activation != "elu" {
            return Err(ImportError::Layout(format!(
                "activation {:?}: the controller runs ELU only",
                self.activation
            )));
        }
        let obs_from = self.observation_sources(kind)?;
        let action_to = self.action_targets(kind)?;
        if !(self.action_scale.is_finite() && self.action_scale != 0.0) {
            return Err(ImportError::Layout(format!(
                "action_scale {} must be finite and not 0",
                self.action_scale
            )));
        }
        if !(self.normaliser_eps.is_finite() && self.normaliser_eps >= 0.0) {
            return Err(ImportError::Layout(format!(
                "normaliser_eps {} must be at least 0",
                self.normaliser_eps
            )));
        }
        Ok(CheckedLayout {
            kind,
            obs_from,
            action_to,
            action_scale: self.action_scale,
            normaliser_eps: self.normaliser_eps,
        })
    }

    /// Per controller observation value, the checkpoint's input it comes from and its scale.
    fn observation_sources(&self, kind: ActionKind) -> Result<Vec<(usize, f32)>, ImportError> {
        // Where each controller term starts.
        let mut starts = Vec::new();
        let mut at = 0;
        for t in kind.terms() {
            starts.push((t.name, at, t.dim));
            at += t.dim;
        }
        let mut obs_from = Vec::new();
        let mut seen = Vec::new();
        for e in &self.obs {
            let Some(&(name, start, dim)) = starts.iter().find(|(n, _, _)| *n == e.term) else {
                let known: Vec<&str> = starts.iter().map(|s| s.0).collect();
                return Err(ImportError::Layout(format!(
                    "observation term {:?}: the controller's {} layout cannot produce it (its terms: {})",
                    e.term,
                    self.kind,
                    known.join(", ")
                )));
            };
            if seen.contains(&name) {
                return Err(ImportError::Layout(format!(
                    "observation term {name:?} listed twice"
                )));
            }
            if !(e.scale.is_finite() && e.scale > 0.0) {
                return Err(ImportError::Layout(format!(
                    "observation term {name:?}: scale {} must be above 0",
                    e.scale
                )));
            }
            seen.push(name);
            let order: Vec<usize> = if name == "mode" {
                let meaning = self
                    .mode_one_hot
                    .clone()
                    .unwrap_or_else(|| vec!["wheeled".into(), "walking".into()]);
                meaning
                    .iter()
                    .map(|m| match m.as_str() {
                        "wheeled" => Ok(0),
                        "walking" => Ok(1),
                        other => Err(ImportError::Layout(format!(
                            "mode_one_hot entry {other:?}: wheeled or walking"
                        ))),
                    })
                    .collect::<Result<_, _>>()?
            } else {
                (0..dim).collect()
            };
            if order.len() != dim || (0..dim).any(|i| !order.contains(&i)) {
                return Err(ImportError::Layout(format!(
                    "observation term {name:?}: its entries do not cover its {dim} values"
                )));
            }
            obs_from.extend(order.iter().map(|&k| (start + k, e.scale)));
        }
        if let Some(missing) = starts.iter().find(|s| !seen.contains(&s.0)) {
            return Err(ImportError::Layout(format!(
                "observation term {:?} of the controller's layout is not in the checkpoint's",
                missing.0
            )));
        }
        Ok(obs_from)
    }

    /// Per checkpoint action, the controller action it drives.
    fn action_targets(&self, kind: ActionKind) -> Result<Vec<usize>, ImportError> {
        let controller_actions = action_joints(kind);
        if self.action_joints.len() != controller_actions.len() {
            return Err(ImportError::Layout(format!(
                "{} actions listed, the {} policy has {}",
                self.action_joints.len(),
                self.kind,
                controller_actions.len()
            )));
        }
        let mut action_to = Vec::new();
        for name in &self.action_joints {
            let joint = JOINTS.iter().position(|j| j.name == name).ok_or_else(|| {
                ImportError::Layout(format!("action joint {name:?}: no such joint"))
            })?;
            let k = controller_actions
                .iter()
                .position(|&j| j == joint)
                .ok_or_else(|| {
                    ImportError::Layout(format!(
                        "action joint {name:?}: the {} policy does not drive it",
                        self.kind
                    ))
                })?;
            if action_to.contains(&k) {
                return Err(ImportError::Layout(format!(
                    "action joint {name:?} listed twice"
                )));
            }
            action_to.push(k);
        }
        Ok(action_to)
    }
}
