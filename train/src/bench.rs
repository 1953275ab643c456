//! `cargo run --release -p train -- bench`: what bounds training, in the figures a long run reports.
//!
//! - end-to-end walking PPO iterations at 256 and 1,024 environments, with the rollout split into
//!   the learner's part (actor and critic inference, sampling, storage) and the environments' step
//!   (physics, sensors, rewards, resets), and the update apart;
//! - the PPO update of the reference batch (2,048 envs x 24 steps = 49,152 transitions);
//! - distillation: the student's forward, backward and Adam per sample;
//! - the environments' snapshot that a checkpoint writes;
//! - the thread count and the matrix kernel.
//!
//! Timed figures are medians of `repeats` runs; nothing here is asserted (tests assert behaviour).

use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim_core::env::{EnvConfig, VecEnv};
use sim_core::robot::RobotModel;

use crate::algorithms::{Dataset, DistillConfig, Distiller, Ppo, PpoConfig};
use crate::modules::gemm::{REDUCTION_BLOCK, ROW_BLOCK};

/// The action standard deviation of the end-to-end figures' teacher: the warm start's default, with
/// which a cloned teacher starts its PPO fine-tune.
pub const BENCH_ACTION_STD: f32 = 0.2;

/// What to measure.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    /// The walking teacher network that drives the end-to-end figures (a policy that walks, falls
    /// and resets as a long run's does), with where it came from; a fresh policy if `None`.
    pub teacher: Option<(crate::modules::Mlp, String)>,
    /// Environment counts of the end-to-end PPO figures.
    pub envs: Vec<usize>,
    /// Iterations per end-to-end figure (the first is a warm-up and not counted).
    pub iterations: usize,
    /// Transitions in the timed update (the reference: 2048 x 24).
    pub update_samples: usize,
    /// Repetitions of each timed figure (the median is printed).
    pub repeats: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The sgemm kernel `matrixmultiply` picks on this processor.
fn kernel_name() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("fma") && std::is_x86_feature_detected!("avx") {
            return "matrixmultiply sgemm, AVX2+FMA kernel";
        }
        if std::is_x86_feature_detected!("avx") {
            return "matrixmultiply sgemm, AVX kernel";
        }
    }
    "matrixmultiply sgemm, portable kernel"
}

/// One iteration's times, seconds.
struct IterationTimes {
    act_s: f64,
    env_s: f64,
    update_s: f64,
}

fn ppo_iteration(ppo: &mut Ppo, env: &mut VecEnv) -> IterationTimes {
    let (mut act_s, mut env_s) = (0.0, 0.0);
    for _ in 0..ppo.cfg.num_steps_per_env {
        let t = Instant::now();
        let actions = ppo.act(env.observations());
        act_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let r = env.step(&actions);
        env_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        ppo.process_env_step(&r.rewards, &r.dones, &r.timeouts);
        act_s += t.elapsed().as_secs_f64();
    }
    let t = Instant::now();
    let last = env.observations().to_vec();
    ppo.compute_returns(&last);
    ppo.update();
    IterationTimes {
        act_s,
        env_s,
        update_s: t.elapsed().as_secs_f64(),
    }
}

/// Prints every figure.
pub fn print_bench(model: RobotModel, cfg: &BenchConfig) {
    println!(
        "threads: {} (RAYON_NUM_THREADS); kernel: {}, blocks of {ROW_BLOCK} rows ({REDUCTION_BLOCK} per partial sum)",
        rayon::current_num_threads(),
        kernel_name()
    );
    print_end_to_end(&model, cfg);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    print_update(model, cfg, &mut rng);
    print_distillation(cfg, &mut rng);
}

/// Walking PPO end to end at each environment count, the full and the walking-only robot.
fn print_end_to_end(model: &RobotModel, cfg: &BenchConfig) {
    println!(
        "\nwalking PPO end to end (24 steps per env, teacher and critic 128-128-128), driven by {}:",
        match &cfg.teacher {
            Some((_, from)) => format!("the teacher of {from} (action std {BENCH_ACTION_STD})"),
            None => "a fresh policy (no walking teacher found)".to_string(),
        }
    );
    println!(
        "| robot | envs | samples/s | rollout s | of it learner (act) | of it environments | update s |"
    );
    println!("|---|---|---|---|---|---|---|");
    for &envs in &cfg.envs {
        for locked in [false, true] {
            let mut env_cfg = EnvConfig::walking(envs, 1);
            env_cfg.physics.locked_wheel_joints = locked;
            let mut env = VecEnv::new(model.clone(), env_cfg);
            let mut ppo = Ppo::new(env.obs_dim(), env.action_dim(), envs, PpoConfig::default());
            if let Some((teacher, _)) = &cfg.teacher {
                ppo.actor.mean = teacher.clone();
                ppo.set_action_std(BENCH_ACTION_STD);
            }
            let _warm_up = ppo_iteration(&mut ppo, &mut env);
            let times: Vec<IterationTimes> = (1..cfg.iterations.max(2))
                .map(|_| ppo_iteration(&mut ppo, &mut env))
                .collect();
            let m = |f: &dyn Fn(&IterationTimes) -> f64| median(times.iter().map(f).collect());
            let (act, step, update) = (m(&|t| t.act_s), m(&|t| t.env_s), m(&|t| t.update_s));
            let rollout = act + step;
            println!(
                "| {} | {envs} | {:.0} | {rollout:.2} | {act:.2} ({:.0} %) | {step:.2} | {update:.2} |",
                if locked {
                    "walking-only (18 DOF)"
                } else {
                    "full (26 DOF)"
                },
                (envs * 24) as f64 / (rollout + update),
                100.0 * act / rollout
            );
            if !locked && envs == *cfg.envs.last().unwrap_or(&0) {
                print_snapshot(&env);
            }
        }
    }
}

/// The environments' snapshot a checkpoint writes (an exact resume reads it back): its size and
/// times.
fn print_snapshot(env: &VecEnv) {
    let t = Instant::now();
    let snapshot = env.snapshot().expect("the environments serialise");
    let save_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let restored = VecEnv::from_snapshot(env.model().clone(), env.config().clone(), &snapshot)
        .expect("the snapshot restores");
    let restore_s = t.elapsed().as_secs_f64();
    assert_eq!(restored.observations(), env.observations());
    println!(
        "environment snapshot ({} walking envs): {:.1} MB, written in {save_s:.2} s, restored in {restore_s:.2} s",
        env.num_envs(),
        snapshot.len() as f64 / 1e6
    );
}

/// The PPO update on a synthetic rollout of the reference size.
fn print_update(model: RobotModel, cfg: &BenchConfig, rng: &mut ChaCha8Rng) {
    let probe = VecEnv::new(model, EnvConfig::walking(1, 1));
    let (od, ad) = (probe.obs_dim(), probe.action_dim());
    let n_envs = cfg.update_samples / 24;
    let mut update_s = Vec::new();
    for _ in 0..cfg.repeats.max(1) {
        let mut big = Ppo::new(od, ad, n_envs, PpoConfig::default());
        for _ in 0..24 {
            let obs: Vec<f32> = (0..n_envs * od)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            big.act(&obs);
            let rewards: Vec<f32> = (0..n_envs).map(|_| rng.random_range(-0.1..0.1)).collect();
            big.process_env_step(&rewards, &vec![false; n_envs], &vec![false; n_envs]);
        }
        let last: Vec<f32> = (0..n_envs * od)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let t = Instant::now();
        big.compute_returns(&last);
        big.update();
        update_s.push(t.elapsed().as_secs_f64());
    }
    println!(
        "\nPPO update ({} samples, 5 epochs x 4 mini-batches, actor and critic 128-128-128): {:.2} s",
        n_envs * 24,
        median(update_s)
    );
}

/// Distillation per sample: the student's forward, backward and Adam step over batches of the
/// reference's 10,000, on a synthetic set of 4 batches.
fn print_distillation(cfg: &BenchConfig, rng: &mut ChaCha8Rng) {
    let (sd, sa, rows) = (
        controller::layout::STUDENT_OBS_DIM,
        controller::layout::STUDENT_ACTION_DIM,
        40_000,
    );
    let data = Dataset {
        obs_dim: sd,
        act_dim: sa,
        obs: (0..rows * sd)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect(),
        act: (0..rows * sa)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect(),
    };
    let all: Vec<usize> = (0..rows).collect();
    let mut student = Distiller::new(sd, sa, DistillConfig::default());
    student.train_epoch(&data, &all);
    let epoch_s: Vec<f64> = (0..cfg.repeats.max(1))
        .map(|_| {
            let t = Instant::now();
            student.train_epoch(&data, &all);
            t.elapsed().as_secs_f64()
        })
        .collect();
    println!(
        "distillation (student 260-512-256-128-20, batch 10,000: forward + backward + Adam): {:.0} samples/s",
        rows as f64 / median(epoch_s)
    );
}
