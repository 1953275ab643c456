//! Observation pre-processing: a checked frame, command, previous action and mode in, the policy's
//! observation vector out, in the layout of [`crate::layout::ActionKind::terms`].
//!
//! This is the paper's "pre-process" (section 4.5): each teacher sees only its own joints, relative
//! to its own posture, and its own previous action; the student sees the 16 non-wheel joints relative
//! to the intermediate pose, its 20-d previous action and the mode one-hot; the walking teacher and
//! the student see the gait clock ([`crate::gait`]). Observations are
//! noise-free here; simulators add the reference noise to the sensor frame.

use crate::frame::{ValidCommand, ValidFrame};
use crate::gait::GaitClock;
use crate::layout::{
    ActionKind, HEIGHT_SCAN_CLIP_M, HEIGHT_SCAN_OFFSET_M, INTERMEDIATE_POSE_RAD, LocomotionMode,
    MAX_ACTION_DIM, MAX_OBS_DIM, STUDENT_JOINT_POS_JOINTS, WALKING_JOINTS, WALKING_POSE_RAD,
    WHEELED_POSE_RAD, WHEELED_POSITION_JOINTS,
};

/// A fixed-capacity observation vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    values: [f32; MAX_OBS_DIM],
    len: usize,
}

impl Observation {
    /// The observation's entries.
    pub fn as_slice(&self) -> &[f32] {
        self.values.get(..self.len).unwrap_or(&[])
    }

    fn push(&mut self, values: impl IntoIterator<Item = f32>) {
        for v in values {
            if let Some(slot) = self.values.get_mut(self.len) {
                *slot = v;
                self.len += 1;
            }
        }
    }
}

/// Everything an observation is built from.
#[derive(Clone, Copy, Debug)]
pub struct ObsInputs<'a> {
    /// The checked sensor frame.
    pub frame: &'a ValidFrame<'a>,
    /// The checked command.
    pub command: &'a ValidCommand,
    /// The policy's previous raw (clipped) action; entries past its action size are ignored.
    pub last_action: &'a [f32; MAX_ACTION_DIM],
    /// Mode for the student's one-hot (ignored by the teachers, which each know one mode).
    pub mode: LocomotionMode,
    /// The trot clock of this tick (observed by the walking teacher and the student).
    pub gait: &'a GaitClock,
}

/// Builds the observation of a `kind` policy. Every input is checked finite and bounded, so the output
/// is finite and has exactly `kind.obs_dim()` entries.
#[expect(
    clippy::indexing_slicing,
    reason = "indices from the layout's joint tables, each below NUM_JOINTS (asserted in `layout::poses`)"
)]
pub fn build(kind: ActionKind, inputs: &ObsInputs<'_>) -> Observation {
    let f = inputs.frame.frame();
    let mut obs = Observation {
        values: [0.0; MAX_OBS_DIM],
        len: 0,
    };
    obs.push(f.base_linear_velocity_m_s);
    obs.push(f.imu.angular_velocity_rad_s);
    obs.push(f.imu.projected_gravity);
    obs.push(inputs.command.velocity());
    let q = &f.joint_position_rad;
    let joint_pos = |joints: &'static [usize], pose: &'static [f32; 20]| {
        joints.iter().map(move |&j| q[j] - pose[j])
    };
    match kind {
        ActionKind::Walking => obs.push(joint_pos(&WALKING_JOINTS, &WALKING_POSE_RAD)),
        ActionKind::Wheeled => obs.push(joint_pos(&WHEELED_POSITION_JOINTS, &WHEELED_POSE_RAD)),
        ActionKind::Student => {
            obs.push(joint_pos(&STUDENT_JOINT_POS_JOINTS, &INTERMEDIATE_POSE_RAD))
        }
    }
    obs.push(f.joint_velocity_rad_s);
    obs.push(inputs.last_action.iter().take(kind.action_dim()).copied());
    obs.push(
        f.height_scan_m
            .as_flattened()
            .iter()
            .map(|h| (h - HEIGHT_SCAN_OFFSET_M).clamp(-HEIGHT_SCAN_CLIP_M, HEIGHT_SCAN_CLIP_M)),
    );
    if kind != ActionKind::Wheeled {
        obs.push(inputs.gait.observation());
    }
    if kind == ActionKind::Student {
        obs.push(inputs.mode.one_hot());
    }
    obs
}
