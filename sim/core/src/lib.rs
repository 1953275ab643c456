//! The tqw simulator's physics and environment (ARCHITECTURE 2): the wheelchair
//! robot read from URDF onto a rapier3d multibody, the reference terrains and the long course's
//! geometry, sensors, passenger and disturbances, the closed loop around the `controller`, and the
//! vectorised environment that `train` learns in. No command line, plotting or analysis: those are
//! the lab's (`sim`).

pub mod closed_loop;
pub mod env;
pub mod error;
pub mod fingerprint;
pub mod fixtures;
pub mod golden_trace;
pub mod passenger;
pub mod policy_io;
pub mod posture_policy;
pub mod render;
pub mod robot;
pub mod scene;
pub mod seat;
pub mod sensors;
pub mod spawn;
pub mod terrain;
pub mod world;

pub use error::SimError;
