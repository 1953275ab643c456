//! Sensor-frame validation: finite, in range, and newer than the previous frame.

use core::fmt;

use super::sensor::SensorFrame;
use crate::layout::{JOINTS, NUM_JOINTS};
use crate::time::{Duration, Instant};

/// A group of fields in a [`SensorFrame`], named in validation errors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Field {
    /// `imu.angular_velocity_rad_s`.
    AngularVelocity,
    /// `imu.linear_acceleration_m_s2`.
    LinearAcceleration,
    /// `imu.projected_gravity`.
    ProjectedGravity,
    /// `base_linear_velocity_m_s`.
    BaseVelocity,
    /// `joint_position_rad`.
    JointPosition,
    /// `joint_velocity_rad_s`.
    JointVelocity,
    /// `joint_torque_nm`.
    JointTorque,
    /// `foot_contact_force_n`.
    FootContactForce,
    /// `wheel_contact_force_n`.
    WheelContactForce,
    /// `height_scan_m`.
    HeightScan,
}

/// Why a sensor frame was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum FrameError {
    /// A NaN or infinity in the field.
    NonFinite(Field),
    /// A finite value outside the sensor's physical range.
    OutOfRange(Field),
    /// The sequence number is not newer than the previous frame's (duplicate or reordered frame).
    SequenceNotAdvancing,
    /// The timestamp is not later than the previous frame's (a frozen or rewound sender clock).
    TimeNotAdvancing,
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FrameError::NonFinite(field) => write!(f, "non-finite value in {field:?}"),
            FrameError::OutOfRange(field) => write!(f, "value out of range in {field:?}"),
            FrameError::SequenceNotAdvancing => f.write_str("sequence number not advancing"),
            FrameError::TimeNotAdvancing => f.write_str("timestamp not advancing"),
        }
    }
}

impl core::error::Error for FrameError {}

/// The sequence number and time of an accepted frame, kept to check the next one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FrameStamp {
    /// Sequence number.
    pub seq: u32,
    /// Sample time.
    pub time: Instant,
}

/// Physical ranges beyond which a reading is a sensor fault, not a state of the robot.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameLimits {
    /// Per-axis gyro range, rad/s. Default 34.9 (a 2000 deg/s MEMS gyro's full scale).
    pub angular_velocity_rad_s: f32,
    /// Per-axis accelerometer range, m/s^2. Default 156.9 (16 g full scale).
    pub linear_acceleration_m_s2: f32,
    /// Allowed deviation of the gravity direction's norm from 1. Default 0.1.
    pub gravity_norm_tolerance: f32,
    /// Per-axis base velocity range, m/s. Default 10 (ten times the fastest command).
    pub base_velocity_m_s: f32,
    /// Joint positions may exceed the hard limits by this much before they are a fault, rad. Default
    /// 0.1 (encoder offset and compliance; beyond that the joint would be mechanically broken).
    pub joint_position_margin_rad: f32,
    /// Joint velocities may exceed the velocity limits by this factor. Default 2.
    pub joint_velocity_factor: f32,
    /// Drive torque readings may exceed the effort limits by this factor. Default 1.5 (a current
    /// loop's overshoot; beyond it the reading is garbage).
    pub joint_torque_factor: f32,
    /// Largest plausible contact force, N. Default 5000 (about five times the loaded robot's weight).
    pub contact_force_n: f32,
    /// Largest plausible |height| reading, m. Default 100 (the ray caster starts 20 m up; values
    /// beyond +-5 m are clipped by the observation anyway, this only rejects garbage).
    pub height_scan_m: f32,
    /// Largest accepted wheel angle magnitude, rad. Default 1e6 (about 160,000 turns; beyond that
    /// f32 loses the resolution a counter needs, so the sender must wrap it).
    pub wheel_angle_rad: f32,
}

impl FrameLimits {
    /// The limits documented on each field.
    pub const DEFAULT: FrameLimits = FrameLimits {
        angular_velocity_rad_s: 34.9,
        linear_acceleration_m_s2: 156.9,
        gravity_norm_tolerance: 0.1,
        base_velocity_m_s: 10.0,
        joint_position_margin_rad: 0.1,
        joint_velocity_factor: 2.0,
        joint_torque_factor: 1.5,
        contact_force_n: 5000.0,
        height_scan_m: 100.0,
        wheel_angle_rad: 1.0e6,
    };
}

impl Default for FrameLimits {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A sensor frame that passed [`ValidFrame::new`]: every value finite and in range, and newer than
/// the previous accepted frame. Only this type reaches the observation builder.
#[derive(Clone, Copy, Debug)]
pub struct ValidFrame<'a> {
    frame: &'a SensorFrame,
    since_previous: Option<Duration>,
}

fn check_all(
    values: &[f32],
    field: Field,
    in_range: impl Fn(usize, f32) -> bool,
) -> Result<(), FrameError> {
    if values.iter().any(|v| !v.is_finite()) {
        return Err(FrameError::NonFinite(field));
    }
    if values.iter().enumerate().any(|(i, &v)| !in_range(i, v)) {
        return Err(FrameError::OutOfRange(field));
    }
    Ok(())
}

fn within(limit: f32) -> impl Fn(usize, f32) -> bool {
    move |_, v| v.abs() <= limit
}

/// `true` if sequence number `seq` is newer than `prev` in serial-number arithmetic (RFC 1982):
/// ahead by 1 to 2^31 - 1, so the counter may wrap.
const fn seq_newer(seq: u32, prev: u32) -> bool {
    let d = seq.wrapping_sub(prev);
    d != 0 && d < (1 << 31)
}

impl<'a> ValidFrame<'a> {
    /// Checks every field of `frame` against `limits`, and its stamp against `previous` (the stamp of
    /// the last accepted frame, `None` after start or reset). Never panics.
    #[expect(
        clippy::indexing_slicing,
        reason = "check_all's index runs over a [f32; NUM_JOINTS], and JOINTS has NUM_JOINTS entries"
    )]
    pub fn new(
        frame: &'a SensorFrame,
        previous: Option<FrameStamp>,
        limits: &FrameLimits,
    ) -> Result<Self, FrameError> {
        let imu = &frame.imu;
        check_all(
            &imu.angular_velocity_rad_s,
            Field::AngularVelocity,
            within(limits.angular_velocity_rad_s),
        )?;
        check_all(
            &imu.linear_acceleration_m_s2,
            Field::LinearAcceleration,
            within(limits.linear_acceleration_m_s2),
        )?;
        check_all(&imu.projected_gravity, Field::ProjectedGravity, |_, _| true)?;
        let g = imu.projected_gravity;
        let norm_sq = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
        let (lo, hi) = (
            1.0 - limits.gravity_norm_tolerance,
            1.0 + limits.gravity_norm_tolerance,
        );
        if !(lo * lo..=hi * hi).contains(&norm_sq) {
            return Err(FrameError::OutOfRange(Field::ProjectedGravity));
        }
        check_all(
            &frame.base_linear_velocity_m_s,
            Field::BaseVelocity,
            within(limits.base_velocity_m_s),
        )?;
        check_all(&frame.joint_position_rad, Field::JointPosition, |i, q| {
            let j = &JOINTS[i];
            if j.is_position() {
                q >= j.lower_rad - limits.joint_position_margin_rad
                    && q <= j.upper_rad + limits.joint_position_margin_rad
            } else {
                q.abs() <= limits.wheel_angle_rad
            }
        })?;
        check_all(&frame.joint_velocity_rad_s, Field::JointVelocity, |i, v| {
            v.abs() <= JOINTS[i].velocity_limit_rad_s * limits.joint_velocity_factor
        })?;
        check_all(&frame.joint_torque_nm, Field::JointTorque, |i, t| {
            t.abs() <= JOINTS[i].effort_limit_nm * limits.joint_torque_factor
        })?;
        let force_ok = |_, f: f32| (0.0..=limits.contact_force_n).contains(&f);
        check_all(
            &frame.foot_contact_force_n,
            Field::FootContactForce,
            force_ok,
        )?;
        check_all(
            &frame.wheel_contact_force_n,
            Field::WheelContactForce,
            force_ok,
        )?;
        check_all(
            frame.height_scan_m.as_flattened(),
            Field::HeightScan,
            within(limits.height_scan_m),
        )?;

        let since_previous = match previous {
            None => None,
            Some(prev) => {
                if !seq_newer(frame.seq, prev.seq) {
                    return Err(FrameError::SequenceNotAdvancing);
                }
                match frame.time.checked_since(prev.time) {
                    Some(dt) if dt > Duration::ZERO => Some(dt),
                    _ => return Err(FrameError::TimeNotAdvancing),
                }
            }
        };
        Ok(Self {
            frame,
            since_previous,
        })
    }

    /// The checked frame.
    pub fn frame(&self) -> &'a SensorFrame {
        self.frame
    }

    /// Time since the previous accepted frame (`None` for the first frame).
    pub fn since_previous(&self) -> Option<Duration> {
        self.since_previous
    }
}

impl SensorFrame {
    /// The frame's sequence number and time.
    pub fn stamp(&self) -> FrameStamp {
        FrameStamp {
            seq: self.seq,
            time: self.time,
        }
    }

    /// Validates the frame with the default limits: see [`ValidFrame::new`].
    pub fn check(&self, previous: Option<FrameStamp>) -> Result<ValidFrame<'_>, FrameError> {
        ValidFrame::new(self, previous, &FrameLimits::DEFAULT)
    }
}

const _: () = assert!(NUM_JOINTS == JOINTS.len());

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serial_numbers_wrap() {
        assert!(seq_newer(1, 0));
        assert!(seq_newer(0, u32::MAX));
        assert!(!seq_newer(5, 5));
        assert!(!seq_newer(4, 5));
        assert!(!seq_newer(5 + (1 << 31), 5));
    }
}
