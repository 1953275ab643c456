//! Learning algorithms. Each has `act`, `process_env_step`, `compute_returns` and `update`; the
//! collection rounds that the cloning and the distillation fit are in [`collect_teacher_rows`] and
//! [`collect_student_rows`].

mod collection;
mod distillation;
mod ppo;

pub use collection::{TeacherNetwork, collect_student_rows, collect_teacher_rows};
pub use distillation::{Dataset, DistillConfig, Distiller, EpochLog, teacher_env_config};
pub use ppo::{Ppo, PpoCheckpoint, PpoConfig, UpdateStats};
