//! The policy-free part of a control tick: validation and observation before the policy, mapping and
//! limiting after it, and the state kept between ticks. [`crate::Controller`] wraps it around its own
//! MLP; a trainer wraps it around a batched network, so both run the very same pre- and
//! post-processing.

use crate::actuate;
use crate::frame::{
    ActuatorFrame, Command, CommandError, FrameError, FrameLimits, FrameStamp, SensorFrame,
    ValidCommand, ValidFrame, VelocityLimits,
};
use crate::gait::GaitClock;
use crate::layout::{
    ActionKind, JOINTS, LocomotionMode, MAX_ACTION_DIM, NUM_JOINTS, NUM_POSITION_JOINTS,
    WALKING_POSE_RAD, WHEELED_POSE_RAD,
};
use crate::observe::{self, ObsInputs, Observation};
use crate::status::{Status, StepFault};

/// Pre- and post-processing for one policy kind, with everything kept between ticks. Serialisable,
/// so a simulator's snapshot can hold it (an exact training resume).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pipeline {
    kind: ActionKind,
    frame_limits: FrameLimits,
    velocity_limits: VelocityLimits,
    /// Stamp of the last accepted frame.
    last_stamp: Option<FrameStamp>,
    /// The policy's previous raw (clipped) action, fed back as an observation.
    last_action: [f32; MAX_ACTION_DIM],
    /// Targets sent last tick; the rate limiter's reference. `None` until the first output.
    last_targets: Option<[f32; NUM_JOINTS]>,
    /// Mode of the current tick.
    mode: LocomotionMode,
    /// The trot clock, stepped by every walking observation and reset in wheeled mode.
    gait: GaitClock,
    /// Sequence number of the frame being processed.
    seq: u32,
}

const fn fixed_mode(kind: ActionKind) -> Option<LocomotionMode> {
    match kind {
        ActionKind::Walking => Some(LocomotionMode::Walking),
        ActionKind::Wheeled => Some(LocomotionMode::Wheeled),
        ActionKind::Student => None,
    }
}

impl Pipeline {
    /// A pipeline for `kind` with the default limits. A teacher always acts in its own mode; the
    /// student starts in wheeled mode (REFERENCE 2.5: mode 0 on reset).
    pub fn new(kind: ActionKind) -> Self {
        Self {
            kind,
            frame_limits: FrameLimits::DEFAULT,
            velocity_limits: VelocityLimits::DEFAULT,
            last_stamp: None,
            last_action: [0.0; MAX_ACTION_DIM],
            last_targets: None,
            mode: fixed_mode(kind).unwrap_or(LocomotionMode::Wheeled),
            gait: GaitClock::new(),
            seq: 0,
        }
    }

    /// Replaces the sensor range limits.
    #[must_use]
    pub fn with_frame_limits(mut self, limits: FrameLimits) -> Self {
        self.frame_limits = limits;
        self
    }

    /// Replaces the velocity command envelope.
    #[must_use]
    pub fn with_velocity_limits(mut self, limits: VelocityLimits) -> Self {
        self.velocity_limits = limits;
        self
    }

    /// The policy kind this pipeline serves.
    pub fn kind(&self) -> ActionKind {
        self.kind
    }

    /// Mode of the current tick.
    pub fn mode(&self) -> LocomotionMode {
        self.mode
    }

    /// The trot clock of the current tick (standing at its start outside walking).
    pub fn gait_clock(&self) -> GaitClock {
        self.gait
    }

    /// The policy's previous raw (clipped) action.
    pub fn last_action(&self) -> &[f32; MAX_ACTION_DIM] {
        &self.last_action
    }

    /// Overwrites the previous action fed back in the next observation. For a pipeline that only
    /// *observes* while another policy acts (a trainer collecting student observations under a
    /// teacher): give it the acting policy's action in this pipeline's action space
    /// ([`crate::actuate::as_student_action`]).
    pub fn set_last_action(&mut self, action: [f32; MAX_ACTION_DIM]) {
        self.last_action = action;
    }

    /// Forgets everything kept between ticks, as at start-up (limits are kept).
    pub fn reset(&mut self) {
        *self = Self {
            frame_limits: self.frame_limits,
            velocity_limits: self.velocity_limits,
            ..Self::new(self.kind)
        };
    }

    /// Before the policy: handles a reset request, validates the frame and the command, chooses the
    /// mode (the command's request for the student) and builds the observation. On `Err`, call
    /// [`Self::hold`] with the fault instead of running the policy.
    pub fn observe(
        &mut self,
        frame: &SensorFrame,
        command: &Command,
    ) -> Result<Observation, StepFault> {
        if command.reset {
            self.reset();
        }
        let command = self.validate_command(command).map_err(StepFault::Command)?;
        let valid = self.validate(frame).map_err(StepFault::Frame)?;
        let mode = fixed_mode(self.kind).unwrap_or(command.requested_mode());
        Ok(self.observation(&valid, &command, mode))
    }

    /// Validates `frame` against the limits and the previous accepted frame; on success remembers
    /// its stamp (and, on the first frame, where the joints are, as the rate limiter's reference).
    pub fn validate<'f>(&mut self, frame: &'f SensorFrame) -> Result<ValidFrame<'f>, FrameError> {
        self.seq = frame.seq;
        let valid = ValidFrame::new(frame, self.last_stamp, &self.frame_limits)?;
        self.last_stamp = Some(frame.stamp());
        if self.last_targets.is_none() {
            self.last_targets = Some(measured_targets(frame));
        }
        Ok(valid)
    }

    /// Validates `command` against the velocity envelope.
    pub fn validate_command(&self, command: &Command) -> Result<ValidCommand, CommandError> {
        command.check(&self.velocity_limits)
    }

    /// The observation of a validated frame and command, with the policy acting in `mode` (a teacher
    /// always acts in its own mode, whatever `mode` says). A tick of this: the gait clock steps under
    /// the command in walking, and stands at its start otherwise.
    pub fn observation(
        &mut self,
        frame: &ValidFrame<'_>,
        command: &ValidCommand,
        mode: LocomotionMode,
    ) -> Observation {
        self.mode = fixed_mode(self.kind).unwrap_or(mode);
        match self.mode {
            LocomotionMode::Walking => self
                .gait
                .advance_recovering(command.velocity(), frame.frame().planar_speed_m_s()),
            LocomotionMode::Wheeled => self.gait = GaitClock::new(),
        }
        observe::build(
            self.kind,
            &ObsInputs {
                frame,
                command,
                last_action: &self.last_action,
                mode: self.mode,
                gait: &self.gait,
            },
        )
    }

    /// Targets sent last tick, if any.
    pub fn last_targets(&self) -> Option<&[f32; NUM_JOINTS]> {
        self.last_targets.as_ref()
    }

    /// Sends `targets` instead of a policy action (a transformation's trajectory, a safe stop's
    /// posture): soft limits and the rate limit apply; the previous action is kept.
    pub fn drive(&mut self, mut targets: [f32; NUM_JOINTS]) -> ActuatorFrame {
        actuate::clip_to_limits(&mut targets);
        let previous = self.last_targets.unwrap_or_else(|| nominal_pose(self.mode));
        actuate::rate_limit(&mut targets, &previous);
        self.last_targets = Some(targets);
        self.output(targets, None)
    }

    /// Hands the robot to the policy in `mode` at that mode's posture, as a transformation ends: the
    /// rate limiter starts from the posture and the previous action is the posture's (the student's
    /// absolute targets with zero wheels; zero for a teacher, whose offsets are its posture), and the
    /// gait clock starts again, standing.
    pub fn enter_mode(&mut self, mode: LocomotionMode) {
        self.mode = fixed_mode(self.kind).unwrap_or(mode);
        self.gait = GaitClock::new();
        let pose = nominal_pose(self.mode);
        self.last_targets = Some(pose);
        self.last_action = [0.0; MAX_ACTION_DIM];
        if self.kind == ActionKind::Student {
            self.last_action[..NUM_POSITION_JOINTS].copy_from_slice(&pose[..NUM_POSITION_JOINTS]);
        }
    }

    /// After the policy: clips the raw action, maps it onto the joints, applies the soft limits and
    /// the rate limit, and remembers it. A non-finite action holds instead.
    pub fn act(&mut self, raw: &[f32; MAX_ACTION_DIM]) -> ActuatorFrame {
        self.act_with(raw, |_| {})
    }

    /// [`Self::act`], with `adjust` changing the policy's targets before the soft limits and the
    /// rate limit (a safe stop's targets for a leg whose drive is dead). The action remembered as
    /// the previous one is the policy's own.
    pub fn act_with(
        &mut self,
        raw: &[f32; MAX_ACTION_DIM],
        adjust: impl FnOnce(&mut [f32; NUM_JOINTS]),
    ) -> ActuatorFrame {
        let Some(action) = actuate::clip_raw(raw) else {
            return self.hold(StepFault::PolicyOutput);
        };
        let mut targets = actuate::map_action(self.kind, self.mode, &action);
        adjust(&mut targets);
        actuate::clip_to_limits(&mut targets);
        let previous = self.last_targets.unwrap_or_else(|| nominal_pose(self.mode));
        actuate::rate_limit(&mut targets, &previous);
        self.last_action = action;
        self.last_targets = Some(targets);
        self.output(targets, None)
    }

    /// The safe output when the policy cannot run: the previous position targets (the mode's
    /// posture before any), wheels ramped towards zero at the wheel acceleration limit.
    pub fn hold(&mut self, fault: StepFault) -> ActuatorFrame {
        let previous = self.last_targets.unwrap_or_else(|| nominal_pose(self.mode));
        let mut targets = previous;
        targets[NUM_POSITION_JOINTS..].fill(0.0);
        actuate::rate_limit(&mut targets, &previous);
        self.last_targets = Some(targets);
        self.output(targets, Some(fault))
    }

    fn output(&self, targets: [f32; NUM_JOINTS], fault: Option<StepFault>) -> ActuatorFrame {
        let mut position_target_rad = [0.0; NUM_POSITION_JOINTS];
        position_target_rad.copy_from_slice(&targets[..NUM_POSITION_JOINTS]);
        let mut wheel_velocity_target_rad_s = [0.0; NUM_JOINTS - NUM_POSITION_JOINTS];
        wheel_velocity_target_rad_s.copy_from_slice(&targets[NUM_POSITION_JOINTS..]);
        ActuatorFrame {
            seq: self.seq,
            position_target_rad,
            wheel_velocity_target_rad_s,
            kp_nm_rad: JOINTS.map(|j| j.kp_nm_rad),
            kd_nm_s_rad: JOINTS.map(|j| j.kd_nm_s_rad),
            status: Status {
                fault,
                ..Status::running(self.mode)
            },
        }
    }
}

/// The rate limiter's reference on the first tick: where the joints are and how fast the wheels turn,
/// clipped to the limits every output keeps. Only called with a validated frame.
fn measured_targets(frame: &SensorFrame) -> [f32; NUM_JOINTS] {
    let mut t = frame.joint_position_rad;
    t[NUM_POSITION_JOINTS..].copy_from_slice(&frame.joint_velocity_rad_s[NUM_POSITION_JOINTS..]);
    actuate::clip_to_limits(&mut t);
    t
}

/// The posture of `mode`, used by a hold before any target was sent.
fn nominal_pose(mode: LocomotionMode) -> [f32; NUM_JOINTS] {
    match mode {
        LocomotionMode::Walking => WALKING_POSE_RAD,
        LocomotionMode::Wheeled => WHEELED_POSE_RAD,
    }
}
