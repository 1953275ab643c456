//! `train bench`: the training's throughput figures.

use std::path::PathBuf;

use controller::layout::ActionKind;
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
    /// Walking teacher policy file whose network drives the end-to-end figures (default: the
    /// shipped one, `fixtures/policy/walking.postcard`; a fresh network where none is shipped).
    #[arg(long)]
    pub policy: Option<PathBuf>,
}

/// `train bench`: prints rollout, update and distillation rates.
pub fn cmd_bench(model: RobotModel, a: BenchArgs) -> Result<(), TrainError> {
    if a.envs.contains(&0) || a.update_samples < 24 {
        return Err(TrainError::Usage(
            "--envs must be positive and --update-samples at least 24".into(),
        ));
    }
    let path = a
        .policy
        .clone()
        .unwrap_or_else(|| sim_core::policy_io::fixture_policy("walking.postcard"));
    let teacher = if a.policy.is_some() || path.exists() {
        let kind = ActionKind::Walking;
        let hidden = crate::algorithms::PpoConfig::default().actor_hidden;
        let dims = [&[kind.obs_dim()][..], &hidden, &[kind.action_dim()][..]].concat();
        let net = crate::policy_files::network_of(&path, ActionKind::Walking, &dims)?;
        Some((net, sim_core::policy_io::shown_path(&path)))
    } else {
        None
    };
    let cfg = crate::bench::BenchConfig {
        teacher,
        envs: a.envs,
        iterations: a.iterations,
        update_samples: a.update_samples,
        repeats: a.repeats,
    };
    crate::bench::print_bench(model, &cfg);
    Ok(())
}
