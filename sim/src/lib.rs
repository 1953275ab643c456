//! The rapier3d simulator around the `controller`: the wheelchair robot from URDF, the reference
//! terrains and long course, sensors, passenger and disturbances, scenarios, and the vectorised
//! environment that `train` learns in.

pub mod baseline;
pub mod bench;
pub mod closed_loop;
pub mod course_batch;
pub mod env;
pub mod error;
pub mod faults;
pub mod fingerprint;
pub mod golden;
pub mod passenger;
pub mod policy_io;
pub mod posture_policy;
pub mod report;
pub mod robot;
pub mod scenario;
pub mod sensors;
pub mod spawn;
pub mod staircase;
pub mod sway;
pub mod table5;
pub mod terrain;
pub mod walking_expert;
pub mod world;

pub use error::SimError;
