//! Frames that cross the controller's boundary: [`SensorFrame`] and [`Command`] in, [`ActuatorFrame`]
//! out, their postcard wire forms, and the checks that turn untrusted values into [`ValidFrame`] and
//! [`ValidCommand`].
//!
//! # Contract (after smoltcp's `wire` module)
//! Bytes become values only through `from_wire`, which never panics and returns a [`WireError`] for
//! any malformed input. Values become trusted only through [`SensorFrame::check`] and
//! [`Command::check`]; every function downstream of them takes the checked types, so a non-finite or
//! out-of-range value cannot reach the policy.

mod actuator;
mod command;
mod sensor;
mod validate;
mod wire;

pub use actuator::ActuatorFrame;
pub use actuator::MAX_ACTUATOR_WIRE_LEN;
pub use command::{
    Command, CommandError, MAX_COMMAND_WIRE_LEN, ModeRequest, ValidCommand, VelocityLimits,
};
pub use sensor::{Imu, MAX_SENSOR_WIRE_LEN, STANDARD_GRAVITY_M_S2, SensorFrame};
pub use validate::{Field, FrameError, FrameLimits, FrameStamp, ValidFrame};
pub use wire::WireError;
