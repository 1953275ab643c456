//! `VecEnv`: reset/step over N environments.
//!
//! Shapes: observations are `num_envs x obs_dim` row-major ([`VecEnv::observations`]); actions
//! `num_envs x action_dim`; rewards, dones and time-outs `num_envs`. An environment that ends is reset
//! inside `step`, and its row of observations is then the new episode's first; the observation the
//! episode ended on is kept in [`StepResult::final_observations`] (what a value function bootstraps a
//! time-out from, and what gymnasium's same-step autoreset hands over as `final_obs`).

use controller::Pipeline;
use controller::actuate::as_student_action;
use controller::frame::{ActuatorFrame, Command};
use controller::layout::{
    ActionKind, JOINTS, LocomotionMode, MAX_ACTION_DIM, NUM_JOINTS, NUM_LEGS, NUM_POSITION_JOINTS,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::math::{Pose, Vector};
use rayon::prelude::*;

use super::commands::{CommandConfig, CommandState, HeadingRange};
use super::curriculum::{Curriculum, CurriculumConfig};
use super::rewards::{RewardInputs, RewardTerm, RewardTerms, RewardWeights};
use crate::closed_loop::rpy;
use crate::passenger::{PassengerConfig, PassengerDisturbance};
use crate::robot::RobotModel;
use crate::sensors::{SensorNoise, read_sensors};
use crate::spawn::{place_on_ground, posture};
use crate::terrain::{ROUGH_SET, SubTerrain, Terrain, TerrainSet, Tile};
use crate::world::{PhysicsConfig, SimWorld};

/// Everything that defines a training environment. Defaults follow the reference (REFERENCE 4-6).
#[derive(Clone, Debug)]
pub struct EnvConfig {
    /// The acting policy's kind (its observation and action layout).
    pub kind: ActionKind,
    /// Mode of every environment (the teachers' own; for the student, the mode it is told).
    pub mode: LocomotionMode,
    /// Number of environments.
    pub num_envs: usize,
    /// Seed; environment `i` draws from its own stream derived from `(seed, i)`.
    pub seed: u64,
    /// Episode length, s (REFERENCE 5.1: 20).
    pub episode_s: f32,
    /// Sensor noise (REFERENCE 2.1; on in training).
    pub noise: SensorNoise,
    /// Passenger randomisation (REFERENCE 6).
    pub passenger: PassengerConfig,
    /// Physics settings.
    pub physics: PhysicsConfig,
    /// Command sampling (REFERENCE 5.3).
    pub commands: CommandConfig,
    /// Terrain curriculum (REFERENCE 5.4).
    pub curriculum: CurriculumConfig,
    /// Parameter ranges of the sub-terrains (REFERENCE 5.5).
    pub terrain_set: TerrainSet,
    /// Reward weights (REFERENCE 4).
    pub rewards: RewardWeights,
    /// A second pipeline that only observes beside the acting one, for distillation data:
    /// `Some(Student)` under a teacher gives the student's observations (mode one-hot included) with
    /// the teacher's applied action as their last action; `Some(Walking)` or `Some(Wheeled)` under
    /// the student gives that teacher's observations, whose last action the trainer sets with
    /// [`VecEnv::set_shadow_last_actions`] (DAgger: the student drives, the teacher labels).
    pub shadow: Option<ActionKind>,
    /// Largest base tilt before termination, rad.
    pub max_tilt_rad: f32,
}

impl EnvConfig {
    /// The walking teacher's environment: six sub-terrains with the curriculum.
    pub fn walking(num_envs: usize, seed: u64) -> Self {
        Self {
            kind: ActionKind::Walking,
            mode: LocomotionMode::Walking,
            num_envs,
            seed,
            episode_s: 20.0,
            noise: SensorNoise::REFERENCE,
            passenger: PassengerConfig::REFERENCE,
            physics: PhysicsConfig::default(),
            commands: CommandConfig::REFERENCE,
            curriculum: CurriculumConfig::walking(),
            terrain_set: ROUGH_SET,
            rewards: RewardWeights::WALKING,
            shadow: None,
            max_tilt_rad: 1.0,
        }
    }

    /// The same environments at fixed levels spread evenly over all of them, `(level + U(0, 1)) /
    /// levels` each, instead of a curriculum that starts at levels 0-5 and moves only as episodes end:
    /// what an evaluation measures on, and what a collection of cloning data must cover (an 8 s
    /// collection ends no episode, so under the curriculum it never reaches levels 6-9).
    pub fn at_every_level(mut self) -> Self {
        self.curriculum.enabled = false;
        self.curriculum.max_initial_level = self.curriculum.levels - 1;
        self
    }

    /// The same environments at fixed levels drawn from `lo..=hi` only (clamped to the levels that
    /// exist), as [`Self::at_every_level`] spreads them over all: to measure, or to collect cloning
    /// data, where the hardest tiles are.
    pub fn at_levels(mut self, lo: u32, hi: u32) -> Self {
        self = self.at_every_level();
        let top = self.curriculum.levels - 1;
        self.curriculum.max_initial_level = hi.min(top);
        self.curriculum.min_initial_level = lo.min(hi).min(top);
        self
    }

    /// The same environments with forward speed commands up to `max_m_s` (m/s) instead of the
    /// reference's 1.0: for a teacher that must follow the long course's accelerated wheeled runs
    /// (`docs/design.md`, "The long course").
    pub fn with_max_forward_speed(mut self, max_m_s: f32) -> Self {
        self.commands.vx_m_s[1] = max_m_s;
        self
    }

    /// The same environments on `kinds` only, environment `i` on the `i % n`-th (repeat one to
    /// weight it); an empty `kinds` keeps the mode's own.
    pub fn on_terrains(mut self, kinds: &[SubTerrain]) -> Self {
        if !kinds.is_empty() {
            self.curriculum.kinds = kinds.to_vec();
        }
        self
    }

    /// The wheeled teacher's environment: the two pyramid slopes with the curriculum.
    pub fn wheeled(num_envs: usize, seed: u64) -> Self {
        Self {
            kind: ActionKind::Wheeled,
            mode: LocomotionMode::Wheeled,
            curriculum: CurriculumConfig::wheeled(),
            rewards: RewardWeights::WHEELED,
            ..Self::walking(num_envs, seed)
        }
    }
}

/// Why an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
pub enum EndCause {
    /// The episode ran its full length (a truncation, not a fall).
    TimeOut,
    /// A body part other than feet and wheels pushed on the ground with more than 1 N (REFERENCE 5.2).
    BodyContact,
    /// The base tilted beyond [`EnvConfig::max_tilt_rad`].
    Tilted,
    /// The physics state left the finite numbers.
    NonFinite,
    /// The controller rejected the sensor frame (for example a joint read beyond its range), so the
    /// policy could not be stepped: on the robot this is a hold and then a safe stop.
    FrameRejected,
}

/// How an episode ended, with its statistics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeEnd {
    /// Environment index.
    pub env: usize,
    /// Steps in the episode.
    pub steps: u32,
    /// Sum of rewards.
    pub return_: f32,
    /// Sum of each weighted term, [`super::REWARD_TERMS`] order.
    pub terms: [f32; super::NUM_REWARD_TERMS],
    /// Why it ended.
    pub cause: EndCause,
    /// Curriculum level the episode ran at.
    pub level: u32,
    /// Sub-terrain.
    pub terrain: SubTerrain,
    /// RMS planar velocity tracking error, m/s.
    pub tracking_rms_m_s: f32,
    /// RMS yaw-rate tracking error, rad/s.
    pub yaw_rate_rms_rad_s: f32,
}

impl EpisodeEnd {
    /// Whether the episode ran its full length (a truncation) rather than ending in a fall.
    pub fn timed_out(&self) -> bool {
        self.cause == EndCause::TimeOut
    }
}

/// What one step returned.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepResult {
    /// Reward per environment.
    pub rewards: Vec<f32>,
    /// Episode ended (terminated or timed out) per environment.
    pub dones: Vec<bool>,
    /// Episode timed out per environment (bootstrap these).
    pub timeouts: Vec<bool>,
    /// Episodes that ended this step.
    pub episodes: Vec<EpisodeEnd>,
    /// The observation each ended episode ended on, `episodes.len() x obs_dim`: row `k` belongs to
    /// `episodes[k]`. Its sensor noise comes from a stream of its own, so keeping it changes no
    /// other draw. Where the last frame was rejected, the row is the episode's last accepted
    /// observation.
    pub final_observations: Vec<f32>,
}

impl StepResult {
    /// Per environment: the episode ended in a terminal state (a fall or a rejected frame), not by
    /// its time limit; gymnasium's `terminated`, where [`Self::timeouts`] is its `truncated`.
    pub fn terminated(&self) -> Vec<bool> {
        self.dones
            .iter()
            .zip(&self.timeouts)
            .map(|(&done, &timeout)| done && !timeout)
            .collect()
    }
}

/// One environment's whole state (a [`VecEnv::snapshot`] holds one per environment).
#[derive(serde::Serialize, serde::Deserialize)]
pub(super) struct Env {
    pub(super) index: usize,
    world: SimWorld,
    pipeline: Pipeline,
    shadow: Option<Pipeline>,
    rng: ChaCha8Rng,
    passenger: PassengerDisturbance,
    curriculum: Curriculum,
    terrain: SubTerrain,
    command: CommandState,
    cmd: [f32; 3],
    seq: u32,
    steps: u32,
    prev_qd: [f32; NUM_JOINTS],
    prev_raw: [f32; MAX_ACTION_DIM],
    air_time_s: [f32; NUM_LEGS],
    episode_return: f32,
    episode_terms: [f32; super::NUM_REWARD_TERMS],
    track_sq: [f32; 2],
    obs: Vec<f32>,
    shadow_obs: Vec<f32>,
    origin: [f32; 2],
}

fn env_rng(seed: u64, index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64 + 1);
    rng
}

impl Env {
    fn new(model: &RobotModel, cfg: &EnvConfig, index: usize) -> Self {
        let mut rng = env_rng(cfg.seed, index);
        let curriculum = Curriculum::initial(&cfg.curriculum, &mut rng);
        let terrain = cfg.curriculum.kinds[index % cfg.curriculum.kinds.len()];
        let mut env = Self {
            index,
            world: SimWorld::new(
                model,
                Terrain::flat(),
                Pose::IDENTITY,
                &posture(cfg.mode),
                Default::default(),
                cfg.physics,
            ),
            pipeline: Pipeline::new(cfg.kind),
            shadow: cfg.shadow.map(Pipeline::new),
            rng,
            passenger: PassengerDisturbance::new(cfg.passenger),
            curriculum,
            terrain,
            command: CommandState::sample(
                &cfg.commands,
                0.0,
                HeadingRange::Any,
                &mut ChaCha8Rng::seed_from_u64(0),
            ),
            cmd: [0.0; 3],
            seq: 0,
            steps: 0,
            prev_qd: [0.0; NUM_JOINTS],
            prev_raw: [0.0; MAX_ACTION_DIM],
            air_time_s: [0.0; NUM_LEGS],
            episode_return: 0.0,
            episode_terms: [0.0; super::NUM_REWARD_TERMS],
            track_sq: [0.0; 2],
            obs: Vec::new(),
            shadow_obs: Vec::new(),
            origin: [0.0; 2],
        };
        env.reset(model, cfg);
        env
    }

    /// The headings this environment's tile allows: along the flight on a staircase, any elsewhere.
    fn headings(&self) -> HeadingRange {
        match self.terrain {
            SubTerrain::Staircase | SubTerrain::SunkenStaircase => HeadingRange::STAIRCASE,
            _ => HeadingRange::Any,
        }
    }

    /// A new episode: a fresh world with this level's tile, the passenger, the posture, the command.
    fn reset(&mut self, model: &RobotModel, cfg: &EnvConfig) {
        let difficulty = self.curriculum.difficulty(&cfg.curriculum, &mut self.rng);
        let tile = Tile::generate(
            self.terrain,
            difficulty,
            [0.0, 0.0],
            &cfg.terrain_set,
            &mut self.rng,
        );
        let masses = cfg.passenger.draw_masses(&mut self.rng);
        let q = posture(cfg.mode);
        self.world = SimWorld::new(
            model,
            Terrain::single(tile),
            Pose::IDENTITY,
            &q,
            masses,
            cfg.physics,
        );
        // REFERENCE 6 reset_base: x, y U(+-0.5 m), yaw U(+-pi), velocities 0.
        let (x, y) = (
            self.rng.random_range(-0.5..0.5),
            self.rng.random_range(-0.5..0.5),
        );
        let headings = self.headings();
        let x = if headings == HeadingRange::Any {
            x
        } else {
            0.2 * x
        };
        let yaw = headings.heading_rad(
            self.rng
                .random_range(-core::f32::consts::PI..core::f32::consts::PI),
        );
        place_on_ground(&mut self.world, x, y, yaw, &q);
        self.origin = [0.0, 0.0];
        self.pipeline.reset();
        if let Some(s) = self.shadow.as_mut() {
            s.reset();
        }
        self.passenger = PassengerDisturbance::new(cfg.passenger);
        self.command = CommandState::sample(&cfg.commands, 0.0, headings, &mut self.rng);
        self.steps = 0;
        self.prev_qd = [0.0; NUM_JOINTS];
        self.prev_raw = [0.0; MAX_ACTION_DIM];
        self.air_time_s = [0.0; NUM_LEGS];
        self.episode_return = 0.0;
        self.episode_terms = [0.0; super::NUM_REWARD_TERMS];
        self.track_sq = [0.0; 2];
        // The first observation; a state so broken that its frame is rejected cannot occur at rest.
        let _ = self.observe(cfg);
    }

    /// Senses and builds the observation(s); `false` if the frame was rejected.
    fn observe(&mut self, cfg: &EnvConfig) -> bool {
        let yaw = rpy(self.world.base_pose().rotation)[2];
        let headings = self.headings();
        self.cmd = self.command.update(
            &cfg.commands,
            headings,
            self.world.time_s(),
            yaw,
            &mut self.rng,
        );
        let frame = read_sensors(&self.world, self.seq, &cfg.noise, &mut self.rng);
        self.seq = self.seq.wrapping_add(1);
        let command = Command {
            vx_m_s: self.cmd[0],
            vy_m_s: self.cmd[1],
            yaw_rate_rad_s: self.cmd[2],
            ..Command::idle(cfg.mode)
        };
        let ok = match self.pipeline.observe(&frame, &command) {
            Ok(obs) => {
                self.obs.clear();
                self.obs.extend_from_slice(obs.as_slice());
                true
            }
            Err(_) => false,
        };
        if let Some(s) = self.shadow.as_mut()
            && let Ok(obs) = s.observe(&frame, &command)
        {
            self.shadow_obs.clear();
            self.shadow_obs.extend_from_slice(obs.as_slice());
        }
        ok
    }

    fn step(&mut self, model: &RobotModel, cfg: &EnvConfig, action: &[f32]) -> StepOutcome {
        let (out, applied) = self.actuate(cfg, action);
        // Terminations (REFERENCE 5.2), ahead of the reward, whose `termination` term reads them.
        let fall = fall_cause(&self.world, cfg.max_tilt_rad);
        let fell = fall.is_some();
        let dt = cfg.physics.dt_s * cfg.physics.substeps as f32;
        let mut reward = self.reward(cfg, &out, applied, fell, dt);

        // The next observation, after the reward: it moves the command on (heading control,
        // resampling), and the reward tracks the command the action was chosen under.
        let timeout = !fell && self.steps as f32 * dt >= cfg.episode_s;
        let rejected = !fell && !timeout && !self.observe(cfg);
        if rejected {
            // A rejected frame ends the episode as a fall does (`termination`).
            let price = cfg.rewards.termination * dt;
            self.episode_terms[RewardTerm::Termination as usize] += price;
            reward += price;
        }
        self.episode_return += reward;
        let done = fell || timeout || rejected;
        let end = done.then(|| self.episode_end(fall, timeout));
        if done {
            self.finish_episode(cfg, rejected);
        }
        let final_obs = done.then(|| self.obs.clone());
        if done {
            self.reset(model, cfg);
        }
        StepOutcome {
            reward,
            done,
            timeout,
            end,
            final_obs,
        }
    }

    /// Runs `action` through the pipeline and the world for one tick (the passenger's disturbance
    /// drawn first); returns the actuator frame and the action the pipeline applied.
    fn actuate(
        &mut self,
        cfg: &EnvConfig,
        action: &[f32],
    ) -> (ActuatorFrame, [f32; MAX_ACTION_DIM]) {
        let mut raw = [0.0; MAX_ACTION_DIM];
        for (r, a) in raw.iter_mut().zip(action) {
            *r = *a;
        }
        let out = self.pipeline.act(&raw);
        let applied = *self.pipeline.last_action();
        if cfg.shadow == Some(ActionKind::Student)
            && let Some(s) = self.shadow.as_mut()
        {
            s.set_last_action(as_student_action(cfg.kind, cfg.mode, &applied));
        }
        let rotation = self.world.base_pose().rotation;
        self.world.disturbance =
            self.passenger
                .update(self.world.time_s(), rotation, &mut self.rng);
        self.world.set_command(out);
        self.world.step_tick();
        self.steps += 1;
        (out, applied)
    }

    /// The tick's reward (REFERENCE 4, in the body frame) after `out` applied `applied`; keeps the
    /// feet's air times, the tracking sums and the episode's terms.
    fn reward(
        &mut self,
        cfg: &EnvConfig,
        out: &ActuatorFrame,
        applied: [f32; MAX_ACTION_DIM],
        fell: bool,
        dt: f32,
    ) -> f32 {
        let pose = self.world.base_pose();
        let inv = pose.rotation.inverse();
        let v = inv * self.world.base_velocity();
        let w = inv * self.world.base_angular_velocity();
        let (q, qd) = self.world.joint_state();
        let torques = pd_torques_nm(out, &q, &qd);
        let acc: [f32; NUM_JOINTS] = core::array::from_fn(|i| (qd[i] - self.prev_qd[i]) / dt);
        self.prev_qd = qd;
        let contacts = *self.world.contacts();
        let mut air = 0.0;
        let moving = (self.cmd[0].powi(2) + self.cmd[1].powi(2)).sqrt() > 0.1;
        for l in 0..NUM_LEGS {
            if contacts.feet_n[l] > 1.0 {
                if self.air_time_s[l] > 0.0 {
                    air += self.air_time_s[l] - 0.5; // first contact after a swing
                }
                self.air_time_s[l] = 0.0;
            } else {
                self.air_time_s[l] += dt;
            }
        }
        let track_err = (self.cmd[0] - v.x).powi(2) + (self.cmd[1] - v.y).powi(2);
        let yaw_err = (self.cmd[2] - w.z).powi(2);
        self.track_sq[0] += track_err;
        self.track_sq[1] += yaw_err;
        let terms = RewardTerms::compute(&RewardInputs {
            lin_vel_error_sq: track_err,
            yaw_rate_error_sq: yaw_err,
            lin_vel_m_s: v.to_array(),
            ang_vel_rad_s: w.to_array(),
            torques_nm: &torques,
            joint_acc_rad_s2: &acc,
            action: &applied,
            previous_action: &self.prev_raw,
            air_time_s: air,
            commanded_motion: moving,
            thigh_contact: contacts.thigh_max_n > 1.0,
            fell,
        });
        self.prev_raw = applied;
        for (sum, share) in self
            .episode_terms
            .iter_mut()
            .zip(terms.weighted(&cfg.rewards, dt))
        {
            *sum += share;
        }
        terms.total(&cfg.rewards, dt)
    }

    /// The record of the episode that ends now (`fall`'s cause, or a time-out, or a rejected frame).
    fn episode_end(&self, fall: Option<EndCause>, timeout: bool) -> EpisodeEnd {
        let cause = match fall {
            Some(c) => c,
            None if timeout => EndCause::TimeOut,
            None => EndCause::FrameRejected,
        };
        EpisodeEnd {
            env: self.index,
            steps: self.steps,
            return_: self.episode_return,
            terms: self.episode_terms,
            cause,
            level: self.curriculum.level,
            terrain: self.terrain,
            tracking_rms_m_s: (self.track_sq[0] / self.steps as f32).sqrt(),
            yaw_rate_rms_rad_s: (self.track_sq[1] / self.steps as f32).sqrt(),
        }
    }

    /// An episode ends: the curriculum moves by how far it went, and (unless its last frame was
    /// rejected) the final observation is taken.
    fn finish_episode(&mut self, cfg: &EnvConfig, rejected: bool) {
        let p = self.world.base_pose().translation;
        let distance = ((p.x - self.origin[0]).powi(2) + (p.y - self.origin[1]).powi(2)).sqrt();
        let speed = (self.cmd[0].powi(2) + self.cmd[1].powi(2)).sqrt();
        self.curriculum.update(
            &cfg.curriculum,
            distance,
            speed,
            cfg.episode_s,
            &mut self.rng,
        );
        if !rejected {
            self.observe_final(cfg);
        }
    }

    /// The observation of the state an episode ended in, into `self.obs`, without touching any state
    /// the episode after it depends on: the sensor noise is drawn from a stream of its own, the frame
    /// counter is put back, and [`Self::reset`] replaces the command and the pipelines. A frame the
    /// pipeline rejects leaves the last accepted observation.
    fn observe_final(&mut self, cfg: &EnvConfig) {
        let mut side = self.rng.clone();
        side.set_stream(FINAL_OBSERVATION_STREAM | self.index as u64);
        let main = core::mem::replace(&mut self.rng, side);
        let (seq, cmd) = (self.seq, self.cmd);
        let _ = self.observe(cfg);
        self.rng = main;
        (self.seq, self.cmd) = (seq, cmd);
    }
}

/// The high bit marks the random stream of the final observations, apart from every environment's own
/// (`index + 1`, [`env_rng`]).
const FINAL_OBSERVATION_STREAM: u64 = 1 << 63;

/// The PD torque each joint's drive applies to reach the output's targets from `q` / `qd`, clipped
/// to its effort limit, N m (what the torque penalty prices).
fn pd_torques_nm(
    out: &controller::frame::ActuatorFrame,
    q: &[f32; NUM_JOINTS],
    qd: &[f32; NUM_JOINTS],
) -> [f32; NUM_JOINTS] {
    let targets = out.targets();
    core::array::from_fn(|i| {
        let tau = if i < NUM_POSITION_JOINTS {
            out.kp_nm_rad[i] * (targets[i] - q[i]) - out.kd_nm_s_rad[i] * qd[i]
        } else {
            out.kd_nm_s_rad[i] * (targets[i] - qd[i])
        };
        tau.clamp(-JOINTS[i].effort_limit_nm, JOINTS[i].effort_limit_nm)
    })
}

/// Whether and how the robot fell (REFERENCE 5.2): a non-finite state, a body part other than
/// feet and wheels pushing with more than 1 N, or a tilt beyond `max_tilt_rad`.
fn fall_cause(world: &SimWorld, max_tilt_rad: f32) -> Option<EndCause> {
    let up = world.base_pose().rotation * Vector::Z;
    if !world.is_finite() {
        Some(EndCause::NonFinite)
    } else if world.contacts().body_max_n > 1.0 {
        Some(EndCause::BodyContact)
    } else if up.z < max_tilt_rad.cos() {
        Some(EndCause::Tilted)
    } else {
        None
    }
}

/// What one environment's step gave.
struct StepOutcome {
    /// The step's reward.
    reward: f32,
    /// Whether the episode ended (and the environment was reset).
    done: bool,
    /// Whether it ended by running its full length (bootstrap it).
    timeout: bool,
    /// The episode's statistics, when it ended.
    end: Option<EpisodeEnd>,
    /// The observation it ended on, when it ended.
    final_obs: Option<Vec<f32>>,
}

/// N environments.
pub struct VecEnv {
    pub(super) model: RobotModel,
    pub(super) cfg: EnvConfig,
    pub(super) envs: Vec<Env>,
    obs: Vec<f32>,
    shadow_obs: Vec<f32>,
}

impl VecEnv {
    /// Builds and resets every environment.
    pub fn new(model: RobotModel, cfg: EnvConfig) -> Self {
        let envs: Vec<Env> = (0..cfg.num_envs)
            .into_par_iter()
            .map(|i| Env::new(&model, &cfg, i))
            .collect();
        Self::from_parts(model, cfg, envs)
    }

    /// `envs` under `model` and `cfg`, with their observations gathered.
    pub(super) fn from_parts(model: RobotModel, cfg: EnvConfig, envs: Vec<Env>) -> Self {
        let mut v = Self {
            model,
            cfg,
            envs,
            obs: Vec::new(),
            shadow_obs: Vec::new(),
        };
        v.gather();
        v
    }

    fn gather(&mut self) {
        self.obs.clear();
        self.shadow_obs.clear();
        for e in &self.envs {
            self.obs.extend_from_slice(&e.obs);
            self.shadow_obs.extend_from_slice(&e.shadow_obs);
        }
    }

    /// Environment `i`'s world (its true state: what a privileged expert reads).
    ///
    /// # Panics
    /// If `i` is not below [`Self::num_envs`].
    pub fn world(&self, i: usize) -> &crate::world::SimWorld {
        &self.envs[i].world
    }

    /// Environment `i`'s trot clock of this tick, as its acting pipeline stepped it (what a walking
    /// policy observes, and what a walking expert steps by).
    ///
    /// # Panics
    /// If `i` is not below [`Self::num_envs`].
    pub fn gait_clock(&self, i: usize) -> controller::gait::GaitClock {
        self.envs[i].pipeline.gait_clock()
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }
    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }
    /// Number of environments.
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }
    /// Observation size of the acting policy.
    pub fn obs_dim(&self) -> usize {
        self.cfg.kind.obs_dim()
    }
    /// Action size of the acting policy.
    pub fn action_dim(&self) -> usize {
        self.cfg.kind.action_dim()
    }
    /// Current observations, `num_envs x obs_dim`.
    pub fn observations(&self) -> &[f32] {
        &self.obs
    }
    /// Current observations of the [`EnvConfig::shadow`] pipeline, `num_envs x` its observation
    /// size (empty without a shadow).
    pub fn shadow_observations(&self) -> &[f32] {
        &self.shadow_obs
    }
    /// Sets the last action the shadow pipeline of each environment feeds back in its next
    /// observation (`actions[e]`: raw and clipped, in the shadow's action space). For a teacher
    /// shadow under the student, call it with the teacher's labels before [`Self::step`].
    pub fn set_shadow_last_actions(&mut self, actions: &[[f32; MAX_ACTION_DIM]]) {
        for (e, a) in self.envs.iter_mut().zip(actions) {
            if let Some(s) = e.shadow.as_mut() {
                s.set_last_action(*a);
            }
        }
    }
    /// The velocity command each environment's current observation holds, `(vx m/s, vy m/s, yaw
    /// rate rad/s)` in the body frame (the heading controller's yaw rate).
    pub fn commands(&self) -> Vec<[f32; 3]> {
        self.envs.iter().map(|e| e.cmd).collect()
    }
    /// Curriculum level per environment.
    pub fn levels(&self) -> Vec<u32> {
        self.envs.iter().map(|e| e.curriculum.level).collect()
    }
    /// The previous applied (clipped) raw action of each environment in the student's action space,
    /// `num_envs x 20`: the distillation labels of the last step.
    pub fn student_actions(&self) -> Vec<f32> {
        self.envs
            .iter()
            .flat_map(|e| as_student_action(self.cfg.kind, self.cfg.mode, e.pipeline.last_action()))
            .collect()
    }

    /// Applies `actions` (`num_envs x action_dim`), steps every environment one control tick in
    /// parallel, resets those that ended. Panics if `actions` has the wrong length.
    pub fn step(&mut self, actions: &[f32]) -> StepResult {
        let adim = self.action_dim();
        assert_eq!(
            actions.len(),
            self.envs.len() * adim,
            "actions must be num_envs x action_dim"
        );
        let (model, cfg) = (&self.model, &self.cfg);
        let results: Vec<StepOutcome> = self
            .envs
            .par_iter_mut()
            .zip(actions.par_chunks(adim))
            .map(|(e, a)| e.step(model, cfg, a))
            .collect();
        self.gather();
        let mut out = StepResult::default();
        for o in results {
            out.rewards.push(o.reward);
            out.dones.push(o.done);
            out.timeouts.push(o.timeout);
            out.episodes.extend(o.end);
            if let Some(f) = o.final_obs {
                out.final_observations.extend(f);
            }
        }
        out
    }
}
