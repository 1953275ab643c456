//! The robot choosing its own mode, in closed loop with the shipped student
//! (`controller::mode_select`, `docs/design.md`, "Mode selection"): rolling towards a staircase it
//! stops short of the first riser, backs up, transforms and walks on; walking on open flat ground
//! it transforms and rolls; it never asks for a switch while it transforms or moves fast; and it
//! backs up no faster than asked and stands at a standing command.

use controller::frame::{Command, ModeRequest};
use controller::layout::LocomotionMode;
use controller::mode::ModeState;
use sim::staircase::{StaircaseOptions, staircase_terrain};
use sim_core::closed_loop::{ClosedLoop, rpy};
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::{PolicyData, fixture_policy};
use sim_core::robot::{MassRandomisation, RobotModel, default_urdf_path};
use sim_core::sensors::SensorNoise;
use sim_core::spawn::world_at;
use sim_core::terrain::Terrain;
use sim_core::world::PhysicsConfig;

fn student() -> (RobotModel, PolicyData) {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy = PolicyData::load(&fixture_policy("student.postcard")).unwrap();
    (model, policy)
}

/// The student in `mode`'s posture at `start` (x m, y m, yaw rad) on `terrain`, with `noise` on the
/// sensors and the selector told the scan's.
fn closed_loop<'p>(
    model: &RobotModel,
    policy: &'p PolicyData,
    terrain: Terrain,
    mode: LocomotionMode,
    start: [f32; 3],
    seed: u64,
    noise: SensorNoise,
) -> ClosedLoop<'p> {
    let world = world_at(
        model,
        terrain,
        mode,
        start,
        MassRandomisation::default(),
        PhysicsConfig::default(),
    );
    let controller = controller::Controller::new(policy.policy())
        .with_initial_mode(mode)
        .with_scan_noise_m(noise.height_m);
    ClosedLoop::new(world, controller, noise, PassengerConfig::REFERENCE, seed)
}

/// The student rolling in the wheeled posture 3 m before the first riser of a 0.15 m staircase
/// along +x; returns the loop and that riser's x, m.
fn wheeled_before_staircase<'p>(
    model: &RobotModel,
    policy: &'p PolicyData,
    seed: u64,
    noise: SensorNoise,
) -> (ClosedLoop<'p>, f32) {
    let (terrain, stairs) = staircase_terrain(&StaircaseOptions {
        riser_m: 0.15,
        ..StaircaseOptions::default()
    });
    let first_riser_x = -stairs.flight_foot_m();
    let start = [first_riser_x - 3.0, 0.0, 0.0];
    let cl = closed_loop(
        model,
        policy,
        terrain,
        LocomotionMode::Wheeled,
        start,
        seed,
        noise,
    );
    (cl, first_riser_x)
}

/// Forward at `speed_m_s` along +x, the mode left to the robot.
fn auto_command(cl: &ClosedLoop<'_>, speed_m_s: f32) -> Command {
    let yaw = rpy(cl.world.base_pose().rotation)[2];
    Command {
        vx_m_s: speed_m_s,
        vy_m_s: 0.0,
        yaw_rate_rad_s: (-1.5 * yaw).clamp(-0.5, 0.5),
        requested_mode: ModeRequest::Auto,
        stop: false,
        reset: false,
    }
}

#[test]
fn rolling_towards_stairs_the_robot_stops_short_transforms_and_walks() {
    rolls_to_stairs_stops_short_transforms_and_walks(SensorNoise::NONE);
}

#[test]
fn with_the_reference_s_sensor_noise_too() {
    // The scan's rays +-0.1 m: the selector low-passes them (`controller::mode_select::filter`).
    rolls_to_stairs_stops_short_transforms_and_walks(SensorNoise::REFERENCE);
}

fn rolls_to_stairs_stops_short_transforms_and_walks(noise: SensorNoise) {
    let (model, policy) = student();
    let (mut cl, first_riser_x) = wheeled_before_staircase(&model, &policy, 1, noise);
    let mut transformation_started_x = None;
    let mut stops = 0;
    let mut was_stopping = false;
    let mut fastest_rolling_m_s = 0.0f32;
    let mut walking_at = None;
    for tick in 0..2500 {
        let command = auto_command(&cl, 1.0);
        let row = cl.tick(&command);
        assert!(!cl.fallen(), "fell at tick {tick}");
        let x = cl.world.base_pose().translation.x;
        let stopping = cl
            .controller
            .mode_advice()
            .is_some_and(|a| a.speed_limit_m_s == 0.0);
        if stopping && !was_stopping {
            stops += 1;
        }
        was_stopping = stopping;
        if row.status.state == ModeState::Transforming {
            transformation_started_x.get_or_insert(x);
        } else if row.status.mode == LocomotionMode::Wheeled {
            fastest_rolling_m_s = fastest_rolling_m_s.max(row.body_vel[0]);
        }
        if row.status.mode == LocomotionMode::Walking && row.status.state == ModeState::Walking {
            walking_at.get_or_insert(tick);
            // Walking on: the front feet reach the first riser.
            if x > first_riser_x - 0.2 {
                let started = transformation_started_x.expect("transformed first");
                // The transformation started with the riser at least 0.8 m ahead (the scan's
                // reach: the robot backed up until it saw none of it); measured 0.87 m.
                assert!(
                    first_riser_x - started > 0.8,
                    "started {:.2} m short of the riser",
                    first_riser_x - started
                );
                // It rolled no faster than it could stop from with the rider's ramp
                // (the cap 0.44 m/s, measured at most 0.46), asked for 1 m/s.
                let cap = controller::mode_select::max_rolling_speed_m_s(0.8);
                assert!(
                    fastest_rolling_m_s < cap + 0.05,
                    "{fastest_rolling_m_s} m/s"
                );
                // One stop, for the stairs (none for a noisy reading of the flat floor).
                assert_eq!(stops, 1);
                return;
            }
        }
    }
    panic!(
        "did not walk to the stairs: transformation from {transformation_started_x:?}, walking from tick {walking_at:?}"
    );
}

#[test]
fn walking_on_open_flat_ground_the_robot_transforms_and_rolls() {
    walks_on_flat_ground_transforms_once_and_rolls(SensorNoise::NONE);
}

#[test]
fn walking_on_open_flat_ground_with_the_reference_s_sensor_noise_too() {
    walks_on_flat_ground_transforms_once_and_rolls(SensorNoise::REFERENCE);
}

fn walks_on_flat_ground_transforms_once_and_rolls(noise: SensorNoise) {
    let (model, policy) = student();
    let mode = LocomotionMode::Walking;
    let mut cl = closed_loop(&model, &policy, Terrain::flat(), mode, [0.0; 3], 2, noise);
    let mut switches = 0;
    let mut last_mode = mode;
    for tick in 0..1500 {
        let row = cl.tick(&auto_command(&cl, 0.5));
        assert!(!cl.fallen(), "fell at tick {tick}");
        if row.status.mode != last_mode {
            switches += 1;
            last_mode = row.status.mode;
        }
        if let Some(advice) = cl.controller.mode_advice()
            && advice.mode != row.status.mode
        {
            // A switch is asked for only while slow and not transforming.
            let speed = (row.body_vel[0].powi(2) + row.body_vel[1].powi(2)).sqrt();
            assert!(
                speed < controller::mode_select::SWITCH_SPEED_LIMIT_M_S + 0.1,
                "tick {tick}: {speed} m/s"
            );
        }
    }
    // 4 m of walking (about 8 s), the 4 s transformation, then rolling to the end; once.
    assert_eq!(last_mode, LocomotionMode::Wheeled);
    assert_eq!(switches, 1);
    let x = cl.world.base_pose().translation.x;
    assert!(x > 6.0, "rolled to x {x:.2} m");
}

// The back-up is the controller's (`controller::reverse`): the policy, trained on forward commands
// only, ran away backwards at up to 0.8 m/s after it, under a standing command.
#[test]
fn a_standing_command_stops_the_back_up() {
    let (model, policy) = student();
    let (mut cl, _) = wheeled_before_staircase(&model, &policy, 3, SensorNoise::NONE);
    // Roll at the stairs until the selector backs the robot away from them.
    let backing = (0..1500).any(|_| {
        cl.tick(&auto_command(&cl, 1.0));
        cl.controller
            .mode_advice()
            .is_some_and(|a| a.back_up_m_s > 0.0)
    });
    assert!(backing, "never backed up");
    // Backing up for 2 s: no faster than asked (0.2 m/s; measured at most 0.17). The policy,
    // asked for it, ran away backwards at 0.83 m/s.
    let mut fastest_back_m_s = 0.0f32;
    for _ in 0..100 {
        let row = cl.tick(&auto_command(&cl, 1.0));
        assert!(!cl.fallen());
        fastest_back_m_s = fastest_back_m_s.max(-row.body_vel[0]);
    }
    assert!(
        cl.controller
            .mode_advice()
            .is_some_and(|a| a.back_up_m_s > 0.0),
        "still backing up"
    );
    assert!(fastest_back_m_s < 0.25, "{fastest_back_m_s} m/s backwards");
    // The operator asks to stand (no heading hold either: any motion asked for backs up): after
    // the ramp's stop (0.2 m/s at 0.5 m/s^2) the policy holds the robot (measured 0.01 m of drift
    // over the next 5 s), and it does not transform.
    let stand = Command {
        yaw_rate_rad_s: 0.0,
        ..auto_command(&cl, 0.0)
    };
    let mut x_at_1_s = 0.0;
    for tick in 0..300 {
        cl.tick(&stand);
        assert!(!cl.fallen());
        if tick == 50 {
            x_at_1_s = cl.world.base_pose().translation.x;
        }
    }
    let drift_m = cl.world.base_pose().translation.x - x_at_1_s;
    assert!(drift_m.abs() < 0.05, "drifted {drift_m:.3} m");
    assert_eq!(cl.controller.modes().mode(), LocomotionMode::Wheeled);
    assert!(!cl.controller.modes().is_transforming());
}
