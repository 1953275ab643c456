//! The wheeled warm start: the analytic driver's action, mapped by the controller as a wheeled
//! teacher's, gives exactly the driver's joint targets; the cloned network learns it; the run it
//! writes resumes as PPO.

mod common;

use controller::actuate::map_action;
use controller::layout::{
    ActionKind, JointKind, LEGS, LocomotionMode, MAX_ACTION_DIM, NUM_JOINTS, joint_index,
};
use experts::wheeled::{AnalyticDriver, analytic_action};
use sim_core::env::EnvConfig;
use sim_core::robot::{RobotModel, default_urdf_path};
use train::algorithms::{DistillConfig, PpoConfig, collect_teacher_rows};
use train::runners::{Expert, OnPolicyRunner, ResumeEnvs, WarmStart, warm_start};

fn model() -> RobotModel {
    RobotModel::from_urdf_file(&default_urdf_path()).unwrap()
}

fn mapped(a: &[f32; 16]) -> [f32; NUM_JOINTS] {
    let mut raw = [0.0; MAX_ACTION_DIM];
    raw[..16].copy_from_slice(a);
    map_action(ActionKind::Wheeled, LocomotionMode::Wheeled, &raw)
}

#[test]
fn the_analytic_action_maps_onto_the_drivers_targets() {
    let driver = AnalyticDriver::new(&model());
    let level = [0.0, 0.0, -1.0];
    for command in [
        [0.0, 0.0, 0.0],
        [0.8, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.5, -0.5, 0.7],
    ] {
        let t = mapped(&analytic_action(&driver, command, level));
        let want = driver.targets(command[0], command[1], command[2]);
        for (i, (got, want)) in t.iter().zip(want).enumerate() {
            assert!(
                (got - want).abs() < 1e-5,
                "{command:?}: joint {i}: {got} vs {want}"
            );
        }
    }
    // Pure lateral driving steers every wheel a quarter turn (to the soft limit).
    let lateral = mapped(&analytic_action(&driver, [0.0, 1.0, 0.0], level));
    for leg in LEGS {
        let steer = lateral[joint_index(JointKind::Upper2, leg)];
        assert!(steer.abs() > 1.5, "{leg:?} steers {steer}");
    }
    // Nose up by 0.2 rad: the thighs lean 0.2 rad forward, nothing else moves.
    let (s, c) = 0.2f32.sin_cos();
    let uphill = mapped(&analytic_action(&driver, [0.5, 0.0, 0.0], [-s, 0.0, -c]));
    let flat = mapped(&analytic_action(&driver, [0.5, 0.0, 0.0], level));
    for i in 0..NUM_JOINTS {
        let lean = uphill[i] - flat[i];
        let thigh = LEGS.iter().any(|&l| joint_index(JointKind::Upper1, l) == i);
        let want = if thigh { 0.2 } else { 0.0 };
        assert!((lean - want).abs() < 1e-4, "joint {i} leans {lean}");
    }
    // Rolled by 0.2 rad either way: every hip abducts 1.5 x 0.2 = 0.3 rad (left +, right -), nothing
    // else moves.
    for roll in [0.2f32, -0.2] {
        let (s, c) = roll.sin_cos();
        let rolled = mapped(&analytic_action(&driver, [0.5, 0.0, 0.0], [0.0, -s, -c]));
        for i in 0..NUM_JOINTS {
            let moved = rolled[i] - flat[i];
            let want = match LEGS.iter().find(|&&l| joint_index(JointKind::Hip, l) == i) {
                Some(l) if l.is_left() => 0.3,
                Some(_) => -0.3,
                None => 0.0,
            };
            assert!(
                (moved - want).abs() < 1e-4,
                "roll {roll}: joint {i} moves {moved}"
            );
        }
    }
}

#[test]
fn collection_labels_the_analytic_action_and_the_clone_learns_it() {
    let mut driver = AnalyticDriver::new(&model());
    let env = sim_core::env::VecEnv::new(model(), EnvConfig::wheeled(8, 3).at_every_level());
    let data = collect_teacher_rows(env, &mut driver, None, 0.0, 0.3, 40, 3);
    assert_eq!((data.len(), data.obs_dim, data.act_dim), (320, 247, 16));
    assert!(data.act.iter().all(|a| a.is_finite() && a.abs() <= 10.0));

    let dir = std::env::temp_dir().join(format!("tqw-warm-start-{}", std::process::id()));
    let ws = WarmStart {
        envs: 8,
        steps: 40,
        noise_std: 0.3,
        dagger_rounds: 1,
        epochs: 60,
        action_std: 0.2,
        seed: 3,
        mode: Expert::Wheeled,
        expert_share: 0.0,
        expert: Default::default(),
        terrains: vec![],
        max_forward_speed_m_s: None,
    };
    let fit = DistillConfig {
        batch_size: 64,
        learning_rate: 1e-3,
        ..DistillConfig::default()
    };
    let logs = warm_start(model(), &ws, PpoConfig::default(), fit, &dir).unwrap();
    let (first, last) = (logs[0].1, logs.last().unwrap().1);
    assert!(
        last.validation_loss < 0.5 * first.validation_loss,
        "the clone did not learn: {first:?} -> {last:?}"
    );
    assert!(logs.iter().any(|(round, _)| *round == 1), "no DAgger round");
    // The folder is a PPO run at iteration 0 that resumes exactly, with the chosen noise.
    let runner =
        OnPolicyRunner::resume(model(), EnvConfig::wheeled(8, 3), &dir, ResumeEnvs::Exact).unwrap();
    assert_eq!(runner.iteration(), 0);
    let std = runner.ppo.actor.log_std.map(f32::exp);
    assert!(std.iter().all(|s| (s - 0.2).abs() < 1e-6), "{std:?}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_walking_expert_labels_walking_rows_and_its_clone_learns_them() {
    // Under the expert: walking teacher rows (246 observations, 12 actions), finite labels.
    let data = common::walking_expert_rows(
        model(),
        sim_core::env::EnvConfig::walking(8, 5),
        Default::default(),
        0.3,
        40,
    );
    assert_eq!((data.len(), data.obs_dim, data.act_dim), (320, 246, 12));
    assert!(data.act.iter().all(|a| a.is_finite()));
    // The expert steps: its labels move the legs away from the posture (a zero action holds it).
    let moving = data.act.iter().filter(|a| a.abs() > 0.5).count();
    assert!(
        moving > data.act.len() / 10,
        "{moving} of {}",
        data.act.len()
    );
    // The same labels again from the same seed (collection is deterministic).
    let again = common::walking_expert_rows(
        model(),
        sim_core::env::EnvConfig::walking(8, 5),
        Default::default(),
        0.3,
        40,
    );
    assert_eq!(data, again);

    let dir = std::env::temp_dir().join(format!("tqw-warm-start-walking-{}", std::process::id()));
    let ws = WarmStart {
        envs: 8,
        steps: 40,
        noise_std: 0.3,
        dagger_rounds: 1,
        epochs: 60,
        action_std: 0.2,
        seed: 5,
        mode: Expert::Walking,
        expert_share: 0.5,
        expert: Default::default(),
        terrains: vec![],
        max_forward_speed_m_s: None,
    };
    let fit = DistillConfig {
        batch_size: 64,
        learning_rate: 1e-3,
        ..DistillConfig::default()
    };
    let logs = warm_start(model(), &ws, PpoConfig::default(), fit, &dir).unwrap();
    // On 320 rows (16 held out) the fit must learn, and hold out better than at start.
    let (first, last) = (logs[0].1, logs.last().unwrap().1);
    assert!(
        last.train_loss < 0.5 * first.train_loss && last.validation_loss < first.validation_loss,
        "the clone did not learn: {first:?} -> {last:?}"
    );
    let runner =
        OnPolicyRunner::resume(model(), EnvConfig::walking(8, 5), &dir, ResumeEnvs::Exact).unwrap();
    assert_eq!(runner.iteration(), 0);
    let _ = std::fs::remove_dir_all(dir);
}
