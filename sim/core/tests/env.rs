//! The training environment: shapes, rewards, terminations, time-outs, commands and curriculum.

use controller::layout::{ActionKind, STUDENT_OBS_DIM};
use sim_core::env::{
    Curriculum, CurriculumConfig, EndCause, EnvConfig, REWARD_TERMS, RewardWeights, VecEnv,
};
use sim_core::robot::{RobotModel, default_urdf_path};

fn model() -> RobotModel {
    RobotModel::from_urdf_file(&default_urdf_path()).unwrap()
}

#[test]
fn shapes_follow_the_layout() {
    let mut env = VecEnv::new(
        model(),
        EnvConfig {
            shadow: Some(ActionKind::Student),
            ..EnvConfig::wheeled(3, 1)
        },
    );
    assert_eq!(env.obs_dim(), ActionKind::Wheeled.obs_dim());
    assert_eq!(env.observations().len(), 3 * 247);
    assert_eq!(env.shadow_observations().len(), 3 * STUDENT_OBS_DIM);
    let r = env.step(&[0.0; 3 * 16]);
    assert_eq!(
        (r.rewards.len(), r.dones.len(), r.timeouts.len()),
        (3, 3, 3)
    );
    assert!(env.observations().iter().all(|x| x.is_finite()));
    // The student observation carries the wheeled one-hot at its end.
    let s = &env.shadow_observations()[..STUDENT_OBS_DIM];
    assert_eq!(&s[STUDENT_OBS_DIM - 2..], &[1.0, 0.0]);
    assert_eq!(env.student_actions().len(), 3 * 20);
}

#[test]
fn holding_the_posture_times_out_after_twenty_seconds_with_positive_reward() {
    // Zero actions hold the wheeled posture on gentle slopes: no fall, the episode ends by time-out at
    // 1000 steps, and the tracking terms keep the return positive.
    let mut cfg = EnvConfig::wheeled(2, 5);
    cfg.curriculum.max_initial_level = 0;
    cfg.curriculum.enabled = false;
    let mut env = VecEnv::new(model(), cfg);
    let mut ends = Vec::new();
    for step in 1..=1000 {
        let r = env.step(&[0.0; 2 * 16]);
        assert!(r.rewards.iter().all(|x| x.is_finite()));
        if step < 1000 {
            assert!(
                r.dones.iter().all(|d| !d),
                "ended early at step {step}: {:?}",
                r.episodes
            );
        }
        ends.extend(r.episodes);
    }
    assert_eq!(ends.len(), 2);
    for e in ends {
        assert!(e.timed_out() && e.steps == 1000);
        assert!(e.return_ > 0.0, "{e:?}");
        let terms: f32 = e.terms.iter().sum();
        assert!(
            (terms - e.return_).abs() < 1e-2 * e.return_.abs().max(1.0),
            "terms add up to the return"
        );
    }
}

/// Large sinusoidal actions on hips, thighs and calves of environments 0 and 1; environments 2
/// and 3 hold the walking posture (a zero action).
fn flailing_and_still(step: usize) -> Vec<f32> {
    (0..4 * 12)
        .map(|k| {
            if k < 2 * 12 {
                8.0 * ((k * 7 + step * 13) as f32).sin()
            } else {
                0.0
            }
        })
        .collect()
}

#[test]
fn flailing_walker_falls_and_is_reset() {
    // Large random actions knock the walking robot over: falls (a tilt or a body on the ground), not
    // time-outs or rejected frames, and each fallen environment starts again: its world from tick 0,
    // its base upright over the ground, its episode counter from 1.
    let mut env = VecEnv::new(model(), EnvConfig::walking(4, 2));
    let mut falls = 0;
    for step in 0..300 {
        let r = env.step(&flailing_and_still(step));
        for e in &r.episodes {
            assert!(e.env < 2, "an environment that stood still ended: {e:?}");
            assert!(
                matches!(e.cause, EndCause::Tilted | EndCause::BodyContact),
                "not a fall: {e:?}"
            );
            falls += 1;
            let world = env.world(e.env);
            assert!(
                world.ticks() <= 1,
                "world not reset: tick {}",
                world.ticks()
            );
            let [roll, pitch, _] = sim_core::closed_loop::rpy(world.base_pose().rotation);
            assert!(roll.abs() < 0.05 && pitch.abs() < 0.05, "{roll} {pitch}");
        }
        assert!(env.observations().iter().all(|x| x.is_finite()));
    }
    assert!(falls >= 2, "{falls} falls");
}

#[test]
fn a_termination_weight_prices_each_early_end_once() {
    // Two flailing walkers and two that stand still, over episodes of 2 s: each episode that ends
    // early carries the termination price (-200, times the 0.02 s step) once in its `termination`
    // term, and each time-out never. Both kinds of end occur.
    let weight = -200.0;
    let rewards = RewardWeights::WALKING.with("termination", weight).unwrap();
    let mut env = VecEnv::new(
        model(),
        EnvConfig {
            rewards,
            episode_s: 2.0,
            ..EnvConfig::walking(4, 2)
        },
    );
    let k = REWARD_TERMS
        .iter()
        .position(|t| *t == "termination")
        .unwrap();
    let (mut falls, mut time_outs) = (0, 0);
    for step in 0..300 {
        for e in env.step(&flailing_and_still(step)).episodes {
            let expected = if e.timed_out() { 0.0 } else { weight * 0.02 };
            assert!((e.terms[k] - expected).abs() < 1e-4, "{e:?}");
            falls += usize::from(!e.timed_out());
            time_outs += usize::from(e.timed_out());
        }
    }
    assert!(
        falls > 0 && time_outs >= 4,
        "{falls} falls, {time_outs} time-outs"
    );
}

#[test]
fn reward_weights_are_set_by_term_name() {
    for (k, name) in REWARD_TERMS.iter().enumerate() {
        let w = RewardWeights::WALKING.with(name, 7.0).unwrap().as_array();
        assert_eq!(w[k], 7.0, "{name}");
        let mut rest = RewardWeights::WALKING.as_array();
        rest[k] = 7.0;
        assert_eq!(w, rest, "{name} moved another term");
    }
    assert!(RewardWeights::WALKING.with("feet_air", 1.0).is_none());
}

#[test]
fn reward_weights_match_the_reference() {
    let w = RewardWeights::WALKING.as_array();
    assert_eq!(
        w,
        [
            1.0, 0.5, -2.0, -0.05, -1e-5, -2.5e-7, -0.01, 0.125, -1.0, 0.0
        ]
    );
    assert_eq!(REWARD_TERMS.len(), w.len());
    let wheeled = RewardWeights::WHEELED.as_array();
    assert_eq!(
        &wheeled[7..9],
        &[0.0, 0.0],
        "walking-only terms off in wheeled mode (paper 4.4)"
    );
}

#[test]
fn at_every_level_spreads_fixed_levels_over_all_ten() {
    // The cloning collections' and the evaluation's environments: levels 6-9 too, which the
    // curriculum's start (0-5) never reaches within a collection, and no curriculum moving them.
    let cfg = EnvConfig::walking(60, 3).at_every_level();
    assert!(!cfg.curriculum.enabled);
    let env = VecEnv::new(model(), cfg);
    let levels = env.levels();
    assert!(levels.iter().all(|&l| l < 10));
    let high = levels.iter().filter(|&&l| l >= 6).count();
    assert!((15..=35).contains(&high), "{high} of 60 at levels 6-9");
    let training = VecEnv::new(model(), EnvConfig::walking(60, 3));
    assert!(training.levels().iter().all(|&l| l <= 5));
}

#[test]
fn at_levels_keeps_every_environment_in_its_range() {
    // The hard rows of a cloning collection and an evaluation of the long course's hardest tiles.
    let cfg = EnvConfig::walking(40, 3).at_levels(7, 9);
    assert!(!cfg.curriculum.enabled);
    let levels = VecEnv::new(model(), cfg).levels();
    assert!(levels.iter().all(|l| (7..=9).contains(l)), "{levels:?}");
    for l in 7..=9 {
        assert!(levels.contains(&l), "level {l} missing from {levels:?}");
    }
    // A range past the top is clamped to the levels that exist.
    let top = VecEnv::new(model(), EnvConfig::walking(8, 3).at_levels(12, 20)).levels();
    assert!(top.iter().all(|&l| l == 9), "{top:?}");
}

#[test]
fn curriculum_promotes_demotes_and_wraps() {
    use rand::SeedableRng;
    let cfg = CurriculumConfig::walking();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut c = Curriculum { level: 3 };
    c.update(&cfg, 4.5, 1.0, 20.0, &mut rng);
    assert_eq!(c.level, 4, "walked out of the 8 m tile");
    c.update(&cfg, 2.0, 1.0, 20.0, &mut rng);
    assert_eq!(c.level, 3, "less than half of the commanded 20 m");
    c.update(&cfg, 3.9, 0.1, 20.0, &mut rng);
    assert_eq!(c.level, 3, "neither");
    let mut top = Curriculum { level: 9 };
    top.update(&cfg, 5.0, 1.0, 20.0, &mut rng);
    assert!(top.level < 10, "beyond the top: a random level");
}

#[test]
fn a_faster_command_range_commands_past_the_reference_speed() {
    // The reference samples forward commands in 0..1 m/s; a teacher cloned for the accelerated
    // course samples up to its own maximum, and never past it.
    let fastest = |cfg: EnvConfig| {
        let env = VecEnv::new(model(), cfg);
        env.commands().iter().map(|c| c[0]).fold(0.0f32, f32::max)
    };
    let reference = fastest(EnvConfig::wheeled(64, 3));
    let faster = fastest(EnvConfig::wheeled(64, 3).with_max_forward_speed(1.5));
    assert!(reference <= 1.0, "reference {reference}");
    assert!(faster > 1.0 && faster <= 1.5, "faster {faster}");
}

#[test]
fn on_a_staircase_the_robot_starts_and_is_sent_along_the_flight() {
    use sim_core::terrain::SubTerrain;
    let env = VecEnv::new(
        model(),
        EnvConfig::walking(32, 5)
            .on_terrains(&[SubTerrain::Staircase, SubTerrain::SunkenStaircase]),
    );
    // Within 0.2 rad of +x or -x (a person drives a wheelchair straight up or down a flight), on
    // the landing (0.1 m of the centre), and at most 0.1 m/s sideways (the heading, drawn apart
    // from the start's yaw, may turn the robot round on the landing first).
    let along = |yaw: f32| yaw.abs().min(core::f32::consts::PI - yaw.abs());
    for (i, c) in env.commands().iter().enumerate() {
        let pose = env.world(i).base_pose();
        let yaw = sim_core::closed_loop::rpy(pose.rotation)[2];
        assert!(along(yaw) <= 0.2 + 1e-4, "env {i}: yaw {yaw}");
        assert!(
            pose.translation.x.abs() <= 0.1 + 1e-4,
            "env {i}: x {}",
            pose.translation.x
        );
        assert!(c[1].abs() <= 0.1 + 1e-6, "env {i}: vy {}", c[1]);
    }
    // Elsewhere: any heading and the reference's lateral range.
    let env = VecEnv::new(
        model(),
        EnvConfig::walking(32, 5).on_terrains(&[SubTerrain::Boxes]),
    );
    let sideways = env
        .commands()
        .iter()
        .map(|c| c[1].abs())
        .fold(0.0f32, f32::max);
    assert!(sideways > 0.5, "{sideways} m/s");
}

#[test]
fn the_covering_terrain_set_spans_both_sets() {
    use sim_core::terrain::{COURSE_SET, ROUGH_SET, TerrainSetName};
    let both = TerrainSetName::Both.set();
    for (b, r, c) in [
        (
            both.step_height_m,
            ROUGH_SET.step_height_m,
            COURSE_SET.step_height_m,
        ),
        (
            both.box_height_m,
            ROUGH_SET.box_height_m,
            COURSE_SET.box_height_m,
        ),
        (
            both.rough_noise_m,
            ROUGH_SET.rough_noise_m,
            COURSE_SET.rough_noise_m,
        ),
        (both.slope, ROUGH_SET.slope, COURSE_SET.slope),
    ] {
        assert_eq!(b, [r[0].min(c[0]), r[1].max(c[1])]);
    }
    assert_eq!(both.step_height_m, [0.01, 0.15]);
    assert_eq!(TerrainSetName::Rough.set(), ROUGH_SET);
    assert_eq!(TerrainSetName::Course.set(), COURSE_SET);
}

#[test]
fn an_ended_episode_hands_over_the_observation_it_ended_on() {
    // Episodes of 10 steps under one constant action: at step 10 every environment times out and is
    // reset. The observation it ended on still feeds that action back (the `actions` term), the reset
    // one starts from zero.
    let mut cfg = EnvConfig::walking(3, 4);
    cfg.episode_s = 0.19; // 10 ticks of 20 ms, short of the rounding of 10 x 0.02
    cfg.curriculum.max_initial_level = 0;
    let mut env = VecEnv::new(model(), cfg);
    let (obs_dim, action_dim) = (env.obs_dim(), env.action_dim());
    let offset: usize = ActionKind::Walking
        .terms()
        .iter()
        .take_while(|t| t.name != "actions")
        .map(|t| t.dim)
        .sum();
    let action = [0.25f32; 3 * 12];
    for _ in 1..10 {
        let r = env.step(&action);
        assert!(r.episodes.is_empty() && r.final_observations.is_empty());
    }
    let r = env.step(&action);
    assert_eq!(r.episodes.len(), 3);
    assert!(r.episodes.iter().all(|e| e.timed_out()));
    assert_eq!(r.final_observations.len(), 3 * obs_dim);
    for (k, e) in r.episodes.iter().enumerate() {
        let last = &r.final_observations[k * obs_dim..(k + 1) * obs_dim];
        let first = &env.observations()[e.env * obs_dim..(e.env + 1) * obs_dim];
        assert!(last.iter().all(|x| x.is_finite()));
        assert_eq!(&last[offset..offset + action_dim], &[0.25; 12]);
        assert_eq!(&first[offset..offset + action_dim], &[0.0; 12]);
    }
}

#[test]
fn the_urdf_text_builds_the_model_its_file_does() {
    // The Python package builds its robot from the fixture's text, compiled in.
    let text = std::fs::read_to_string(default_urdf_path()).unwrap();
    let from_text = RobotModel::from_urdf_str(&text).unwrap();
    assert_eq!(format!("{from_text:?}"), format!("{:?}", model()));
    assert!(RobotModel::from_urdf_str("<robot name='x'></robot>").is_err());
}
