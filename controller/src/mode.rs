//! The mode manager: walking, wheeled, the transformation between them, and the safe-stop state.
//!
//! The reference teleports the robot between postures (REFERENCE 5.6); a real robot cannot. Here a
//! mode request is honoured only once the robot is nearly still and statically supported; then the
//! joints follow a timed trajectory (settle into the current mode's posture, then move to the other
//! one, both minimum-jerk), checked every tick by the stance margin and by how well the joints follow.
//! The policy's mode one-hot switches when the trajectory has finished. While a request is pending
//! or a transformation runs, the velocity command is held at zero.

use crate::frame::SensorFrame;
use crate::layout::{
    LocomotionMode, NUM_JOINTS, NUM_POSITION_JOINTS, WALKING_POSE_RAD, WHEELED_POSE_RAD,
};
use crate::stance::{self, SupportSet};
use crate::time::{Duration, Instant};

/// Base speed below which the robot counts as still, m/s (a slow walk is 0.3 m/s).
pub const STILL_SPEED_M_S: f32 = 0.1;
/// Body angular rate below which the robot counts as still, rad/s.
pub const STILL_ANGULAR_RATE_RAD_S: f32 = 0.3;
/// How long the robot must stay still before a transformation starts.
pub const STILL_TIME: Duration = Duration::from_millis(400);
/// Least stance margin of the current mode's contacts for a transformation to start, m: a fifth of
/// the smaller half-width of the support rectangle (about 0.25 m), room for the passenger's offset.
pub const MIN_TRANSFORM_MARGIN_M: f32 = 0.05;
/// Duration of the settle phase (last targets to the current mode's posture).
pub const SETTLE_TIME: Duration = Duration::from_millis(500);
/// Duration of the move phase (one posture to the other). With [`STILL_TIME`] and [`SETTLE_TIME`] a
/// transformation of a robot that is already still takes 3.4 s, within the reference's 4 s stop.
pub const MOVE_TIME: Duration = Duration::from_millis(2500);
/// A joint further than this from its trajectory target aborts the transformation, rad.
pub const TRANSFORM_TRACKING_LIMIT_RAD: f32 = 0.5;

/// What the status word reports as the controller's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum ModeState {
    /// The policy walks.
    Walking = 0,
    /// The policy rolls.
    Wheeled = 1,
    /// A transformation's trajectory drives the joints.
    Transforming = 2,
    /// The fail-safe stops the robot.
    SafeStop = 3,
}

impl ModeState {
    /// The state of a controller running the policy in `mode`.
    pub const fn of(mode: LocomotionMode) -> Self {
        match mode {
            LocomotionMode::Walking => ModeState::Walking,
            LocomotionMode::Wheeled => ModeState::Wheeled,
        }
    }
}

/// The posture of `mode`, rad (wheels zero).
pub const fn posture(mode: LocomotionMode) -> [f32; NUM_JOINTS] {
    match mode {
        LocomotionMode::Walking => WALKING_POSE_RAD,
        LocomotionMode::Wheeled => WHEELED_POSE_RAD,
    }
}

/// The contacts that support the robot in `mode`.
pub const fn support_set(mode: LocomotionMode) -> SupportSet {
    match mode {
        LocomotionMode::Walking => SupportSet::Feet,
        LocomotionMode::Wheeled => SupportSet::Wheels,
    }
}

const fn other(mode: LocomotionMode) -> LocomotionMode {
    match mode {
        LocomotionMode::Walking => LocomotionMode::Wheeled,
        LocomotionMode::Wheeled => LocomotionMode::Walking,
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Settle,
    Move,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Transform {
    to: LocomotionMode,
    phase: Phase,
    phase_start: Instant,
    start_targets: [f32; NUM_JOINTS],
}

/// What the mode manager wants this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Plan {
    /// Run the policy in `mode`; with `hold_still` the velocity command is replaced by zero (a
    /// request is pending).
    Policy {
        /// Mode of the policy's one-hot.
        mode: LocomotionMode,
        /// Zero the velocity command.
        hold_still: bool,
    },
    /// Send these joint targets (rad; wheels rad/s, zero) from the transformation's trajectory.
    Trajectory {
        /// Targets.
        targets: [f32; NUM_JOINTS],
        /// Stance margin of every touching foot and wheel, m.
        margin_m: f32,
    },
    /// The transformation just finished: the policy takes over in `mode` next tick, starting from
    /// its posture.
    Finished {
        /// The new mode.
        mode: LocomotionMode,
    },
    /// The transformation was aborted (negative stance margin or a joint not following).
    Aborted {
        /// Stance margin at the abort, m.
        margin_m: f32,
    },
}

/// The mode manager's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeManager {
    mode: LocomotionMode,
    can_switch: bool,
    still_since: Option<Instant>,
    transform: Option<Transform>,
}

fn min_jerk(tau: f32) -> f32 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

fn progress(now: Instant, start: Instant, length: Duration) -> f32 {
    let elapsed = now.checked_since(start).map_or(0, Duration::total_micros);
    elapsed as f32 / length.total_micros().max(1) as f32
}

impl ModeManager {
    /// A manager starting in `mode`; `can_switch` is `false` for a single-mode teacher, whose mode
    /// requests are ignored.
    pub const fn new(mode: LocomotionMode, can_switch: bool) -> Self {
        Self {
            mode,
            can_switch,
            still_since: None,
            transform: None,
        }
    }

    /// The mode whose posture the robot is in (the origin while transforming).
    pub fn mode(&self) -> LocomotionMode {
        self.mode
    }

    /// Whether a transformation is running.
    pub fn is_transforming(&self) -> bool {
        self.transform.is_some()
    }

    /// Gives up a running transformation (the fail-safe took over); the mode stays the origin's.
    pub fn cancel(&mut self) {
        self.transform = None;
        self.still_since = None;
    }

    /// One tick with a validated `frame`, the operator's `requested` mode and the targets sent last
    /// tick. Never panics.
    pub fn plan(
        &mut self,
        now: Instant,
        frame: &SensorFrame,
        requested: LocomotionMode,
        last_targets: &[f32; NUM_JOINTS],
    ) -> Plan {
        if let Some(t) = self.transform {
            return self.follow(now, frame, t, last_targets);
        }
        let pending = self.can_switch && requested != self.mode;
        if !pending {
            self.still_since = None;
            return Plan::Policy {
                mode: self.mode,
                hold_still: false,
            };
        }
        let v = frame.base_linear_velocity_m_s;
        let w = frame.imu.angular_velocity_rad_s;
        let speed = libm::sqrtf(v[0] * v[0] + v[1] * v[1]);
        let rate = libm::sqrtf(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
        let margin = stance::evaluate(frame, support_set(self.mode)).margin_m;
        let ready = speed < STILL_SPEED_M_S
            && rate < STILL_ANGULAR_RATE_RAD_S
            && margin >= MIN_TRANSFORM_MARGIN_M;
        if !ready {
            self.still_since = None;
        } else {
            let since = *self.still_since.get_or_insert(now);
            let still_for = now.checked_since(since).map_or(0, Duration::total_micros);
            if still_for >= STILL_TIME.total_micros() {
                let t = Transform {
                    to: other(self.mode),
                    phase: Phase::Settle,
                    phase_start: now,
                    start_targets: *last_targets,
                };
                self.transform = Some(t);
                self.still_since = None;
                return self.follow(now, frame, t, last_targets);
            }
        }
        Plan::Policy {
            mode: self.mode,
            hold_still: true,
        }
    }

    fn follow(
        &mut self,
        now: Instant,
        frame: &SensorFrame,
        mut t: Transform,
        last_targets: &[f32; NUM_JOINTS],
    ) -> Plan {
        let margin_m = stance::evaluate(frame, SupportSet::Any).margin_m;
        let lagging = frame.joint_position_rad[..NUM_POSITION_JOINTS]
            .iter()
            .zip(&last_targets[..NUM_POSITION_JOINTS])
            .any(|(q, target)| (q - target).abs() > TRANSFORM_TRACKING_LIMIT_RAD);
        if margin_m < 0.0 || lagging {
            self.cancel();
            return Plan::Aborted { margin_m };
        }
        let (from, to, length) = match t.phase {
            Phase::Settle => (t.start_targets, posture(self.mode), SETTLE_TIME),
            Phase::Move => (posture(self.mode), posture(t.to), MOVE_TIME),
        };
        let tau = progress(now, t.phase_start, length);
        if tau >= 1.0 {
            match t.phase {
                Phase::Settle => {
                    t.phase = Phase::Move;
                    t.phase_start = now;
                    self.transform = Some(t);
                    return Plan::Trajectory {
                        targets: posture(self.mode),
                        margin_m,
                    };
                }
                Phase::Move => {
                    self.mode = t.to;
                    self.transform = None;
                    return Plan::Finished { mode: t.to };
                }
            }
        }
        self.transform = Some(t);
        let s = min_jerk(tau);
        let mut targets = [0.0; NUM_JOINTS];
        for ((out, a), b) in targets
            .iter_mut()
            .zip(&from)
            .zip(&to)
            .take(NUM_POSITION_JOINTS)
        {
            *out = a + s * (b - a);
        }
        Plan::Trajectory { targets, margin_m }
    }
}
