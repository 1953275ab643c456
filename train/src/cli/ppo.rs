//! `train ppo`: a teacher trained with PPO, new or resumed.

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};
use sim_core::env::{EnvConfig, VecEnv};
use sim_core::robot::RobotModel;

use super::Mode;
use crate::TrainError;
use crate::algorithms::{Ppo, PpoConfig};
use crate::config::TrainConfig;
use crate::runners::{CHECKPOINT_FILE, OnPolicyRunner, ResumeEnvs};

/// `train ppo`'s options.
#[derive(clap::Args, Debug)]
pub struct PpoArgs {
    /// Which teacher.
    #[arg(long, value_enum)]
    pub mode: Mode,
    /// Parallel environments.
    #[arg(long, default_value_t = 128)]
    pub envs: usize,
    /// PPO iterations.
    #[arg(long, default_value_t = 300)]
    pub iterations: usize,
    /// Export the policy every this many iterations.
    #[arg(long, default_value_t = 50)]
    pub save_interval: usize,
    /// Seed of environments and learner.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder (log.csv, policy.postcard, checkpoint.postcard); default `runs/train-<mode>-seed<seed>`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the run in `<out>` from its last save (`checkpoint.postcard` and the environments'
    /// `envs.postcard`): with the run's own `--mode`, `--envs` and `--seed` it goes on bit for bit
    /// as if it had never stopped (`--iterations` more). The checkpoint's PPO settings carry on
    /// unless `--config` or `--set` is given, which replace them (the network shapes must match).
    #[arg(long)]
    pub resume: bool,
    /// On resume, start new environments from `--seed` instead of restoring the saved ones (after
    /// a change to the environment, or from a checkpoint saved without them): the learner
    /// continues, on other episodes.
    #[arg(long, requires = "resume")]
    pub fresh_envs: bool,
    /// The first this many of the iterations train only the critic (the actor and its noise stay):
    /// for an actor that did not come from this run's PPO, such as `warm-start`'s clone. Not
    /// recorded in the checkpoint: a run stopped during its warm-up resumes exactly with the
    /// warm-up iterations it had left (stopped at iteration 25 of a 50-iteration warm-up:
    /// `--resume --critic-warmup 25`).
    #[arg(long, default_value_t = 0)]
    pub critic_warmup: usize,
    /// On resume, set every action's standard deviation to this (explore less in a fine-tune).
    #[arg(long, requires = "resume")]
    pub reset_action_std: Option<f32>,
    /// Start a new run whose actor is this teacher policy file's network (of `--mode`'s kind and
    /// the config's actor sizes), with a fresh critic: a fine-tune of a shipped teacher
    /// (`fixtures/policy/walking.postcard`), usually with `--critic-warmup`.
    #[arg(long, conflicts_with = "resume")]
    pub init: Option<PathBuf>,
    /// With `--init`: every action's standard deviation at the start (the warm start's default).
    #[arg(long, requires = "init", default_value_t = 0.2)]
    pub init_action_std: f32,
    /// The config file and overrides.
    #[command(flatten)]
    pub config: super::ConfigArgs,
    /// Walking only: train on the walking-only robot, whose steering and wheel joints are fixed
    /// joints (18 degrees of freedom instead of 26; cheaper physics). Evaluation keeps the full
    /// robot. An exact resume needs the run's own setting.
    #[arg(long)]
    pub walking_only_model: bool,
}

/// `train ppo`: a new run, or the run in `--out` resumed.
pub fn cmd_ppo(model: RobotModel, args: PpoArgs) -> Result<(), TrainError> {
    let PpoArgs {
        mode,
        envs,
        iterations,
        save_interval,
        seed,
        out,
        resume,
        fresh_envs,
        critic_warmup,
        reset_action_std,
        init,
        init_action_std,
        config,
        walking_only_model,
    } = args;
    if walking_only_model && mode != Mode::Walking {
        return Err(TrainError::Usage(
            "--walking-only-model is for --mode walking".into(),
        ));
    }
    let resume = resume.then_some((
        reset_action_std,
        if fresh_envs {
            ResumeEnvs::Fresh
        } else {
            ResumeEnvs::Exact
        },
    ));
    let train_cfg = config.load()?;
    if envs == 0 || iterations == 0 {
        return Err(TrainError::Usage(
            "--envs and --iterations must be positive".into(),
        ));
    }
    let mut cfg = match mode {
        Mode::Walking => EnvConfig::walking(envs, seed),
        Mode::Wheeled => EnvConfig::wheeled(envs, seed),
    };
    cfg.physics.locked_wheel_joints = walking_only_model;
    cfg.rewards = train_cfg.reward_weights(cfg.rewards)?;
    let name = format!("{mode:?}").to_lowercase();
    let out = out.unwrap_or_else(|| PathBuf::from(format!("runs/train-{name}-seed{seed}")));
    let mut runner = match resume {
        Some((reset_std, envs)) => {
            resumed_runner(model, cfg, &out, envs, reset_std, &config, &train_cfg)?
        }
        None => new_runner(
            model,
            cfg,
            seed,
            &train_cfg,
            init.as_deref(),
            init_action_std,
        )?,
    };
    // The settings this run actually uses (a resumed run's come from its checkpoint unless replaced).
    let effective = TrainConfig {
        ppo: runner.ppo.cfg.clone(),
        ..train_cfg
    };
    effective.save_in(&out)?;
    let bar = ProgressBar::new(iterations as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} it {msg}")
            .expect("valid template"),
    );
    bar.set_prefix(format!("ppo {name}"));
    let start = runner.iteration();
    let progress = |it: &crate::runners::IterationLog| {
        bar.set_position((it.iteration - start) as u64);
        bar.set_message(iteration_message(it));
    };
    let result =
        runner.learn_with_critic_warmup(critic_warmup, iterations, save_interval, &out, progress);
    bar.finish();
    let policy = result.map_err(TrainError::io(&out))?;
    println!(
        "policy {} and log {}",
        policy.display(),
        out.join("log.csv").display()
    );
    Ok(())
}

/// An iteration's figures as the progress bar shows them.
fn iteration_message(it: &crate::runners::IterationLog) -> String {
    format!(
        "return {:.2} reward/step {:.4} level {:.2} track {:.2} m/s std {:.2} {:.0} samples/s",
        it.mean_return,
        it.mean_step_reward,
        it.mean_level,
        it.tracking_rms_m_s,
        it.update.action_std,
        it.samples_per_s
    )
}

/// The run in `out` resumed (`envs`: exactly or on fresh environments), its PPO settings replaced
/// by `train_cfg`'s if `config` gave any, its action noise reset to `reset_std` if given.
fn resumed_runner(
    model: RobotModel,
    cfg: EnvConfig,
    out: &std::path::Path,
    envs: ResumeEnvs,
    reset_std: Option<f32>,
    config: &super::ConfigArgs,
    train_cfg: &TrainConfig,
) -> Result<OnPolicyRunner, TrainError> {
    let checkpoint = out.join(CHECKPOINT_FILE);
    let mut r = OnPolicyRunner::resume(model, cfg, out, envs).map_err(|e| {
        let hint = if envs == ResumeEnvs::Exact {
            "\nhint: an exact resume needs the run's own --mode, --envs and --seed; \
             --fresh-envs starts new environments instead"
        } else {
            ""
        };
        TrainError::Mismatch(format!("resuming: {e}{hint}"))
    })?;
    if config.given() {
        r.ppo.reconfigure(train_cfg.ppo.clone()).map_err(|e| {
            TrainError::Mismatch(format!("resuming from {}: {e}", checkpoint.display()))
        })?;
    }
    if let Some(std) = reset_std {
        if !(std.is_finite() && std > 0.0) {
            return Err(TrainError::Usage(format!(
                "--reset-action-std must be positive, got {std}"
            )));
        }
        r.ppo.set_action_std(std);
    }
    Ok(r)
}

/// A new run in the environments of `cfg`, its actor `init`'s network if given (at
/// `init_action_std`).
fn new_runner(
    model: RobotModel,
    cfg: EnvConfig,
    seed: u64,
    train_cfg: &TrainConfig,
    init: Option<&std::path::Path>,
    init_action_std: f32,
) -> Result<OnPolicyRunner, TrainError> {
    let kind = cfg.kind;
    let env = VecEnv::new(model, cfg);
    let mut ppo = Ppo::new(
        env.obs_dim(),
        env.action_dim(),
        env.num_envs(),
        PpoConfig {
            seed,
            ..train_cfg.ppo.clone()
        },
    );
    if let Some(path) = &init {
        if !(init_action_std.is_finite() && init_action_std > 0.0) {
            return Err(TrainError::Usage(format!(
                "--init-action-std must be positive, got {init_action_std}"
            )));
        }
        let dims = ppo.actor.mean.dims();
        ppo.actor.mean = crate::policy_files::network_of(path, kind, &dims)?;
        ppo.set_action_std(init_action_std);
    }
    Ok(OnPolicyRunner::new(env, ppo))
}
