//! The learner's bits do not depend on the thread count: a PPO run (synthetic rollouts large enough
//! that every mini-batch spans several of the products' row and reduction blocks, and a real one
//! through the runner and the simulator) and a distillation give identical weights on 1 thread and
//! on 2 (rayon pools of each size, as `RAYON_NUM_THREADS=1` and `=2` would give).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim_core::env::{EnvConfig, VecEnv};
use sim_core::robot::{RobotModel, default_urdf_path};
use train::algorithms::{Dataset, DistillConfig, Distiller, Ppo, PpoCheckpoint, PpoConfig};
use train::modules::MlpState;
use train::modules::gemm::{REDUCTION_BLOCK, ROW_BLOCK};
use train::runners::OnPolicyRunner;

fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Two PPO updates on seeded random rollouts of `envs x 24` transitions.
fn synthetic_ppo(envs: usize) -> PpoCheckpoint {
    let (od, ad) = (235, 12);
    let mut ppo = Ppo::new(
        od,
        ad,
        envs,
        PpoConfig {
            actor_hidden: vec![64, 48],
            critic_hidden: vec![40, 32],
            ..PpoConfig::default()
        },
    );
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let obs = |rng: &mut ChaCha8Rng| -> Vec<f32> {
        (0..envs * od)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect()
    };
    for _ in 0..2 {
        for _ in 0..24 {
            ppo.act(&obs(&mut rng));
            let rewards: Vec<f32> = (0..envs).map(|_| rng.random_range(-0.1..0.1)).collect();
            let dones: Vec<bool> = (0..envs)
                .map(|_| rng.random_range(0.0..1.0) < 0.02)
                .collect();
            ppo.process_env_step(&rewards, &dones, &vec![false; envs]);
        }
        let last = obs(&mut rng);
        ppo.compute_returns(&last);
        ppo.update();
    }
    ppo.checkpoint()
}

#[test]
fn ppo_updates_give_the_same_bits_on_one_and_two_threads() {
    // 4 mini-batches of 2,304 rows: 5 row blocks and 2 reduction blocks each.
    let envs = 384;
    const { assert!(384 * 24 / 4 > REDUCTION_BLOCK) };
    const { assert!(384 * 24 / 4 > 4 * ROW_BLOCK) };
    let one = on_threads(1, || synthetic_ppo(envs));
    let two = on_threads(2, || synthetic_ppo(envs));
    assert_eq!(one, two);
    // And the run moved: the check is not of two untouched networks.
    let untouched = Ppo::new(
        235,
        12,
        envs,
        PpoConfig {
            actor_hidden: vec![64, 48],
            critic_hidden: vec![40, 32],
            ..PpoConfig::default()
        },
    );
    assert_ne!(one.actor, untouched.checkpoint().actor);
}

#[test]
fn a_ppo_run_through_the_simulator_gives_the_same_bits_on_one_and_two_threads() {
    let run = || {
        let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
        let env = VecEnv::new(model, EnvConfig::walking(6, 13));
        let ppo = Ppo::new(
            env.obs_dim(),
            env.action_dim(),
            env.num_envs(),
            PpoConfig {
                num_steps_per_env: 8,
                seed: 7,
                ..PpoConfig::default()
            },
        );
        let mut runner = OnPolicyRunner::new(env, ppo);
        for _ in 0..2 {
            runner.iterate();
        }
        (runner.ppo.checkpoint(), runner.env.observations().to_vec())
    };
    let (one, two) = (on_threads(1, run), on_threads(2, run));
    assert_eq!(one.0, two.0);
    assert_eq!(
        one.1.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        two.1.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
}

#[test]
fn a_distillation_gives_the_same_bits_on_one_and_two_threads() {
    let (od, ad, n) = (257, 20, 5000);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let data = Dataset {
        obs_dim: od,
        act_dim: ad,
        obs: (0..n * od).map(|_| rng.random_range(-1.0..1.0)).collect(),
        act: (0..n * ad).map(|_| rng.random_range(-1.0..1.0)).collect(),
    };
    let fit = || {
        let mut d = Distiller::new(
            od,
            ad,
            DistillConfig {
                // Whole-set batches of 4,750 rows: 10 row blocks, 3 reduction blocks.
                batch_size: 5000,
                max_epochs: 3,
                hidden: vec![96, 64, 32],
                ..DistillConfig::default()
            },
        );
        let logs = d.fit(&data, |_| {});
        (MlpState::from(&d.student), logs)
    };
    let (one, two) = (on_threads(1, fit), on_threads(2, fit));
    assert_eq!(one.1.len(), 3);
    assert_eq!(one, two);
}

#[test]
fn an_evaluation_gives_the_same_report_on_one_and_two_threads() {
    // The shipped student walking, 4 episodes: every figure of the report, bit for bit.
    let evaluate = || {
        let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
        let bytes = std::fs::read(sim_core::policy_io::fixture_policy("student.postcard")).unwrap();
        let file = controller::policy::PolicyFile::parse(&bytes).unwrap();
        let mut params = vec![0.0; file.param_count()];
        file.read_params(&mut params).unwrap();
        let report = train::eval::evaluate(
            model,
            &bytes,
            &params,
            controller::layout::LocomotionMode::Walking,
            4,
            5,
            &train::eval::Diagnosis::default(),
        );
        serde_json::to_string(&report).unwrap()
    };
    assert_eq!(on_threads(1, evaluate), on_threads(2, evaluate));
}
