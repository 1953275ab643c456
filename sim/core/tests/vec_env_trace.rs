//! The training environments' trace for fixed seeds, against `fixtures/vec_env/*.json`: the same
//! file the Python package's test (`python/tests/test_vec_env.py`) replays through `tqw.VecEnv`, so
//! that both check the same bits. `BLESS=1 cargo test -p sim-core --test vec_env_trace` writes the files
//! anew after an intended change (each only if a second run reproduces it) and then fails, so that a
//! run with `BLESS` set can never pass as a check.
//!
//! A trace runs `steps` ticks under the actions `a[t][e][j] = ((7 (e action_dim + j) + t) mod 11 - 5)
//! / 8` (exact in f32 and in Python), with episodes of 0.19 s (10 ticks) so that every environment
//! ends and restarts three times. Observations are kept as the 64-bit FNV-1a hash of their f32 bit
//! patterns, rewards as their bit patterns.

use controller::layout::ActionKind;
use serde::{Deserialize, Serialize};
use sim_core::env::{EnvConfig, VecEnv};
use sim_core::robot::{RobotModel, default_urdf_path};

#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct Trace {
    mode: String,
    policy: String,
    num_envs: usize,
    seed: u64,
    episode_s: f32,
    actions: String,
    reset_obs_fnv: String,
    steps: Vec<Step>,
}

#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct Step {
    obs_fnv: String,
    reward_bits: Vec<u32>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    ended: Vec<usize>,
    final_obs_fnv: String,
}

const EPISODE_S: f32 = 0.19;
const STEPS: usize = 30;

fn fnv(values: &[f32]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in values {
        h ^= u64::from(v.to_bits());
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

fn record(mode: &str, policy: &str, num_envs: usize, seed: u64) -> Trace {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let mut cfg = match mode {
        "walking" => EnvConfig::walking(num_envs, seed),
        _ => EnvConfig::wheeled(num_envs, seed),
    };
    if policy == "student" {
        cfg.kind = ActionKind::Student;
    }
    cfg.episode_s = EPISODE_S;
    let mut env = VecEnv::new(model, cfg);
    let adim = env.action_dim();
    let reset_obs_fnv = fnv(env.observations());
    let steps = (0..STEPS)
        .map(|t| {
            let actions: Vec<f32> = (0..num_envs * adim)
                .map(|k| ((7 * k + t) % 11) as f32 / 8.0 - 5.0 / 8.0)
                .collect();
            let r = env.step(&actions);
            Step {
                obs_fnv: fnv(env.observations()),
                reward_bits: r.rewards.iter().map(|x| x.to_bits()).collect(),
                terminated: r.terminated(),
                truncated: r.timeouts.clone(),
                ended: r.episodes.iter().map(|e| e.env).collect(),
                final_obs_fnv: fnv(&r.final_observations),
            }
        })
        .collect();
    Trace {
        mode: mode.into(),
        policy: policy.into(),
        num_envs,
        seed,
        episode_s: EPISODE_S,
        actions: "a[t][e][j] = ((7 (e action_dim + j) + t) mod 11 - 5) / 8".into(),
        reset_obs_fnv,
        steps,
    }
}

fn check(name: &str, mode: &str, policy: &str) {
    let trace = record(mode, policy, 3, 7);
    let path = sim_core::fixtures::path(&format!("vec_env/{name}.json"));
    // Every environment ended three times, so the final observations were covered.
    let ends: usize = trace.steps.iter().map(|s| s.ended.len()).sum();
    assert_eq!(ends, 9, "{name}");
    if std::env::var_os("BLESS").is_some() {
        // Only a trace that a second run reproduces bit for bit is written.
        assert_eq!(
            record(mode, policy, 3, 7),
            trace,
            "{name}: two runs differ; not blessed"
        );
        let text = serde_json::to_string_pretty(&trace).unwrap();
        std::fs::write(&path, text + "\n").unwrap();
        panic!(
            "{name}: BLESS wrote {}; run again without BLESS to check against it",
            path.display()
        );
    }
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}; BLESS=1 writes it", path.display()));
    let expected: Trace = serde_json::from_str(&text).unwrap();
    for (t, (a, b)) in trace.steps.iter().zip(&expected.steps).enumerate() {
        assert_eq!(a, b, "{name}: tick {t} differs from the fixture");
    }
    assert_eq!(trace, expected, "{name}: differs from the fixture");
}

#[test]
fn the_walking_teacher_s_environments_give_the_fixture_s_bits() {
    check("walking_teacher_seed7", "walking", "teacher");
}

#[test]
fn the_student_s_wheeled_environments_give_the_fixture_s_bits() {
    check("wheeled_student_seed7", "wheeled", "student");
}
