//! `cargo run --release -p train -- eval --policy FILE`: the first episode of each of N seeded
//! environments, actions from the *controller's* inference of the policy file (what ships), with
//! noise, passenger randomisation and disturbances on. Reports the figures of the table.

use controller::layout::{ActionKind, LocomotionMode, MAX_ACTION_DIM};
use controller::policy::Policy;
use rayon::prelude::*;
use sim_core::env::{EnvConfig, EpisodeEnd, VecEnv};
use sim_core::robot::RobotModel;

/// Figures over the evaluated episodes.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EvalReport {
    /// Policy kind.
    pub kind: String,
    /// Mode evaluated.
    pub mode: String,
    /// Episodes.
    pub episodes: usize,
    /// Mean episodic reward.
    pub mean_return: f32,
    /// RMS planar tracking error over all steps, m/s.
    pub tracking_rms_m_s: f32,
    /// RMS yaw-rate tracking error, rad/s.
    pub yaw_rate_rms_rad_s: f32,
    /// Fraction of episodes that ended in a fall.
    pub fall_fraction: f32,
    /// Mean episode length, s.
    pub mean_length_s: f32,
    /// The forward command range, m/s (the training range unless narrowed for a diagnosis).
    pub vx_range_m_s: [f32; 2],
    /// The lateral command range, m/s (the training range unless narrowed for a diagnosis).
    pub vy_range_m_s: [f32; 2],
    /// The yaw-rate command clip, rad/s (the training's unless narrowed for a diagnosis).
    pub yaw_rate_max_rad_s: f32,
    /// Passenger masses and disturbances randomised as in training (false: the nominal passenger).
    pub passenger_randomised: bool,
    /// Physics settings (the training's unless the reference's 200 Hz was asked for).
    pub physics: sim_core::world::PhysicsConfig,
    /// Falls and episodes per curriculum level, `[falls, episodes]`, level 0 first.
    pub falls_by_level: Vec<[u32; 2]>,
    /// RMS planar tracking error of the episodes at each curriculum level, m/s, level 0 first.
    pub tracking_rms_by_level_m_s: Vec<f32>,
    /// Falls and episodes per sub-terrain, `(name, [falls, episodes])`.
    pub falls_by_terrain: Vec<(String, [u32; 2])>,
    /// Episodes per way of ending (time-out, then each fall cause), `(cause, episodes)`.
    pub ends_by_cause: Vec<(String, u32)>,
}

/// `[falls, episodes]` of the episodes grouped by `key`, in first-seen order of the keys.
fn falls_by<K: PartialEq>(
    ends: &[EpisodeEnd],
    key: impl Fn(&EpisodeEnd) -> K,
) -> Vec<(K, [u32; 2])> {
    let mut groups: Vec<(K, [u32; 2])> = Vec::new();
    for e in ends {
        let k = key(e);
        let slot = match groups.iter().position(|(g, _)| *g == k) {
            Some(i) => i,
            None => {
                groups.push((k, [0, 0]));
                groups.len() - 1
            }
        };
        groups[slot].1[0] += u32::from(!e.timed_out());
        groups[slot].1[1] += 1;
    }
    groups
}

/// Narrowings of the evaluation's commands and passenger, to find what a policy fails at (every
/// field unset: the training's ranges, which the reported evaluations use).
#[derive(Clone, Debug, Default, PartialEq, clap::Args)]
pub struct Diagnosis {
    /// Forward command range, m/s (a diagnosis; default: the training's 0..1).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"])]
    pub vx_range: Option<Vec<f32>>,
    /// Narrow the lateral command range to +-this, m/s (a diagnosis; default: the training's 1).
    #[arg(long)]
    pub vy_max: Option<f32>,
    /// Clip the heading controller's yaw-rate command to +-this, rad/s (a diagnosis; default: the
    /// training's 1; 0 commands no turning).
    #[arg(long)]
    pub yaw_rate_max: Option<f32>,
    /// The nominal 50 kg passenger, no added base mass and no disturbance forces (a diagnosis).
    #[arg(long)]
    pub nominal_passenger: bool,
    /// The reference's 200 Hz physics (4 steps of 5 ms per tick with 4 solver iterations, about 2.5
    /// times slower) instead of the default's one solver iteration (a diagnosis).
    #[arg(long)]
    pub reference_physics: bool,
    /// One 20 ms physics step per tick (`PhysicsConfig::ONE_STEP_20MS`, cheaper, the default before
    /// `docs/design.md`, "Physics setting") instead of four of 5 ms (a diagnosis).
    #[arg(long, conflicts_with = "reference_physics")]
    pub one_step_20ms: bool,
    /// The walking-only robot (steering and wheel joints fixed, `train ppo --walking-only-model`)
    /// instead of the full one: for checking that training on it is equivalent, never for results.
    #[arg(long)]
    pub walking_only_model: bool,
    /// With `--walking-expert`: its terrain refinements to switch off.
    #[command(flatten)]
    pub expert: crate::expert::ExpertOptions,
    /// Evaluate on these sub-terrains only, episode `i` on the `i % n`-th (a diagnosis; default:
    /// the mode's training sub-terrains), e.g. `--terrains boxes`.
    #[arg(long, value_enum, value_delimiter = ',', num_args = 1..)]
    pub terrains: Vec<sim_core::terrain::SubTerrain>,
    /// Exact sensors, without the reference's noise (a diagnosis; the course scenario's default).
    #[arg(long)]
    pub no_noise: bool,
    /// The sub-terrains' parameter ranges (a diagnosis; default: the training's, `rough`):
    /// `course` is the long course's (stairs to 0.15 m, boxes to 0.10 m, no slopes).
    #[arg(long, value_enum)]
    pub terrain_set: Option<sim_core::terrain::TerrainSetName>,
    /// Draw the episodes' levels from `LO..=HI` only (a diagnosis; default: all ten, 0..=9), e.g.
    /// `--levels 7 9` for the tiles of the long course's hardest rows.
    #[arg(long, num_args = 2, value_names = ["LO", "HI"])]
    pub levels: Option<Vec<u32>>,
    /// End an episode as a fall when the base tilts more than this, rad (a diagnosis; default: the
    /// training's 1.0). The controller's fail-safe latches a safe stop at 0.6 rad, which the
    /// evaluation, running the policy without it, does not otherwise see.
    #[arg(long, value_name = "RAD")]
    pub max_tilt: Option<f32>,
}

impl Diagnosis {
    /// Applies the narrowings to `cfg`.
    pub fn apply(&self, cfg: &mut EnvConfig) {
        if let Some(&[lo, hi]) = self.vx_range.as_deref() {
            cfg.commands.vx_m_s = [lo.min(hi), lo.max(hi)];
        }
        if let Some(v) = self.vy_max {
            cfg.commands.vy_m_s = [-v.abs(), v.abs()];
        }
        if let Some(w) = self.yaw_rate_max {
            cfg.commands.yaw_rate_rad_s = w.abs();
        }
        if self.nominal_passenger {
            cfg.passenger = sim_core::passenger::PassengerConfig::NOMINAL;
        }
        if self.reference_physics {
            cfg.physics = sim_core::world::PhysicsConfig::REFERENCE_200HZ;
        }
        if self.one_step_20ms {
            cfg.physics = sim_core::world::PhysicsConfig::ONE_STEP_20MS;
        }
        cfg.physics.locked_wheel_joints |= self.walking_only_model;
        if self.no_noise {
            cfg.noise = sim_core::sensors::SensorNoise::NONE;
        }
        if let Some(t) = self.max_tilt {
            cfg.max_tilt_rad = t;
        }
        if let Some(set) = self.terrain_set {
            cfg.terrain_set = set.set();
        }
        *cfg = cfg.clone().on_terrains(&self.terrains);
    }
}

/// The evaluation settings for a `kind` policy in `mode`: `episodes` environments seeded from
/// `seed`, each at a curriculum level drawn uniformly from 0..=9 and kept there, with the
/// `diagnosis` narrowings applied.
pub fn eval_config(
    kind: ActionKind,
    mode: LocomotionMode,
    episodes: usize,
    seed: u64,
    diagnosis: &Diagnosis,
) -> EnvConfig {
    let mut cfg = match (kind, mode) {
        (ActionKind::Walking, _) | (ActionKind::Student, LocomotionMode::Walking) => {
            EnvConfig::walking(episodes, seed)
        }
        _ => EnvConfig::wheeled(episodes, seed),
    };
    cfg.kind = kind;
    cfg.mode = match kind {
        ActionKind::Walking => LocomotionMode::Walking,
        ActionKind::Wheeled => LocomotionMode::Wheeled,
        ActionKind::Student => mode,
    };
    diagnosis.apply(&mut cfg);
    match diagnosis.levels.as_deref() {
        Some(&[lo, hi]) => cfg.at_levels(lo.min(hi), lo.max(hi)),
        _ => cfg.at_every_level(),
    }
}

/// Evaluates `policy` (its kind picks the environment; a student is run in `mode`) with
/// [`eval_config`]'s settings.
pub fn evaluate(
    model: RobotModel,
    file_bytes: &[u8],
    params: &[f32],
    mode: LocomotionMode,
    episodes: usize,
    seed: u64,
    diagnosis: &Diagnosis,
) -> EvalReport {
    let policy = sim_core::policy_io::policy_of(file_bytes, params).expect("checked by the caller");
    let cfg = eval_config(policy.kind(), mode, episodes, seed, diagnosis);
    evaluate_actor(model, cfg, |env| {
        let ad = env.action_dim();
        env.observations()
            .par_chunks(env.obs_dim())
            .flat_map_iter(|obs| {
                let mut out = [0.0; MAX_ACTION_DIM];
                policy.infer(obs, &mut out);
                out[..ad].to_vec()
            })
            .collect()
    })
}

/// Evaluates the reference's analytic wheeled driver with its slope posture (thigh lean, hip
/// abduction; `experts::wheeled::analytic_action`): the baseline the wheeled warm start clones.
pub fn evaluate_analytic_wheeled(
    model: RobotModel,
    episodes: usize,
    seed: u64,
    diagnosis: &Diagnosis,
) -> EvalReport {
    let cfg = eval_config(
        ActionKind::Wheeled,
        LocomotionMode::Wheeled,
        episodes,
        seed,
        diagnosis,
    );
    let mut driver = experts::wheeled::AnalyticDriver::new(&model);
    evaluate_actor(model, cfg, |env| experts::Labeller::label(&mut driver, env))
}

/// Evaluates the model-based walking expert (`experts::walking::WalkingExpert`, privileged: it
/// reads each environment's world) in the walking teacher's action space: what the walking
/// teacher is to be cloned from.
pub fn evaluate_walking_expert(
    model: RobotModel,
    episodes: usize,
    seed: u64,
    diagnosis: &Diagnosis,
) -> EvalReport {
    let cfg = eval_config(
        ActionKind::Walking,
        LocomotionMode::Walking,
        episodes,
        seed,
        diagnosis,
    );
    let gait = diagnosis.expert.gait();
    let mut experts = experts::walking::WalkingExperts::with_gait(cfg.num_envs, gait);
    evaluate_actor(model, cfg, move |env| experts.actions(env))
}

/// Runs `act` (all environments' actions from their state) in the environments of `cfg` until each
/// has finished its first episode, and reports those episodes.
pub fn evaluate_actor(
    model: RobotModel,
    cfg: EnvConfig,
    mut act: impl FnMut(&VecEnv) -> Vec<f32>,
) -> EvalReport {
    let kind = cfg.kind;
    let mut env = VecEnv::new(model, cfg);
    let n = env.num_envs();
    let mut first: Vec<Option<EpisodeEnd>> = vec![None; n];
    while first.iter().any(Option::is_none) {
        let actions = act(&env);
        for e in env.step(&actions).episodes {
            first[e.env].get_or_insert(e);
        }
    }
    let ends: Vec<EpisodeEnd> = first.into_iter().flatten().collect();
    let steps: f32 = ends.iter().map(|e| e.steps as f32).sum();
    let weighted = |f: &dyn Fn(&EpisodeEnd) -> f32| step_weighted_rms(&ends, f);
    let levels = ends.iter().map(|e| e.level).max().map_or(0, |l| l + 1);
    EvalReport {
        kind: format!("{kind:?}"),
        mode: format!("{:?}", env.config().mode),
        episodes: ends.len(),
        mean_return: ends.iter().map(|e| e.return_).sum::<f32>() / ends.len() as f32,
        tracking_rms_m_s: weighted(&|e| e.tracking_rms_m_s),
        yaw_rate_rms_rad_s: weighted(&|e| e.yaw_rate_rms_rad_s),
        fall_fraction: ends.iter().filter(|e| !e.timed_out()).count() as f32 / ends.len() as f32,
        mean_length_s: steps / ends.len() as f32 * 0.02,
        vx_range_m_s: env.config().commands.vx_m_s,
        vy_range_m_s: env.config().commands.vy_m_s,
        yaw_rate_max_rad_s: env.config().commands.yaw_rate_rad_s,
        passenger_randomised: env.config().passenger
            != sim_core::passenger::PassengerConfig::NOMINAL,
        physics: env.config().physics,
        falls_by_level: {
            let mut by_level = falls_by(&ends, |e| e.level);
            by_level.sort_by_key(|(level, _)| *level);
            by_level.into_iter().map(|(_, c)| c).collect()
        },
        tracking_rms_by_level_m_s: (0..levels)
            .map(|l| {
                let at: Vec<EpisodeEnd> = ends.iter().filter(|e| e.level == l).copied().collect();
                step_weighted_rms(&at, &|e| e.tracking_rms_m_s)
            })
            .collect(),
        falls_by_terrain: falls_by(&ends, |e| format!("{:?}", e.terrain)),
        ends_by_cause: ends_by_cause(&ends),
    }
}

/// The RMS over every step of `ends` of a per-episode RMS figure `f` (0 for no episodes).
fn step_weighted_rms(ends: &[EpisodeEnd], f: &dyn Fn(&EpisodeEnd) -> f32) -> f32 {
    let steps: f32 = ends.iter().map(|e| e.steps as f32).sum();
    if steps == 0.0 {
        return 0.0;
    }
    (ends
        .iter()
        .map(|e| f(e).powi(2) * e.steps as f32)
        .sum::<f32>()
        / steps)
        .sqrt()
}

/// Episodes per [`EndCause`], in declaration order, causes that never happened left out.
fn ends_by_cause(ends: &[EpisodeEnd]) -> Vec<(String, u32)> {
    let mut by_cause = falls_by(ends, |e| e.cause);
    by_cause.sort_by_key(|(cause, _)| *cause);
    by_cause
        .into_iter()
        .map(|(cause, [_, episodes])| (format!("{cause:?}"), episodes))
        .collect()
}

/// The observations `policy` meets driving `envs` environments for `ticks` ticks in each mode it
/// runs in (a student both, a teacher its own), as `train eval` sets them up (every curriculum
/// level, noise, the passenger randomised; an environment that ends starts again).
pub fn closed_loop_observations(
    model: &RobotModel,
    policy: &Policy<'_>,
    envs: usize,
    ticks: usize,
    seed: u64,
) -> Vec<Vec<f32>> {
    let kind = policy.kind();
    let modes: &[LocomotionMode] = match kind {
        ActionKind::Walking => &[LocomotionMode::Walking],
        ActionKind::Wheeled => &[LocomotionMode::Wheeled],
        ActionKind::Student => &[LocomotionMode::Walking, LocomotionMode::Wheeled],
    };
    let mut observations = Vec::new();
    for &mode in modes {
        let cfg = eval_config(kind, mode, envs, seed, &Diagnosis::default());
        let mut env = VecEnv::new(model.clone(), cfg);
        let (od, ad) = (env.obs_dim(), env.action_dim());
        for _ in 0..ticks {
            let mut actions = Vec::with_capacity(env.num_envs() * ad);
            for obs in env.observations().chunks(od) {
                observations.push(obs.to_vec());
                let mut out = [0.0f32; MAX_ACTION_DIM];
                let _ = policy.infer(obs, &mut out);
                actions.extend_from_slice(&out[..ad]);
            }
            env.step(&actions);
        }
    }
    observations
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_core::env::EndCause;
    use sim_core::terrain::SubTerrain;

    fn end(level: u32, timeout: bool) -> EpisodeEnd {
        EpisodeEnd {
            env: 0,
            steps: 10,
            return_: 0.0,
            terms: [0.0; sim_core::env::NUM_REWARD_TERMS],
            cause: if timeout {
                EndCause::TimeOut
            } else {
                EndCause::Tilted
            },
            level,
            terrain: SubTerrain::PyramidSlope,
            tracking_rms_m_s: 0.0,
            yaw_rate_rms_rad_s: 0.0,
        }
    }

    #[test]
    fn falls_are_counted_per_group() {
        let ends = [end(9, false), end(0, true), end(9, true), end(9, false)];
        assert_eq!(falls_by(&ends, |e| e.level), vec![(9, [2, 3]), (0, [0, 1])]);
        assert_eq!(
            ends_by_cause(&ends),
            vec![("TimeOut".to_string(), 2), ("Tilted".to_string(), 2)]
        );
    }

    #[test]
    fn no_diagnosis_keeps_the_training_ranges_and_each_narrowing_changes_only_its_own() {
        let kind = ActionKind::Walking;
        let walking = LocomotionMode::Walking;
        let reference = eval_config(kind, walking, 4, 7, &Diagnosis::default());
        let training = EnvConfig::walking(4, 7);
        assert_eq!(reference.commands, training.commands);
        assert_eq!(reference.passenger, training.passenger);

        let narrowed = eval_config(
            kind,
            walking,
            4,
            7,
            &Diagnosis {
                vx_range: Some(vec![0.4, 0.2]),
                vy_max: Some(-0.3),
                yaw_rate_max: Some(0.0),
                nominal_passenger: true,
                reference_physics: true,
                one_step_20ms: false,
                expert: Default::default(),
                terrains: vec![],
                no_noise: false,
                walking_only_model: false,
                terrain_set: Some(sim_core::terrain::TerrainSetName::Course),
                levels: None,
                max_tilt: None,
            },
        );
        assert_eq!(narrowed.terrain_set, sim_core::terrain::COURSE_SET);
        assert_eq!(reference.terrain_set, sim_core::terrain::ROUGH_SET);
        assert_eq!(narrowed.commands.vx_m_s, [0.2, 0.4]);
        assert_eq!(narrowed.commands.vy_m_s, [-0.3, 0.3]);
        assert_eq!(narrowed.commands.yaw_rate_rad_s, 0.0);
        assert_eq!(
            narrowed.commands.heading_gain,
            training.commands.heading_gain
        );
        assert_eq!(
            narrowed.passenger,
            sim_core::passenger::PassengerConfig::NOMINAL
        );
        assert_eq!(narrowed.noise, training.noise);
        assert_eq!(reference.physics, training.physics);
        assert_eq!(
            narrowed.physics,
            sim_core::world::PhysicsConfig::REFERENCE_200HZ
        );
        assert!(!reference.physics.locked_wheel_joints);
        let locked = Diagnosis {
            walking_only_model: true,
            ..Diagnosis::default()
        };
        let locked = eval_config(kind, walking, 4, 7, &locked);
        assert!(locked.physics.locked_wheel_joints);
        assert_eq!(locked.physics.dt_s, training.physics.dt_s);
        let boxes_exact = Diagnosis {
            terrains: vec![SubTerrain::Boxes],
            no_noise: true,
            ..Diagnosis::default()
        };
        let boxes_exact = eval_config(kind, walking, 4, 7, &boxes_exact);
        assert_eq!(boxes_exact.curriculum.kinds, vec![SubTerrain::Boxes]);
        assert_eq!(boxes_exact.noise, sim_core::sensors::SensorNoise::NONE);
        assert_eq!(reference.curriculum.kinds, training.curriculum.kinds);
        assert_eq!(reference.curriculum.max_initial_level, 9);
        assert_eq!(reference.curriculum.min_initial_level, 0);
        assert_eq!(reference.max_tilt_rad, training.max_tilt_rad);
        let hardest = Diagnosis {
            levels: Some(vec![9, 7]),
            max_tilt: Some(0.6),
            ..Diagnosis::default()
        };
        let hardest = eval_config(kind, walking, 4, 7, &hardest);
        assert_eq!(
            [
                hardest.curriculum.min_initial_level,
                hardest.curriculum.max_initial_level
            ],
            [7, 9]
        );
        assert!(!hardest.curriculum.enabled);
        assert_eq!(hardest.max_tilt_rad, 0.6);
    }
}
