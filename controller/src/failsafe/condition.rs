//! The conditions the checks raise, and the flat set of them that one tick fills.

/// One fault condition; the reason reported with an action.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[repr(u8)]
pub enum Condition {
    /// Base tilt beyond [`super::checks::TILT_WARN_RAD`].
    TiltHigh = 0,
    /// Base tilt beyond [`super::checks::TILT_STOP_RAD`].
    TiltExcessive = 1,
    /// Base tilt beyond [`super::checks::TILT_FALLEN_RAD`]: the robot has fallen.
    Fallen = 2,
    /// Body angular rate beyond [`super::checks::ANGULAR_RATE_WARN_RAD_S`].
    AngularRateHigh = 3,
    /// Body angular rate beyond [`super::checks::ANGULAR_RATE_STOP_RAD_S`].
    AngularRateExcessive = 4,
    /// Negative stance margin where the robot should be statically supported (wheeled mode, or at
    /// rest), outside transformations.
    StanceMargin = 5,
    /// No sensor frame arrived this tick.
    FrameMissing = 6,
    /// The sensor frame was rejected: non-finite, out of range, or stale (sequence or time not
    /// advancing).
    FrameRejected = 7,
    /// The command was rejected (non-finite).
    CommandRejected = 8,
    /// A position joint missed its target by more than [`super::checks::TRACKING_ERROR_LIMIT_RAD`] for
    /// [`super::checks::TRACKING_ERROR_TIME`].
    TrackingError = 9,
    /// The policy produced a non-finite output.
    PolicyNonFinite = 10,
    /// At least [`super::checks::SATURATION_FRACTION`] of the policy's outputs sit at the action
    /// clip; that output is not applied.
    PolicySaturated = 11,
    /// No valid policy is loaded.
    InvalidPolicy = 12,
    /// A transformation was aborted (negative stance margin or a joint not following).
    TransformAborted = 13,
    /// A requested transformation found no still moment to start from within
    /// [`crate::mode::SETTLE_TIMEOUT`]; the request is refused until it is withdrawn
    /// ([`crate::mode::ModeManager::refused`]).
    TransformTimedOut = 14,
    /// A joint that does not move while its target does: a leg joint whose target swept
    /// [`super::stuck::STUCK_TARGET_TRAVEL_RAD`] within [`super::stuck::STUCK_WINDOW`] while it
    /// stayed still, or a wheel asked to turn that did not ([`super::stuck`]).
    JointStuck = 15,
    /// A drive that gives far less torque than its PD law asks at the frame's joint angles, tick
    /// after tick: a dead motor, or a joint encoder that disagrees with the drive's own
    /// ([`super::drive`]).
    DriveFault = 16,
}

impl Condition {
    /// Every condition, in reporting order.
    pub const ALL: [Condition; 17] = [
        Condition::TiltHigh,
        Condition::TiltExcessive,
        Condition::Fallen,
        Condition::AngularRateHigh,
        Condition::AngularRateExcessive,
        Condition::StanceMargin,
        Condition::FrameMissing,
        Condition::FrameRejected,
        Condition::CommandRejected,
        Condition::TrackingError,
        Condition::PolicyNonFinite,
        Condition::PolicySaturated,
        Condition::InvalidPolicy,
        Condition::TransformAborted,
        Condition::TransformTimedOut,
        Condition::JointStuck,
        Condition::DriveFault,
    ];
}

/// The conditions active this tick, one flag each, filled by separate checks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultFlags {
    /// [`Condition::TiltHigh`].
    pub tilt_high: bool,
    /// [`Condition::TiltExcessive`].
    pub tilt_excessive: bool,
    /// [`Condition::Fallen`].
    pub fallen: bool,
    /// [`Condition::AngularRateHigh`].
    pub angular_rate_high: bool,
    /// [`Condition::AngularRateExcessive`].
    pub angular_rate_excessive: bool,
    /// [`Condition::StanceMargin`].
    pub stance_margin: bool,
    /// [`Condition::FrameMissing`].
    pub frame_missing: bool,
    /// [`Condition::FrameRejected`].
    pub frame_rejected: bool,
    /// [`Condition::CommandRejected`].
    pub command_rejected: bool,
    /// [`Condition::TrackingError`].
    pub tracking_error: bool,
    /// [`Condition::PolicyNonFinite`].
    pub policy_non_finite: bool,
    /// [`Condition::PolicySaturated`].
    pub policy_saturated: bool,
    /// [`Condition::InvalidPolicy`].
    pub invalid_policy: bool,
    /// [`Condition::TransformAborted`].
    pub transform_aborted: bool,
    /// [`Condition::TransformTimedOut`].
    pub transform_timed_out: bool,
    /// [`Condition::JointStuck`].
    pub joint_stuck: bool,
    /// [`Condition::DriveFault`].
    pub drive_fault: bool,
}

impl FaultFlags {
    /// Whether `condition` is active.
    pub const fn is_active(&self, condition: Condition) -> bool {
        match condition {
            Condition::TiltHigh => self.tilt_high,
            Condition::TiltExcessive => self.tilt_excessive,
            Condition::Fallen => self.fallen,
            Condition::AngularRateHigh => self.angular_rate_high,
            Condition::AngularRateExcessive => self.angular_rate_excessive,
            Condition::StanceMargin => self.stance_margin,
            Condition::FrameMissing => self.frame_missing,
            Condition::FrameRejected => self.frame_rejected,
            Condition::CommandRejected => self.command_rejected,
            Condition::TrackingError => self.tracking_error,
            Condition::PolicyNonFinite => self.policy_non_finite,
            Condition::PolicySaturated => self.policy_saturated,
            Condition::InvalidPolicy => self.invalid_policy,
            Condition::TransformAborted => self.transform_aborted,
            Condition::TransformTimedOut => self.transform_timed_out,
            Condition::JointStuck => self.joint_stuck,
            Condition::DriveFault => self.drive_fault,
        }
    }

    /// Raises `condition`.
    pub fn raise(&mut self, condition: Condition) {
        let flag = match condition {
            Condition::TiltHigh => &mut self.tilt_high,
            Condition::TiltExcessive => &mut self.tilt_excessive,
            Condition::Fallen => &mut self.fallen,
            Condition::AngularRateHigh => &mut self.angular_rate_high,
            Condition::AngularRateExcessive => &mut self.angular_rate_excessive,
            Condition::StanceMargin => &mut self.stance_margin,
            Condition::FrameMissing => &mut self.frame_missing,
            Condition::FrameRejected => &mut self.frame_rejected,
            Condition::CommandRejected => &mut self.command_rejected,
            Condition::TrackingError => &mut self.tracking_error,
            Condition::PolicyNonFinite => &mut self.policy_non_finite,
            Condition::PolicySaturated => &mut self.policy_saturated,
            Condition::InvalidPolicy => &mut self.invalid_policy,
            Condition::TransformAborted => &mut self.transform_aborted,
            Condition::TransformTimedOut => &mut self.transform_timed_out,
            Condition::JointStuck => &mut self.joint_stuck,
            Condition::DriveFault => &mut self.drive_fault,
        };
        *flag = true;
    }

    /// Whether any condition is active.
    pub fn any(&self) -> bool {
        Condition::ALL.iter().any(|&c| self.is_active(c))
    }
}
