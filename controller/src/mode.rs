//! The mode manager: walking, wheeled, the transformation between them, and the safe-stop state.
//!
//! The reference teleports the robot between postures (REFERENCE 5.6); a real robot cannot. Here a
//! mode request first holds the velocity command at zero; once the robot is slow and its contacts hold
//! the centre of mass [`MIN_TRANSFORM_MARGIN_M`] inside their polygon, the controller takes the joints
//! over: it settles, holding the policy's last targets (with damping, wheels braked), and waits until
//! the robot is still and statically supported; then the joints follow timed minimum-jerk moves
//! from those targets through the two crossover poses, one standing on the feet with the wheels
//! just clear and one where feet and wheels both carry, to the other posture; and the new mode's
//! policy is blended in from that posture over [`HANDOVER_TIME`]. Along the moves the wheels roll
//! with the legs' motion ([`crate::rolling`]) and the targets cancel the legs' sag under the
//! nominal weight ([`crate::sag`]). Every tick the stance margin of the touching contacts and the joints'
//! tracking are checked; a joint that does not follow, or a negative margin once the legs move,
//! aborts into a safe stop (while settling, a negative margin only holds the move back). A tick in
//! which the fail-safe holds the targets (a transient frame or command fault) pauses the trajectory
//! ([`ModeManager::hold`]): it resumes where it stopped once the fault clears, or the fail-safe's stop
//! takes over when it does not.
//! The policy's mode one-hot switches when the trajectory has finished.

use crate::failsafe::checks;
use crate::frame::SensorFrame;
use crate::layout::{
    JointKind, LEGS, LocomotionMode, NUM_JOINTS, NUM_POSITION_JOINTS, WALKING_POSE_RAD,
    WHEELED_POSE_RAD, joint_index,
};
use crate::rolling::{Anchor, body_speed_m_s, wheel_rates_rad_s};
use crate::sag::sag_offsets_rad;
use crate::stance::{SupportSet, TickStance};
use crate::time::{Duration, Instant};

/// Base speed below which the robot counts as still, m/s (a slow walk is 0.3 m/s).
pub const STILL_SPEED_M_S: f32 = 0.1;
/// Body angular rate below which the robot counts as still, rad/s.
pub const STILL_ANGULAR_RATE_RAD_S: f32 = 0.3;
/// Base speed below which a pending request starts the settle phase, m/s: slow enough that holding
/// the posture with braked wheels stops the robot without a jolt (0.3 m/s in the 0.2 s settle is 0.15 g).
pub const SETTLE_START_SPEED_M_S: f32 = 0.3;
/// Body angular rate below which a pending request starts the settle phase, rad/s: a swaying or
/// stepping robot rocks at up to about 0.6 rad/s, and the settle's first job is to end that.
pub const SETTLE_START_ANGULAR_RATE_RAD_S: f32 = 1.0;
/// How long the robot must stay still in its posture before the move starts.
pub const STILL_TIME: Duration = Duration::from_millis(100);
/// Longest the settle phase waits for the robot to be still before it gives up: back to the policy,
/// and the request refused until it is withdrawn ([`ModeManager::refused`]).
pub const SETTLE_TIMEOUT: Duration = Duration::from_millis(3000);
/// Least stance margin of the current mode's contacts for a transformation to start, m: a fifth of
/// the smaller half-width of the support rectangle (about 0.25 m), room for the passenger's offset.
pub const MIN_TRANSFORM_MARGIN_M: f32 = 0.05;
/// A transformation from walking hands the robot back to the walking policy when a push sets it
/// moving, up to this share of the move to the crossover pose: while the feet carry it near the
/// walking posture's height, the policy can step where a posture held stiff tips over. Settling,
/// "moving" is what stops a settle from starting ([`SETTLE_START_SPEED_M_S`],
/// [`SETTLE_START_ANGULAR_RATE_RAD_S`]); on the move, [`HANDBACK_SPEED_M_S`] or
/// [`HANDBACK_ANGULAR_RATE_RAD_S`].
pub const HANDBACK_PROGRESS: f32 = 0.5;
/// Planar speed that hands a transformation from walking back on its move, m/s: twice the 0.3 m/s
/// at which the legs carry the body backwards half-way to the crossover pose.
pub const HANDBACK_SPEED_M_S: f32 = 0.6;
/// Angular rate that hands it back on its move, rad/s (the move itself: under 0.5 rad/s).
pub const HANDBACK_ANGULAR_RATE_RAD_S: f32 = 1.5;
/// Longest a moving transformation waits, paused, for its support to come back (a push tipped the
/// centre of mass out of the touching contacts' polygon) before it is aborted.
pub const UNSUPPORTED_PAUSE_LIMIT: Duration = Duration::from_millis(1000);
/// Duration of the move phase between the walking posture and the standing crossover pose. The feet carry the
/// robot and slide 0.1 m (the walking posture's feet are 0.76 m apart front to rear, the crossover
/// pose's 0.66 m), and the ground forces that move the body over the feet pitch it: slowly.
pub const FEET_MOVE_TIME: Duration = Duration::from_millis(1900);
/// Duration of the load shift between the crossover pose and the standing crossover pose: a vertical
/// move of about 4 cm in which the wheels land under the slowly lowered body (or lift off as the
/// feet raise it), with the body held where it is.
pub const LOAD_SHIFT_TIME: Duration = Duration::from_millis(900);
/// Duration of the move phase between the crossover pose and the wheeled posture (the wheels keep
/// their 0.64 m spacing, nothing slides). With [`STILL_TIME`], [`FEET_MOVE_TIME`] and
/// [`LOAD_SHIFT_TIME`] a transformation of a robot that is already still takes 4.0 s, the
/// reference's 4 s stop.
pub const WHEELS_MOVE_TIME: Duration = Duration::from_millis(1100);

/// How long the new mode's policy is blended in from its posture after a transformation: its
/// targets weigh `min_jerk(t / HANDOVER_TIME)` against the posture's (`docs/design.md`,
/// "Transformation").
pub const HANDOVER_TIME: Duration = Duration::from_millis(500);

/// The pose of the crossover end of the move phase at the `mode` end of the trajectory: the
/// standing crossover for walking, the crossover for wheeled.
const fn crossover_end(mode: LocomotionMode) -> [f32; NUM_JOINTS] {
    match mode {
        LocomotionMode::Walking => STANDING_CROSSOVER_POSE_RAD,
        LocomotionMode::Wheeled => CROSSOVER_POSE_RAD,
    }
}

/// The move phase's duration at the `mode` end of the trajectory.
const fn move_time(mode: LocomotionMode) -> Duration {
    match mode {
        LocomotionMode::Walking => FEET_MOVE_TIME,
        LocomotionMode::Wheeled => WHEELS_MOVE_TIME,
    }
}

/// Thigh angles of the crossover pose, rad: front 0.3, rear 0.4. The rear thigh leans further so the
/// feet slide less on the way from the walking posture (feet 0.69 m apart front to rear instead of
/// the posture's 0.76 m) and the rear, which carries more of the load and sags more, sits 1 cm higher.
const CROSSOVER_THIGH_FRONT_RAD: f32 = 0.3;
const CROSSOVER_THIGH_REAR_RAD: f32 = 0.4;
/// Absolute calf angle of the crossover pose (thigh + calf), rad: it puts the foot sphere's bottom
/// 1 cm below the wheel's (0.35 cos(-1.346) + 0.032 = 0.1 + 0.01 m below the knee; the hips' 0.1 rad
/// roll adds 0.7 cm), so the feet still carry the robot when the wheels touch.
const CROSSOVER_CALF_ABS_RAD: f32 = -1.346;

/// Absolute calf angle of the standing crossover pose, rad: the foot sphere's bottom 5 cm below the
/// wheel's (0.35 cos(-1.25) + 0.032 = 0.1 + 0.043 m below the knee, with the hips' roll), so the feet
/// carry the whole robot with the wheels clear of the ground under the legs' sag.
const STANDING_CROSSOVER_CALF_ABS_RAD: f32 = -1.25;

/// The pose between the postures where feet and wheels both reach the ground: thighs at
/// `CROSSOVER_THIGH_FRONT_RAD` / `CROSSOVER_THIGH_REAR_RAD`, calves at the absolute angle
/// `CROSSOVER_CALF_ABS_RAD` (-1.346 rad), hips and steering as in the wheeled posture (the wider track for the
/// moment the wheels land). Every transformation stops here (zero joint velocity), so support passes
/// between feet and wheels slowly.
pub const CROSSOVER_POSE_RAD: [f32; NUM_JOINTS] = crossover_pose(CROSSOVER_CALF_ABS_RAD);

/// The crossover pose with the calves stretched to the absolute angle
/// `STANDING_CROSSOVER_CALF_ABS_RAD` (-1.25 rad): the robot stands on its feet with the wheels
/// just clear of the ground. A transformation moves the body over the feet only here and in the
/// walking posture's half, and shifts the load between feet and wheels only between this pose and
/// [`CROSSOVER_POSE_RAD`], slowly and with the body held still (`docs/design.md`, "Transformation").
pub const STANDING_CROSSOVER_POSE_RAD: [f32; NUM_JOINTS] =
    crossover_pose(STANDING_CROSSOVER_CALF_ABS_RAD);

#[expect(
    clippy::indexing_slicing,
    reason = "a const fn evaluated into a const: an index out of range fails the build, not a tick"
)]
const fn crossover_pose(calf_abs_rad: f32) -> [f32; NUM_JOINTS] {
    let mut q = WHEELED_POSE_RAD;
    let mut l = 0;
    while l < LEGS.len() {
        let thigh = if LEGS[l].is_front() {
            CROSSOVER_THIGH_FRONT_RAD
        } else {
            CROSSOVER_THIGH_REAR_RAD
        };
        q[joint_index(JointKind::Upper1, LEGS[l])] = thigh;
        q[joint_index(JointKind::Lower, LEGS[l])] = calf_abs_rad - thigh;
        l += 1;
    }
    q
}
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
    /// Hold the last targets until still.
    Settle {
        /// Since when the robot has been still.
        still_since: Option<Instant>,
    },
    /// The posture to the crossover end of its move ([`STANDING_CROSSOVER_POSE_RAD`] from
    /// walking, [`CROSSOVER_POSE_RAD`] from wheeled).
    ToCrossover,
    /// Between the two crossover poses: the load passes between feet and wheels.
    ShiftLoad,
    /// The other crossover pose to the other posture.
    ToTarget,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Transform {
    to: LocomotionMode,
    phase: Phase,
    phase_start: Instant,
    start_targets: [f32; NUM_JOINTS],
    /// The first tick of a pause ([`ModeManager::hold`]) that the trajectory has not made up yet.
    held_since: Option<Instant>,
    /// The first tick of the current run of ticks without support, while moving.
    unsupported_since: Option<Instant>,
}

/// What the mode manager wants this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Plan {
    /// Run the policy in `mode`; with `hold_still` the velocity command is replaced by zero (a
    /// request is pending), which [`crate::Controller`] ramps down to ([`crate::ramp`]).
    Policy {
        /// Mode of the policy's one-hot.
        mode: LocomotionMode,
        /// Zero the velocity command.
        hold_still: bool,
    },
    /// Send these joint targets (rad; wheels rad/s, the rates at which they roll with the legs'
    /// motion, [`crate::rolling`]) from the transformation's trajectory.
    Trajectory {
        /// Targets.
        targets: [f32; NUM_JOINTS],
        /// `true` while the legs move the body over the ground (the wheels roll at their targets
        /// with a light damping);
        /// `false` while settling (wheels braked).
        moving: bool,
    },
    /// The transformation just finished: the policy takes over in `mode` next tick, starting from
    /// its posture.
    Finished {
        /// The new mode.
        mode: LocomotionMode,
    },
    /// The transformation was aborted (negative stance margin or a joint not following).
    Aborted,
}

/// The mode manager's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeManager {
    mode: LocomotionMode,
    can_switch: bool,
    transform: Option<Transform>,
    refused: bool,
}

/// Whether the base moves horizontally slower than `speed_m_s` and turns slower than
/// `angular_rate_rad_s`.
fn slow(frame: &SensorFrame, speed_m_s: f32, angular_rate_rad_s: f32) -> bool {
    let w = frame.imu.angular_velocity_rad_s;
    frame.planar_speed_m_s() < speed_m_s
        && libm::sqrtf(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) < angular_rate_rad_s
}

/// Whether the body tilts over the ground by more than the fail-safe's warning
/// ([`checks::TILT_WARN_RAD`]): a transformation on level or sloped ground does not.
fn tilted(frame: &SensorFrame) -> bool {
    checks::cos_tilt_over_ground(frame, crate::ground::ground_pitch_rad(frame))
        < libm::cosf(checks::TILT_WARN_RAD)
}

/// The minimum-jerk blend of progress `tau` (0 to 1, clamped): 0 at 0, 1 at 1, with zero velocity
/// and acceleration at both ends.
pub(crate) fn min_jerk(tau: f32) -> f32 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

/// The rate of [`min_jerk`] per unit of progress at `tau` (0 outside 0 to 1).
pub(crate) fn min_jerk_rate(tau: f32) -> f32 {
    if (0.0..=1.0).contains(&tau) {
        30.0 * tau * tau * (1.0 - tau) * (1.0 - tau)
    } else {
        0.0
    }
}

/// The share of `length` that has passed from `start` to `now` (0 before `start`, unclamped).
pub(crate) fn progress(now: Instant, start: Instant, length: Duration) -> f32 {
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
            transform: None,
            refused: false,
        }
    }

    /// Whether the last request timed out in its settle phase (the robot never held still for
    /// [`STILL_TIME`] within [`SETTLE_TIMEOUT`]: a swaying passenger, or an IMU whose bias reads as
    /// a rotation). The request is then refused, and the policy drives on in the current mode, until
    /// the operator withdraws it (asks for the current mode) or resets; the controller reports
    /// [`crate::failsafe::Condition::TransformTimedOut`] meanwhile.
    pub fn refused(&self) -> bool {
        self.refused
    }

    /// Whether it can transform at all (`false` for a single-mode teacher or without a policy).
    pub fn can_switch(&self) -> bool {
        self.can_switch
    }

    /// The mode whose posture the robot is in (the origin while transforming).
    pub fn mode(&self) -> LocomotionMode {
        self.mode
    }

    /// Whether a transformation is running.
    pub fn is_transforming(&self) -> bool {
        self.transform.is_some()
    }

    /// Whether the walking policy can still take the robot back from the running transformation at
    /// `now`: one from walking, settling or before [`HANDBACK_PROGRESS`] of its move to the crossover
    /// pose, while the feet still carry the body near the walking posture's height (a pause is
    /// counted as progress, so a paused move hands back no later than an unpaused one).
    pub fn can_hand_back(&self, now: Instant) -> bool {
        self.mode == LocomotionMode::Walking
            && self.transform.is_some_and(|t| match t.phase {
                Phase::Settle { .. } => true,
                Phase::ToCrossover => {
                    min_jerk(progress(now, t.phase_start, move_time(self.mode))) < HANDBACK_PROGRESS
                }
                Phase::ShiftLoad | Phase::ToTarget => false,
            })
    }

    /// Gives up a running transformation (the fail-safe took over); the mode stays the origin's.
    pub fn cancel(&mut self) {
        self.transform = None;
    }

    /// Forgets a refused request (a reset: the operator may ask again at once).
    pub fn forgive(&mut self) {
        self.refused = false;
    }

    /// Pauses a running transformation at `now`: the controller held the last targets this tick
    /// instead of the trajectory's. The next tick the mode manager follows, the trajectory's clock
    /// moves on by the time since the pause began, so it resumes from the targets it was held at.
    /// The settle phase's stillness is timed anew.
    pub fn hold(&mut self, now: Instant) {
        if let Some(t) = self.transform.as_mut() {
            t.held_since.get_or_insert(now);
        }
    }

    /// One tick with a validated frame and its margins (`stance`, shared with the controller's own
    /// stance check), the operator's `requested` mode and the targets sent last tick. Never panics.
    pub fn plan(
        &mut self,
        now: Instant,
        stance: &mut TickStance<'_>,
        requested: LocomotionMode,
        last_targets: &[f32; NUM_JOINTS],
    ) -> Plan {
        let frame = stance.frame();
        if let Some(t) = self.transform {
            return self.follow(now, stance, t, last_targets);
        }
        if requested == self.mode {
            self.refused = false;
        }
        let pending = self.can_switch && requested != self.mode && !self.refused;
        // The settle freezes the policy's balancing, so it starts only from a stance that holds the
        // robot up on its own: the current mode's touching contacts with the centre of mass at least
        // `MIN_TRANSFORM_MARGIN_M` inside. A stepping robot (two feet down) waits, under its policy,
        // for a tick with its feet down (`docs/design.md`, "Transformation").
        if pending
            && slow(
                frame,
                SETTLE_START_SPEED_M_S,
                SETTLE_START_ANGULAR_RATE_RAD_S,
            )
            && stance.margin_m(support_set(self.mode)) >= MIN_TRANSFORM_MARGIN_M
        {
            // The settle holds the policy's last position targets on braked wheels.
            let mut start_targets = *last_targets;
            start_targets
                .iter_mut()
                .skip(NUM_POSITION_JOINTS)
                .for_each(|w| *w = 0.0);
            let t = Transform {
                to: other(self.mode),
                phase: Phase::Settle { still_since: None },
                phase_start: now,
                start_targets,
                held_since: None,
                unsupported_since: None,
            };
            self.transform = Some(t);
            return self.follow(now, stance, t, last_targets);
        }
        Plan::Policy {
            mode: self.mode,
            hold_still: pending,
        }
    }

    fn follow(
        &mut self,
        now: Instant,
        stance: &mut TickStance<'_>,
        mut t: Transform,
        last_targets: &[f32; NUM_JOINTS],
    ) -> Plan {
        let frame = stance.frame();
        resume_after_hold(&mut t, now);
        let lagging = checks::tracking_error_present(
            &stance.valid_frame(),
            last_targets,
            checks::TRACKING_ERROR_LIMIT_RAD,
        );
        // While settling the robot stands in its current mode's posture with braked wheels, as a
        // safe stop would hold it; a wheel or foot that lifts there (the policy was turning) only
        // delays the move, which needs the margin back. Once the legs move, a negative margin aborts.
        let moving = !matches!(t.phase, Phase::Settle { .. });
        // Evaluated only when it can abort: settling checks its own mode's contacts below.
        let unsupported = moving && stance.margin_m(SupportSet::Any) < 0.0;
        if lagging && moving {
            self.cancel();
            return Plan::Aborted;
        }
        if self.pushed(&t, now, frame) {
            // The request stays pending: the transformation starts again once the robot is slow
            // and standing.
            self.cancel();
            return Plan::Policy {
                mode: self.mode,
                hold_still: true,
            };
        }
        if unsupported {
            return self.pause_unsupported(t, now, last_targets);
        }
        t.unsupported_since = None;
        let (from, to, length) = match t.phase {
            // The settle holds the last targets: it moves nothing (`docs/design.md`,
            // "Transformation").
            Phase::Settle { .. } => (t.start_targets, t.start_targets, Duration::ZERO),
            Phase::ToCrossover => (
                t.start_targets,
                crossover_end(self.mode),
                move_time(self.mode),
            ),
            Phase::ShiftLoad => (
                crossover_end(self.mode),
                crossover_end(t.to),
                LOAD_SHIFT_TIME,
            ),
            Phase::ToTarget => (crossover_end(t.to), posture(t.to), move_time(t.to)),
        };
        let tau = progress(now, t.phase_start, length);
        if let Phase::Settle { still_since } = t.phase
            && tau >= 1.0
            && let Some(plan) = self.hold_until_still(&mut t, still_since, now, stance, to)
        {
            return plan;
        }
        if tau >= 1.0 {
            return match self.next_phase(t, now, to) {
                // The next phase's first targets, this tick (its offsets and wheel rates included).
                Plan::Trajectory { .. } if self.transform.is_some() => {
                    let next = self.transform.unwrap_or(t);
                    self.follow(now, stance, next, last_targets)
                }
                plan => plan,
            };
        }
        self.transform = Some(t);
        let (sag_weight, feet_share, anchor) = self.loads(&t, min_jerk(tau));
        let targets = move_targets(&from, &to, tau, length, sag_weight, feet_share, anchor);
        Plan::Trajectory {
            targets,
            moving: !matches!(t.phase, Phase::Settle { .. }),
        }
    }

    /// How the robot's weight rests during `t`'s phase at blend `s`: the weight of the sag
    /// offsets (faded in from the start's targets and out into the posture the policy takes over
    /// from), the share of the weight on the feet, and what stays in place on the ground. The feet
    /// carry the robot between the walking posture and the standing crossover pose, the wheels
    /// alone between the crossover pose and the wheeled posture; the load shift between the two
    /// crossover poses moves the body up or down only, held where it is.
    fn loads(&self, t: &Transform, s: f32) -> (f32, f32, Anchor) {
        let from_walking = self.mode == LocomotionMode::Walking;
        let on_feet = |yes: bool| if yes { 1.0 } else { 0.0 };
        let anchor = |feet: bool| if feet { Anchor::Feet } else { Anchor::Body };
        match t.phase {
            Phase::Settle { .. } => (0.0, 0.0, Anchor::Body),
            // From walking, the offsets wait until the walking policy can no longer take the robot
            // back: a push in the hand-back window meets the policy's own legs, not straightened
            // ones (4 falls in 100 pushed transformations with the offsets from the start, 1 without).
            Phase::ToCrossover if from_walking => (
                ((s - HANDBACK_PROGRESS) / (1.0 - HANDBACK_PROGRESS)).clamp(0.0, 1.0),
                1.0,
                Anchor::Feet,
            ),
            Phase::ToCrossover => (s, 0.0, Anchor::Body),
            Phase::ShiftLoad => (1.0, if from_walking { 1.0 - s } else { s }, Anchor::Body),
            Phase::ToTarget => (1.0 - s, on_feet(!from_walking), anchor(!from_walking)),
        }
    }

    /// Whether a walking robot was pushed early in its transformation (moving or tilted while it
    /// settles, or before [`HANDBACK_PROGRESS`] of the move to the crossover pose): the walking
    /// policy then takes it back.
    fn pushed(&self, t: &Transform, now: Instant, frame: &SensorFrame) -> bool {
        self.mode == LocomotionMode::Walking
            && match t.phase {
                Phase::Settle { .. } => {
                    !slow(
                        frame,
                        SETTLE_START_SPEED_M_S,
                        SETTLE_START_ANGULAR_RATE_RAD_S,
                    ) || tilted(frame)
                }
                Phase::ToCrossover => {
                    min_jerk(progress(now, t.phase_start, move_time(self.mode))) < HANDBACK_PROGRESS
                        && (!slow(frame, HANDBACK_SPEED_M_S, HANDBACK_ANGULAR_RATE_RAD_S)
                            || tilted(frame))
                }
                Phase::ShiftLoad | Phase::ToTarget => false,
            }
    }

    /// Without support (a push), the move pauses at the targets held and resumes once the centre
    /// of mass is back inside; it aborts only if the support stays lost for
    /// [`UNSUPPORTED_PAUSE_LIMIT`].
    fn pause_unsupported(
        &mut self,
        mut t: Transform,
        now: Instant,
        last_targets: &[f32; NUM_JOINTS],
    ) -> Plan {
        let since = *t.unsupported_since.get_or_insert(now);
        let lost_for = now.checked_since(since).map_or(0, Duration::total_micros);
        if lost_for >= UNSUPPORTED_PAUSE_LIMIT.total_micros() {
            self.cancel();
            return Plan::Aborted;
        }
        t.held_since = Some(now);
        self.transform = Some(t);
        let mut targets = *last_targets;
        targets
            .iter_mut()
            .skip(NUM_POSITION_JOINTS)
            .for_each(|w| *w = 0.0);
        Plan::Trajectory {
            targets,
            moving: true,
        }
    }

    /// While settling: holds `posture` (the last targets) until the robot has been still for
    /// [`STILL_TIME`] (the plan to return), refusing the request after [`SETTLE_TIMEOUT`]; `None`
    /// once it is still, to go on.
    fn hold_until_still(
        &mut self,
        t: &mut Transform,
        still_since: Option<Instant>,
        now: Instant,
        stance: &mut TickStance<'_>,
        posture: [f32; NUM_JOINTS],
    ) -> Option<Plan> {
        let still = slow(stance.frame(), STILL_SPEED_M_S, STILL_ANGULAR_RATE_RAD_S)
            && stance.margin_m(support_set(self.mode)) >= MIN_TRANSFORM_MARGIN_M;
        let since = if still {
            still_since.or(Some(now))
        } else {
            None
        };
        let still_for = since
            .and_then(|s| now.checked_since(s))
            .map_or(0, Duration::total_micros);
        let waited = now
            .checked_since(t.phase_start)
            .map_or(0, Duration::total_micros);
        if waited >= SETTLE_TIMEOUT.total_micros() {
            self.cancel();
            self.refused = true;
            return Some(Plan::Policy {
                mode: self.mode,
                hold_still: false,
            });
        }
        if still_for < STILL_TIME.total_micros() {
            t.phase = Phase::Settle { still_since: since };
            self.transform = Some(*t);
            return Some(Plan::Trajectory {
                targets: posture,
                moving: false,
            });
        }
        None
    }

    /// The phase `t` was in has reached `reached` (its end pose): on to the next, or the
    /// transformation is finished.
    fn next_phase(&mut self, mut t: Transform, now: Instant, reached: [f32; NUM_JOINTS]) -> Plan {
        let next = match t.phase {
            Phase::Settle { .. } => Phase::ToCrossover,
            Phase::ToCrossover => Phase::ShiftLoad,
            Phase::ShiftLoad => Phase::ToTarget,
            Phase::ToTarget => {
                self.mode = t.to;
                self.transform = None;
                return Plan::Finished { mode: t.to };
            }
        };
        t.phase = next;
        t.phase_start = now;
        self.transform = Some(t);
        Plan::Trajectory {
            targets: reached,
            moving: true,
        }
    }
}

/// The targets of a minimum-jerk move from `from` to `to` over `length`, at progress `tau` (0 to
/// 1): the position joints on the blend with `sag_weight` of the sag offsets for `feet_share` of
/// the weight on the feet ([`crate::sag`]), and the wheels at the rates that roll them with the
/// move, `anchor` held in place ([`crate::rolling`]).
fn move_targets(
    from: &[f32; NUM_JOINTS],
    to: &[f32; NUM_JOINTS],
    tau: f32,
    length: Duration,
    sag_weight: f32,
    feet_share: f32,
    anchor: Anchor,
) -> [f32; NUM_JOINTS] {
    let s = min_jerk(tau);
    let s_rate_per_s = min_jerk_rate(tau) / length.as_secs_f32().max(f32::MIN_POSITIVE);
    let mut targets = [0.0; NUM_JOINTS];
    let mut rates = [0.0; NUM_JOINTS];
    for (((out, rate), a), b) in targets
        .iter_mut()
        .zip(&mut rates)
        .zip(from)
        .zip(to)
        .take(NUM_POSITION_JOINTS)
    {
        *out = a + s * (b - a);
        *rate = s_rate_per_s * (b - a);
    }
    // The offsets cost 16 forward kinematics: skipped while faded out.
    if sag_weight > 0.0 {
        let sag = sag_offsets_rad(&targets, feet_share);
        for (out, o) in targets.iter_mut().zip(sag).take(NUM_POSITION_JOINTS) {
            *out += sag_weight * o;
        }
    }
    let body_m_s = body_speed_m_s(&targets, &rates, anchor);
    let wheels = wheel_rates_rad_s(&targets, &rates, body_m_s);
    for (out, w) in targets.iter_mut().skip(NUM_POSITION_JOINTS).zip(wheels) {
        *out = w;
    }
    targets
}

/// A transformation held (paused) since some tick resumes now: its phase's clock moves on by the
/// pause, and a settle waits for stillness again.
fn resume_after_hold(t: &mut Transform, now: Instant) {
    if let Some(since) = t.held_since.take() {
        t.phase_start = t.phase_start + (now - since);
        if let Phase::Settle { still_since } = &mut t.phase {
            *still_since = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::JOINTS;
    use crate::stance::{FOOT_RADIUS_M, WHEEL_RADIUS_M, foot_centre_m, wheel_centre_m};

    /// How far each foot's bottom reaches below its wheel's in `pose`, m, is within `range`.
    fn assert_feet_below_wheels(pose: &[f32; NUM_JOINTS], range: core::ops::Range<f32>) {
        for leg in LEGS {
            let foot = foot_centre_m(leg, pose)[2] - FOOT_RADIUS_M;
            let wheel = wheel_centre_m(leg, pose)[2] - WHEEL_RADIUS_M;
            assert!(
                range.contains(&(wheel - foot)),
                "{leg:?}: foot {foot} wheel {wheel}"
            );
        }
    }

    #[test]
    fn stance_crossover_has_feet_just_below_the_wheels() {
        assert_feet_below_wheels(&CROSSOVER_POSE_RAD, 0.01..0.02);
    }

    #[test]
    fn standing_crossover_has_the_wheels_clear_of_the_ground_and_only_the_calves_differ() {
        assert_feet_below_wheels(&STANDING_CROSSOVER_POSE_RAD, 0.04..0.06);
        for (j, (a, b)) in STANDING_CROSSOVER_POSE_RAD
            .iter()
            .zip(&CROSSOVER_POSE_RAD)
            .enumerate()
        {
            assert_eq!(a == b, JOINTS[j].kind != JointKind::Lower, "joint {j}");
        }
    }

    #[test]
    fn minimum_jerk_rate_is_the_slope_of_the_blend() {
        for k in 1..20 {
            let tau = k as f32 / 20.0;
            let slope = (min_jerk(tau + 1e-3) - min_jerk(tau - 1e-3)) / 2e-3;
            assert!((min_jerk_rate(tau) - slope).abs() < 1e-2, "{tau}");
        }
        assert_eq!(min_jerk_rate(-0.1), 0.0);
        assert_eq!(min_jerk_rate(1.1), 0.0);
    }

    #[test]
    fn minimum_jerk_starts_and_ends_at_rest() {
        assert_eq!(min_jerk(0.0), 0.0);
        assert_eq!(min_jerk(1.0), 1.0);
        assert!((min_jerk(0.5) - 0.5).abs() < 1e-6);
        let slope = |t: f32| (min_jerk(t + 1e-3) - min_jerk(t)) / 1e-3;
        assert!(slope(0.0) < 1e-2 && slope(0.999) < 1e-2);
    }
}
