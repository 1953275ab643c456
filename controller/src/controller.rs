//! [`Controller::step`]: the one entry point, one call per 20 ms tick.

use crate::actuate;
use crate::frame::{
    ActuatorFrame, Command, FrameLimits, FrameStamp, SensorFrame, Status, StepFault, ValidFrame,
    VelocityLimits,
};
use crate::layout::{
    ActionKind, JOINTS, LocomotionMode, MAX_ACTION_DIM, NUM_JOINTS, NUM_POSITION_JOINTS,
    WALKING_POSE_RAD, WHEELED_POSE_RAD,
};
use crate::observe::{self, ObsInputs};
use crate::policy::Policy;

/// The whole on-robot control state: the policy (borrowed parameters) and what is kept between ticks.
///
/// Fixed size (`controller_size_is_fixed_and_small` in `tests/`: 440 bytes on a 64-bit host, excluding the
/// parameters it borrows); `step` additionally uses about 6 KiB of stack for the observation and the
/// student's hidden activations.
#[derive(Clone, Debug)]
pub struct Controller<'w> {
    policy: Policy<'w>,
    frame_limits: FrameLimits,
    velocity_limits: VelocityLimits,
    /// Stamp of the last accepted frame.
    last_stamp: Option<FrameStamp>,
    /// The policy's previous raw (clipped) action, fed back as an observation.
    last_action: [f32; MAX_ACTION_DIM],
    /// Targets sent last tick; the rate limiter's reference. `None` until the first output.
    last_targets: Option<[f32; NUM_JOINTS]>,
    /// Mode the policy acted in last tick.
    mode: LocomotionMode,
}

impl<'w> Controller<'w> {
    /// A controller running `policy` with the default frame and velocity limits. A teacher policy
    /// always acts in its own mode; the student starts in wheeled mode (REFERENCE 2.5: mode 0 on reset).
    pub fn new(policy: Policy<'w>) -> Self {
        Self {
            policy,
            frame_limits: FrameLimits::DEFAULT,
            velocity_limits: VelocityLimits::DEFAULT,
            last_stamp: None,
            last_action: [0.0; MAX_ACTION_DIM],
            last_targets: None,
            mode: Self::fixed_mode(policy.kind()).unwrap_or(LocomotionMode::Wheeled),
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

    /// The policy being run.
    pub fn policy(&self) -> &Policy<'w> {
        &self.policy
    }

    /// The policy's previous raw (clipped) action.
    pub fn last_action(&self) -> &[f32; MAX_ACTION_DIM] {
        &self.last_action
    }

    /// Forgets everything kept between ticks, as at start-up.
    pub fn reset(&mut self) {
        *self = Self {
            policy: self.policy,
            frame_limits: self.frame_limits,
            velocity_limits: self.velocity_limits,
            ..Self::new(self.policy)
        };
    }

    const fn fixed_mode(kind: ActionKind) -> Option<LocomotionMode> {
        match kind {
            ActionKind::Walking => Some(LocomotionMode::Walking),
            ActionKind::Wheeled => Some(LocomotionMode::Wheeled),
            ActionKind::Student => None,
        }
    }

    /// One control tick. Deterministic, allocation-free and panic-free for every input.
    ///
    /// Phases: validate the frame and the command; choose the mode (the command's request for the
    /// student; the mode manager of ARCHITECTURE.md section 5 will take over this phase); build the
    /// observation; run the policy; map, clip and rate-limit the action. A rejected frame or command
    /// or a non-finite policy output skips the policy and *holds*: the previous position targets are
    /// kept and the wheels are ramped towards zero at the wheel acceleration limit; the fault is in the
    /// status word. (Escalation beyond a hold is the fail-safe's job.)
    pub fn step(&mut self, frame: &SensorFrame, command: &Command) -> ActuatorFrame {
        if command.reset {
            self.reset();
        }
        let valid = match ValidFrame::new(frame, self.last_stamp, &self.frame_limits) {
            Ok(v) => v,
            Err(e) => return self.hold(frame.seq, StepFault::Frame(e)),
        };
        let command = match command.check(&self.velocity_limits) {
            Ok(c) => c,
            Err(e) => return self.hold(frame.seq, StepFault::Command(e)),
        };
        self.last_stamp = Some(frame.stamp());
        let kind = self.policy.kind();
        let mode = Self::fixed_mode(kind).unwrap_or(command.requested_mode());
        let obs = observe::build(
            kind,
            &ObsInputs {
                frame: &valid,
                command: &command,
                last_action: &self.last_action,
                mode,
            },
        );
        let mut raw = [0.0; MAX_ACTION_DIM];
        let ran = self.policy.infer(obs.as_slice(), &mut raw);
        let Some(action) = actuate::clip_raw(&raw).filter(|_| ran) else {
            return self.hold(frame.seq, StepFault::PolicyOutput);
        };
        let mut targets = actuate::map_action(kind, mode, &action);
        actuate::clip_to_soft_limits(&mut targets);
        let previous = self.last_targets.unwrap_or_else(|| measured_targets(frame));
        actuate::rate_limit(&mut targets, &previous);
        self.last_action = action;
        self.last_targets = Some(targets);
        self.mode = mode;
        self.output(frame.seq, targets, None)
    }

    fn hold(&mut self, seq: u32, fault: StepFault) -> ActuatorFrame {
        let previous = self.last_targets.unwrap_or_else(|| nominal_pose(self.mode));
        let mut targets = previous;
        targets[NUM_POSITION_JOINTS..].fill(0.0);
        actuate::rate_limit(&mut targets, &previous);
        self.last_targets = Some(targets);
        self.output(seq, targets, Some(fault))
    }

    fn output(
        &self,
        seq: u32,
        targets: [f32; NUM_JOINTS],
        fault: Option<StepFault>,
    ) -> ActuatorFrame {
        let mut position_target_rad = [0.0; NUM_POSITION_JOINTS];
        position_target_rad.copy_from_slice(&targets[..NUM_POSITION_JOINTS]);
        let mut wheel_velocity_target_rad_s = [0.0; NUM_JOINTS - NUM_POSITION_JOINTS];
        wheel_velocity_target_rad_s.copy_from_slice(&targets[NUM_POSITION_JOINTS..]);
        ActuatorFrame {
            seq,
            position_target_rad,
            wheel_velocity_target_rad_s,
            kp_nm_rad: JOINTS.map(|j| j.kp_nm_rad),
            kd_nm_s_rad: JOINTS.map(|j| j.kd_nm_s_rad),
            status: Status {
                mode: self.mode,
                fault,
            },
        }
    }
}

/// The rate limiter's reference on the first tick: where the joints are (positions clipped to the soft
/// limits) and how fast the wheels turn. Only called with a validated frame.
fn measured_targets(frame: &SensorFrame) -> [f32; NUM_JOINTS] {
    let mut t = frame.joint_position_rad;
    t[NUM_POSITION_JOINTS..].copy_from_slice(&frame.joint_velocity_rad_s[NUM_POSITION_JOINTS..]);
    actuate::clip_to_soft_limits(&mut t);
    t
}

/// The posture of `mode`, used by a hold before any target was sent.
fn nominal_pose(mode: LocomotionMode) -> [f32; NUM_JOINTS] {
    match mode {
        LocomotionMode::Walking => WALKING_POSE_RAD,
        LocomotionMode::Wheeled => WHEELED_POSE_RAD,
    }
}
