//! The simulator's error type.

use std::fmt;

/// Everything that can go wrong setting up or running a simulation.
#[derive(Debug)]
pub enum SimError {
    /// The URDF file could not be read or parsed.
    Urdf(String),
    /// The URDF is readable but does not describe the robot the controller's layout expects.
    RobotModel(String),
    /// A policy file could not be read.
    PolicyIo(std::io::Error),
    /// A policy file was rejected by the controller.
    Policy(controller::policy::PolicyError),
    /// A configuration value is invalid (name and reason).
    Config(String),
    /// Writing outputs failed.
    Io(std::io::Error),
    /// An environment snapshot could not be written, or does not fit the environments it is
    /// restored into.
    Snapshot(String),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Urdf(e) => write!(f, "URDF: {e}"),
            SimError::RobotModel(e) => write!(f, "robot model: {e}"),
            SimError::PolicyIo(e) => write!(f, "reading policy file: {e}"),
            SimError::Policy(e) => write!(f, "policy file rejected: {e}"),
            SimError::Config(e) => write!(f, "configuration: {e}"),
            SimError::Io(e) => write!(f, "writing outputs: {e}"),
            SimError::Snapshot(e) => write!(f, "environment snapshot: {e}"),
        }
    }
}

impl std::error::Error for SimError {}

impl From<controller::policy::PolicyError> for SimError {
    fn from(e: controller::policy::PolicyError) -> Self {
        SimError::Policy(e)
    }
}
