//! Environment snapshots: a restored `VecEnv` steps on bit for bit as the original does (through
//! falls, resets and curriculum moves), and a snapshot restored under other settings, another
//! environment count or from damaged bytes is refused with an error.

use controller::layout::ActionKind;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim_core::SimError;
use sim_core::env::{EnvConfig, StepResult, VecEnv};
use sim_core::robot::{RobotModel, default_urdf_path};

fn model() -> RobotModel {
    RobotModel::from_urdf_file(&default_urdf_path()).unwrap()
}

/// Walking on the rough tiles with the student shadow on, so every part of an environment's state
/// is exercised: height fields, both pipelines, the curriculum.
fn config() -> EnvConfig {
    EnvConfig {
        shadow: Some(ActionKind::Student),
        ..EnvConfig::walking(6, 9)
    }
}

/// Large random actions: the robots stumble and fall within a few seconds, so resets happen.
fn actions(rng: &mut ChaCha8Rng, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-3.0..3.0)).collect()
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn same(a: &StepResult, b: &StepResult) -> bool {
    bits(&a.rewards) == bits(&b.rewards)
        && a.dones == b.dones
        && a.timeouts == b.timeouts
        && bits(&a.final_observations) == bits(&b.final_observations)
}

#[test]
fn a_restored_vec_env_steps_on_bit_for_bit() {
    let cfg = config();
    let n = cfg.num_envs * cfg.kind.action_dim();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut original = VecEnv::new(model(), cfg.clone());
    for _ in 0..60 {
        original.step(&actions(&mut rng, n));
    }
    let snapshot = original.snapshot().unwrap();
    let mut restored = VecEnv::from_snapshot(model(), cfg, &snapshot).unwrap();
    assert_eq!(bits(restored.observations()), bits(original.observations()));
    assert_eq!(
        bits(restored.shadow_observations()),
        bits(original.shadow_observations())
    );
    let mut episodes = 0;
    for step in 0..500 {
        let a = actions(&mut rng, n);
        let (ra, rb) = (original.step(&a), restored.step(&a));
        assert!(same(&ra, &rb), "rewards or dones differ at step {step}");
        assert_eq!(
            ra.episodes, rb.episodes,
            "episode ends differ at step {step}"
        );
        assert_eq!(
            bits(original.observations()),
            bits(restored.observations()),
            "observations differ at step {step}"
        );
        assert_eq!(original.levels(), restored.levels());
        episodes += ra.episodes.len();
    }
    println!("{episodes} episodes ended after the snapshot");
    assert!(
        episodes >= 4,
        "only {episodes} episodes ended: resets untested"
    );
}

#[test]
fn a_snapshot_is_refused_under_other_settings_or_when_damaged() {
    let cfg = config();
    let env = VecEnv::new(model(), cfg.clone());
    let snapshot = env.snapshot().unwrap();
    let refused = |cfg: EnvConfig, bytes: &[u8]| match VecEnv::from_snapshot(model(), cfg, bytes) {
        Err(SimError::Snapshot(why)) => why,
        Err(e) => panic!("wrong error {e}"),
        Ok(_) => panic!("accepted"),
    };
    let others = [
        (
            EnvConfig {
                seed: 10,
                ..cfg.clone()
            },
            "configuration",
        ),
        (
            EnvConfig {
                num_envs: 3,
                ..cfg.clone()
            },
            "environments",
        ),
        (
            EnvConfig {
                episode_s: 10.0,
                ..cfg.clone()
            },
            "configuration",
        ),
    ];
    for (other, reason) in others {
        let why = refused(other, &snapshot);
        assert!(why.contains(reason), "{why}");
    }
    refused(cfg.clone(), &snapshot[..snapshot.len() / 2]);
    refused(cfg.clone(), &[]);
    let mut flipped = snapshot.clone();
    flipped[0] ^= 0x40; // the format version
    let why = refused(cfg, &flipped);
    assert!(why.contains("version"), "{why}");
}
