//! Behaviour-cloning warm start of the wheeled teacher: before PPO, its actor learns to reproduce an
//! analytic driver, the reference's gen-1 four-wheel steering (REFERENCE 3.2: per wheel
//! `v = (vx - wz y, vy + wz x)`, steering `atan2`, speed `|v| / r`) plus, on slopes, a thigh lean
//! of `experts::wheeled::LEAN_PER_PITCH` times the base pitch and a hip abduction of
//! `experts::wheeled::ABDUCTION_PER_ROLL` times the base roll (`experts::wheeled::add_slope_posture`).
//!
//! Why: PPO from scratch rarely discovers steering the wheels a quarter turn for a lateral command
//! (the lateral half of the command range), and the wheeled teacher it trained tracked at 0.26 m/s
//! where the analytic driver alone tracks at 0.14 (train/logs/README.md has the figures). The result is
//! still a plain 128-128-128 MLP in the teacher's own action space, so the controller, the policy
//! file and the distillation do not change. PPO can fine-tune it (`train ppo --resume
//! --critic-warmup N`); the fine-tunes measured so far held or lost its figures
//! (`train/logs/wheeled-ws-ft*`).

use controller::layout::{
    ActionKind, JOINTS, JointKind, NUM_POSITION_JOINTS, NUM_WHEELS, WHEEL_SPEED_SCALE_RAD_S,
    WHEELED_ACTION_SCALE, WHEELED_POSE_RAD, WHEELED_POSITION_JOINTS, WHEELED_STEERING_SCALE,
};
use experts::wheeled::{WheeledBaseline, add_slope_posture, pitch_roll_rad};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim_core::env::{EnvConfig, VecEnv};
use sim_core::robot::RobotModel;

use super::distillation::Dataset;
use crate::modules::{Batch, Mlp, standard_normal};

/// Offset of the projected gravity (body frame, unit) in the wheeled teacher's observation.
fn projected_gravity_offset() -> usize {
    ActionKind::Wheeled
        .terms()
        .iter()
        .take_while(|t| t.name != "projected_gravity")
        .map(|t| t.dim)
        .sum()
}

/// The analytic driver's action in the wheeled teacher's raw action space (hips, thighs, steering,
/// then wheels; REFERENCE 3.1) for the command `(vx m/s, vy m/s, yaw rate rad/s)` and the base's
/// projected gravity (from which the pitch, nose up positive, and the roll are read).
pub fn analytic_action(
    driver: &WheeledBaseline,
    command: [f32; 3],
    projected_gravity: [f32; 3],
) -> [f32; 16] {
    let mut t = driver.targets(command[0], command[1], command[2]);
    let (pitch_rad, roll_rad) = pitch_roll_rad(projected_gravity);
    // The teacher's mapping holds the calves at the wheeled pose's; the lean is not folded into them.
    add_slope_posture(&mut t, pitch_rad, roll_rad);
    let mut a = [0.0; 16];
    for (i, &j) in WHEELED_POSITION_JOINTS.iter().enumerate() {
        let scale = if JOINTS[j].kind == JointKind::Upper2 {
            WHEELED_STEERING_SCALE
        } else {
            WHEELED_ACTION_SCALE
        };
        a[i] = (t[j] - WHEELED_POSE_RAD[j]) / scale;
    }
    for w in 0..NUM_WHEELS {
        a[WHEELED_POSITION_JOINTS.len() + w] = t[NUM_POSITION_JOINTS + w] / WHEEL_SPEED_SCALE_RAD_S;
    }
    a
}

/// [`analytic_action`] for every environment of `env` (wheeled teacher layout), `num_envs x 16`.
pub fn analytic_actions(driver: &WheeledBaseline, env: &VecEnv) -> Vec<f32> {
    let g = projected_gravity_offset();
    env.commands()
        .iter()
        .zip(env.observations().chunks(env.obs_dim()))
        .flat_map(|(c, o)| analytic_action(driver, *c, [o[g], o[g + 1], o[g + 2]]))
        .collect()
}

/// Runs `num_envs` wheeled training environments, spread over all ten levels
/// ([`EnvConfig::at_every_level`]), for `steps` ticks and records each state's teacher observation
/// with the analytic driver's action as its label. The environments are driven by the
/// analytic driver, or by `driver` (a network being cloned: DAgger, so the data covers the states
/// it reaches), with Gaussian noise of `noise_std` added to every raw action (more states).
pub fn collect_analytic(
    model: RobotModel,
    driver: Option<&Mlp>,
    noise_std: f32,
    num_envs: usize,
    steps: usize,
    seed: u64,
) -> Dataset {
    let cfg = EnvConfig::wheeled(num_envs, seed).at_every_level();
    collect_analytic_in(model, cfg, driver, noise_std, steps)
}

/// [`collect_analytic`] in the wheeled environments of `cfg` (perhaps with other commands), seeded
/// from its seed.
pub fn collect_analytic_in(
    model: RobotModel,
    cfg: EnvConfig,
    driver: Option<&Mlp>,
    noise_std: f32,
    steps: usize,
) -> Dataset {
    let seed = cfg.seed;
    let analytic = WheeledBaseline::new(&model);
    let env = VecEnv::new(model, cfg);
    collect_labelled(env, driver, 0.0, noise_std, steps, seed, |env| {
        analytic_actions(&analytic, env)
    })
}

/// Steps `env` for `steps` ticks, recording each state's observation with `label(env)` (the
/// expert's actions for every environment), driven by the labels or by `driver`'s, with Gaussian
/// noise of `noise_std` on every raw action. With a driver, each raw action is
/// `expert_share x label + (1 - expert_share) x driver's` (beta-DAgger, Ross et al. 2011, blended
/// rather than switched: it keeps the robot near the expert's own states).
fn collect_labelled(
    mut env: VecEnv,
    driver: Option<&Mlp>,
    expert_share: f32,
    noise_std: f32,
    steps: usize,
    seed: u64,
    mut label: impl FnMut(&VecEnv) -> Vec<f32>,
) -> Dataset {
    let (n, od, ad) = (env.num_envs(), env.obs_dim(), env.action_dim());
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let mut data = Dataset {
        obs_dim: od,
        act_dim: ad,
        ..Dataset::default()
    };
    for _ in 0..steps {
        let obs = env.observations().to_vec();
        let labels = label(&env);
        let mut actions = match driver {
            None => labels.clone(),
            Some(net) => net
                .forward(&Batch::from_rows(&obs, n, od))
                .as_slice()
                .iter()
                .zip(&labels)
                .map(|(c, e)| expert_share * e + (1.0 - expert_share) * c)
                .collect(),
        };
        if noise_std > 0.0 {
            actions
                .iter_mut()
                .for_each(|a| *a += noise_std * standard_normal(&mut rng));
        }
        data.obs.extend_from_slice(&obs);
        data.act.extend_from_slice(&labels);
        env.step(&actions);
    }
    data
}

/// Runs the walking training environments of `cfg` (`EnvConfig::walking`, perhaps on other
/// sub-terrains) for `steps` ticks and records each state's walking teacher observation with the model-based walking expert's action as its label
/// (`experts::walking::WalkingExpert`, privileged: it reads each world). The environments are
/// driven by the expert (with the gait settings `gait`), or by `driver` (the clone: DAgger) blended
/// with the expert by `expert_share`, with Gaussian noise of `noise_std` on every raw action. Each
/// environment's expert steps by its environment's trot clock (the one the clone observes,
/// `controller::gait`) and resets with its episode, also while the clone drives: its label is what it
/// would do in that state at that moment of the gait.
/// The action noise is seeded from `cfg.seed`.
pub fn collect_walking_expert(
    model: RobotModel,
    cfg: EnvConfig,
    gait: &experts::walking::GaitParams,
    driver: Option<&Mlp>,
    expert_share: f32,
    noise_std: f32,
    steps: usize,
) -> Dataset {
    let (num_envs, seed) = (cfg.num_envs, cfg.seed);
    let env = VecEnv::new(model, cfg);
    let mut experts = experts::walking::WalkingExperts::with_gait(num_envs, *gait);
    collect_labelled(env, driver, expert_share, noise_std, steps, seed, |env| {
        experts.actions(env)
    })
}
