//! `train eval`: a policy, the analytic wheeled driver or the walking expert over seeded episodes.

use std::path::PathBuf;

use sim_core::robot::RobotModel;

use super::Mode;
use crate::TrainError;
use crate::policy_files::load_policy_file;

/// `train eval`'s options.
#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// Policy file.
    #[arg(long, required_unless_present_any = ["analytic_wheeled", "walking_expert"])]
    pub policy: Option<PathBuf>,
    /// Evaluate the analytic wheeled driver (four-wheel steering with a slope posture, the warm
    /// start's baseline) instead of a policy file.
    #[arg(long, conflicts_with_all = ["policy", "walking_expert"])]
    pub analytic_wheeled: bool,
    /// Evaluate the model-based walking expert (a trot with forces folded into the targets and
    /// footholds on the terrain; privileged) instead of a policy file.
    #[arg(long, conflicts_with = "policy")]
    pub walking_expert: bool,
    /// Episodes (one environment each).
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    /// Mode for a student policy (teachers use their own).
    #[arg(long, value_enum, default_value = "wheeled")]
    pub mode: Mode,
    /// Seed.
    #[arg(long, default_value_t = 1000)]
    pub seed: u64,
    /// Narrowings for a diagnosis.
    #[command(flatten)]
    pub diagnosis: crate::eval::Diagnosis,
}

/// `train eval`: prints the evaluation report as JSON.
pub fn cmd_eval(model: RobotModel, a: EvalArgs) -> Result<(), TrainError> {
    if a.diagnosis.expert.any() && !a.walking_expert {
        return Err(TrainError::Usage(
            "the --expert-* options need --walking-expert".into(),
        ));
    }
    let episodes = a.episodes.max(1);
    let report = if a.walking_expert {
        crate::eval::evaluate_walking_expert(model, episodes, a.seed, &a.diagnosis)
    } else {
        match (a.policy, a.analytic_wheeled) {
            (Some(path), false) => {
                let (bytes, params) = load_policy_file(&path)?;
                crate::eval::evaluate(
                    model,
                    &bytes,
                    &params,
                    a.mode.locomotion(),
                    episodes,
                    a.seed,
                    &a.diagnosis,
                )
            }
            _ => crate::eval::evaluate_analytic_wheeled(model, episodes, a.seed, &a.diagnosis),
        }
    };
    println!(
        "{}",
        serde_json::to_string_pretty(&report).expect("a report serialises")
    );
    Ok(())
}
