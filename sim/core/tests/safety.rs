//! The mode manager and the fail-safe in closed loop with the physics: transformations each way
//! with passenger randomisation, and fault injection (NaN IMU, frozen frames, a strong push, a joint
//! losing torque). The policy is the posture student (`sim_core::posture_policy`), so these results do
//! not depend on training.

use controller::failsafe::{Action, Condition};
use controller::frame::Command;
use controller::layout::LocomotionMode;
use controller::mode::ModeState;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::math::Vector;
use sim_core::closed_loop::{ClosedLoop, TraceRow};
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::PolicyData;
use sim_core::posture_policy::posture_student_bytes;
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::sensors::SensorNoise;
use sim_core::spawn::flat_closed_loop;

const WHEELED: LocomotionMode = LocomotionMode::Wheeled;
const WALKING: LocomotionMode = LocomotionMode::Walking;

fn closed_loop<'p>(
    model: &RobotModel,
    policy: &'p PolicyData,
    mode: LocomotionMode,
    seed: u64,
) -> ClosedLoop<'p> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let masses = PassengerConfig::REFERENCE.draw_masses(&mut rng);
    flat_closed_loop(model, policy, mode, masses, SensorNoise::NONE, seed)
}

fn setup() -> (RobotModel, PolicyData) {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy = PolicyData::from_bytes(posture_student_bytes()).unwrap();
    (model, policy)
}

/// Runs `seconds` with `cmd`; returns the rows.
fn run(cl: &mut ClosedLoop<'_>, seconds: f32, cmd: &Command) -> Vec<TraceRow> {
    (0..(seconds / 0.02).round() as usize)
        .map(|_| cl.tick(cmd))
        .collect()
}

/// One transformation from `from`: settle 1 s, request the other mode, wait up to 6 s. Returns the
/// time from the request to the end of the transformation (mode switched, state no longer
/// transforming), or why it failed.
fn transform(cl: &mut ClosedLoop<'_>, from: LocomotionMode) -> Result<f64, String> {
    let to = match from {
        WALKING => WHEELED,
        WHEELED => WALKING,
    };
    // Stand still for 2 s first, as the reference stops 2 s before its teleport.
    let settle = run(cl, 2.0, &Command::idle(from));
    if let Some(r) = settle.iter().find(|r| r.status.action >= Action::Hold) {
        return Err(format!(
            "fault {:?} before the request at {:.2} s",
            r.status.reason, r.t_s
        ));
    }
    let t0 = cl.world.time_s();
    for _ in 0..300 {
        let row = cl.tick(&Command::idle(to));
        if cl.fallen() {
            return Err(format!("fell at {:.2} s", row.t_s - t0));
        }
        if row.status.action >= Action::Hold {
            return Err(format!(
                "action {:?} reason {:?} margin {:.3} at {:.2} s",
                row.status.action,
                row.status.reason,
                row.status.stance_margin_m,
                row.t_s - t0
            ));
        }
        if row.status.mode == to && row.status.state != ModeState::Transforming {
            return Ok(row.t_s - t0);
        }
    }
    Err("did not finish in 6 s".into())
}

#[test]
fn hundred_transformations_each_way_finish_in_about_four_seconds_without_fall_or_fault() {
    let (model, policy) = setup();
    let mut worst = [0.0f64; 2];
    let mut failures = Vec::new();
    let mut slow = Vec::new();
    'seeds: for seed in 0..100 {
        let mut cl = closed_loop(&model, &policy, WHEELED, seed);
        for (k, from) in [WHEELED, WALKING].into_iter().enumerate() {
            match transform(&mut cl, from) {
                Ok(t) => {
                    worst[k] = worst[k].max(t);
                    // Planned: 4.0 s (the still time and the three moves), and the settle's wait
                    // for a robot still for 0.1 s (from walking up to 0.26 s more over these seeds).
                    if t > 4.3 {
                        slow.push(format!("seed {seed} from {from:?}: {t:.2} s"));
                    }
                }
                Err(e) => {
                    failures.push(format!("seed {seed}, from {from:?}: {e}"));
                    continue 'seeds;
                }
            }
        }
        // And it stays up in the new posture.
        let rows = run(&mut cl, 1.0, &Command::idle(WHEELED));
        if cl.fallen() || rows.iter().any(|r| r.status.action >= Action::Hold) {
            failures.push(format!(
                "seed {seed}: fault or fall after the transformations"
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    println!(
        "slowest transformation: wheeled->walking {:.2} s, walking->wheeled {:.2} s",
        worst[0], worst[1]
    );
    assert!(slow.is_empty(), "slower than 4.3 s:\n{}", slow.join("\n"));
}

/// Settles the robot 1 s in `mode`, then returns the loop ready for a fault.
fn resting<'p>(
    model: &RobotModel,
    policy: &'p PolicyData,
    mode: LocomotionMode,
    seed: u64,
) -> ClosedLoop<'p> {
    let mut cl = closed_loop(model, policy, mode, seed);
    let rows = run(&mut cl, 1.0, &Command::idle(mode));
    assert!(rows.iter().all(|r| r.status.action < Action::Hold));
    cl
}

fn first_tick_with(rows: &[TraceRow], f: impl Fn(&TraceRow) -> bool) -> Option<usize> {
    rows.iter().position(f)
}

#[test]
fn an_imu_giving_nan_holds_at_once_then_stops_without_a_fall() {
    let (model, policy) = setup();
    for mode in [WHEELED, WALKING] {
        let mut cl = resting(&model, &policy, mode, 3);
        let start = cl.world.ticks();
        cl.frame_filter = Some(Box::new(move |tick, f| {
            if tick >= start {
                f.imu.angular_velocity_rad_s[0] = f32::NAN;
            }
            true
        }));
        let rows = run(&mut cl, 3.0, &Command::idle(mode));
        // Detected on the first bad frame: Hold in that very tick.
        assert_eq!(rows[0].status.action, Action::Hold, "{mode:?}");
        assert_eq!(rows[0].status.reason, Some(Condition::FrameRejected));
        // SafeStop once the hold delay has run out (10 ticks), latched from then on.
        let stop = first_tick_with(&rows, |r| r.status.action == Action::SafeStop).unwrap();
        assert!((9..=11).contains(&stop), "{mode:?}: stop at tick {stop}");
        assert!(
            rows[stop..]
                .iter()
                .all(|r| r.status.action == Action::SafeStop)
        );
        assert!(!cl.fallen(), "{mode:?}: fell");
    }
}

#[test]
fn frozen_frames_hold_at_once_then_stop_without_a_fall() {
    let (model, policy) = setup();
    for mode in [WHEELED, WALKING] {
        let mut cl = resting(&model, &policy, mode, 4);
        let start = cl.world.ticks();
        let mut frozen = None;
        cl.frame_filter = Some(Box::new(move |tick, f| {
            if tick >= start {
                *f = *frozen.get_or_insert(*f);
            }
            true
        }));
        let rows = run(&mut cl, 3.0, &Command::idle(mode));
        // The first copy is new; the second is the first stale frame: Hold in that tick.
        assert_eq!(rows[0].status.action, Action::None, "{mode:?}");
        assert_eq!(rows[1].status.action, Action::Hold, "{mode:?}");
        assert_eq!(rows[1].status.reason, Some(Condition::FrameRejected));
        let stop = first_tick_with(&rows, |r| r.status.action == Action::SafeStop).unwrap();
        assert!((10..=12).contains(&stop), "{mode:?}: stop at tick {stop}");
        assert!(!cl.fallen(), "{mode:?}: fell");
    }
}

#[test]
fn frames_that_stop_arriving_hold_then_stop_without_a_fall() {
    let (model, policy) = setup();
    let mut cl = resting(&model, &policy, WHEELED, 5);
    let start = cl.world.ticks();
    cl.frame_filter = Some(Box::new(move |tick, _| tick < start));
    let rows = run(&mut cl, 3.0, &Command::idle(WHEELED));
    assert_eq!(rows[0].status.action, Action::Hold);
    assert_eq!(rows[0].status.reason, Some(Condition::FrameMissing));
    let stop = first_tick_with(&rows, |r| r.status.action == Action::SafeStop).unwrap();
    assert!((9..=11).contains(&stop), "stop at tick {stop}");
    assert!(!cl.fallen());
}

#[test]
fn a_strong_push_warns_in_the_tick_it_is_felt_and_the_robot_stays_up() {
    let (model, policy) = setup();
    let mut cl = resting(&model, &policy, WHEELED, 6);
    // 400 N sideways on the passenger for 0.3 s (a person shoving the chair hard).
    cl.push_n = Vector::new(0.0, 400.0, 0.0);
    let mut rows = run(&mut cl, 0.3, &Command::idle(WHEELED));
    cl.push_n = Vector::ZERO;
    rows.extend(run(&mut cl, 3.0, &Command::idle(WHEELED)));
    let felt =
        first_tick_with(&rows, |r| r.status.action == Action::Warn).expect("the push is detected");
    let peak = rows.iter().map(|r| r.status.action).max().unwrap();
    println!(
        "push detected after {:.2} s as reason {:?}",
        rows[felt].t_s - rows[0].t_s,
        rows[felt].status.reason
    );
    // Felt as a lifted wheel (negative stance margin) or a high body rate, both warnings.
    let warnings = [
        Condition::StanceMargin,
        Condition::AngularRateHigh,
        Condition::TiltHigh,
    ];
    assert!(
        warnings
            .iter()
            .any(|&c| rows[felt].status.reason == Some(c))
    );
    assert!(felt <= 15, "detected late: tick {felt}");
    assert_eq!(peak, Action::Warn, "a push is not a stop");
    assert!(!cl.fallen(), "fell");
}

#[test]
fn a_joint_losing_torque_is_found_by_its_drive_reading_long_before_the_tracking_check() {
    use controller::failsafe::drive::{DRIVE_COMMANDS_KEPT, DRIVE_DEAD_TICKS};
    let (model, policy) = setup();
    let mut cl = resting(&model, &policy, WHEELED, 7);
    // Healthy and at rest, the calf's drive holds its share of the load: its reading is what the
    // PD law gives at the frame's angle.
    run(&mut cl, 0.2, &Command::idle(WHEELED));
    let frame = cl.last_frame.expect("a frame");
    let out = cl.last_output.expect("an output");
    let calf = &controller::layout::JOINTS[12];
    let law = calf.drive_torque_nm(
        out.targets()[12],
        out.kp_nm_rad[12],
        out.kd_nm_s_rad[12],
        frame.joint_position_rad[12],
        frame.joint_velocity_rad_s[12],
    );
    assert!(
        frame.joint_torque_nm[12].abs() > 1.0,
        "the calf carries load"
    );
    assert!(
        (frame.joint_torque_nm[12] - law).abs() < 0.2 * law.abs().max(5.0),
        "reading {} vs the PD law's {law}",
        frame.joint_torque_nm[12]
    );
    // The front-left calf's drive dies; the folded calf swings down under gravity.
    cl.world.joint_faults[12] = sim_core::robot::JointFault::NoTorque;
    let rows = run(&mut cl, 3.0, &Command::idle(WHEELED));
    assert_eq!(
        cl.last_frame.unwrap().joint_torque_nm[12],
        0.0,
        "a dead drive reads nothing"
    );
    let limit = controller::failsafe::checks::TRACKING_ERROR_LIMIT_RAD;
    let lag = first_tick_with(&rows, |r| (r.q[12] - r.targets[12]).abs() > limit)
        .expect("the calf falls behind its target");
    let stop = first_tick_with(&rows, |r| r.status.action == Action::SafeStop).unwrap();
    assert_eq!(rows[stop].status.reason, Some(Condition::DriveFault));
    // Found once the calf has sagged far enough for its PD law to ask a tenth of its effort limit,
    // after the starved ticks; the tracking check would have waited for 0.5 s past `lag`.
    let within = DRIVE_COMMANDS_KEPT + usize::from(DRIVE_DEAD_TICKS) + 5;
    assert!(
        stop <= within,
        "stop at tick {stop}, the error passed 0.5 rad at {lag}"
    );
    assert!(stop < lag + 25);
    assert!(!cl.fallen(), "fell");
}
