//! The controller's `SensorFrame` from the simulated world, with the reference's observation noise.

use controller::frame::{Imu, SensorFrame};
use controller::layout::{HEIGHT_SCAN_NX, HEIGHT_SCAN_NY, NUM_JOINTS, height_scan_point_m};
use controller::time::Instant;
use rand::{Rng, RngExt};
use rapier3d::math::{Rotation, Vector};

use crate::world::{GRAVITY_M_S2, SimWorld};

/// The contact force sensors' range, N: a foot's or a wheel's load cell reads at most this, as a
/// real one saturates at its range. It is the controller's limit for a contact reading
/// ([`controller::frame::FrameLimits::DEFAULT`]): a reading beyond would say the sensor is broken. The
/// rigid contacts of the simulation can sum to 6-12 kN on one foot for a few ticks, where a foot is
/// wedged between two boxes, and frames with them were rejected as out of range until the fail-safe
/// stopped the robot (`docs/design.md`, "Simulation choices").
pub const CONTACT_SENSOR_RANGE_N: f32 = controller::frame::FrameLimits::DEFAULT.contact_force_n;

/// Uniform additive noise half-widths (REFERENCE 2.1), applied to the sensor values the policy
/// observes. `SensorNoise::NONE` turns it off (evaluation); training uses [`SensorNoise::REFERENCE`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorNoise {
    /// Base linear velocity, m/s (0.1).
    pub lin_vel_m_s: f32,
    /// Base angular velocity, rad/s (0.2).
    pub ang_vel_rad_s: f32,
    /// Projected gravity, unit vector components (0.05).
    pub gravity: f32,
    /// Joint positions, rad (0.01).
    pub joint_pos_rad: f32,
    /// Joint velocities, rad/s (1.5).
    pub joint_vel_rad_s: f32,
    /// Height scan, m (0.1).
    pub height_m: f32,
    /// Drive torque readings, N m (2; not in the reference, whose policies do not observe
    /// torque: about 1 % of a 200 N m drive's range, a current sensor's error). Drawn from a
    /// stream of its own ([`add_torque_noise`]), so the reference's draws stay where they were.
    pub joint_torque_nm: f32,
}

impl SensorNoise {
    /// No noise.
    pub const NONE: SensorNoise = SensorNoise {
        lin_vel_m_s: 0.0,
        ang_vel_rad_s: 0.0,
        gravity: 0.0,
        joint_pos_rad: 0.0,
        joint_vel_rad_s: 0.0,
        height_m: 0.0,
        joint_torque_nm: 0.0,
    };
    /// The reference's noise (REFERENCE 2.1).
    pub const REFERENCE: SensorNoise = SensorNoise {
        lin_vel_m_s: 0.1,
        ang_vel_rad_s: 0.2,
        gravity: 0.05,
        joint_pos_rad: 0.01,
        joint_vel_rad_s: 1.5,
        height_m: 0.1,
        joint_torque_nm: 2.0,
    };
}

fn add_noise<const N: usize>(v: &mut [f32; N], half_width: f32, rng: &mut impl Rng) {
    if half_width > 0.0 {
        for x in v.iter_mut() {
            *x += rng.random_range(-half_width..=half_width);
        }
    }
}

/// Yaw-only rotation of the base (the height scan's frame, REFERENCE 2.4: "yaw-only alignment").
pub fn yaw_rotation(rotation: Rotation) -> Rotation {
    let forward = rotation * Vector::X;
    Rotation::from_rotation_z(forward.y.atan2(forward.x))
}

/// Height of the base above the ground at each scan point, m (`base_z - ground_z`), `[iy][ix]`.
///
/// Vertical rays onto the terrain hit exactly its analytic height (tested against rapier ray casts in
/// `tests/physics.rs`), so the scan reads the terrain's height function directly: 187 casts would cost
/// more than the rest of the tick.
pub fn height_scan(world: &SimWorld) -> [[f32; HEIGHT_SCAN_NX]; HEIGHT_SCAN_NY] {
    let pose = world.base_pose();
    let yaw = yaw_rotation(pose.rotation);
    let mut out = [[0.0; HEIGHT_SCAN_NX]; HEIGHT_SCAN_NY];
    for (k, h) in out.as_flattened_mut().iter_mut().enumerate() {
        let [x, y] = height_scan_point_m(k);
        let p = pose.translation + yaw * Vector::new(x, y, 0.0);
        *h = pose.translation.z - world.terrain.height_at(p.x, p.y);
    }
    out
}

/// Adds `noise`'s torque noise to `frame`'s drive torque readings, drawn from `rng` (a stream
/// apart from [`read_sensors`]'s).
pub fn add_torque_noise(frame: &mut SensorFrame, noise: &SensorNoise, rng: &mut impl Rng) {
    add_noise(&mut frame.joint_torque_nm, noise.joint_torque_nm, rng);
}

/// Reads a sensor frame: ground truth plus `noise` drawn from `rng`, the drive torques without
/// their noise ([`add_torque_noise`]).
pub fn read_sensors(
    world: &SimWorld,
    seq: u32,
    noise: &SensorNoise,
    rng: &mut impl Rng,
) -> SensorFrame {
    let pose = world.base_pose();
    let inv = pose.rotation.inverse();
    let (mut q, mut qd) = world.joint_state();
    let gravity = Vector::new(0.0, 0.0, -GRAVITY_M_S2);
    let specific_force = inv * (world.base_acceleration() - gravity);
    let mut imu = Imu {
        angular_velocity_rad_s: (inv * world.base_angular_velocity()).to_array(),
        linear_acceleration_m_s2: specific_force.to_array(),
        projected_gravity: (inv * Vector::new(0.0, 0.0, -1.0)).to_array(),
    };
    let mut v = (inv * world.base_velocity()).to_array();
    let mut scan = height_scan(world);
    add_noise(&mut imu.angular_velocity_rad_s, noise.ang_vel_rad_s, rng);
    add_noise(&mut imu.projected_gravity, noise.gravity, rng);
    add_noise(&mut v, noise.lin_vel_m_s, rng);
    add_noise::<NUM_JOINTS>(&mut q, noise.joint_pos_rad, rng);
    add_noise::<NUM_JOINTS>(&mut qd, noise.joint_vel_rad_s, rng);
    for row in scan.iter_mut() {
        add_noise(row, noise.height_m, rng);
    }
    let c = world.contacts();
    SensorFrame {
        seq,
        time: Instant::from_micros(world.ticks() * world.tick_us()),
        imu,
        base_linear_velocity_m_s: v,
        joint_position_rad: q,
        joint_velocity_rad_s: qd,
        joint_torque_nm: *world.drive_torques_nm(),
        foot_contact_force_n: c.feet_n.map(|f| f.min(CONTACT_SENSOR_RANGE_N)),
        wheel_contact_force_n: c.wheels_n.map(|f| f.min(CONTACT_SENSOR_RANGE_N)),
        height_scan_m: scan,
    }
}
