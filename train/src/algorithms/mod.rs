//! Learning algorithms. Each has `act`, `process_env_step`, `compute_returns` and `update`.

mod distillation;
mod ppo;

pub use distillation::{Dataset, DistillConfig, Distiller, EpochLog, collect};
pub use ppo::{Ppo, PpoCheckpoint, PpoConfig, UpdateStats};
