//! Learning algorithms. Each has `act`, `process_env_step`, `compute_returns` and `update`.

mod distillation;
mod ppo;
mod warm_start;

pub use distillation::{
    Dataset, DistillConfig, Distiller, EpochLog, collect, collect_in,
    collect_walking_expert_labels, teacher_env_config,
};
pub use ppo::{Ppo, PpoCheckpoint, PpoConfig, UpdateStats};
pub use warm_start::{
    analytic_action, analytic_actions, collect_analytic, collect_analytic_in,
    collect_walking_expert,
};
