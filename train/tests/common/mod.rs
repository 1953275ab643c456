//! Helpers shared by the train crate's integration tests.

use experts::walking::{GaitParams, WalkingExperts};
use sim_core::env::{EnvConfig, VecEnv};
use sim_core::robot::RobotModel;
use train::algorithms::{Dataset, collect_teacher_rows};

/// The walking expert's rows in the walking teacher's layout (`warm-start --mode walking`'s first
/// collection: the expert drives, with action noise `noise_std`) in the environments of `cfg`.
pub fn walking_expert_rows(
    model: RobotModel,
    cfg: EnvConfig,
    gait: GaitParams,
    noise_std: f32,
    steps: usize,
) -> Dataset {
    let seed = cfg.seed;
    let mut expert = WalkingExperts::with_gait(cfg.num_envs, gait);
    let env = VecEnv::new(model, cfg);
    collect_teacher_rows(env, &mut expert, None, 0.0, noise_std, steps, seed)
}
