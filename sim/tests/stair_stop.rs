//! A safe stop on a staircase, in closed loop (`docs/design.md`, "A stop that holds on a step"): the
//! shipped student walks up and down a flight of 0.15 m risers, and a stop latches mid-flight. The
//! controller's stop keeps the robot up for 10 s where the old one, holding the flat-ground walking
//! posture, tips it over (the old stop is replayed here by driving the posture after the stop tick,
//! as the controller did before this change).

use controller::failsafe::{Action, Condition};
use controller::frame::{Command, SensorFrame};
use controller::layout::{JOINTS, LocomotionMode, NUM_JOINTS, WALKING_POSE_RAD};
use controller::mode::ModeState;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim::staircase::{StaircaseOptions, staircase_command, staircase_terrain, world_on_approach};
use sim_core::closed_loop::ClosedLoop;
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::{PolicyData, fixture_policy};
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::sensors::SensorNoise;
use sim_core::spawn::actuator_frame;

const WALKING: LocomotionMode = LocomotionMode::Walking;

/// The student on the approach of a 0.15 m / 0.28 m staircase, facing up it.
fn on_the_approach<'p>(model: &RobotModel, policy: &'p PolicyData, seed: u64) -> ClosedLoop<'p> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let masses = PassengerConfig::REFERENCE.draw_masses(&mut rng);
    let (world, _) = world_on_approach(
        model,
        &StaircaseOptions {
            riser_m: 0.15,
            tread_m: 0.28,
            ..StaircaseOptions::default()
        },
        masses,
    );
    ClosedLoop::new(
        world,
        controller::Controller::new(policy.policy()).with_initial_mode(WALKING),
        SensorNoise::NONE,
        PassengerConfig::REFERENCE,
        seed,
    )
}

fn walk_command(cl: &ClosedLoop<'_>) -> Command {
    let yaw = sim_core::closed_loop::rpy(cl.world.base_pose().rotation)[2];
    let [vx_m_s, vy_m_s, yaw_rate_rad_s] = staircase_command(0.5, yaw);
    Command {
        vx_m_s,
        vy_m_s,
        yaw_rate_rad_s,
        ..Command::idle(WALKING)
    }
}

/// Walks until the base passes `x_m` (at most 30 s); panics on a fall.
fn walk_to(cl: &mut ClosedLoop<'_>, x_m: f32) {
    for _ in 0..1500 {
        if cl.world.base_pose().translation.x >= x_m {
            return;
        }
        let c = walk_command(cl);
        cl.tick(&c);
        assert!(!cl.fallen(), "fell walking to x = {x_m}");
    }
    panic!("did not reach x = {x_m}");
}

/// How the stop is carried out after its first tick.
#[derive(Clone, Copy, Debug, PartialEq)]
enum AfterStop {
    /// The controller's own stop.
    Controller,
    /// The old stop: the walking posture held with the posture damping, as the controller drove it
    /// (rate-limited from the last targets) before this change.
    PostureHold,
}

/// Runs 10 s after a stop raised in this tick by `fault` (on this tick's frame only); returns
/// whether the robot fell.
fn stop_and_hold(cl: &mut ClosedLoop<'_>, fault: fn(&mut SensorFrame), after: AfterStop) -> bool {
    let stop_tick = cl.world.ticks();
    cl.frame_filter = Some(Box::new(move |tick, frame| {
        if tick == stop_tick {
            fault(frame);
        }
        true
    }));
    let mut targets = cl.last_output.map_or(WALKING_POSE_RAD, |o| o.targets());
    for k in 0..500 {
        let c = walk_command(cl);
        let stopped = cl
            .last_output
            .is_some_and(|o| o.status.state == ModeState::SafeStop);
        if after == AfterStop::PostureHold && k > 0 && stopped {
            cl.tick_driven(&c, &mut |_, _| {
                // The old stop: towards the posture at the pipeline's rate limit (0.05 rad per
                // tick is well above it for these small moves; the wheels braked).
                for (j, t) in targets.iter_mut().enumerate().take(NUM_JOINTS) {
                    if JOINTS[j].is_position() {
                        *t += (WALKING_POSE_RAD[j] - *t).clamp(-0.05, 0.05);
                    } else {
                        *t = 0.0;
                    }
                }
                let mut out = actuator_frame(&targets, WALKING);
                for (i, j) in JOINTS.iter().enumerate() {
                    if j.is_position() {
                        out.kd_nm_s_rad[i] =
                            out.kd_nm_s_rad[i].max(controller::POSTURE_KD_NM_S_RAD);
                    }
                }
                out
            });
        } else {
            let row = cl.tick(&c);
            if k == 0 {
                assert_eq!(
                    row.status.action,
                    Action::SafeStop,
                    "the fault stops the robot"
                );
            }
            targets = row.targets;
        }
        if cl.fallen() {
            return true;
        }
    }
    false
}

fn setup() -> (RobotModel, PolicyData) {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy = PolicyData::load(&fixture_policy("student.postcard")).unwrap();
    (model, policy)
}

fn gyro_spike(frame: &mut SensorFrame) {
    frame.imu.angular_velocity_rad_s = [0.0, 0.0, 5.0];
}

/// The stops of seeds 1-5 mid-ascent, each raised by one frame with a 5 rad/s gyro spike (a
/// latched `AngularRateExcessive` stop with the policy and its inputs healthy): returns per seed
/// whether the robot fell within 10 s and how far the base moved along x, m.
fn stops_mid_ascent(after: AfterStop) -> Vec<(bool, f32)> {
    let (model, policy) = setup();
    let stairs = staircase_terrain(&StaircaseOptions {
        riser_m: 0.15,
        tread_m: 0.28,
        ..StaircaseOptions::default()
    })
    .1;
    (1..=5)
        .map(|seed| {
            let mut cl = on_the_approach(&model, &policy, seed);
            walk_to(&mut cl, -stairs.flight_foot_m() + 1.0);
            let x0 = cl.world.base_pose().translation.x;
            let fell = stop_and_hold(&mut cl, gyro_spike, after);
            if after == AfterStop::Controller {
                let status = cl.last_output.unwrap().status;
                assert_eq!(
                    (status.state, status.reason),
                    (ModeState::SafeStop, Some(Condition::AngularRateExcessive)),
                    "seed {seed}: the stop stays latched"
                );
            }
            (fell, cl.world.base_pose().translation.x - x0)
        })
        .collect()
}

#[test]
fn a_stop_mid_ascent_keeps_the_student_up_where_the_posture_hold_tips_it_over() {
    let controller = stops_mid_ascent(AfterStop::Controller);
    for (seed, (fell, moved_m)) in (1..).zip(&controller) {
        assert!(!fell, "seed {seed}: fell in the controller's stop");
        // The student at zero command drifts down a few treads before it stands (no standing on
        // stairs in its training yet), but it stays on the flight.
        assert!(moved_m.abs() < 2.0, "seed {seed}: moved {moved_m:.2} m");
    }
    let posture = stops_mid_ascent(AfterStop::PostureHold);
    let falls = posture.iter().filter(|(fell, _)| *fell).count();
    assert!(
        falls >= 3,
        "the flat-ground posture hold fell in {falls} of 5: the story no longer shows the difference"
    );
}
