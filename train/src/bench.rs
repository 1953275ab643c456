//! `cargo run --release -p train -- bench`: rollout samples/s, the environments' snapshot (size and
//! time), PPO update time for the reference batch, and forward+backward samples/s of the student
//! network (what distillation costs per sample).

use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::env::{EnvConfig, VecEnv};
use sim::robot::RobotModel;

use crate::algorithms::{Ppo, PpoConfig};
use crate::modules::{Batch, Mlp};

/// Prints the three figures. `envs` environments collect the rollout; the update is timed on a
/// rollout of `update_samples` transitions (the reference: 2048 envs x 24 steps = 49,152).
pub fn print_bench(model: RobotModel, envs: usize, update_samples: usize) {
    let cfg = EnvConfig::walking(envs, 1);
    let mut env = VecEnv::new(model, cfg);
    let (od, ad) = (env.obs_dim(), env.action_dim());
    let mut ppo = Ppo::new(od, ad, envs, PpoConfig::default());
    let t = Instant::now();
    let steps = 24;
    for _ in 0..steps {
        let a = ppo.act(env.observations());
        let r = env.step(&a);
        ppo.process_env_step(&r.rewards, &r.dones, &r.timeouts);
    }
    let rollout = (envs * steps) as f64 / t.elapsed().as_secs_f64();
    println!(
        "rollout (walking, {envs} envs, {} threads, teacher 128-128-128): {rollout:.0} samples/s",
        rayon::current_num_threads()
    );

    // The environments' snapshot a checkpoint writes (an exact resume reads it back).
    let t = Instant::now();
    let snapshot = env.snapshot().expect("the environments serialise");
    let save_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let restored = VecEnv::from_snapshot(env.model().clone(), env.config().clone(), &snapshot)
        .expect("the snapshot restores");
    let restore_s = t.elapsed().as_secs_f64();
    assert_eq!(restored.observations(), env.observations());
    println!(
        "environment snapshot ({envs} walking envs): {:.1} MB, written in {save_s:.2} s, restored in {restore_s:.2} s",
        snapshot.len() as f64 / 1e6
    );

    // The update on a synthetic rollout of the reference size.
    let n_envs = update_samples / 24;
    let mut big = Ppo::new(od, ad, n_envs, PpoConfig::default());
    let mut rng = ChaCha8Rng::seed_from_u64(2);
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
    println!(
        "PPO update ({} samples, 5 epochs x 4 mini-batches, actor and critic 128-128-128): {:.2} s",
        n_envs * 24,
        t.elapsed().as_secs_f64()
    );

    // Distillation cost per sample: the student network forward and backward on a batch of 10,000.
    let student = Mlp::new(&[257, 512, 256, 128, 20], 1.0, &mut rng);
    let batch = 10_000;
    let x = Batch::from_fn(batch, 257, |_, _| rng.random_range(-1.0..1.0f32));
    let t = Instant::now();
    let reps = 3;
    for _ in 0..reps {
        let (y, tape) = student.forward_tape(&x);
        let grads = student.backward(&x, &tape, &y);
        std::hint::black_box(grads);
    }
    println!(
        "student 257-512-256-128-20 forward + backward (batch {batch}): {:.0} samples/s",
        (batch * reps) as f64 / t.elapsed().as_secs_f64()
    );
}
