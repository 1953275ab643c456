//! The actuator frame: joint targets and gains for one tick, with the controller's status word
//! ([`crate::status`]).

use super::wire::{self, WireError};
use crate::layout::{NUM_JOINTS, NUM_POSITION_JOINTS, NUM_WHEELS};
use crate::status::Status;

/// One tick of actuator commands. Each joint runs the PD law
/// `tau = kp (q_target - q) + kd (qd_target - qd)`, with `qd_target = 0` for position joints and
/// `q`-terms absent (kp = 0) for wheels.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ActuatorFrame {
    /// Sequence number of the sensor frame this answers.
    pub seq: u32,
    /// Position targets of joints `0..16` (hip, upper1, upper2, lower), rad.
    pub position_target_rad: [f32; NUM_POSITION_JOINTS],
    /// Velocity targets of the wheels (joints `16..20`), rad/s.
    pub wheel_velocity_target_rad_s: [f32; NUM_WHEELS],
    /// Position gain per joint, N m/rad.
    pub kp_nm_rad: [f32; NUM_JOINTS],
    /// Velocity gain per joint, N m s/rad.
    pub kd_nm_s_rad: [f32; NUM_JOINTS],
    /// Status word.
    pub status: Status,
}

/// Upper bound of an [`ActuatorFrame`]'s wire length in bytes.
pub const MAX_ACTUATOR_WIRE_LEN: usize = 61 * 4 + 5 + 12;

impl ActuatorFrame {
    /// Encodes the frame with postcard into `buf`; returns the used prefix.
    pub fn to_wire<'b>(&self, buf: &'b mut [u8]) -> Result<&'b mut [u8], WireError> {
        wire::encode(self, buf)
    }

    /// Decodes a frame from exactly `bytes`. Never panics.
    pub fn from_wire(bytes: &[u8]) -> Result<Self, WireError> {
        wire::decode(bytes)
    }

    /// All 20 targets in joint order: rad for position joints, rad/s for wheels.
    pub fn targets(&self) -> [f32; NUM_JOINTS] {
        let mut out = [0.0; NUM_JOINTS];
        out[..NUM_POSITION_JOINTS].copy_from_slice(&self.position_target_rad);
        out[NUM_POSITION_JOINTS..].copy_from_slice(&self.wheel_velocity_target_rad_s);
        out
    }
}
