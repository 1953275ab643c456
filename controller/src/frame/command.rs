//! The operator's command: velocity, requested mode, stop and reset.

use core::fmt;

use super::wire::{self, WireError};
use crate::bound::within;
use crate::layout::LocomotionMode;

/// What the operator (joystick, planner, course script) asks for this tick.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Command {
    /// Forward velocity in the body frame, m/s.
    pub vx_m_s: f32,
    /// Leftward velocity in the body frame, m/s.
    pub vy_m_s: f32,
    /// Yaw rate about body z, rad/s (positive turns left).
    pub yaw_rate_rad_s: f32,
    /// Locomotion mode the operator wants: one pinned, or [`ModeRequest::Auto`] for the robot's
    /// own choice ([`crate::mode_select`]).
    pub requested_mode: ModeRequest,
    /// Stop request: the velocity command is treated as zero (the reference multiplies the command by
    /// `1 - stop`, REFERENCE 5.6).
    pub stop: bool,
    /// Reset request: forget the previous action, the rate limiter's state and the last frame stamp,
    /// as at start-up.
    pub reset: bool,
}

impl Command {
    /// Stand still in `mode`.
    pub const fn idle(mode: LocomotionMode) -> Self {
        Self {
            vx_m_s: 0.0,
            vy_m_s: 0.0,
            yaw_rate_rad_s: 0.0,
            requested_mode: ModeRequest::pinned(mode),
            stop: false,
            reset: false,
        }
    }

    /// Encodes the command with postcard into `buf`; returns the used prefix.
    pub fn to_wire<'b>(&self, buf: &'b mut [u8]) -> Result<&'b mut [u8], WireError> {
        wire::encode(self, buf)
    }

    /// Decodes a command from exactly `bytes`. Never panics; the result is not yet validated.
    pub fn from_wire(bytes: &[u8]) -> Result<Self, WireError> {
        wire::decode(bytes)
    }

    /// Validates the command against `limits`: see [`ValidCommand`].
    pub fn check(&self, limits: &VelocityLimits) -> Result<ValidCommand, CommandError> {
        let v = [self.vx_m_s, self.vy_m_s, self.yaw_rate_rad_s];
        if v.iter().any(|x| !x.is_finite()) {
            return Err(CommandError::NonFinite);
        }
        let velocity = if self.stop {
            [0.0; 3]
        } else {
            [
                within(self.vx_m_s, -limits.vx_m_s, limits.vx_m_s),
                within(self.vy_m_s, -limits.vy_m_s, limits.vy_m_s),
                within(
                    self.yaw_rate_rad_s,
                    -limits.yaw_rate_rad_s,
                    limits.yaw_rate_rad_s,
                ),
            ]
        };
        Ok(ValidCommand {
            velocity,
            request: self.requested_mode,
            mode: self
                .requested_mode
                .mode()
                .unwrap_or(LocomotionMode::Walking),
            reset: self.reset,
        })
    }
}

/// The mode an operator asks for. On the wire the two pinned modes keep the bytes that
/// [`LocomotionMode`] had there (postcard's variant index: wheeled 0, walking 1), so recorded
/// commands read the same; `Auto` is 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum ModeRequest {
    /// Roll, whatever the ground.
    Wheeled,
    /// Walk, whatever the ground.
    Walking,
    /// Let the robot choose from its height scan ([`crate::mode_select`]).
    Auto,
}

impl ModeRequest {
    /// The request that pins `mode`.
    pub const fn pinned(mode: LocomotionMode) -> Self {
        match mode {
            LocomotionMode::Wheeled => ModeRequest::Wheeled,
            LocomotionMode::Walking => ModeRequest::Walking,
        }
    }

    /// The pinned mode (`None` for [`ModeRequest::Auto`]).
    pub const fn mode(self) -> Option<LocomotionMode> {
        match self {
            ModeRequest::Wheeled => Some(LocomotionMode::Wheeled),
            ModeRequest::Walking => Some(LocomotionMode::Walking),
            ModeRequest::Auto => None,
        }
    }
}

impl From<LocomotionMode> for ModeRequest {
    fn from(mode: LocomotionMode) -> Self {
        Self::pinned(mode)
    }
}

/// Upper bound of a [`Command`]'s wire length in bytes.
pub const MAX_COMMAND_WIRE_LEN: usize = 3 * 4 + 3;

/// The velocity envelope; finite commands outside it are clamped to it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VelocityLimits {
    /// |vx| bound, m/s. Default 2.0: twice the course's 1.0 m/s (REFERENCE 5.6), room for the paper's
    /// "accelerated wheeled mode" (section 6.4), whose speeds are not in the reference.
    pub vx_m_s: f32,
    /// |vy| bound, m/s. Default 1.0 (REFERENCE 5.3 training range).
    pub vy_m_s: f32,
    /// |yaw rate| bound, rad/s. Default 2.0 (REFERENCE 5.6 course controller clip).
    pub yaw_rate_rad_s: f32,
}

impl VelocityLimits {
    /// The defaults documented on each field.
    pub const DEFAULT: VelocityLimits = VelocityLimits {
        vx_m_s: 2.0,
        vy_m_s: 1.0,
        yaw_rate_rad_s: 2.0,
    };
}

impl Default for VelocityLimits {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A command that passed [`Command::check`]: finite, inside the envelope, zero if stop was asked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidCommand {
    velocity: [f32; 3],
    request: ModeRequest,
    mode: LocomotionMode,
    reset: bool,
}

impl ValidCommand {
    /// `(vx m/s, vy m/s, yaw rate rad/s)`, as the policy observes it.
    pub fn velocity(&self) -> [f32; 3] {
        self.velocity
    }
    /// The mode to act in: the pinned one, or for [`ModeRequest::Auto`] the mode selector's
    /// choice once the controller has made it ([`Self::with_mode`]); walking before that (a bare
    /// [`crate::Pipeline`] has no selector).
    pub fn requested_mode(&self) -> LocomotionMode {
        self.mode
    }
    /// What the operator asked for.
    pub fn request(&self) -> ModeRequest {
        self.request
    }
    /// The same command acting in `mode` (the mode selector's choice).
    pub fn with_mode(self, mode: LocomotionMode) -> Self {
        Self { mode, ..self }
    }
    /// Whether a reset was requested.
    pub fn reset(&self) -> bool {
        self.reset
    }
    /// The same command with `velocity` (vx m/s, vy m/s, yaw rate rad/s) instead, for the
    /// controller's own overrides (zero while a mode request is pending or a stop brakes).
    pub fn with_velocity(self, velocity: [f32; 3]) -> Self {
        Self { velocity, ..self }
    }
}

/// Why a command was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CommandError {
    /// A NaN or infinite velocity.
    NonFinite,
}

impl fmt::Display for CommandError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CommandError::NonFinite => f.write_str("non-finite velocity command"),
        }
    }
}

impl core::error::Error for CommandError {}
