//! The controller closing the loop around a simulated world, tick by tick, with a trace.

use controller::Controller;

use controller::frame::{ActuatorFrame, Command, SensorFrame};
use controller::layout::NUM_JOINTS;

use controller::status::{Status, StepFault};
use controller::time::{CONTROL_PERIOD, Instant};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::math::Vector;

use crate::passenger::{PassengerConfig, PassengerDisturbance};
use crate::sensors::{SensorNoise, add_torque_noise, read_sensors};
use crate::world::SimWorld;

/// One row of the per-tick trace.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TraceRow {
    /// Simulated time, s.
    pub t_s: f64,
    /// Base position, world, m.
    pub base_m: [f32; 3],
    /// Base roll, pitch, yaw, rad.
    pub rpy_rad: [f32; 3],
    /// Base velocity in the body frame (x, y), m/s, and yaw rate, rad/s.
    pub body_vel: [f32; 3],
    /// Commanded (vx, vy, yaw rate) after stop.
    pub command: [f32; 3],
    /// Requested mode (pinned, or the robot's own choice).
    pub requested_mode: controller::frame::ModeRequest,
    /// The controller's status word this tick (mode, state, fail-safe action and reason, stance
    /// margin, rejected input).
    pub status: Status,
    /// Joint targets (rad, wheels rad/s).
    pub targets: [f32; NUM_JOINTS],
    /// Joint positions, rad.
    pub q: [f32; NUM_JOINTS],
    /// Passenger centre of mass, world, m.
    pub passenger_m: [f32; 3],
    /// Sum of foot and wheel normal forces, N.
    pub support_n: f32,
    /// Largest force on base, chair, passenger or thighs, N.
    pub body_contact_n: f32,
}

/// Roll, pitch, yaw (rad) of a rotation (Z-Y-X convention).
pub fn rpy(rotation: rapier3d::math::Rotation) -> [f32; 3] {
    let (yaw, pitch, roll) = rotation.to_euler(rapier3d::glamx::EulerRot::ZYX);
    [roll, pitch, yaw]
}

/// A function that may rewrite the sensor frame of tick `n` before the controller sees it; returning
/// `false` drops the frame (the controller's tick runs without one).
pub type FrameFilter = Box<dyn FnMut(u64, &mut SensorFrame) -> bool>;

/// A driver in the controller's place ([`ClosedLoop::tick_driven`]): the world and the tick's
/// command in, the actuator frame out.
pub type ExternalDriver<'d> = dyn FnMut(&SimWorld, &Command) -> ActuatorFrame + 'd;

/// The controller, the world, and the randomness of sensors and passenger, each seeded.
pub struct ClosedLoop<'p> {
    /// The simulated world.
    pub world: SimWorld,
    /// The controller under test.
    pub controller: Controller<'p>,
    noise: SensorNoise,
    noise_rng: ChaCha8Rng,
    torque_noise_rng: ChaCha8Rng,
    passenger: PassengerDisturbance,
    passenger_rng: ChaCha8Rng,
    seq: u32,
    /// Replaces the sensor frame before the controller sees it (fault injection).
    pub frame_filter: Option<FrameFilter>,
    /// The last frame read from the sensors (after the frame filter).
    pub last_frame: Option<SensorFrame>,
    /// Whether [`Self::last_frame`] reached the controller (the frame filter may drop it).
    pub last_delivered: bool,
    /// The last output.
    pub last_output: Option<ActuatorFrame>,
    /// An extra force on the passenger's centre of mass, world frame, N, added to the passenger
    /// disturbance every tick while set (a push, for fault injection).
    pub push_n: Vector,
    /// An extra torque on the base, world frame, N m, added every tick while set (a passenger's
    /// lean: the moment of a shifted mass's weight, for fault injection).
    pub lean_torque_nm: Vector,
}

impl<'p> ClosedLoop<'p> {
    /// Sensors with `noise` and the passenger `config`, seeded from `seed`.
    pub fn new(
        world: SimWorld,
        controller: Controller<'p>,
        noise: SensorNoise,
        passenger: PassengerConfig,
        seed: u64,
    ) -> Self {
        Self {
            world,
            controller,
            noise,
            noise_rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5e45_0000),
            torque_noise_rng: ChaCha8Rng::seed_from_u64(seed ^ 0x7a00_0000),
            passenger: PassengerDisturbance::new(passenger),
            passenger_rng: ChaCha8Rng::seed_from_u64(seed ^ 0x9a55_0000),
            seq: 0,
            frame_filter: None,
            last_frame: None,
            last_delivered: false,
            last_output: None,
            push_n: Vector::ZERO,
            lean_torque_nm: Vector::ZERO,
        }
    }

    /// One tick: sense, control, disturb, simulate. Returns the trace row of the tick.
    pub fn tick(&mut self, command: &Command) -> TraceRow {
        self.tick_with(command, None)
    }

    /// [`Self::tick`] with another driver in the controller's place: `drive` reads the world (a
    /// privileged expert) and answers the tick's actuator frame. The sensors, the passenger and
    /// the trace are the same as under the controller, which does not run.
    pub fn tick_driven(&mut self, command: &Command, drive: &mut ExternalDriver<'_>) -> TraceRow {
        self.tick_with(command, Some(drive))
    }

    fn tick_with(&mut self, command: &Command, drive: Option<&mut ExternalDriver<'_>>) -> TraceRow {
        let mut frame = read_sensors(&self.world, self.seq, &self.noise, &mut self.noise_rng);
        add_torque_noise(&mut frame, &self.noise, &mut self.torque_noise_rng);
        let delivered = match self.frame_filter.as_mut() {
            Some(f) => f(self.world.ticks(), &mut frame),
            None => true,
        };
        self.seq = self.seq.wrapping_add(1);
        let now = Instant::from_micros(self.world.ticks() * CONTROL_PERIOD.total_micros());
        let out = match drive {
            Some(drive) => drive(&self.world, command),
            None => self
                .controller
                .step(now, delivered.then_some(&frame), command),
        };
        let pose = self.world.base_pose();
        self.world.disturbance =
            self.passenger
                .update(self.world.time_s(), pose.rotation, &mut self.passenger_rng);
        self.world.disturbance.force_n += self.push_n;
        self.world.disturbance.torque_nm += self.lean_torque_nm;
        self.world.set_command(out);
        let (q, _) = self.world.joint_state();
        let v = pose.rotation.inverse() * self.world.base_velocity();
        let w = pose.rotation.inverse() * self.world.base_angular_velocity();
        let c = *self.world.contacts();
        let effective = if command.stop {
            [0.0; 3]
        } else {
            [command.vx_m_s, command.vy_m_s, command.yaw_rate_rad_s]
        };
        let row = TraceRow {
            t_s: self.world.time_s(),
            base_m: pose.translation.to_array(),
            rpy_rad: rpy(pose.rotation),
            body_vel: [v.x, v.y, w.z],
            command: effective,
            requested_mode: command.requested_mode,
            status: out.status,
            targets: out.targets(),
            q,
            passenger_m: self.world.passenger_position().to_array(),
            support_n: c.feet_n.iter().chain(&c.wheels_n).sum(),
            body_contact_n: c.body_max_n,
        };
        self.last_frame = Some(frame);
        self.last_delivered = delivered;
        self.last_output = Some(out);
        self.world.step_tick();
        row
    }

    /// Whether the robot has fallen: a body part other than feet and wheels pushes on the ground with
    /// more than 1 N (REFERENCE 5.2), the base tilts more than 1 rad, or the state left the finite
    /// numbers.
    pub fn fallen(&self) -> bool {
        self.fall_cause().is_some()
    }

    /// Why [`Self::fallen`] holds, the first of its tests that does; `None` while upright.
    pub fn fall_cause(&self) -> Option<FallCause> {
        let up = self.world.base_pose().rotation * Vector::Z;
        if !self.world.is_finite() {
            Some(FallCause::NonFinite)
        } else if self.world.contacts().body_max_n > 1.0 {
            Some(FallCause::BodyContact)
        } else if up.z < 1.0f32.cos() {
            Some(FallCause::Tilt)
        } else {
            None
        }
    }
}

/// What made [`ClosedLoop::fallen`] true.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FallCause {
    /// The simulated state is no longer finite.
    NonFinite,
    /// The base, chair, passenger or a thigh touched the ground with more than 1 N.
    BodyContact,
    /// The base tilted more than 1 rad from upright.
    Tilt,
}

impl FallCause {
    /// The cause in words, for tables.
    pub fn name(self) -> &'static str {
        match self {
            FallCause::NonFinite => "non-finite state",
            FallCause::BodyContact => "body contact",
            FallCause::Tilt => "tilt over 1 rad",
        }
    }
}

/// The trace's name of a rejected input (`non-finite`, `out-of-range`, `sequence`, `time`,
/// `command`, `policy-output`).
pub fn fault_name(f: StepFault) -> &'static str {
    use controller::frame::FrameError;
    match f {
        StepFault::Frame(FrameError::NonFinite(_)) => "non-finite",
        StepFault::Frame(FrameError::OutOfRange(_)) => "out-of-range",
        StepFault::Frame(FrameError::SequenceNotAdvancing) => "sequence",
        StepFault::Frame(FrameError::TimeNotAdvancing) => "time",
        StepFault::Command(_) => "command",
        StepFault::PolicyOutput => "policy-output",
    }
}
