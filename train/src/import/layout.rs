//! The import layout file: what a checkpoint's observation and action vectors are, against the
//! controller's contract (`controller::layout`).
//!
//! ```toml
//! kind = "walking"              # the controller's policy kind: walking | wheeled | student
//! activation = "elu"            # the actor's hidden activation (the controller runs ELU)
//! # The checkpoint's observation terms in its order; each a term of the controller's layout for the
//! # kind, with the factor it was scaled by and an offset (checkpoint value = scale x controller
//! # value + offset; default 1 and 0; one number, or one per value of the entry; a negative scale
//! # for a joint that turns the other way).
//! obs = [{ term = "base_ang_vel", scale = 0.25 }, { term = "base_lin_vel" }, ...,
//!   # A joint term in the checkpoint's joint order; joints this robot lacks are held at a value.
//!   { term = "joint_pos", joints = ["ChairArm_joint", "FL_hip", ...], held = { ChairArm_joint = 0.0 } },
//!   # Inputs the controller has no term for, held at a constant.
//!   { constant = 0.0, dim = 3, name = "foot_contact" }]
//! # Controller terms the checkpoint does not take (their weights are zero).
//! unused = ["gait_clock"]
//! # The checkpoint's joint names that are another name for one of the controller's joints.
//! joint_names = { FL_hip_joint = "FL_hip", FL_thigh_joint = "FL_upper1" }
//! # A student's mode one-hot, in the checkpoint's entry order (default ["wheeled", "walking"]).
//! mode_one_hot = ["walking", "wheeled"]
//! # The checkpoint's actions in its order, by joint name (`controller::layout::JOINTS`).
//! action_joints = ["FR_hip", "FL_hip", ...]
//! action_scale = 1.0            # controller action = action_scale x checkpoint action + action_offset
//! action_offset = 0.0           # (each one number, or one per action)
//! normaliser_eps = 0.01         # rsl_rl divides by (std + eps)
//! ```

use std::collections::BTreeMap;

use super::ImportError;
use controller::layout::{
    ActionKind, JOINTS, STUDENT_JOINT_POS_JOINTS, WALKING_JOINTS, WHEELED_POSITION_JOINTS,
};

use crate::onnx::action_joints;

/// One number for every value of an entry, or one number per value.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(untagged)]
pub enum PerValue {
    /// The same number for every value.
    One(f32),
    /// One number per value, in the entry's order.
    Each(Vec<f32>),
}

impl PerValue {
    /// The numbers for an entry of `n` values, or why they do not fit it.
    fn expand(&self, n: usize, what: &str) -> Result<Vec<f32>, ImportError> {
        let v = match self {
            PerValue::One(x) => vec![*x; n],
            PerValue::Each(v) if v.len() == n => v.clone(),
            PerValue::Each(v) => {
                return Err(ImportError::Layout(format!(
                    "{what}: {} numbers for {n} values",
                    v.len()
                )));
            }
        };
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(ImportError::Layout(format!("{what}: {x} is not finite")));
        }
        Ok(v)
    }
}

/// One observation entry of the checkpoint: a controller term, or a constant.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObsEntry {
    /// The controller term it is (`controller::layout::ObsTerm::name`); absent for a constant.
    #[serde(default)]
    pub term: Option<String>,
    /// Checkpoint value = `scale` x controller value + `offset`; each scale not 0 (negative for a
    /// joint or axis that turns the other way).
    #[serde(default = "one")]
    pub scale: PerValue,
    /// See `scale`.
    #[serde(default = "zero")]
    pub offset: PerValue,
    /// A joint term's entries in the checkpoint's order, by joint name (the controller's, one of
    /// `joint_names`, or one of `held`).
    #[serde(default)]
    pub joints: Option<Vec<String>>,
    /// Joints of `joints` that the controller's term does not have, and the value the checkpoint
    /// sees for each.
    #[serde(default)]
    pub held: BTreeMap<String, f32>,
    /// A constant entry: its value ...
    #[serde(default)]
    pub constant: Option<f32>,
    /// ... for this many inputs ...
    #[serde(default)]
    pub dim: Option<usize>,
    /// ... and what it stands for, for the report.
    #[serde(default)]
    pub name: Option<String>,
}

fn one() -> PerValue {
    PerValue::One(1.0)
}

fn zero() -> PerValue {
    PerValue::One(0.0)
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
    /// The checkpoint's observation entries, in its order.
    pub obs: Vec<ObsEntry>,
    /// Controller terms the checkpoint does not take.
    #[serde(default)]
    pub unused: Vec<String>,
    /// Checkpoint joint name -> controller joint name.
    #[serde(default)]
    pub joint_names: BTreeMap<String, String>,
    /// A student's mode one-hot in the checkpoint's order.
    #[serde(default)]
    pub mode_one_hot: Option<Vec<String>>,
    /// The checkpoint's actions, in its order, by joint name.
    pub action_joints: Vec<String>,
    /// Controller action = `action_scale` x checkpoint action + `action_offset`.
    #[serde(default = "one")]
    pub action_scale: PerValue,
    /// See `action_scale`.
    #[serde(default = "zero")]
    pub action_offset: PerValue,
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

/// What feeds one checkpoint input.
#[derive(Clone, Debug, PartialEq)]
pub enum ObsSource {
    /// Checkpoint value = `scale` x controller observation `index` + `offset`.
    Controller {
        /// Index into the controller's observation.
        index: usize,
        /// Not 0.
        scale: f32,
        /// Added after the scale.
        offset: f32,
    },
    /// An input the controller does not produce: the checkpoint always sees `value`.
    Held {
        /// The value.
        value: f32,
        /// What the input is (`joint_pos[ChairArm_joint]`, a constant's name), for the report.
        label: String,
    },
}

/// Where one checkpoint action goes: controller action `index` = `scale` x it + `offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionTarget {
    /// Index into the controller's action.
    pub index: usize,
    /// Not 0.
    pub scale: f32,
    /// Added after the scale.
    pub offset: f32,
}

/// A layout checked against the controller's contract: index maps between the two orders.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckedLayout {
    /// The controller's policy kind.
    pub kind: ActionKind,
    /// Per checkpoint observation input, what feeds it.
    pub obs_from: Vec<ObsSource>,
    /// Controller terms the checkpoint does not take.
    pub unused: Vec<&'static str>,
    /// Per checkpoint action, where it goes.
    pub action_to: Vec<ActionTarget>,
    /// Added to the normaliser's standard deviation, as rsl_rl does.
    pub normaliser_eps: f32,
}

impl CheckedLayout {
    /// The held inputs, as `(checkpoint index, label, value)`.
    pub fn held_inputs(&self) -> Vec<(usize, &str, f32)> {
        self.obs_from
            .iter()
            .enumerate()
            .filter_map(|(j, s)| match s {
                ObsSource::Held { value, label } => Some((j, label.as_str(), *value)),
                ObsSource::Controller { .. } => None,
            })
            .collect()
    }
}

/// The joints (indices into `JOINTS`) of a joint term's values, in the controller's order.
fn term_joints(kind: ActionKind, term: &str) -> Option<Vec<usize>> {
    match (term, kind) {
        ("joint_pos", ActionKind::Walking) => Some(WALKING_JOINTS.to_vec()),
        ("joint_pos", ActionKind::Wheeled) => Some(WHEELED_POSITION_JOINTS.to_vec()),
        ("joint_pos", ActionKind::Student) => Some(STUDENT_JOINT_POS_JOINTS.to_vec()),
        ("joint_vel", _) => Some((0..JOINTS.len()).collect()),
        ("actions", _) => Some(action_joints(kind)),
        _ => None,
    }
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
        for (from, to) in &self.joint_names {
            if !JOINTS.iter().any(|j| j.name == to) {
                return Err(ImportError::Layout(format!(
                    "joint_names: {from:?} -> {to:?}, which is not one of the controller's joints"
                )));
            }
        }
        let (obs_from, unused) = self.observation_sources(kind)?;
        let action_to = self.action_targets(kind)?;
        if !(self.normaliser_eps.is_finite() && self.normaliser_eps >= 0.0) {
            return Err(ImportError::Layout(format!(
                "normaliser_eps {} must be at least 0",
                self.normaliser_eps
            )));
        }
        Ok(CheckedLayout {
            kind,
            obs_from,
            unused,
            action_to,
            normaliser_eps: self.normaliser_eps,
        })
    }

    /// A joint name as the controller knows it (through `joint_names`), or `None`.
    fn controller_joint(&self, name: &str) -> Option<usize> {
        let name = self.joint_names.get(name).map_or(name, String::as_str);
        JOINTS.iter().position(|j| j.name == name)
    }

    /// Per checkpoint input, what feeds it; and the controller terms it does not take.
    fn observation_sources(
        &self,
        kind: ActionKind,
    ) -> Result<(Vec<ObsSource>, Vec<&'static str>), ImportError> {
        // Where each controller term starts.
        let mut starts = Vec::new();
        let mut at = 0;
        for t in kind.terms() {
            starts.push((t.name, at, t.dim));
            at += t.dim;
        }
        let find = |term: &str, what: &str| {
            starts
                .iter()
                .find(|(n, _, _)| *n == term)
                .copied()
                .ok_or_else(|| {
                    let known: Vec<&str> = starts.iter().map(|s| s.0).collect();
                    ImportError::Layout(format!(
                        "{what} {term:?}: the controller's {} layout cannot produce it (its terms: {})",
                        self.kind,
                        known.join(", ")
                    ))
                })
        };
        let mut unused = Vec::new();
        for name in &self.unused {
            let (name, _, _) = find(name, "unused term")?;
            if unused.contains(&name) {
                return Err(ImportError::Layout(format!(
                    "unused term {name:?} listed twice"
                )));
            }
            unused.push(name);
        }
        let mut obs_from = Vec::new();
        let mut seen: Vec<&str> = Vec::new();
        for e in &self.obs {
            let Some(term) = &e.term else {
                obs_from.extend(constant_entry(e)?);
                continue;
            };
            let (name, start, dim) = find(term, "observation term")?;
            if seen.contains(&name) || unused.contains(&name) {
                return Err(ImportError::Layout(format!(
                    "observation term {name:?} listed twice"
                )));
            }
            if e.constant.is_some() || e.dim.is_some() || e.name.is_some() {
                return Err(ImportError::Layout(format!(
                    "observation term {name:?}: constant, dim and name belong to constant entries"
                )));
            }
            seen.push(name);
            // Per checkpoint value of the entry: the controller value (offset into the term), or a
            // held value with its label.
            let values: Vec<Result<usize, (f32, String)>> = match &e.joints {
                Some(joints) => self.joint_entry(kind, name, joints, &e.held)?,
                None if !e.held.is_empty() => {
                    return Err(ImportError::Layout(format!(
                        "observation term {name:?}: held joints need a joints list"
                    )));
                }
                None if name == "mode" => self.mode_order()?.into_iter().map(Ok).collect(),
                None => (0..dim).map(Ok).collect(),
            };
            let scale = e.scale.expand(values.len(), &format!("{name} scale"))?;
            let offset = e.offset.expand(values.len(), &format!("{name} offset"))?;
            if let Some(s) = scale.iter().find(|s| **s == 0.0) {
                return Err(ImportError::Layout(format!(
                    "observation term {name:?}: scale {s} must not be 0"
                )));
            }
            for ((v, s), o) in values.into_iter().zip(scale).zip(offset) {
                obs_from.push(match v {
                    Ok(k) => ObsSource::Controller {
                        index: start + k,
                        scale: s,
                        offset: o,
                    },
                    Err((value, label)) => ObsSource::Held { value, label },
                });
            }
        }
        if let Some(missing) = starts
            .iter()
            .find(|s| !seen.contains(&s.0) && !unused.contains(&s.0))
        {
            return Err(ImportError::Layout(format!(
                "observation term {:?} of the controller's layout is neither in the checkpoint's \
                 nor listed as unused",
                missing.0
            )));
        }
        Ok((obs_from, unused))
    }

    /// The mode one-hot's entries in the checkpoint's order, as offsets into the controller's.
    fn mode_order(&self) -> Result<Vec<usize>, ImportError> {
        let meaning = self
            .mode_one_hot
            .clone()
            .unwrap_or_else(|| vec!["wheeled".into(), "walking".into()]);
        let order: Vec<usize> = meaning
            .iter()
            .map(|m| match m.as_str() {
                "wheeled" => Ok(0),
                "walking" => Ok(1),
                other => Err(ImportError::Layout(format!(
                    "mode_one_hot entry {other:?}: wheeled or walking"
                ))),
            })
            .collect::<Result<_, _>>()?;
        if order.len() != 2 || !order.contains(&0) || !order.contains(&1) {
            return Err(ImportError::Layout(
                "observation term \"mode\": its entries do not cover its 2 values".into(),
            ));
        }
        Ok(order)
    }

    /// A joint term's checkpoint values: each the controller's value of a joint (as an offset into
    /// the term), or a held joint's value and label. Every joint of the controller's term must be
    /// listed once.
    #[expect(
        clippy::type_complexity,
        reason = "a private helper: one value per entry, either a source or a held value"
    )]
    fn joint_entry(
        &self,
        kind: ActionKind,
        term: &str,
        joints: &[String],
        held: &BTreeMap<String, f32>,
    ) -> Result<Vec<Result<usize, (f32, String)>>, ImportError> {
        let Some(controller) = term_joints(kind, term) else {
            return Err(ImportError::Layout(format!(
                "observation term {term:?} is not a joint term; joints lists go with joint_pos, \
                 joint_vel and actions"
            )));
        };
        for name in held.keys() {
            if !joints.contains(name) {
                return Err(ImportError::Layout(format!(
                    "{term}: held joint {name:?} is not in its joints list"
                )));
            }
        }
        let mut out = Vec::new();
        let mut covered = Vec::new();
        for name in joints {
            if let Some(&value) = held.get(name) {
                if !value.is_finite() {
                    return Err(ImportError::Layout(format!(
                        "{term}: held joint {name:?} at {value}, not a finite value"
                    )));
                }
                out.push(Err((value, format!("{term}[{name}]"))));
                continue;
            }
            let position = self
                .controller_joint(name)
                .and_then(|j| controller.iter().position(|&c| c == j));
            let Some(k) = position else {
                return Err(ImportError::Layout(format!(
                    "{term}: joint {name:?} is not one of the controller's joints in this term; \
                     hold it (held = {{ {name} = 0.0 }}) or name it (joint_names)"
                )));
            };
            if covered.contains(&k) {
                return Err(ImportError::Layout(format!(
                    "{term}: joint {name:?} listed twice"
                )));
            }
            covered.push(k);
            out.push(Ok(k));
        }
        if let Some(k) = (0..controller.len()).find(|k| !covered.contains(k)) {
            return Err(ImportError::Layout(format!(
                "{term}: the controller's joint {:?} is not in the joints list",
                JOINTS[controller[k]].name
            )));
        }
        Ok(out)
    }

    /// Per checkpoint action, the controller action it drives, with its scale and offset.
    fn action_targets(&self, kind: ActionKind) -> Result<Vec<ActionTarget>, ImportError> {
        let controller_actions = action_joints(kind);
        let n = self.action_joints.len();
        if n != controller_actions.len() {
            return Err(ImportError::Layout(format!(
                "{n} actions listed, the {} policy has {}",
                self.kind,
                controller_actions.len()
            )));
        }
        let scale = self.action_scale.expand(n, "action_scale")?;
        let offset = self.action_offset.expand(n, "action_offset")?;
        if let Some(s) = scale.iter().find(|s| **s == 0.0) {
            return Err(ImportError::Layout(format!(
                "action_scale {s} must be finite and not 0"
            )));
        }
        let mut action_to: Vec<ActionTarget> = Vec::new();
        for (j, name) in self.action_joints.iter().enumerate() {
            let joint = self.controller_joint(name).ok_or_else(|| {
                ImportError::Layout(format!("action joint {name:?}: no such joint"))
            })?;
            let index = controller_actions
                .iter()
                .position(|&c| c == joint)
                .ok_or_else(|| {
                    ImportError::Layout(format!(
                        "action joint {name:?}: the {} policy does not drive it",
                        self.kind
                    ))
                })?;
            if action_to.iter().any(|t| t.index == index) {
                return Err(ImportError::Layout(format!(
                    "action joint {name:?} listed twice"
                )));
            }
            action_to.push(ActionTarget {
                index,
                scale: scale[j],
                offset: offset[j],
            });
        }
        Ok(action_to)
    }
}

/// A constant entry's held inputs.
fn constant_entry(e: &ObsEntry) -> Result<Vec<ObsSource>, ImportError> {
    let label = e.name.clone().unwrap_or_else(|| "constant".into());
    let (Some(value), Some(dim)) = (e.constant, e.dim) else {
        return Err(ImportError::Layout(format!(
            "observation entry {label:?}: an entry names a term, or is a constant with a dim"
        )));
    };
    if e.joints.is_some()
        || !e.held.is_empty()
        || e.scale != one()
        || e.offset != zero()
        || !value.is_finite()
        || dim == 0
    {
        return Err(ImportError::Layout(format!(
            "constant entry {label:?}: a finite value and a dim above 0, nothing else"
        )));
    }
    Ok((0..dim)
        .map(|i| ObsSource::Held {
            value,
            label: if dim == 1 {
                label.clone()
            } else {
                format!("{label}[{i}]")
            },
        })
        .collect())
}
