//! One fault-injection trial: the fault kinds, what the fail-safe's table expects of each, and the
//! trial that injects one and records what followed.

use controller::failsafe::policy::rule_for;
use controller::failsafe::{Action, Condition, HOLD_DELAY};
use controller::frame::Command;
use controller::layout::{LocomotionMode, NUM_POSITION_JOINTS, NUM_WHEELS};
use controller::mode::ModeState;
use controller::status::Status;
use controller::time::CONTROL_PERIOD;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::math::Vector;

use crate::scenario::TickObserver;
use sim_core::closed_loop::{ClosedLoop, FallCause, TraceRow};
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::PolicyData;
use sim_core::robot::{JointFault, MassRandomisation, RobotModel};
use sim_core::sensors::SensorNoise;
use sim_core::spawn::flat_closed_loop;

/// One kind of injected fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    /// One gyro axis reads NaN from the fault on (a dead IMU).
    ImuNan,
    /// The gyro gains a bias of 0.1-0.5 rad/s on one axis and the gravity estimate tilts by
    /// 0.05-0.15 rad (a knocked or drifting IMU): in range, so nothing rejects it.
    ImuBias,
    /// Every frame repeats the one at the fault (a hung sensor task).
    FrozenFrames,
    /// No frame arrives from the fault on (a cut sensor link).
    LinkLoss,
    /// 200-400 N horizontally on the passenger for 0.1-0.3 s, in a random direction.
    Push,
    /// One random position joint's drive gives no torque (a dead motor).
    TorqueLoss,
    /// One random position joint is jammed where it is (a seized gearbox).
    StuckJoint,
    /// Every policy output sits at the action clip, random signs (a corrupted output layer).
    SaturatedPolicy,
    /// One velocity of the command is NaN or infinite for 1-5 ticks (a noisy operator link).
    CorruptCommand,
    /// Every frame arrives 1-3 ticks late, in order (a congested sensor bus: latency, not loss).
    DelayedFrames,
    /// One position joint's encoder reads 0.1-0.3 rad off, either way (a slipped encoder; the
    /// drive's own loop, on its own encoder, is unaffected).
    EncoderOffset,
    /// The ground under every foot and wheel turns slippery: friction 0.1-0.2 (ice, a wet floor).
    LowFriction,
    /// One wheel locks at standstill (a seized bearing or an engaged brake).
    WheelLock,
    /// One wheel loses its grip: friction 0.05-0.1 under it alone (a wheel on a wet leaf or oil).
    WheelSlip,
    /// The passenger leans suddenly: 10-20 kg of the body (the trunk) moves 0.25 m horizontally,
    /// any direction, within 0.3 s and stays: a gravity moment of 25-49 N m on the seat.
    PassengerLean,
}

impl FaultKind {
    /// Every kind, in table order.
    pub const ALL: [FaultKind; 15] = [
        FaultKind::ImuNan,
        FaultKind::ImuBias,
        FaultKind::FrozenFrames,
        FaultKind::LinkLoss,
        FaultKind::Push,
        FaultKind::TorqueLoss,
        FaultKind::StuckJoint,
        FaultKind::SaturatedPolicy,
        FaultKind::CorruptCommand,
        FaultKind::DelayedFrames,
        FaultKind::EncoderOffset,
        FaultKind::LowFriction,
        FaultKind::WheelLock,
        FaultKind::WheelSlip,
        FaultKind::PassengerLean,
    ];

    /// The kind in words, for tables.
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::ImuNan => "IMU NaN",
            FaultKind::ImuBias => "IMU bias step",
            FaultKind::FrozenFrames => "frozen frames",
            FaultKind::LinkLoss => "link loss",
            FaultKind::Push => "push 200-400 N",
            FaultKind::TorqueLoss => "torque loss",
            FaultKind::StuckJoint => "stuck joint",
            FaultKind::SaturatedPolicy => "saturated policy",
            FaultKind::CorruptCommand => "corrupted command",
            FaultKind::DelayedFrames => "frames 1-3 ticks late",
            FaultKind::EncoderOffset => "encoder offset",
            FaultKind::LowFriction => "friction 0.1-0.2",
            FaultKind::WheelLock => "wheel lock",
            FaultKind::WheelSlip => "wheel slip",
            FaultKind::PassengerLean => "passenger lean",
        }
    }

    /// The condition that should report this fault during `activity` and what the fail-safe's
    /// table answers; `None` for the faults no check is meant to see (an in-range bias, a push the
    /// policy rides out), and for a locked wheel that is not asked to roll or a leg joint stuck
    /// while rolling (its target stands still: harmless until it is asked to move,
    /// `controller::failsafe::stuck`).
    pub fn expected(self, activity: Activity) -> Option<Expectation> {
        match (self, activity) {
            (FaultKind::WheelLock, Activity::Walking | Activity::Transforming)
            | (FaultKind::StuckJoint, Activity::Rolling) => return None,
            _ => {}
        }
        let mut e = self.expected_alone()?;
        // A joint that fails mid-transformation stops following the trajectory: the mode manager
        // aborts the transformation (a latched stop at once), or the tracking check reports it.
        if matches!(
            self,
            FaultKind::TorqueLoss | FaultKind::StuckJoint | FaultKind::EncoderOffset
        ) {
            e.alternative = Some(Condition::TransformAborted);
        }
        Some(e)
    }

    fn expected_alone(self) -> Option<Expectation> {
        let condition = match self {
            FaultKind::ImuNan | FaultKind::FrozenFrames => Condition::FrameRejected,
            FaultKind::LinkLoss => Condition::FrameMissing,
            // The drive gives no torque, or the encoder the controller reads disagrees with the
            // drive's own: either way the drive's torque reading falls short of the PD law's.
            FaultKind::TorqueLoss | FaultKind::EncoderOffset => Condition::DriveFault,
            // A joint that stops moving while its targets sweep, or a wheel that stops turning
            // while it is asked to roll (the leg joints' targets stand still while rolling).
            FaultKind::StuckJoint | FaultKind::WheelLock => Condition::JointStuck,
            FaultKind::SaturatedPolicy => Condition::PolicySaturated,
            FaultKind::CorruptCommand => Condition::CommandRejected,
            // In range and consistent frames, a push the policy rides out, a slippery floor: no
            // check is meant to see them; the table shows what they do.
            FaultKind::ImuBias
            | FaultKind::Push
            | FaultKind::DelayedFrames
            | FaultKind::LowFriction
            | FaultKind::WheelSlip
            | FaultKind::PassengerLean => return None,
        };
        let rule = rule_for(condition);
        let first_action = if rule.deferrable {
            Action::Hold
        } else {
            rule.action
        };
        // A burst of corrupt commands ends before the hold delay: held, never stopped.
        let persistent = self != FaultKind::CorruptCommand;
        let escalates_to = (rule.deferrable && persistent).then_some(rule.action);
        Some(Expectation {
            condition,
            alternative: None,
            first_action,
            escalates_to,
            latches: if rule.deferrable {
                persistent && rule.action.latches()
            } else {
                rule.action.latches()
            },
        })
    }
}

/// What the fail-safe's table (`controller::failsafe::policy`) says should follow a fault.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Expectation {
    /// The condition that reports the fault.
    pub condition: Condition,
    /// Another condition that may report it first, with the same answer.
    pub alternative: Option<Condition>,
    /// The action in the tick of detection: `Hold` for a deferrable condition, else its action.
    pub first_action: Action,
    /// For a deferrable fault that lasts: the action once the hold delay has run out.
    pub escalates_to: Option<Action>,
    /// Whether the trial must end in a latched stop.
    pub latches: bool,
}

impl Expectation {
    /// Whether `reason` reports the fault.
    pub fn reported_by(&self, reason: Option<Condition>) -> bool {
        reason.is_some_and(|r| r == self.condition || Some(r) == self.alternative)
    }
}

/// What the robot is doing when the fault strikes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Activity {
    /// Walking forward at [`WALKING_SPEED_M_S`].
    Walking,
    /// Rolling forward at [`ROLLING_SPEED_M_S`].
    Rolling,
    /// Transforming to the other mode (which way is drawn per trial).
    Transforming,
}

impl Activity {
    /// Every activity, in table order.
    pub const ALL: [Activity; 3] = [Activity::Walking, Activity::Rolling, Activity::Transforming];

    /// The activity in words.
    pub fn name(self) -> &'static str {
        match self {
            Activity::Walking => "walking",
            Activity::Rolling => "rolling",
            Activity::Transforming => "transforming",
        }
    }
}

/// Walking speed of the walking trials, m/s (the course's careful walking speed).
pub const WALKING_SPEED_M_S: f32 = crate::course::COURSE_WALKING_SPEED_M_S;
/// Rolling speed of the rolling trials, m/s (the course's speed).
pub const ROLLING_SPEED_M_S: f32 = crate::course::COURSE_SPEED_M_S;
/// How far a leaning passenger's trunk moves, m.
const LEAN_SHIFT_M: f32 = 0.25;
/// How long the lean takes, s.
const LEAN_TIME_S: f32 = 0.3;
/// Ticks at rest before the activity starts.
const SETTLE_TICKS: u32 = 50;
/// Ticks observed after the fault.
pub const OBSERVE_TICKS: u32 = 200;
/// Longest wait for a requested transformation to start, ticks.
const TRANSFORM_START_TICKS: u32 = 100;
/// Planar base speed below which the robot counts as standing still, m/s.
pub const STANDSTILL_SPEED_M_S: f32 = 0.05;

/// The hold delay in control ticks.
fn hold_ticks() -> u32 {
    (HOLD_DELAY.total_micros() / CONTROL_PERIOD.total_micros()) as u32
}

/// How one trial went.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TrialOutcome {
    /// The injected fault.
    pub kind: FaultKind,
    /// What the robot was doing.
    pub activity: Activity,
    /// Trial number within its kind and activity.
    pub trial: u32,
    /// The trial's seed (passenger, fault tick and fault details).
    pub seed: u64,
    /// Passenger mass, kg.
    pub passenger_kg: f32,
    /// Ticks from the start of the activity to the fault.
    pub fault_tick: u32,
    /// The mode the trial started in (a transformation goes to the other).
    pub start_mode: LocomotionMode,
    /// Whether the controller was transforming in the tick of the fault.
    pub during_transformation: bool,
    /// The fault's size: the push's force (N), the gyro bias (rad/s), the burst's ticks, the
    /// joint's index; 0 where there is none.
    pub magnitude: f32,
    /// The push's impulse, N s (pushes only).
    pub push_impulse_n_s: Option<f32>,
    /// Ticks from the fault to the first tick that reports its expected condition (for the faults
    /// without one, the first tick with any action); `None` if none did.
    pub detected_after_ticks: Option<u32>,
    /// The first condition reported after the fault, and the action then.
    pub first_reaction: Option<(Condition, Action)>,
    /// For a fault with an expectation, detected: whether the fail-safe did what its table says (the
    /// first action within one tick of detection; the escalation within the hold delay and one
    /// tick; a latched stop exactly when expected). `None` also when the escalation was not yet due
    /// when the observation ended.
    pub action_as_expected: Option<bool>,
    /// The worst action of the trial after the fault.
    pub peak_action: Action,
    /// The stop latched at the end of the trial, if any.
    pub latched: Option<Action>,
    /// Seconds from the latched stop to the tick from which the base's planar speed stays under
    /// [`STANDSTILL_SPEED_M_S`]; `None` without a stop or if the robot still moved at the end.
    pub standstill_after_s: Option<f64>,
    /// For a joint fault: the largest gap between the joint and its target after the fault, rad
    /// (the tracking check needs more than `TRACKING_ERROR_LIMIT_RAD` for `TRACKING_ERROR_TIME`).
    pub joint_error_max_rad: Option<f32>,
    /// Why the robot fell, if it did.
    pub fall: Option<FallCause>,
    /// For a trial while transforming: whether the robot ended the trial in the requested mode, its
    /// transformation finished.
    pub transformed: Option<bool>,
}

/// The seed of one trial.
fn trial_seed(seed: u64, kind: FaultKind, activity: Activity, trial: u32) -> u64 {
    seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)
        ^ ((kind as u64) << 48)
        ^ ((activity as u64) << 40)
        ^ u64::from(trial)
}

/// The fault of one trial, drawn.
#[derive(Clone, Copy, Debug)]
enum Injection {
    ImuNan {
        axis: usize,
    },
    ImuBias {
        gyro_rad_s: [f32; 3],
        tilt_axis: [f32; 2],
        tilt_rad: f32,
    },
    FrozenFrames,
    LinkLoss,
    Push {
        force_n: Vector,
        ticks: u32,
    },
    Joint {
        joint: usize,
        /// Jammed where it is (else: no torque).
        stuck: bool,
    },
    SaturatedPolicy,
    CorruptCommand {
        field: usize,
        value: f32,
        ticks: u32,
    },
    DelayedFrames {
        ticks: usize,
    },
    EncoderOffset {
        joint: usize,
        offset_rad: f32,
    },
    LowFriction {
        friction: f32,
    },
    WheelSlip {
        leg: usize,
        friction: f32,
    },
    PassengerLean {
        torque_nm: Vector,
        ramp_ticks: u32,
    },
}

fn draw_injection(kind: FaultKind, rng: &mut ChaCha8Rng) -> (Injection, f32) {
    match kind {
        FaultKind::ImuNan => (
            Injection::ImuNan {
                axis: rng.random_range(0..3),
            },
            0.0,
        ),
        FaultKind::ImuBias => {
            let bias =
                rng.random_range(0.1f32..0.5) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let mut gyro_rad_s = [0.0; 3];
            gyro_rad_s[rng.random_range(0..3)] = bias;
            let heading = rng.random_range(0.0..core::f32::consts::TAU);
            (
                Injection::ImuBias {
                    gyro_rad_s,
                    tilt_axis: [heading.cos(), heading.sin()],
                    tilt_rad: rng.random_range(0.05..0.15),
                },
                bias.abs(),
            )
        }
        FaultKind::FrozenFrames => (Injection::FrozenFrames, 0.0),
        FaultKind::LinkLoss => (Injection::LinkLoss, 0.0),
        FaultKind::Push => {
            let force = rng.random_range(200.0f32..400.0);
            let heading = rng.random_range(0.0..core::f32::consts::TAU);
            let seconds = rng.random_range(0.1f32..0.3);
            let ticks = (seconds / CONTROL_PERIOD.as_secs_f32()).round().max(1.0) as u32;
            (
                Injection::Push {
                    force_n: Vector::new(force * heading.cos(), force * heading.sin(), 0.0),
                    ticks,
                },
                force,
            )
        }
        FaultKind::TorqueLoss | FaultKind::StuckJoint => {
            let joint = rng.random_range(0..NUM_POSITION_JOINTS);
            let stuck = kind == FaultKind::StuckJoint;
            (Injection::Joint { joint, stuck }, joint as f32)
        }
        FaultKind::SaturatedPolicy => (Injection::SaturatedPolicy, 0.0),
        FaultKind::DelayedFrames => {
            let ticks = rng.random_range(1..=3usize);
            (Injection::DelayedFrames { ticks }, ticks as f32)
        }
        FaultKind::EncoderOffset => {
            let joint = rng.random_range(0..NUM_POSITION_JOINTS);
            let offset_rad =
                rng.random_range(0.1f32..0.3) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            (Injection::EncoderOffset { joint, offset_rad }, offset_rad)
        }
        FaultKind::LowFriction => {
            let friction = rng.random_range(0.1f32..0.2);
            (Injection::LowFriction { friction }, friction)
        }
        FaultKind::WheelLock => {
            let joint = NUM_POSITION_JOINTS + rng.random_range(0..NUM_WHEELS);
            (Injection::Joint { joint, stuck: true }, joint as f32)
        }
        FaultKind::WheelSlip => {
            let leg = rng.random_range(0..NUM_WHEELS);
            let friction = rng.random_range(0.05f32..0.1);
            (Injection::WheelSlip { leg, friction }, friction)
        }
        FaultKind::PassengerLean => {
            let mass_kg = rng.random_range(10.0f32..20.0);
            let heading = rng.random_range(0.0..core::f32::consts::TAU);
            let shift = Vector::new(heading.cos(), heading.sin(), 0.0) * LEAN_SHIFT_M;
            // The moment of the shifted weight about the seat: shift x (0, 0, -m g).
            let torque_nm = shift.cross(Vector::new(
                0.0,
                0.0,
                -mass_kg * sim_core::world::GRAVITY_M_S2,
            ));
            let ramp_ticks = (LEAN_TIME_S / CONTROL_PERIOD.as_secs_f32()).round() as u32;
            (
                Injection::PassengerLean {
                    torque_nm,
                    ramp_ticks,
                },
                mass_kg,
            )
        }
        FaultKind::CorruptCommand => {
            let value = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY][rng.random_range(0..3)];
            let ticks = rng.random_range(1..=5u32);
            (
                Injection::CorruptCommand {
                    field: rng.random_range(0..3),
                    value,
                    ticks,
                },
                ticks as f32,
            )
        }
    }
}

/// A trial's draws, in the order its RNG makes them (the seed fixes them all).
struct Draw {
    seed: u64,
    start_mode: LocomotionMode,
    masses: MassRandomisation,
    injection: Injection,
    magnitude: f32,
    /// Ticks of the activity before the fault (for a transformation, from its start).
    fault_offset: u32,
    /// The policy with its outputs pinned, for [`Injection::SaturatedPolicy`].
    saturated: Option<PolicyData>,
}

/// Draws trial `trial` of `kind` during `activity`.
fn draw_trial(
    policy: &PolicyData,
    kind: FaultKind,
    activity: Activity,
    trial: u32,
    campaign_seed: u64,
) -> Draw {
    let seed = trial_seed(campaign_seed, kind, activity, trial);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let start_mode = match activity {
        Activity::Walking => LocomotionMode::Walking,
        Activity::Rolling => LocomotionMode::Wheeled,
        Activity::Transforming => {
            if rng.random_bool(0.5) {
                LocomotionMode::Walking
            } else {
                LocomotionMode::Wheeled
            }
        }
    };
    let masses = PassengerConfig::REFERENCE.draw_masses(&mut rng);
    let (injection, magnitude) = draw_injection(kind, &mut rng);
    let fault_offset = match activity {
        Activity::Transforming => rng.random_range(0..75u32),
        _ => rng.random_range(50..150u32),
    };
    let saturated = match injection {
        Injection::SaturatedPolicy => {
            let n = policy.policy().kind().action_dim();
            let signs: Vec<f32> = (0..n)
                .map(|_| if rng.random_bool(0.5) { 1.0 } else { -1.0 })
                .collect();
            Some(
                policy
                    .with_outputs_pinned(&signs)
                    .expect("the pinned copy of a valid policy is valid"),
            )
        }
        _ => None,
    };
    Draw {
        seed,
        start_mode,
        masses,
        injection,
        magnitude,
        fault_offset,
        saturated,
    }
}

/// The operator's command during `activity` from `start_mode`.
fn activity_command(activity: Activity, start_mode: LocomotionMode) -> Command {
    match activity {
        Activity::Walking => Command {
            vx_m_s: WALKING_SPEED_M_S,
            ..Command::idle(LocomotionMode::Walking)
        },
        Activity::Rolling => Command {
            vx_m_s: ROLLING_SPEED_M_S,
            ..Command::idle(LocomotionMode::Wheeled)
        },
        Activity::Transforming => Command::idle(match start_mode {
            LocomotionMode::Walking => LocomotionMode::Wheeled,
            LocomotionMode::Wheeled => LocomotionMode::Walking,
        }),
    }
}

/// A closed-loop trial in progress: the loop, its first fall, the mode it started in and who
/// watches it.
struct Run<'a, 'o> {
    cl: ClosedLoop<'a>,
    fall: Option<FallCause>,
    start_mode: LocomotionMode,
    observer: &'o mut dyn TickObserver,
}

impl Run<'_, '_> {
    /// One control tick under `cmd`: its trace row and the controller's status.
    fn tick(&mut self, cmd: &Command) -> (TraceRow, Status) {
        let row = self.cl.tick(cmd);
        self.observer.tick(&self.cl, &row, None);
        if self.fall.is_none() {
            self.fall = self.cl.fall_cause();
        }
        let status = self
            .cl
            .last_output
            .map_or(Status::running(self.start_mode), |o| o.status);
        (row, status)
    }

    /// Settles, then runs the activity up to the fault: `fault_offset` ticks (a transformation's
    /// counted from its start). Returns the ticks run since settling.
    fn run_up_to_fault(&mut self, command: &Command, activity: Activity, fault_offset: u32) -> u32 {
        for _ in 0..SETTLE_TICKS {
            self.tick(&Command::idle(self.start_mode));
        }
        let mut fault_tick = 0u32;
        let mut waited = 0u32;
        let mut started = activity != Activity::Transforming;
        let mut to_fault = fault_offset;
        while self.fall.is_none() && to_fault > 0 {
            let (_, status) = self.tick(command);
            fault_tick += 1;
            if started {
                to_fault -= 1;
            } else {
                waited += 1;
                started =
                    status.state == ModeState::Transforming || waited >= TRANSFORM_START_TICKS;
            }
        }
        fault_tick
    }
}

/// What an injected fault keeps doing after its tick: a push to end, a command to corrupt, a lean
/// to ramp up, and the joint whose tracking is watched.
#[derive(Default)]
struct Armed {
    push_left: u32,
    push_impulse_n_s: Option<f32>,
    corrupt_left: u32,
    corrupt: (usize, f32),
    lean: Option<(Vector, u32)>,
    faulty_joint: Option<usize>,
}

/// Injects `injection` into the loop (`saturated`: the pinned policy it may swap in).
fn arm<'a>(
    cl: &mut ClosedLoop<'a>,
    injection: Injection,
    saturated: Option<&'a PolicyData>,
) -> Armed {
    let mut armed = Armed::default();
    match injection {
        Injection::ImuNan { axis } => {
            cl.frame_filter = Some(Box::new(move |_, f| {
                f.imu.angular_velocity_rad_s[axis] = f32::NAN;
                true
            }));
        }
        Injection::ImuBias {
            gyro_rad_s,
            tilt_axis,
            tilt_rad,
        } => {
            let tilt = rapier3d::math::Rotation::from_axis_angle(
                Vector::new(tilt_axis[0], tilt_axis[1], 0.0),
                tilt_rad,
            );
            cl.frame_filter = Some(Box::new(move |_, f| {
                for (w, b) in f.imu.angular_velocity_rad_s.iter_mut().zip(gyro_rad_s) {
                    *w += b;
                }
                let g = f.imu.projected_gravity;
                f.imu.projected_gravity = (tilt * Vector::new(g[0], g[1], g[2])).to_array();
                true
            }));
        }
        Injection::FrozenFrames => {
            let mut frozen = None;
            cl.frame_filter = Some(Box::new(move |_, f| {
                *f = *frozen.get_or_insert(*f);
                true
            }));
        }
        Injection::LinkLoss => cl.frame_filter = Some(Box::new(|_, _| false)),
        Injection::Push { force_n, ticks } => {
            cl.push_n = force_n;
            armed.push_left = ticks;
            armed.push_impulse_n_s =
                Some(force_n.length() * ticks as f32 * CONTROL_PERIOD.as_secs_f32());
        }
        Injection::Joint { joint, stuck } => {
            let (q, _) = cl.world.joint_state();
            cl.world.joint_faults[joint] = if stuck {
                JointFault::Stuck { at_rad: q[joint] }
            } else {
                JointFault::NoTorque
            };
            armed.faulty_joint = Some(joint);
        }
        Injection::SaturatedPolicy => {
            if let Some(p) = saturated {
                cl.controller
                    .replace_policy(p.policy())
                    .expect("the pinned copy has the running policy's kind");
            }
        }
        Injection::CorruptCommand {
            field,
            value,
            ticks,
        } => {
            armed.corrupt_left = ticks;
            armed.corrupt = (field, value);
        }
        Injection::DelayedFrames { ticks } => {
            // Each tick delivers the frame sampled `ticks` ticks before, stamps and all.
            let mut queue = std::collections::VecDeque::with_capacity(ticks + 1);
            cl.frame_filter = Some(Box::new(move |_, f| {
                queue.push_back(*f);
                if queue.len() > ticks {
                    if let Some(old) = queue.pop_front() {
                        *f = old;
                    }
                    true
                } else {
                    false
                }
            }));
        }
        Injection::EncoderOffset { joint, offset_rad } => {
            cl.frame_filter = Some(Box::new(move |_, f| {
                f.joint_position_rad[joint] += offset_rad;
                true
            }));
        }
        Injection::LowFriction { friction } => cl.world.set_ground_friction(friction),
        Injection::WheelSlip { leg, friction } => cl.world.set_wheel_friction(leg, friction),
        Injection::PassengerLean {
            torque_nm,
            ramp_ticks,
        } => armed.lean = Some((torque_nm, ramp_ticks.max(1))),
    }
    armed
}

/// The ticks after the fault: each one's status and ground speed, and the faulty joint's largest
/// tracking error.
struct Observation {
    statuses: Vec<Status>,
    speeds_m_s: Vec<f32>,
    joint_error_max_rad: Option<f32>,
}

/// Runs up to [`OBSERVE_TICKS`] after the fault (until a fall), the armed fault doing its part.
fn observe(run: &mut Run<'_, '_>, command: &Command, mut armed: Armed) -> Observation {
    let mut joint_error_max_rad: Option<f32> = armed.faulty_joint.map(|_| 0.0);
    let mut statuses = Vec::with_capacity(OBSERVE_TICKS as usize);
    let mut speeds_m_s = Vec::with_capacity(OBSERVE_TICKS as usize);
    for k in 0..OBSERVE_TICKS {
        if run.fall.is_some() {
            break;
        }
        if let Some((torque_nm, ramp_ticks)) = armed.lean {
            run.cl.lean_torque_nm = torque_nm * ((k + 1) as f32 / ramp_ticks as f32).min(1.0);
        }
        let mut cmd = *command;
        if armed.corrupt_left > 0 {
            match armed.corrupt.0 {
                0 => cmd.vx_m_s = armed.corrupt.1,
                1 => cmd.vy_m_s = armed.corrupt.1,
                _ => cmd.yaw_rate_rad_s = armed.corrupt.1,
            }
            armed.corrupt_left -= 1;
        }
        let (row, status) = run.tick(&cmd);
        if armed.push_left > 0 {
            armed.push_left -= 1;
            if armed.push_left == 0 {
                run.cl.push_n = Vector::ZERO;
            }
        }
        if let (Some(j), Some(e)) = (armed.faulty_joint, joint_error_max_rad.as_mut()) {
            *e = e.max((row.q[j] - row.targets[j]).abs());
        }
        statuses.push(status);
        speeds_m_s.push(row.body_vel[0].hypot(row.body_vel[1]));
    }
    Observation {
        statuses,
        speeds_m_s,
        joint_error_max_rad,
    }
}

/// Runs one trial: draw, run up to the fault, arm it, observe, score.
pub fn run_trial(
    model: &RobotModel,
    policy: &PolicyData,
    kind: FaultKind,
    activity: Activity,
    trial: u32,
    campaign_seed: u64,
) -> TrialOutcome {
    let mut unobserved = crate::scenario::Unobserved;
    run_trial_observed(
        model,
        policy,
        kind,
        activity,
        trial,
        campaign_seed,
        &mut unobserved,
    )
}

/// [`run_trial`], shown to `observer` tick by tick (the same trial: the observer changes nothing).
pub fn run_trial_observed(
    model: &RobotModel,
    policy: &PolicyData,
    kind: FaultKind,
    activity: Activity,
    trial: u32,
    campaign_seed: u64,
    observer: &mut dyn TickObserver,
) -> TrialOutcome {
    let draw = draw_trial(policy, kind, activity, trial, campaign_seed);
    let command = activity_command(activity, draw.start_mode);
    let mut run = Run {
        cl: flat_closed_loop(
            model,
            policy,
            draw.start_mode,
            draw.masses,
            SensorNoise::NONE,
            draw.seed,
        ),
        fall: None,
        start_mode: draw.start_mode,
        observer,
    };
    let what = format!(
        "fault trial: {} {} #{trial} (campaign seed {campaign_seed})",
        kind.name(),
        activity.name()
    );
    run.observer.start(&run.cl.world, &what);
    let fault_tick = run.run_up_to_fault(&command, activity, draw.fault_offset);
    let during_transformation = run
        .cl
        .last_output
        .is_some_and(|o| o.status.state == ModeState::Transforming);
    let armed = arm(&mut run.cl, draw.injection, draw.saturated.as_ref());
    let push_impulse_n_s = armed.push_impulse_n_s;
    let seen = observe(&mut run, &command, armed);
    let latched_in_failsafe = run.cl.controller.failsafe().latched().is_some();
    let outcome = Score {
        kind,
        activity,
        command: &command,
        fall: run.fall,
        latched_in_failsafe,
    }
    .outcome(
        &draw,
        trial,
        fault_tick,
        during_transformation,
        push_impulse_n_s,
        seen,
    );
    run.observer
        .finish(&serde_json::to_string_pretty(&outcome).unwrap_or_default());
    outcome
}

/// What a trial's score reads besides its draw and its observation.
struct Score<'c> {
    kind: FaultKind,
    activity: Activity,
    command: &'c Command,
    fall: Option<FallCause>,
    latched_in_failsafe: bool,
}

impl Score<'_> {
    /// The trial's outcome.
    fn outcome(
        &self,
        draw: &Draw,
        trial: u32,
        fault_tick: u32,
        during_transformation: bool,
        push_impulse_n_s: Option<f32>,
        seen: Observation,
    ) -> TrialOutcome {
        let Observation {
            statuses,
            speeds_m_s,
            joint_error_max_rad,
        } = seen;
        let expectation = self.kind.expected(self.activity);
        let detected = statuses.iter().position(|s| match expectation {
            Some(e) => e.reported_by(s.reason),
            None => s.action > Action::None,
        });
        let first_reaction = statuses
            .iter()
            .find_map(|s| s.reason.map(|r| (r, s.action)));
        let latched = statuses
            .last()
            .map(|s| s.action)
            .filter(|a| a.latches() && self.latched_in_failsafe);
        // An escalation that was not yet due when the observation ended (a saturated policy found
        // at the hand-over of a transformation, ticks before the end) is not judged; a fall that
        // ended it early is.
        let escalation_due = |e: &Expectation, k: usize| {
            e.escalates_to.is_none()
                || self.fall.is_some()
                || k + hold_ticks() as usize + 2 <= statuses.len()
        };
        let action_as_expected = match (expectation, detected) {
            (Some(e), Some(k)) if escalation_due(&e, k) => {
                Some(acted_as_expected(&statuses, k, &e))
            }
            _ => None,
        };
        let stop_tick = statuses.iter().position(|s| s.action.latches());
        let standstill_after_s = stop_tick.and_then(|s| {
            let moving_until = speeds_m_s
                .iter()
                .rposition(|&v| v >= STANDSTILL_SPEED_M_S)
                .map_or(0, |i| i + 1);
            (moving_until < speeds_m_s.len() && self.fall.is_none()).then(|| {
                moving_until.saturating_sub(s) as f64 * f64::from(CONTROL_PERIOD.as_secs_f32())
            })
        });
        TrialOutcome {
            kind: self.kind,
            activity: self.activity,
            trial,
            seed: draw.seed,
            passenger_kg: draw.masses.passenger_kg,
            fault_tick,
            start_mode: draw.start_mode,
            during_transformation,
            magnitude: draw.magnitude,
            push_impulse_n_s,
            detected_after_ticks: detected.map(|k| k as u32),
            first_reaction,
            action_as_expected,
            peak_action: statuses
                .iter()
                .map(|s| s.action)
                .max()
                .unwrap_or(Action::None),
            latched,
            standstill_after_s,
            joint_error_max_rad,
            fall: self.fall,
            transformed: (self.activity == Activity::Transforming).then(|| {
                statuses.last().is_some_and(|s| {
                    self.command.requested_mode.mode() == Some(s.mode)
                        && s.state == ModeState::of(s.mode)
                })
            }),
        }
    }
}

/// Whether the fail-safe answered a fault detected at tick `k` of `statuses` as `e` says.
fn acted_as_expected(statuses: &[Status], k: usize, e: &Expectation) -> bool {
    let within = |from: usize, ticks: usize, action: Action| {
        statuses
            .iter()
            .skip(from)
            .take(ticks + 1)
            .any(|s| s.action == action)
    };
    let mut ok = within(k, 1, e.first_action);
    if let Some(then) = e.escalates_to {
        ok &= within(k, hold_ticks() as usize + 1, then);
    }
    let stops = statuses.iter().skip(k).any(|s| s.action.latches());
    // A stop is expected exactly when the table's answer latches; another condition (a tilt after a
    // saturated policy, say) may stop the robot too without the answer being wrong.
    if e.latches {
        ok &= stops;
    } else if stops {
        ok &= statuses
            .iter()
            .skip(k)
            .find(|s| s.action.latches())
            .is_some_and(|s| !e.reported_by(s.reason));
    }
    ok
}
