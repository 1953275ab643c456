//! `train bench`: the training's throughput figures.

use std::path::PathBuf;

use sim_core::robot::RobotModel;

use crate::TrainError;

/// `train bench`'s options.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Environment counts of the end-to-end walking PPO figures.
    #[arg(long, value_delimiter = ',', default_values_t = [256, 1024])]
    pub envs: Vec<usize>,
    /// PPO iterations per environment count (the first is a warm-up, not counted).
    #[arg(long, default_value_t = 3)]
    pub iterations: usize,
    /// Transitions in the timed update (the reference: 2048 x 24).
    #[arg(long, default_value_t = 49_152)]
    pub update_samples: usize,
    /// Repetitions of the update and distillation figures (medians are printed).
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// Walking PPO run whose checkpoint drives the end-to-end figures.
    #[arg(long, default_value = "train/logs/walking-ws-clock-d0")]
    pub policy_run: PathBuf,
}

/// `train bench`: prints rollout, update and distillation rates.
pub fn cmd_bench(model: RobotModel, a: BenchArgs) -> Result<(), TrainError> {
    if a.envs.contains(&0) || a.update_samples < 24 {
        return Err(TrainError::Usage(
            "--envs must be positive and --update-samples at least 24".into(),
        ));
    }
    let cfg = crate::bench::BenchConfig {
        policy_run: a.policy_run,
        envs: a.envs,
        iterations: a.iterations,
        update_samples: a.update_samples,
        repeats: a.repeats,
    };
    crate::bench::print_bench(model, &cfg);
    Ok(())
}
