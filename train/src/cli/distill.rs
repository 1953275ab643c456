//! `train distill`: the mode-conditioned student, from a walking teacher or the walking expert and
//! the wheeled teacher, with DAgger rounds.

use std::path::PathBuf;

use sim_core::robot::RobotModel;

use crate::TrainError;
use crate::algorithms::DistillConfig;
use crate::runners::{Distillation, HardRows, WalkingLabels, WheeledLabels};

/// `train distill`'s options.
#[derive(clap::Args, Debug)]
pub struct DistillArgs {
    /// Walking teacher policy file.
    #[arg(long, required_unless_present = "walking_expert")]
    pub walking: Option<PathBuf>,
    /// Label the walking states with the model-based walking expert (`experts::walking`,
    /// privileged), the source the walking teacher was cloned from, instead of a walking teacher.
    #[arg(long, conflicts_with = "walking")]
    pub walking_expert: bool,
    /// With `--walking-expert`: its terrain refinements to switch off.
    #[command(flatten)]
    pub expert: crate::expert::ExpertOptions,
    /// With `--walking-expert`: collect the walking rows on these sub-terrains, environment `i`
    /// on the `i % n`-th (repeat one to weight it; default: the six training sub-terrains once
    /// each).
    #[arg(long, value_enum, value_delimiter = ',', num_args = 1.., requires = "walking_expert")]
    pub walking_terrains: Vec<sim_core::terrain::SubTerrain>,
    /// With `--walking-expert`: the walking sub-terrains' parameter ranges (`both`: the
    /// training's and the long course's taller stairs in one curriculum).
    #[arg(long, value_enum, default_value = "rough", requires = "walking_expert")]
    pub walking_terrain_set: sim_core::terrain::TerrainSetName,
    /// With `--walking-expert`: also collect as many walking rows again at levels `LO..=HI`
    /// only (on `--walking-hard-terrains`), in the first collection and in every DAgger round:
    /// more of the data where the clone departs from the expert, the long course's tallest
    /// stairs (`--walking-hard-levels 7 9`).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"], requires = "walking_expert")]
    pub walking_hard_levels: Option<Vec<u32>>,
    /// The sub-terrains of `--walking-hard-levels`' rows (default: `--walking-terrains`').
    #[arg(long, value_enum, value_delimiter = ',', num_args = 1.., requires = "walking_hard_levels")]
    pub walking_hard_terrains: Vec<sim_core::terrain::SubTerrain>,
    /// Wheeled teacher policy file, or a student's: its own wheeled actions then label the wheeled
    /// rows (an anchor that keeps a student's rolling while its walking rows are redone).
    #[arg(long)]
    pub wheeled: PathBuf,
    /// The fastest forward command of the wheeled collections, m/s (default: the reference's
    /// 1.0; the shipped student is distilled to the long course's accelerated 1.5, as its
    /// wheeled teacher was cloned: `warm-start --max-forward-speed`).
    #[arg(long = "wheeled-max-forward-speed", value_name = "M_S")]
    pub wheeled_max_forward_speed_m_s: Option<f32>,
    /// Environments per teacher during collection.
    #[arg(long, default_value_t = 128)]
    pub envs: usize,
    /// Ticks per environment during collection (samples per mode = envs x steps).
    #[arg(long, default_value_t = 500)]
    pub steps: usize,
    /// Most epochs.
    #[arg(long, default_value_t = 500)]
    pub epochs: usize,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// DAgger rounds after the first fit: the student drives (teachers label), the rows join the
    /// data set and the student trains on.
    #[arg(long, default_value_t = 0)]
    pub dagger_rounds: usize,
    /// Most epochs of each DAgger round's training.
    #[arg(long, default_value_t = 50)]
    pub dagger_epochs: usize,
    /// Start from this student policy file instead of a random network (its weights; Adam
    /// starts afresh): continue a distillation with new data and more DAgger rounds. Give it a
    /// lower learning rate than a fresh student's (`--set distill.learning_rate=1e-4`): Adam's
    /// first steps move every weight by about one learning rate, and at 3e-4 they took the
    /// shipped student's loss from 0.0015 to 0.007 on new data.
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Output folder (student.postcard, distill_log.csv).
    #[arg(long, default_value = "runs/distill")]
    pub out: PathBuf,
    /// The config file and overrides.
    #[command(flatten)]
    pub config: super::ConfigArgs,
}

/// `train distill`: folds the options into the config, saves it, and distils.
pub fn cmd_distill(model: RobotModel, a: DistillArgs) -> Result<(), TrainError> {
    let mut cfg = a.config.load()?;
    crate::runners::check_max_forward_speed(
        "--wheeled-max-forward-speed",
        a.wheeled_max_forward_speed_m_s,
    )?;
    if a.expert.any() && !a.walking_expert {
        return Err(TrainError::Usage(
            "the --expert-* options need --walking-expert".into(),
        ));
    }
    // The fit's settings as this run uses them, so that the saved config is the run's.
    cfg.distill = DistillConfig {
        max_epochs: a.epochs,
        seed: a.seed,
        ..cfg.distill
    };
    cfg.save_in(&a.out)?;
    let walking = match (a.walking, a.walking_expert) {
        (Some(path), false) => WalkingLabels::Teacher(path),
        _ => WalkingLabels::Expert {
            gait: a.expert.gait(),
            hard: a.walking_hard_levels.as_deref().map(|l| HardRows {
                levels: [l[0].min(l[1]), l[0].max(l[1])],
                terrains: if a.walking_hard_terrains.is_empty() {
                    a.walking_terrains.clone()
                } else {
                    a.walking_hard_terrains
                },
            }),
            terrains: a.walking_terrains,
            terrain_set: a.walking_terrain_set.set(),
        },
    };
    let run = Distillation {
        walking,
        wheeled: WheeledLabels {
            teacher: a.wheeled,
            max_forward_speed_m_s: a.wheeled_max_forward_speed_m_s,
        },
        envs: a.envs,
        steps: a.steps,
        seed: a.seed,
        dagger_rounds: a.dagger_rounds,
        dagger_epochs: a.dagger_epochs,
        init: a.init,
    };
    crate::runners::distill(model, &run, &a.out, cfg.distill)
}
