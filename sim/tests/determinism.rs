//! Same seed, same bits: scenario traces repeat exactly, and the vectorised environment gives the
//! same observations and rewards with 1 and with 2 threads.

use sim::report::trace_csv;
use sim::scenario::{RunOptions, ScenarioKind, run};
use sim_core::env::{EnvConfig, VecEnv};
use sim_core::fingerprint::fnv1a as fnv;
use sim_core::policy_io::{PolicyData, fixture_policy};
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::sensors::SensorNoise;

#[test]
fn a_scenario_twice_gives_the_same_trace() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy = PolicyData::load(&fixture_policy("untrained_student.postcard")).unwrap();
    let options = RunOptions {
        seed: 7,
        noise: SensorNoise::REFERENCE,
        ..RunOptions::default()
    };
    let a = run(ScenarioKind::Course, &model, &policy, &options);
    let b = run(ScenarioKind::Course, &model, &policy, &options);
    assert!(a.rows.len() > 1000);
    assert_eq!(
        fnv(trace_csv(&a.rows).into_bytes()),
        fnv(trace_csv(&b.rows).into_bytes())
    );
    let c = run(
        ScenarioKind::Course,
        &model,
        &policy,
        &RunOptions { seed: 8, ..options },
    );
    assert_ne!(
        fnv(trace_csv(&a.rows).into_bytes()),
        fnv(trace_csv(&c.rows).into_bytes()),
        "the seed matters"
    );
}

fn env_hash(threads: usize, cfg: EnvConfig) -> u64 {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
        let mut env = VecEnv::new(model, cfg);
        let (n, adim) = (env.num_envs(), env.action_dim());
        let mut bytes = Vec::new();
        for step in 0..150 {
            let actions: Vec<f32> = (0..n * adim)
                .map(|k| (0.37 * k as f32 + 0.11 * step as f32).sin())
                .collect();
            let r = env.step(&actions);
            bytes.extend(r.rewards.iter().flat_map(|x| x.to_le_bytes()));
            bytes.extend(r.dones.iter().map(|&d| d as u8));
            bytes.extend(env.observations().iter().flat_map(|x| x.to_le_bytes()));
        }
        fnv(bytes)
    })
}

#[test]
fn vec_env_is_independent_of_the_thread_count() {
    let cfg = EnvConfig::walking(6, 3);
    let one = env_hash(1, cfg.clone());
    let two = env_hash(2, cfg);
    assert_eq!(one, two);
}
