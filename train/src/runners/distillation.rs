//! `train distill`'s runner: the mode-conditioned student (paper section 4.5), its walking rows
//! labelled by a walking teacher or the walking expert and its wheeled rows by the wheeled teacher,
//! fitted with DAgger rounds. The first collection and every DAgger round are one
//! [`Distillation::collect_round`]: the same environments and labellers, in the same order, with the
//! student driving from the first DAgger round on.

use std::path::{Path, PathBuf};

use controller::layout::{ActionKind, STUDENT_ACTION_DIM, STUDENT_OBS_DIM};
use controller::policy::{Policy, PolicyFile};
use experts::Labeller;
use experts::walking::{GaitParams, WalkingExperts};
use sim_core::env::EnvConfig;
use sim_core::robot::RobotModel;
use sim_core::terrain::{SubTerrain, TerrainSet};

use super::on_policy::{export_mlp, write_fit_log};
use crate::TrainError;
use crate::algorithms::{
    Dataset, DistillConfig, Distiller, EpochLog, TeacherNetwork, collect_student_rows,
    teacher_env_config,
};
use crate::policy_files::{initial_student, load_policy_file, parse_kind, policy_of, read_params};

/// Who labels the student's walking states.
#[derive(Clone, Debug, PartialEq)]
pub enum WalkingLabels {
    /// A walking teacher policy file.
    Teacher(PathBuf),
    /// The model-based walking expert.
    Expert {
        /// Its gait settings.
        gait: GaitParams,
        /// The sub-terrains it walks on (none: the training's).
        terrains: Vec<SubTerrain>,
        /// Their parameter ranges.
        terrain_set: TerrainSet,
        /// Extra rows at the hardest levels, if any.
        hard: Option<HardRows>,
    },
}

/// An extra walking collection at a few levels only (`distill --walking-hard-levels`).
#[derive(Clone, Debug, PartialEq)]
pub struct HardRows {
    /// The levels, `[lo, hi]` (both included).
    pub levels: [u32; 2],
    /// The sub-terrains (none: the training's).
    pub terrains: Vec<SubTerrain>,
}

/// Who labels the student's wheeled states, and under which commands.
#[derive(Clone, Debug, PartialEq)]
pub struct WheeledLabels {
    /// The wheeled teacher policy file, or a student's (its wheeled actions label the rows).
    pub teacher: PathBuf,
    /// The fastest forward command, m/s (none: the reference's).
    pub max_forward_speed_m_s: Option<f32>,
}

/// A distillation: who labels, how much is collected, and how the student is fitted.
#[derive(Clone, Debug, PartialEq)]
pub struct Distillation {
    /// The walking rows' labeller.
    pub walking: WalkingLabels,
    /// The wheeled rows' labeller.
    pub wheeled: WheeledLabels,
    /// Environments per collection (each mode, each round).
    pub envs: usize,
    /// Ticks per collection.
    pub steps: usize,
    /// Seed of the first collection; DAgger round `r` collects with `seed + r`.
    pub seed: u64,
    /// DAgger rounds after the first fit.
    pub dagger_rounds: usize,
    /// Most epochs of each DAgger round's fit.
    pub dagger_epochs: usize,
    /// A student policy file to start from (its layer sizes the config's).
    pub init: Option<PathBuf>,
}

/// Who labels the walking rows of a running distillation.
enum WalkingSource<'p> {
    /// The walking expert (made fresh for each collection's environments).
    Expert(GaitParams),
    /// A walking teacher.
    Teacher(Policy<'p>),
}

/// The labellers of a running distillation, the teachers borrowed from their files.
struct Labellers<'p> {
    walking: WalkingSource<'p>,
    wheeled: Policy<'p>,
}

impl Distillation {
    /// The walking collections' environments, seeded from `seed`: all levels, and the hard rows'
    /// if asked for; for a walking teacher, its own training environments.
    fn walking_envs(&self, seed: u64) -> Vec<EnvConfig> {
        match &self.walking {
            WalkingLabels::Expert {
                terrains,
                terrain_set,
                hard,
                ..
            } => {
                let all = EnvConfig {
                    terrain_set: *terrain_set,
                    ..EnvConfig::walking(self.envs, seed)
                        .at_every_level()
                        .on_terrains(terrains)
                };
                let hard = hard.as_ref().map(|h| EnvConfig {
                    terrain_set: *terrain_set,
                    ..EnvConfig::walking(self.envs, seed ^ 0x4a2d_0000)
                        .on_terrains(&h.terrains)
                        .at_levels(h.levels[0], h.levels[1])
                });
                std::iter::once(all).chain(hard).collect()
            }
            WalkingLabels::Teacher(_) => {
                vec![teacher_env_config(ActionKind::Walking, self.envs, seed)]
            }
        }
    }

    /// The wheeled teacher's environments, seeded from `seed`, perhaps with faster commands.
    fn wheeled_envs(&self, seed: u64) -> EnvConfig {
        let cfg = teacher_env_config(ActionKind::Wheeled, self.envs, seed);
        match self.wheeled.max_forward_speed_m_s {
            Some(v) => cfg.with_max_forward_speed(v),
            None => cfg,
        }
    }

    /// One collection round, seeded from `seed`: the walking rows, then the wheeled rows, each
    /// labelled by its mode's labeller, driven by the labellers or by `driver` (the student).
    fn collect_round(
        &self,
        model: &RobotModel,
        labellers: &Labellers<'_>,
        seed: u64,
        driver: Option<&Policy<'_>>,
    ) -> Dataset {
        let walking = self.walking_envs(seed).into_iter().map(|cfg| {
            let labeller: Box<dyn Labeller + '_> = match &labellers.walking {
                WalkingSource::Expert(gait) => {
                    Box::new(WalkingExperts::with_gait(cfg.num_envs, *gait))
                }
                WalkingSource::Teacher(policy) => Box::new(TeacherNetwork::new(policy)),
            };
            (cfg, labeller)
        });
        let wheeled: (EnvConfig, Box<dyn Labeller + '_>) = (
            self.wheeled_envs(seed),
            Box::new(TeacherNetwork::new(&labellers.wheeled)),
        );
        let mut rows = Dataset::student();
        for (cfg, mut labeller) in walking.chain(std::iter::once(wheeled)) {
            let part =
                collect_student_rows(model.clone(), cfg, labeller.as_mut(), driver, self.steps);
            println!(
                "collected {} {:?} samples, {}",
                part.len(),
                labeller.kind(),
                if driver.is_some() {
                    "the student driving"
                } else {
                    "the labeller driving"
                }
            );
            rows.extend(&part);
        }
        rows
    }
}

/// A policy file's bytes and parameters, as read.
type LoadedFile = (Vec<u8>, Vec<f32>);

/// Runs `run`: collects the walking and wheeled rows, fits the student (from `run.init` if given)
/// with `run.dagger_rounds` DAgger rounds, and writes `student.postcard` and the fit's log into
/// `out`. `cfg` is the fit's settings.
pub fn distill(
    model: RobotModel,
    run: &Distillation,
    out: &Path,
    cfg: DistillConfig,
) -> Result<(), TrainError> {
    // The student's file, also the name of the ones exported between DAgger rounds.
    let written = out.join("student.postcard");
    let walking_file = match &run.walking {
        WalkingLabels::Teacher(path) => Some((path, load_policy_file(path)?)),
        WalkingLabels::Expert { .. } => None,
    };
    let wheeled_file: LoadedFile = load_policy_file(&run.wheeled.teacher)?;
    let walking_parsed = walking_file
        .as_ref()
        .map(|(path, (bytes, _))| parse_kind(path, bytes, ActionKind::Walking))
        .transpose()?;
    // The wheeled rows' labeller: the wheeled teacher, or a student whose own wheeled actions then
    // label them (an anchor that keeps a shipped student's rolling while its walking is redone).
    let wheeled_parsed = parse_kind(&run.wheeled.teacher, &wheeled_file.0, ActionKind::Wheeled)
        .or_else(|_| parse_kind(&run.wheeled.teacher, &wheeled_file.0, ActionKind::Student))
        .map_err(|_| {
            TrainError::Mismatch(format!(
                "{} is neither a wheeled teacher nor a student",
                run.wheeled.teacher.display()
            ))
        })?;
    let labellers = Labellers {
        walking: match (&run.walking, &walking_file, &walking_parsed) {
            (WalkingLabels::Expert { gait, .. }, _, _) => WalkingSource::Expert(*gait),
            (_, Some((path, (_, params))), Some(file)) => {
                WalkingSource::Teacher(policy_of(path, file, params)?)
            }
            _ => return Err(TrainError::Usage("no walking labeller".into())),
        },
        wheeled: policy_of(&run.wheeled.teacher, &wheeled_parsed, &wheeled_file.1)?,
    };
    let mut data = run.collect_round(&model, &labellers, run.seed, None);
    let mut d = Distiller::new(STUDENT_OBS_DIM, STUDENT_ACTION_DIM, cfg);
    if let Some(path) = &run.init {
        d.student = initial_student(path, &d.student.dims())?;
        let all: Vec<usize> = (0..data.len()).collect();
        println!(
            "student starts from {} (loss {:.6} on the new data)",
            path.display(),
            d.loss(&data, &all)
        );
    }
    let print = |round: usize, l: &EpochLog| {
        println!(
            "round {round} epoch {:4}  train {:.6}  validation {:.6}",
            l.epoch, l.train_loss, l.validation_loss
        )
    };
    let logs = d.fit_with_rounds(
        &mut data,
        run.dagger_rounds,
        run.dagger_epochs,
        |round, student| {
            let bytes =
                export_mlp(student, ActionKind::Student).map_err(TrainError::policy(&written))?;
            let params = read_params(&written, &bytes)?;
            let file = PolicyFile::parse(&bytes).map_err(TrainError::policy(&written))?;
            let student = policy_of(&written, &file, &params)?;
            println!("round {round}:");
            Ok::<_, TrainError>(run.collect_round(
                &model,
                &labellers,
                run.seed + round as u64,
                Some(&student),
            ))
        },
        print,
    )?;
    write_fit_log(out, "distill", "Distillation loss (0.5 MSE)", &logs)
        .map_err(TrainError::io(out))?;
    let bytes =
        export_mlp(&d.student, ActionKind::Student).map_err(TrainError::policy(&written))?;
    std::fs::write(&written, bytes).map_err(TrainError::io(&written))?;
    println!("student {}", written.display());
    Ok(())
}
