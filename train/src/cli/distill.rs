//! `train distill`: the mode-conditioned student, from a walking teacher or the walking expert and
//! the wheeled teacher, with DAgger rounds.

use std::path::PathBuf;

use controller::layout::{ActionKind, STUDENT_ACTION_DIM, STUDENT_OBS_DIM};
use controller::policy::PolicyFile;
use sim_core::robot::RobotModel;

use super::policy_files::{initial_student, load_policy_file, parse_kind, policy_of, read_params};
use crate::TrainError;
use crate::algorithms::{
    Dataset, DistillConfig, Distiller, collect_in, collect_walking_expert_labels,
    teacher_env_config,
};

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
    /// Wheeled teacher policy file.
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
    )
    .map_err(TrainError::Usage)?;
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
    let rounds = DaggerRounds {
        rounds: a.dagger_rounds,
        epochs: a.dagger_epochs,
    };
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
    distill(
        model,
        &walking,
        &WheeledLabels {
            teacher: &a.wheeled,
            max_forward_speed_m_s: a.wheeled_max_forward_speed_m_s,
        },
        Collection {
            envs: a.envs,
            steps: a.steps,
            seed: a.seed,
        },
        rounds,
        a.init.as_deref(),
        &a.out,
        cfg.distill,
    )
}

/// How much to collect per mode and round: `envs` environments for `steps` ticks each, seeded from
/// `seed` (plus the round).
#[derive(Clone, Copy, Debug)]
struct Collection {
    envs: usize,
    steps: usize,
    seed: u64,
}

#[derive(Clone, Copy, Debug)]
struct DaggerRounds {
    rounds: usize,
    epochs: usize,
}

/// The controller's policy over a parsed file and its parameters.
/// Who labels the student's walking states.
enum WalkingLabels {
    /// A walking teacher policy file.
    Teacher(PathBuf),
    /// The model-based walking expert.
    Expert {
        /// Its gait settings.
        gait: experts::walking::GaitParams,
        /// The sub-terrains it walks on (none: the training's).
        terrains: Vec<sim_core::terrain::SubTerrain>,
        /// Their parameter ranges.
        terrain_set: sim_core::terrain::TerrainSet,
        /// Extra rows at the hardest levels, if any.
        hard: Option<HardRows>,
    },
}

/// An extra walking collection at a few levels only (`distill --walking-hard-levels`).
struct HardRows {
    /// The levels, `[lo, hi]` (both included).
    levels: [u32; 2],
    /// The sub-terrains (none: the training's).
    terrains: Vec<sim_core::terrain::SubTerrain>,
}

/// Who labels the student's wheeled states, and under which commands.
struct WheeledLabels<'a> {
    /// The wheeled teacher policy file.
    teacher: &'a std::path::Path,
    /// The fastest forward command, m/s (none: the reference's).
    max_forward_speed_m_s: Option<f32>,
}

/// Collects the walking and wheeled rows, fits the student (from `init` if given) with `dagger`
/// rounds, and writes `student.postcard` and the fit's log into `out`. `cfg` is the fit's settings
/// (its epochs and seed already the run's).
#[allow(clippy::too_many_arguments)] // reason: one call, from `cmd_distill`
fn distill(
    model: RobotModel,
    walking: &WalkingLabels,
    wheeled: &WheeledLabels<'_>,
    collection: Collection,
    dagger: DaggerRounds,
    init: Option<&std::path::Path>,
    out: &std::path::Path,
    cfg: DistillConfig,
) -> Result<(), TrainError> {
    let Collection { envs, steps, seed } = collection;
    // The student's file, also the name of the ones exported between DAgger rounds.
    let written = out.join("student.postcard");
    let mut teacher_files = vec![(wheeled.teacher, ActionKind::Wheeled)];
    if let WalkingLabels::Teacher(path) = walking {
        teacher_files.insert(0, (path.as_path(), ActionKind::Walking));
    }
    let loaded = teacher_files
        .iter()
        .map(|(path, _)| load_policy_file(path))
        .collect::<Result<Vec<_>, _>>()?;
    let files = teacher_files
        .iter()
        .zip(&loaded)
        .map(|((path, kind), (bytes, _))| parse_kind(path, bytes, *kind))
        .collect::<Result<Vec<_>, _>>()?;
    let teachers = files
        .iter()
        .zip(&loaded)
        .zip(&teacher_files)
        .map(|((f, (_, p)), (path, _))| policy_of(path, f, p))
        .collect::<Result<Vec<_>, _>>()?;
    let mut data = Dataset::student();
    // The walking collections' environments: all levels, and the hard rows' if asked for.
    let walking_envs = |seed: u64| -> Vec<sim_core::env::EnvConfig> {
        let cfg = sim_core::env::EnvConfig::walking(envs, seed).at_every_level();
        match walking {
            WalkingLabels::Expert {
                terrains,
                terrain_set,
                hard,
                ..
            } => {
                let all = sim_core::env::EnvConfig {
                    terrain_set: *terrain_set,
                    ..cfg.clone().on_terrains(terrains)
                };
                let hard = hard.as_ref().map(|h| sim_core::env::EnvConfig {
                    terrain_set: *terrain_set,
                    ..sim_core::env::EnvConfig::walking(envs, seed ^ 0x4a2d_0000)
                        .on_terrains(&h.terrains)
                        .at_levels(h.levels[0], h.levels[1])
                });
                std::iter::once(all).chain(hard).collect()
            }
            WalkingLabels::Teacher(_) => vec![cfg],
        }
    };
    if let WalkingLabels::Expert { gait, .. } = walking {
        for cfg in walking_envs(seed) {
            let part = collect_walking_expert_labels(model.clone(), cfg, gait, None, steps);
            println!("collected {} samples under the walking expert", part.len());
            data.extend(&part);
        }
    }
    // A teacher's own environments, the wheeled ones perhaps with faster commands.
    let teacher_envs = |kind: ActionKind, seed: u64| {
        let cfg = teacher_env_config(kind, envs, seed);
        match (kind, wheeled.max_forward_speed_m_s) {
            (ActionKind::Wheeled, Some(v)) => cfg.with_max_forward_speed(v),
            _ => cfg,
        }
    };
    for teacher in &teachers {
        let part = collect_in(
            model.clone(),
            teacher,
            None,
            teacher_envs(teacher.kind(), seed),
            steps,
        );
        println!(
            "collected {} samples under the {:?} teacher",
            part.len(),
            teacher.kind()
        );
        data.extend(&part);
    }
    let mut d = Distiller::new(STUDENT_OBS_DIM, STUDENT_ACTION_DIM, cfg);
    if let Some(path) = init {
        d.student = initial_student(path, &d.student.dims())?;
        let all: Vec<usize> = (0..data.len()).collect();
        println!(
            "student starts from {} (loss {:.6} on the new data)",
            path.display(),
            d.loss(&data, &all)
        );
    }
    let print = |round: usize, l: &crate::algorithms::EpochLog| {
        println!(
            "round {round} epoch {:4}  train {:.6}  validation {:.6}",
            l.epoch, l.train_loss, l.validation_loss
        )
    };
    let logs = d.fit_with_rounds(
        &mut data,
        dagger.rounds,
        dagger.epochs,
        |round, student| {
            let bytes = crate::runners::export_mlp(student, ActionKind::Student)
                .map_err(TrainError::policy(&written))?;
            let params = read_params(&written, &bytes)?;
            let file = PolicyFile::parse(&bytes).map_err(TrainError::policy(&written))?;
            let student = policy_of(&written, &file, &params)?;
            let mut rows = Dataset::student();
            if let WalkingLabels::Expert { gait, .. } = walking {
                for cfg in walking_envs(seed + round as u64) {
                    let part = collect_walking_expert_labels(
                        model.clone(),
                        cfg,
                        gait,
                        Some(&student),
                        steps,
                    );
                    println!(
                        "round {round}: {} samples with the student driving, the walking expert \
                         labelling",
                        part.len()
                    );
                    rows.extend(&part);
                }
            }
            for teacher in &teachers {
                let part = collect_in(
                    model.clone(),
                    teacher,
                    Some(&student),
                    teacher_envs(teacher.kind(), seed + round as u64),
                    steps,
                );
                println!(
                    "round {round}: {} samples with the student driving in {:?} mode",
                    part.len(),
                    teacher.kind()
                );
                rows.extend(&part);
            }
            Ok::<_, TrainError>(rows)
        },
        print,
    )?;
    crate::runners::write_fit_log(out, "distill", "Distillation loss (0.5 MSE)", &logs)
        .map_err(TrainError::io(out))?;
    let bytes = crate::runners::export_mlp(&d.student, ActionKind::Student)
        .map_err(TrainError::policy(&written))?;
    std::fs::write(&written, bytes).map_err(TrainError::io(&written))?;
    println!("student {}", written.display());
    Ok(())
}
