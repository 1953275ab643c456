//! Runners: the loop between an algorithm and the simulator, with logging and export.

mod distillation;
mod on_policy;
mod warm_start;

pub use distillation::{Distillation, HardRows, WalkingLabels, WheeledLabels, distill};
pub use on_policy::{
    CHECKPOINT_FILE, ENVS_FILE, IterationLog, OnPolicyRunner, ResumeEnvs, export_checkpoint,
    export_mlp, export_teacher, plot_history, write_fit_log,
};
pub use warm_start::{Expert, WarmStart, check_max_forward_speed, warm_start};
