//! The sensor frame: everything the robot measures in one control tick.

use super::wire::{self, WireError};
use crate::layout::{HEIGHT_SCAN_NX, HEIGHT_SCAN_NY, HEIGHT_SCAN_OFFSET_M, NUM_JOINTS, NUM_LEGS};
use crate::time::Instant;

/// IMU readings in the body frame (x forward, y left, z up).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Imu {
    /// Body angular velocity, rad/s.
    pub angular_velocity_rad_s: [f32; 3],
    /// Specific force (accelerometer reading), m/s^2; about (0, 0, +9.81) at rest.
    pub linear_acceleration_m_s2: [f32; 3],
    /// Unit gravity direction in the body frame (about (0, 0, -1) upright), from the attitude estimate.
    pub projected_gravity: [f32; 3],
}

/// One tick of sensor data. Units are SI and frames are the body frame unless said otherwise.
///
/// Arrays over joints follow [`crate::layout::JOINTS`]; arrays over legs follow
/// [`crate::layout::LEGS`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorFrame {
    /// Sequence number, incremented by one per frame by the sender (wraps).
    pub seq: u32,
    /// Time the frame was sampled, on the sender's clock.
    pub time: Instant,
    /// IMU.
    pub imu: Imu,
    /// Base linear velocity estimate in the body frame, m/s.
    pub base_linear_velocity_m_s: [f32; 3],
    /// Joint positions, rad (wheel angles are continuous and unused by the policies).
    pub joint_position_rad: [f32; NUM_JOINTS],
    /// Joint velocities, rad/s.
    pub joint_velocity_rad_s: [f32; NUM_JOINTS],
    /// Torque each drive reports it applies, N m (its estimate from the motor current, as every
    /// servo drive reports it); the wheels' too. The policies do not observe it; the dead-drive
    /// check compares it with what the drive was asked for ([`crate::failsafe::drive`]).
    pub joint_torque_nm: [f32; NUM_JOINTS],
    /// Normal force on each foot, N (0 when in the air).
    pub foot_contact_force_n: [f32; NUM_LEGS],
    /// Normal force on each knee wheel, N.
    pub wheel_contact_force_n: [f32; NUM_LEGS],
    /// Height of the base above the ground at each scan point, m (`base_z - hit_z`), indexed
    /// `[iy][ix]` over the yaw-aligned grid of [`crate::layout::height_scan_point_m`].
    pub height_scan_m: [[f32; HEIGHT_SCAN_NX]; HEIGHT_SCAN_NY],
}

/// Standard gravity, m/s^2 (ISO 80000-3).
pub const STANDARD_GRAVITY_M_S2: f32 = 9.806_65;

/// Upper bound of a [`SensorFrame`]'s wire length in bytes: 267 floats, a u32 and a u64 varint.
pub const MAX_SENSOR_WIRE_LEN: usize = 267 * 4 + 5 + 10;

impl SensorFrame {
    /// The base's horizontal speed in the body frame, m/s.
    pub fn planar_speed_m_s(&self) -> f32 {
        let v = self.base_linear_velocity_m_s;
        libm::sqrtf(v[0] * v[0] + v[1] * v[1])
    }

    /// A frame of the robot at rest, upright on flat ground: the given joint positions, zero
    /// velocities, the accelerometer reading +1 g, and every height-scan point at
    /// [`HEIGHT_SCAN_OFFSET_M`] below the base (so the height observation is zero). For tests, start-up
    /// and simulators.
    pub fn resting(seq: u32, time: Instant, joint_position_rad: [f32; NUM_JOINTS]) -> Self {
        Self {
            seq,
            time,
            imu: Imu {
                angular_velocity_rad_s: [0.0; 3],
                linear_acceleration_m_s2: [0.0, 0.0, STANDARD_GRAVITY_M_S2],
                projected_gravity: [0.0, 0.0, -1.0],
            },
            base_linear_velocity_m_s: [0.0; 3],
            joint_position_rad,
            joint_velocity_rad_s: [0.0; NUM_JOINTS],
            joint_torque_nm: [0.0; NUM_JOINTS],
            foot_contact_force_n: [0.0; NUM_LEGS],
            wheel_contact_force_n: [0.0; NUM_LEGS],
            height_scan_m: [[HEIGHT_SCAN_OFFSET_M; HEIGHT_SCAN_NX]; HEIGHT_SCAN_NY],
        }
    }

    /// Encodes the frame with postcard into `buf`; returns the used prefix.
    pub fn to_wire<'b>(&self, buf: &'b mut [u8]) -> Result<&'b mut [u8], WireError> {
        wire::encode(self, buf)
    }

    /// Decodes a frame from exactly `bytes`. Never panics; the result is not yet validated.
    pub fn from_wire(bytes: &[u8]) -> Result<Self, WireError> {
        wire::decode(bytes)
    }
}
