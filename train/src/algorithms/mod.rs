//! Learning algorithms. Each has `act`, `process_env_step`, `compute_returns` and `update`.

mod ppo;

pub use ppo::{Ppo, PpoConfig, UpdateStats};
