//! `train ppo --resume`: a run stopped after a save and resumed from its folder ends with the same
//! bits as the run that never stopped (learner, environments and log), and a resume under other
//! environment settings is refused rather than silently inexact.

use std::path::{Path, PathBuf};

use sim_core::env::{EnvConfig, VecEnv};
use sim_core::robot::{RobotModel, default_urdf_path};
use train::algorithms::{Ppo, PpoConfig};
use train::runners::{CHECKPOINT_FILE, ENVS_FILE, OnPolicyRunner, ResumeEnvs};

fn model() -> RobotModel {
    RobotModel::from_urdf_file(&default_urdf_path()).unwrap()
}

fn env_config() -> EnvConfig {
    EnvConfig::walking(4, 21)
}

fn fresh_runner() -> OnPolicyRunner {
    let env = VecEnv::new(model(), env_config());
    let ppo = Ppo::new(
        env.obs_dim(),
        env.action_dim(),
        env.num_envs(),
        PpoConfig {
            critic_hidden: vec![16, 16],
            num_steps_per_env: 8,
            seed: 5,
            ..PpoConfig::default()
        },
    );
    OnPolicyRunner::new(env, ppo)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tqw-resume-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// `log.csv` without the wall-clock columns (samples/s, rollout and update time).
fn log_without_timing(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("log.csv"))
        .unwrap()
        .lines()
        .map(|row| {
            row.split(',')
                .enumerate()
                .filter(|(i, _)| !(2..=4).contains(i))
                .map(|(_, v)| v)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

#[test]
fn a_resumed_run_ends_with_the_bits_of_the_run_that_never_stopped() {
    let straight = scratch("straight");
    let mut never_stopped = fresh_runner();
    never_stopped.learn(4, 2, &straight, |_| {}).unwrap();

    let stopped = scratch("stopped");
    fresh_runner().learn(2, 2, &stopped, |_| {}).unwrap();
    // The stopped run had logged one more iteration after its last save when it was killed.
    let log = stopped.join("log.csv");
    let mut text = std::fs::read_to_string(&log).unwrap();
    let last = text.lines().last().unwrap().to_string();
    text.push_str(&last.replacen("2,", "3,", 1));
    text.push('\n');
    std::fs::write(&log, text).unwrap();

    let mut resumed =
        OnPolicyRunner::resume(model(), env_config(), &stopped, ResumeEnvs::Exact).unwrap();
    assert_eq!(resumed.iteration(), 2);
    resumed.learn(2, 2, &stopped, |_| {}).unwrap();

    // The learner's bits (trained on every rollout, so on every environment step) and the policy.
    // `envs.postcard` is compared by behaviour instead: rapier's hash sets serialise in an order
    // that depends on their insertion history, which a restore does not replay.
    for file in [CHECKPOINT_FILE, "policy.postcard"] {
        assert!(
            std::fs::read(straight.join(file)).unwrap()
                == std::fs::read(stopped.join(file)).unwrap(),
            "{file} differs"
        );
    }
    let bits = |env: &VecEnv| {
        let obs: Vec<u32> = env.observations().iter().map(|x| x.to_bits()).collect();
        (obs, env.levels())
    };
    assert!(
        bits(&never_stopped.env) == bits(&resumed.env),
        "the environments differ"
    );
    let (a, b) = (log_without_timing(&straight), log_without_timing(&stopped));
    assert_eq!(a.len(), 5, "a header and four iterations");
    assert_eq!(
        a, b,
        "the logs differ (or the killed run's extra row was kept)"
    );

    // Fresh environments continue the learner on other episodes: not the same bits.
    let mut fresh =
        OnPolicyRunner::resume(model(), env_config(), &straight, ResumeEnvs::Fresh).unwrap();
    let fresh_dir = scratch("fresh");
    fresh.learn(1, 1, &fresh_dir, |_| {}).unwrap();
    assert_eq!(fresh.iteration(), 5);
    for dir in [straight, stopped, fresh_dir] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn an_exact_resume_under_other_environment_settings_is_refused() {
    let dir = scratch("refused");
    fresh_runner().learn(1, 1, &dir, |_| {}).unwrap();
    let other_seed = EnvConfig {
        seed: 22,
        ..env_config()
    };
    let err = OnPolicyRunner::resume(model(), other_seed.clone(), &dir, ResumeEnvs::Exact)
        .err()
        .expect("another seed is refused")
        .to_string();
    assert!(
        err.contains("configuration") && err.contains("fresh"),
        "{err}"
    );
    // The same settings with fresh environments are accepted.
    assert!(OnPolicyRunner::resume(model(), other_seed, &dir, ResumeEnvs::Fresh).is_ok());
    // Without the environments' snapshot an exact resume is refused too.
    std::fs::remove_file(dir.join(ENVS_FILE)).unwrap();
    let err = OnPolicyRunner::resume(model(), env_config(), &dir, ResumeEnvs::Exact)
        .err()
        .expect("a missing snapshot is refused")
        .to_string();
    assert!(err.contains(ENVS_FILE), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

/// A run that learns `done` iterations, all of them critic-only, is stopped, and is resumed
/// exactly for `remaining` more with `--critic-warmup warmup_left`; returns its folder.
fn stopped_in_warmup(name: &str, done: usize, warmup_left: usize, remaining: usize) -> PathBuf {
    let dir = scratch(name);
    fresh_runner()
        .learn_with_critic_warmup(done, done, 1, &dir, |_| {})
        .unwrap();
    let mut resumed =
        OnPolicyRunner::resume(model(), env_config(), &dir, ResumeEnvs::Exact).unwrap();
    resumed
        .learn_with_critic_warmup(warmup_left, remaining, 1, &dir, |_| {})
        .unwrap();
    dir
}

#[test]
fn a_run_stopped_during_its_critic_warmup_resumes_exactly_with_the_warmup_left() {
    // Straight: 2 critic-only iterations, then 1 full one.
    let straight = scratch("warmup-straight");
    fresh_runner()
        .learn_with_critic_warmup(2, 3, 1, &straight, |_| {})
        .unwrap();
    let checkpoint = |dir: &Path| std::fs::read(dir.join(CHECKPOINT_FILE)).unwrap();
    // Stopped after the first warm-up iteration, resumed with the 1 warm-up iteration left.
    let stopped = stopped_in_warmup("warmup-stopped", 1, 1, 2);
    assert!(
        checkpoint(&straight) == checkpoint(&stopped),
        "the learners differ"
    );
    // Resumed with the whole warm-up again, the actor stays frozen one iteration too long.
    let again = stopped_in_warmup("warmup-again", 1, 2, 2);
    assert!(
        checkpoint(&straight) != checkpoint(&again),
        "freezing the actor one more iteration changed nothing"
    );
    for dir in [straight, stopped, again] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// `train ppo --init <teacher>` starts from the teacher's network: through a critic warm-up (the
/// actor frozen) the run's exported policy is the teacher's own parameters.
#[test]
fn a_run_started_from_a_teacher_file_exports_that_teacher_through_its_critic_warm_up() {
    use clap::Parser;
    let teacher = sim_core::policy_io::fixture_policy("walking.postcard");
    if !teacher.exists() {
        return; // no shipped walking teacher in this checkout
    }
    let out = scratch("init");
    let args = [
        "train",
        "ppo",
        "--mode",
        "walking",
        "--init",
        teacher.to_str().unwrap(),
        "--envs",
        "2",
        "--iterations",
        "1",
        "--critic-warmup",
        "1",
        "--set",
        "ppo.num_steps_per_env=4",
        "--out",
        out.to_str().unwrap(),
    ];
    train::cli::run(train::cli::Cli::parse_from(args)).unwrap();
    let exported = std::fs::read(out.join("policy.postcard")).unwrap();
    assert!(
        exported == std::fs::read(&teacher).unwrap(),
        "the teacher's bits"
    );
    let _ = std::fs::remove_dir_all(&out);
}
