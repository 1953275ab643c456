//! `Controller::step`: never panics, always finite and inside the limits, holds on bad input, and is
//! bit-for-bit deterministic.

use controller::frame::{ActuatorFrame, Command, FrameError, SensorFrame};
use controller::layout::{
    INTERMEDIATE_POSE_RAD, LocomotionMode, NUM_POSITION_JOINTS, WHEELED_POSE_RAD,
};
use controller::status::StepFault;
use controller::time::{CONTROL_PERIOD, Instant};
use proptest::prelude::*;
use tqw_tests::strategies::{command, sensor_frame};
use tqw_tests::{LoadedPolicy, assert_output_within_limits};

fn student() -> LoadedPolicy {
    LoadedPolicy::untrained_student()
}

/// A deterministic input sequence: a robot at rest in the intermediate pose with slowly varying
/// readings, commands changing every 25 ticks and the mode switching once.
fn scripted(tick: u32) -> (SensorFrame, Command) {
    let t = tick as f32 * 0.02;
    let mut f = SensorFrame::resting(
        tick,
        Instant::from_micros(u64::from(tick) * CONTROL_PERIOD.total_micros()),
        INTERMEDIATE_POSE_RAD,
    );
    f.imu.angular_velocity_rad_s = [0.1 * (t * 3.0).sin(), 0.05 * t.cos(), 0.02];
    f.base_linear_velocity_m_s = [0.3 * t.min(1.0), 0.0, 0.01 * (t * 7.0).sin()];
    for (i, q) in f
        .joint_position_rad
        .iter_mut()
        .enumerate()
        .take(NUM_POSITION_JOINTS)
    {
        *q += 0.02 * (t + i as f32).sin();
    }
    for (k, h) in f.height_scan_m.as_flattened_mut().iter_mut().enumerate() {
        *h = 0.55 + 0.05 * ((k as f32) * 0.1 + t).sin();
    }
    let mode = if tick < 60 {
        LocomotionMode::Wheeled
    } else {
        LocomotionMode::Walking
    };
    let phase = (tick / 25) as f32;
    let c = Command {
        vx_m_s: 0.2 * phase,
        vy_m_s: 0.1,
        yaw_rate_rad_s: -0.3,
        ..Command::idle(mode)
    };
    (f, c)
}

fn run_scripted(loaded: &LoadedPolicy, ticks: u32) -> Vec<ActuatorFrame> {
    let mut c = loaded.controller();
    (0..ticks)
        .map(|k| {
            let (f, cmd) = scripted(k);
            c.step(f.time, Some(&f), &cmd)
        })
        .collect()
}

fn hash_outputs(outputs: &[ActuatorFrame]) -> u64 {
    // FNV-1a over the postcard encoding: bit-exact, independent of std's hasher.
    sim_core::fingerprint::fnv1a(
        outputs
            .iter()
            .flat_map(|o| postcard::to_allocvec(o).expect("an actuator frame encodes")),
    )
}

/// The scripted run's output hash with the shipped untrained student. It changes only if the
/// controller's arithmetic, layout or fixture changes; the firmware must reproduce it too.
/// After an intended change, print it with `cargo test -p tqw-tests --test controller_step -- --nocapture`.
const SCRIPTED_HASH: u64 = 0xb3d5_c754_e959_d67b;

#[test]
fn same_inputs_same_bits() {
    let loaded = student();
    let a = run_scripted(&loaded, 120);
    let b = run_scripted(&loaded, 120);
    assert_eq!(a, b);
    assert!(
        a.iter().all(|o| o.status.fault.is_none()),
        "scripted frames are all valid"
    );
    a.iter().for_each(assert_output_within_limits);
    let h = hash_outputs(&a);
    println!("scripted output hash: {h:#018x}");
    assert_eq!(
        h, SCRIPTED_HASH,
        "controller output changed (see SCRIPTED_HASH docs)"
    );
}

#[test]
fn mode_request_waits_while_the_robot_moves() {
    // The scripted robot rolls at 0.3 m/s when walking is requested at tick 60: the mode manager
    // holds the command at zero and does not transform, so the one-hot stays wheeled.
    let outs = run_scripted(&student(), 120);
    assert!(
        outs.iter()
            .all(|o| o.status.mode == LocomotionMode::Wheeled)
    );
    assert!(
        outs.iter()
            .all(|o| o.status.state == controller::mode::ModeState::Wheeled)
    );
}

#[test]
fn bad_frames_hold_previous_targets_with_a_typed_fault() {
    let loaded = student();
    let mut c = loaded.controller();
    let (f0, cmd) = scripted(0);
    let first = c.step(f0.time, Some(&f0), &cmd);
    assert_eq!(first.status.fault, None);

    let mut nan = scripted(1).0;
    nan.imu.angular_velocity_rad_s[1] = f32::NAN;
    let out = c.step(nan.time, Some(&nan), &cmd);
    assert_eq!(
        out.status.fault,
        Some(StepFault::Frame(FrameError::NonFinite(
            controller::frame::Field::AngularVelocity
        )))
    );
    assert_eq!(out.position_target_rad, first.position_target_rad, "hold");

    let duplicate = c.step(f0.time, Some(&f0), &cmd);
    assert_eq!(
        duplicate.status.fault,
        Some(StepFault::Frame(FrameError::SequenceNotAdvancing))
    );

    let mut frozen = scripted(2).0;
    frozen.time = f0.time;
    assert_eq!(
        c.step(frozen.time, Some(&frozen), &cmd).status.fault,
        Some(StepFault::Frame(FrameError::TimeNotAdvancing))
    );

    let mut bad_joint = scripted(3).0;
    bad_joint.joint_position_rad[12] = 0.5; // a calf can't bend forwards
    assert_eq!(
        c.step(bad_joint.time, Some(&bad_joint), &cmd).status.fault,
        Some(StepFault::Frame(FrameError::OutOfRange(
            controller::frame::Field::JointPosition
        )))
    );

    let bad_cmd = Command {
        vx_m_s: f32::INFINITY,
        ..cmd
    };
    let out = c.step(scripted(4).0.time, Some(&scripted(4).0), &bad_cmd);
    assert!(matches!(out.status.fault, Some(StepFault::Command(_))));

    let good = c.step(scripted(5).0.time, Some(&scripted(5).0), &cmd);
    assert_eq!(good.status.fault, None, "recovers on the next good frame");
}

#[test]
fn hold_before_any_output_uses_the_mode_posture() {
    let loaded = student();
    let mut c = loaded.controller();
    let mut f = scripted(0).0;
    f.imu.projected_gravity = [0.0, 0.0, 0.0];
    let out = c.step(f.time, Some(&f), &Command::idle(LocomotionMode::Wheeled));
    assert!(out.status.fault.is_some());
    assert_eq!(
        &out.position_target_rad[..],
        &WHEELED_POSE_RAD[..NUM_POSITION_JOINTS]
    );
    assert_output_within_limits(&out);
}

#[test]
fn a_first_tick_on_fast_wheels_stays_inside_the_wheel_limit() {
    // Validation accepts wheel speeds up to twice the limit; the rate limiter starts from the
    // measured speed (a bumpless start), which must be clipped before it is sent. Found by the
    // random-input campaign (`random_campaign`) with the shipped walking teacher.
    use controller::layout::{JOINTS, NUM_POSITION_JOINTS};
    let limit = JOINTS[NUM_POSITION_JOINTS].velocity_limit_rad_s;
    for name in [
        "untrained_walking",
        "untrained_wheeled",
        "untrained_student",
    ] {
        let loaded = LoadedPolicy::fixture(&format!("policy/{name}.postcard"));
        let mut c = loaded.controller();
        let (mut f, cmd) = scripted(0);
        f.joint_velocity_rad_s[NUM_POSITION_JOINTS..].copy_from_slice(&[
            1.8 * limit,
            -1.8 * limit,
            0.0,
            1.5 * limit,
        ]);
        let out = c.step(f.time, Some(&f), &cmd);
        assert_eq!(out.status.fault, None, "{name}: the frame is valid");
        assert_output_within_limits(&out);
    }
}

#[test]
fn reset_forgets_history() {
    // Fifty ticks of a scripted ride (a command that ramps, a moving base, joints that move) fill
    // every piece of state the controller keeps between ticks: the frame stamp, the command ramp,
    // the last action, the gait clock, the tracking timers. A reset on the next frame must answer
    // it exactly as a new controller answers it as its first frame.
    let loaded = student();
    let mut ridden = loaded.controller();
    for k in 0..50 {
        let (f, cmd) = scripted(k);
        ridden.step(f.time, Some(&f), &cmd);
    }
    let (f, cmd) = scripted(50);
    let after_reset = ridden.step(f.time, Some(&f), &Command { reset: true, ..cmd });
    let fresh = loaded.controller().step(f.time, Some(&f), &cmd);
    assert_eq!(after_reset.status.fault, None);
    assert_eq!(after_reset, fresh);
    // And the ride had moved it away from a fresh start: without the reset the answer differs.
    let mut ridden = loaded.controller();
    for k in 0..50 {
        let (f, cmd) = scripted(k);
        ridden.step(f.time, Some(&f), &cmd);
    }
    assert_ne!(ridden.step(f.time, Some(&f), &cmd), fresh);
}

/// The `k`-th float of `f` in field order (IMU, base velocity, joints, contacts, height scan) and
/// the field it belongs to, or `None` past the last.
fn float_of(f: &mut SensorFrame, k: usize) -> Option<(&mut f32, controller::frame::Field)> {
    use controller::frame::Field;
    let fields: [(&mut [f32], Field); 10] = [
        (&mut f.imu.angular_velocity_rad_s, Field::AngularVelocity),
        (
            &mut f.imu.linear_acceleration_m_s2,
            Field::LinearAcceleration,
        ),
        (&mut f.imu.projected_gravity, Field::ProjectedGravity),
        (&mut f.base_linear_velocity_m_s, Field::BaseVelocity),
        (&mut f.joint_position_rad, Field::JointPosition),
        (&mut f.joint_velocity_rad_s, Field::JointVelocity),
        (&mut f.joint_torque_nm, Field::JointTorque),
        (&mut f.foot_contact_force_n, Field::FootContactForce),
        (&mut f.wheel_contact_force_n, Field::WheelContactForce),
        (f.height_scan_m.as_flattened_mut(), Field::HeightScan),
    ];
    let mut k = k;
    for (values, field) in fields {
        if k < values.len() {
            return Some((&mut values[k], field));
        }
        k -= values.len();
    }
    None
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// A valid frame with exactly one float made non-finite, anywhere: the controller names that
    /// field in a typed fault and holds, for every policy kind.
    #[test]
    fn one_non_finite_float_anywhere_is_named(
        k in 0usize..(3 * 4 + 3 * 20 + 2 * 4 + 187),
        bad in prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)],
    ) {
        let (mut f, cmd) = scripted(1);
        let (value, field) = float_of(&mut f, k).expect("k is inside the frame");
        *value = bad;
        let loaded = student();
        let out = loaded.controller().step(f.time, Some(&f), &cmd);
        prop_assert_eq!(out.status.fault, Some(StepFault::Frame(FrameError::NonFinite(field))));
        assert_output_within_limits(&out);
    }

    /// Any sequence of frames and commands, garbage included: no panic, finite targets inside the soft
    /// limits and the wheel limit, and a fault reported whenever the frame is invalid.
    #[test]
    fn arbitrary_inputs_give_finite_targets_within_limits(
        frames in proptest::collection::vec((sensor_frame(20), command(20)), 1..12),
        hostile in proptest::collection::vec((sensor_frame(1), command(1)), 0..4),
    ) {
        let policies = [
            student(),
            LoadedPolicy::fixture("policy/untrained_walking.postcard"),
            LoadedPolicy::fixture("policy/untrained_wheeled.postcard"),
        ];
        for policy in &policies {
            let mut c = policy.controller();
            for (f, cmd) in frames.iter().chain(&hostile) {
                let out = c.step(f.time, Some(f), cmd);
                assert_output_within_limits(&out);
                prop_assert_eq!(out.seq, f.seq);
                // Every float of the frame and the command: one non-finite value is a fault.
                let any_nonfinite = f
                    .imu
                    .angular_velocity_rad_s
                    .iter()
                    .chain(&f.imu.linear_acceleration_m_s2)
                    .chain(&f.imu.projected_gravity)
                    .chain(&f.base_linear_velocity_m_s)
                    .chain(&f.joint_position_rad)
                    .chain(&f.joint_velocity_rad_s)
                    .chain(&f.joint_torque_nm)
                    .chain(&f.foot_contact_force_n)
                    .chain(&f.wheel_contact_force_n)
                    .chain(f.height_scan_m.as_flattened())
                    .chain(&[cmd.vx_m_s, cmd.vy_m_s, cmd.yaw_rate_rad_s])
                    .any(|v| !v.is_finite());
                if any_nonfinite {
                    prop_assert!(out.status.fault.is_some(), "{:?}", out.status);
                }
            }
        }
    }
}

#[test]
fn teachers_also_stay_within_limits_on_hostile_input() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    // The shipped teachers and the untrained fixtures.
    for name in [
        "walking",
        "wheeled",
        "untrained_walking",
        "untrained_wheeled",
    ] {
        let loaded = LoadedPolicy::fixture(&format!("policy/{name}.postcard"));
        let mut c = loaded.controller();
        let mut runner = TestRunner::deterministic();
        let strat = (sensor_frame(3), command(3));
        for _ in 0..300 {
            let (f, cmd) = strat.new_tree(&mut runner).unwrap().current();
            assert_output_within_limits(&c.step(f.time, Some(&f), &cmd));
        }
    }
}

/// The pipeline's trot clock: a walking observation steps it under a moving command, a standing
/// command stops it at a four-foot moment, a push on a standing robot (the frame's base velocity)
/// steps it again until the base is still, wheeled mode keeps it at its start, and a hand-over into
/// walking starts it again; the observation carries it.
#[test]
fn the_pipeline_steps_the_gait_clock_only_in_walking() {
    use controller::Pipeline;
    use controller::gait::GaitClock;
    use controller::layout::{ActionKind, STUDENT_OBS_DIM};
    let mut pipeline = Pipeline::new(ActionKind::Student);
    let mut reference = GaitClock::new();
    let walk = |mode, vx| Command {
        vx_m_s: vx,
        ..Command::idle(mode)
    };
    let mut was_pushed = false;
    for tick in 0..80u32 {
        let (mut frame, _) = scripted(tick);
        let (mode, vx, speed) = match tick {
            0..10 => (LocomotionMode::Wheeled, 0.5, 0.0),
            10..30 => (LocomotionMode::Walking, 0.5, 0.0),
            30..50 => (LocomotionMode::Walking, 0.0, 0.0),
            50..55 => (LocomotionMode::Walking, 0.0, 0.4),
            _ => (LocomotionMode::Walking, 0.0, 0.0),
        };
        frame.base_linear_velocity_m_s = [speed, 0.0, 0.0];
        let obs = pipeline.observe(&frame, &walk(mode, vx)).expect("valid");
        if mode == LocomotionMode::Walking {
            reference.advance_recovering([vx, 0.0, 0.0], speed);
        }
        assert_eq!(pipeline.gait_clock(), reference, "tick {tick}");
        let clock = &obs.as_slice()[STUDENT_OBS_DIM - 5..STUDENT_OBS_DIM - 2];
        assert_eq!(clock, reference.observation(), "tick {tick}");
        if tick == 49 {
            assert!(
                !pipeline.gait_clock().stepping(),
                "stopped by the zero command"
            );
        }
        was_pushed |= (50..55).contains(&tick) && pipeline.gait_clock().stepping();
        pipeline.act(&[0.0; controller::layout::MAX_ACTION_DIM]);
    }
    assert!(was_pushed, "a push steps the standing clock");
    assert!(!pipeline.gait_clock().stepping(), "and it stops once still");
    pipeline.enter_mode(LocomotionMode::Walking);
    assert_eq!(pipeline.gait_clock(), GaitClock::new());
}

#[test]
fn the_controller_not_the_policy_reverses_the_wheeled_robot() {
    // Trained on forward commands only, the policy does not run while the ramped command is
    // backwards (`controller::reverse`): the legs hold, the steering is straight, every wheel
    // turns back at the ramped speed over the wheel radius, and the lateral and turning parts of
    // the command are dropped. Back at a standing command, the policy runs again.
    use controller::layout::{JOINTS, JointKind};
    use controller::stance::WHEEL_RADIUS_M;
    let loaded = student();
    let mut c = loaded.controller();
    let reverse = Command {
        vx_m_s: -0.2,
        vy_m_s: 0.3,
        yaw_rate_rad_s: 0.5,
        ..Command::idle(LocomotionMode::Wheeled)
    };
    let mut policy_action = None;
    let mut tick = 0u32;
    // The joints track their targets exactly (the drives give what the PD law asks of them).
    let mut q_rad = WHEELED_POSE_RAD;
    let mut step = |c: &mut controller::Controller<'_>, cmd: &Command| {
        let f = SensorFrame::resting(
            tick,
            Instant::from_micros(u64::from(tick) * CONTROL_PERIOD.total_micros()),
            q_rad,
        );
        tick += 1;
        let out = c.step(f.time, Some(&f), cmd);
        q_rad[..NUM_POSITION_JOINTS].copy_from_slice(&out.position_target_rad);
        out
    };
    // Standing first: the policy runs.
    for _ in 0..10 {
        step(&mut c, &Command::idle(LocomotionMode::Wheeled));
    }
    let before = *c.last_action();
    for k in 0..100 {
        let out = step(&mut c, &reverse);
        assert_eq!(out.status.fault, None);
        assert_output_within_limits(&out);
        if k == 0 {
            // The first tick's ramped command is already backwards.
            policy_action = Some(*c.last_action());
        }
        let w = out.wheel_velocity_target_rad_s;
        assert!(w.iter().all(|&r| r == w[0] && r <= 0.0), "{w:?}");
        for (q, j) in out.position_target_rad.iter().zip(&JOINTS) {
            if j.kind == JointKind::Upper2 {
                assert!(q.abs() < 1e-6, "{} steers {q}", j.name);
            }
        }
    }
    assert_eq!(policy_action, Some(before), "the policy did not run");
    assert_eq!(*c.last_action(), before);
    // After 2 s the ramp is at -0.2 m/s: -2 rad/s on every wheel.
    let out = step(&mut c, &reverse);
    for r in out.wheel_velocity_target_rad_s {
        assert!((r - (-0.2 / WHEEL_RADIUS_M)).abs() < 1e-3, "{r}");
    }
    // A standing command: the ramp back to zero (under 1 s), the wheels stop; a forward command
    // runs the policy again.
    for _ in 0..60 {
        step(&mut c, &Command::idle(LocomotionMode::Wheeled));
    }
    let out = step(&mut c, &Command::idle(LocomotionMode::Wheeled));
    assert!(
        out.wheel_velocity_target_rad_s
            .iter()
            .all(|r| r.abs() < 0.05),
        "{:?}",
        out.wheel_velocity_target_rad_s
    );
    let forward = Command {
        vx_m_s: 0.5,
        ..Command::idle(LocomotionMode::Wheeled)
    };
    step(&mut c, &forward);
    assert_ne!(*c.last_action(), before, "the policy runs again");
}
