//! A campaign: every fault kind in every activity, a number of trials each, in parallel.

use rayon::prelude::*;

use super::trial::{Activity, FaultKind, TrialOutcome, run_trial};
use sim_core::policy_io::PolicyData;
use sim_core::robot::RobotModel;

/// The trials of a campaign, in (kind, activity, trial) order.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FaultCampaign {
    /// The campaign's seed.
    pub seed: u64,
    /// Trials per kind and activity.
    pub trials_per_cell: u32,
    /// The kinds run, in table order.
    pub kinds: Vec<FaultKind>,
    /// Every trial.
    pub trials: Vec<TrialOutcome>,
}

/// Runs `trials` trials of each of `kinds` in every activity with `policy` (a student: it
/// transforms), in parallel; the results do not depend on the thread count. A trial's seed does
/// not depend on the other kinds run: a subset repeats its rows of the whole table.
pub fn run_campaign(
    model: &RobotModel,
    policy: &PolicyData,
    kinds: &[FaultKind],
    trials: u32,
    seed: u64,
    on_done: &(dyn Fn() + Sync),
) -> FaultCampaign {
    let specs: Vec<(FaultKind, Activity, u32)> = kinds
        .iter()
        .flat_map(|&k| {
            Activity::ALL
                .iter()
                .flat_map(move |&a| (0..trials).map(move |t| (k, a, t)))
        })
        .collect();
    let outcomes = specs
        .par_iter()
        .map(|&(kind, activity, trial)| {
            let out = run_trial(model, policy, kind, activity, trial, seed);
            on_done();
            out
        })
        .collect();
    FaultCampaign {
        seed,
        trials_per_cell: trials,
        kinds: kinds.to_vec(),
        trials: outcomes,
    }
}
