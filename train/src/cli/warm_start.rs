//! `train warm-start`: a teacher cloned from a model-based expert, as a PPO run at iteration 0.

use std::path::PathBuf;

use sim_core::robot::RobotModel;

use crate::TrainError;
use crate::algorithms::DistillConfig;

/// `train warm-start`'s options.
#[derive(clap::Args, Debug)]
pub struct WarmStartArgs {
    #[command(flatten)]
    pub warm: crate::runners::WarmStart,
    /// Output folder: the PPO run (checkpoint.postcard, envs.postcard, policy.postcard) and
    /// warm_start_log.csv.
    #[arg(long, default_value = "runs/wheeled-warm-start")]
    pub out: PathBuf,
    /// The config file and overrides.
    #[command(flatten)]
    pub config: super::ConfigArgs,
}

/// `train warm-start`: clones the expert and writes the run, its effective config included.
pub fn cmd_warm_start(model: RobotModel, a: WarmStartArgs) -> Result<(), TrainError> {
    let mut cfg = a.config.load()?;
    a.warm.validate()?;
    // The fit's settings as the warm start runs them: the clone's sizes are the actor's.
    cfg.distill = DistillConfig {
        hidden: cfg.ppo.actor_hidden.clone(),
        max_epochs: a.warm.epochs,
        seed: a.warm.seed,
        ..cfg.distill
    };
    cfg.save_in(&a.out)?;
    crate::runners::warm_start(model, &a.warm, cfg.ppo, cfg.distill, &a.out)?;
    let mode = format!("{:?}", a.warm.mode).to_lowercase();
    println!(
        "{mode} teacher {} (iteration 0); fine-tune: train ppo --mode {mode} --resume \
         --critic-warmup 50 --out {} --envs {} --seed {} --iterations N",
        a.out.join("policy.postcard").display(),
        a.out.display(),
        a.warm.envs,
        a.warm.seed
    );
    Ok(())
}
