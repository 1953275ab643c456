//! `train warm-start`: clones a model-based expert into a fresh teacher, with DAgger rounds: the
//! analytic wheeled driver (`experts::wheeled::AnalyticDriver`) or the walking expert
//! (`experts::walking::WalkingExperts`), each round one [`collect_teacher_rows`]; then writes it as
//! a PPO run at iteration 0 (`checkpoint.postcard` with a fresh critic, `envs.postcard`,
//! `policy.postcard`), so `train ppo --mode <mode> --resume` fine-tunes it.
//!
//! Why: PPO from scratch rarely discovers steering the wheels a quarter turn for a lateral command
//! (the lateral half of the command range), and tracks worse than the analytic driver it can be
//! cloned from (`docs/design.md`, "Cloning data"). The result is still a plain 128-128-128 MLP in the
//! teacher's own action space, so the controller, the policy file and the distillation do not
//! change. PPO can fine-tune it (`train ppo --resume --critic-warmup N`).

use std::path::Path;

use experts::Labeller;
use experts::walking::WalkingExperts;
use experts::wheeled::AnalyticDriver;
use sim_core::env::{EnvConfig, VecEnv};
use sim_core::robot::RobotModel;

use super::on_policy::{OnPolicyRunner, write_fit_log};
use crate::TrainError;
use crate::algorithms::{
    Dataset, DistillConfig, Distiller, EpochLog, Ppo, PpoConfig, collect_teacher_rows,
};
use crate::modules::Mlp;

/// Which expert a warm start clones.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Expert {
    /// The analytic four-wheel steering with the slope posture, into a wheeled teacher.
    Wheeled,
    /// The model-based walking expert (`experts::walking`), into a walking teacher.
    Walking,
}

impl Expert {
    fn collect(
        self,
        model: RobotModel,
        driver: Option<&Mlp>,
        ws: &WarmStart,
        seed: u64,
    ) -> Dataset {
        let cfg = self.env_config(ws, seed).at_every_level();
        let (cfg, mut labeller): (_, Box<dyn Labeller>) = match self {
            Expert::Wheeled => (cfg, Box::new(AnalyticDriver::new(&model))),
            Expert::Walking => (
                cfg.on_terrains(&ws.terrains),
                Box::new(WalkingExperts::with_gait(ws.envs, ws.expert.gait())),
            ),
        };
        let seed = cfg.seed;
        let env = VecEnv::new(model, cfg);
        collect_teacher_rows(
            env,
            labeller.as_mut(),
            driver,
            ws.expert_share,
            ws.noise_std,
            ws.steps,
            seed,
        )
    }

    /// The environments of this expert's mode for `ws`, seeded from `seed`.
    fn env_config(self, ws: &WarmStart, seed: u64) -> EnvConfig {
        let cfg = match self {
            Expert::Wheeled => EnvConfig::wheeled(ws.envs, seed),
            Expert::Walking => EnvConfig::walking(ws.envs, seed),
        };
        match ws.max_forward_speed_m_s {
            Some(v) => cfg.with_max_forward_speed(v),
            None => cfg,
        }
    }
}

/// What the warm start does (also the `train warm-start` options).
#[derive(Clone, Debug, PartialEq, clap::Args)]
pub struct WarmStart {
    /// Environments collecting (and of the PPO run it prepares).
    #[arg(long, default_value_t = 256)]
    pub envs: usize,
    /// Ticks per environment and round (samples per round = envs x steps).
    #[arg(long, default_value_t = 400)]
    pub steps: usize,
    /// Gaussian noise on the driving actions during collection, raw action units.
    #[arg(long, default_value_t = 0.3)]
    pub noise_std: f32,
    /// DAgger rounds after the first fit (the clone drives, the analytic driver labels).
    #[arg(long, default_value_t = 2)]
    pub dagger_rounds: usize,
    /// Most epochs of the first fit; each DAgger round gets a third as many.
    #[arg(long, default_value_t = 300)]
    pub epochs: usize,
    /// Action standard deviation the PPO fine-tune starts from.
    #[arg(long, default_value_t = 0.2)]
    pub action_std: f32,
    /// Seed of collection, fit and the PPO run (resume it with this `--seed`).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The expert to clone (and so the teacher's mode).
    #[arg(long, value_enum, default_value = "wheeled")]
    pub mode: Expert,
    /// Walking only: in the DAgger rounds each driving action is this share of the expert's plus
    /// the rest of the clone's (0: the clone drives alone, which works since the clone observes the
    /// trot clock: `docs/design.md`, "Gait clock").
    #[arg(long, default_value_t = 0.0)]
    pub expert_share: f32,
    /// Walking only: collect on these sub-terrains, environment `i` on the `i % n`-th (repeat one to
    /// weight it: `--terrains pyramid-stairs,inverted-pyramid-stairs,boxes,boxes,random-rough,...`;
    /// default: the six training sub-terrains once each).
    #[arg(long, value_enum, value_delimiter = ',', num_args = 1..)]
    pub terrains: Vec<sim_core::terrain::SubTerrain>,
    /// Walking only: the expert's terrain refinements to switch off.
    #[command(flatten)]
    pub expert: crate::expert::ExpertOptions,
    /// The fastest forward command of the collection and of the PPO run it prepares, m/s (default:
    /// the reference's 1.0). The wheeled teacher is cloned up to the long course's accelerated
    /// wheeled speed, 1.5 (`sim::course::table5::ACCELERATED_SPEED_M_S`).
    #[arg(long = "max-forward-speed", value_name = "M_S")]
    pub max_forward_speed_m_s: Option<f32>,
}

/// Rejects a fastest forward command (`EnvConfig::with_max_forward_speed`) that is not a positive
/// speed, naming the option `flag` that set it.
pub fn check_max_forward_speed(flag: &str, max_m_s: Option<f32>) -> Result<(), TrainError> {
    match max_m_s {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(TrainError::Usage(format!(
            "{flag} must be > 0 m/s, got {v}"
        ))),
        _ => Ok(()),
    }
}

impl WarmStart {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), TrainError> {
        let usage = |why: String| Err(TrainError::Usage(why));
        if self.envs == 0 || self.steps == 0 || self.epochs == 0 {
            return usage("--envs, --steps and --epochs must be positive".into());
        }
        if !(self.noise_std.is_finite() && self.noise_std >= 0.0) {
            return usage(format!("--noise-std must be >= 0, got {}", self.noise_std));
        }
        if !(0.0..=1.0).contains(&self.expert_share) {
            return usage(format!(
                "--expert-share must be in 0..1, got {}",
                self.expert_share
            ));
        }
        check_max_forward_speed("--max-forward-speed", self.max_forward_speed_m_s)?;
        if !self.terrains.is_empty() && self.mode != Expert::Walking {
            return usage("--terrains is for --mode walking".into());
        }
        if self.expert.any() && self.mode != Expert::Walking {
            return usage("the --expert-* options are for --mode walking".into());
        }
        if self.expert_share != 0.0 && self.mode != Expert::Walking {
            return usage("--expert-share is for --mode walking".into());
        }
        if !(self.action_std.is_finite() && self.action_std > 0.0) {
            return usage(format!("--action-std must be > 0, got {}", self.action_std));
        }
        Ok(())
    }
}

/// Clones `ws.mode`'s expert and writes the PPO run into `out`; returns the fit's (round, epoch)
/// log. `ppo` sets the networks (the actor's hidden sizes are the clone's) and the fine-tune;
/// `fit` the supervised training (its `hidden` is ignored).
pub fn warm_start(
    model: RobotModel,
    ws: &WarmStart,
    ppo: PpoConfig,
    fit: DistillConfig,
    out: &Path,
) -> Result<Vec<(usize, EpochLog)>, TrainError> {
    let cfg = ws.mode.env_config(ws, ws.seed);
    let (od, ad) = (cfg.kind.obs_dim(), cfg.kind.action_dim());
    let mut d = Distiller::new(
        od,
        ad,
        DistillConfig {
            hidden: ppo.actor_hidden.clone(),
            max_epochs: ws.epochs,
            seed: ws.seed,
            ..fit
        },
    );
    let print = |round: usize, l: &EpochLog| {
        println!(
            "round {round} epoch {:4}  train {:.6}  validation {:.6}",
            l.epoch, l.train_loss, l.validation_loss
        )
    };
    let mut data = ws.mode.collect(model.clone(), None, ws, ws.seed);
    println!(
        "collected {} samples under the {:?} expert",
        data.len(),
        ws.mode
    );
    let logs = d.fit_with_rounds(
        &mut data,
        ws.dagger_rounds,
        (ws.epochs / 3).max(1),
        |round, clone| {
            let part = ws
                .mode
                .collect(model.clone(), Some(clone), ws, ws.seed + round as u64);
            println!(
                "round {round}: {} samples with the clone driving",
                part.len()
            );
            Ok::<_, TrainError>(part)
        },
        print,
    )?;
    std::fs::create_dir_all(out).map_err(TrainError::io(out))?;
    write_fit_log(
        out,
        "warm_start",
        &format!("Warm start: cloning the {:?} expert (0.5 MSE)", ws.mode),
        &logs,
    )
    .map_err(TrainError::io(out))?;
    let env = VecEnv::new(model, cfg);
    let mut learner = Ppo::new(
        od,
        ad,
        ws.envs,
        PpoConfig {
            seed: ws.seed,
            ..ppo
        },
    );
    learner.actor.mean = d.student;
    learner.set_action_std(ws.action_std);
    let runner = OnPolicyRunner::new(env, learner);
    runner.save_checkpoint(out).map_err(TrainError::io(out))?;
    let policy = out.join("policy.postcard");
    runner.export(&policy).map_err(TrainError::io(&policy))?;
    Ok(logs)
}
