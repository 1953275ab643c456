//! Pins the observation concatenation order and the action post-processing with hand-computed cases.

use controller::actuate::{clip_to_limits, map_action, max_step_per_tick, rate_limit};
use controller::frame::{Command, SensorFrame, VelocityLimits};
use controller::gait::GaitClock;
use controller::layout::*;
use controller::observe::{ObsInputs, build};
use controller::time::Instant;

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-6
}

/// A frame whose every entry is distinct and recognisable: field f, index i holds `f * 1000 + i` scaled
/// into the field's range.
fn tagged_frame() -> SensorFrame {
    let mut f = SensorFrame::resting(7, Instant::from_millis(40), INTERMEDIATE_POSE_RAD);
    f.base_linear_velocity_m_s = [0.11, 0.12, 0.13];
    f.imu.angular_velocity_rad_s = [0.21, 0.22, 0.23];
    f.imu.projected_gravity = [0.0, 0.6, -0.8];
    for (i, q) in f.joint_position_rad.iter_mut().enumerate() {
        *q += 0.001 * (i as f32 + 1.0);
    }
    f.joint_velocity_rad_s = core::array::from_fn(|i| 0.5 + i as f32);
    for (k, h) in f.height_scan_m.as_flattened_mut().iter_mut().enumerate() {
        *h = 0.5 + 0.01 * k as f32; // observation 0.01 k
    }
    f.height_scan_m[10][16] = 9.0; // last ray: clipped to +5
    f.height_scan_m[0][1] = -7.0; // ray 1: clipped to -5
    f
}

fn observe(kind: ActionKind, mode: LocomotionMode) -> Vec<f32> {
    let frame = tagged_frame();
    let valid = frame.check(None).expect("valid frame");
    let cmd = Command {
        vx_m_s: 0.31,
        vy_m_s: 0.32,
        yaw_rate_rad_s: 0.33,
        ..Command::idle(mode)
    };
    let cmd = cmd.check(&VelocityLimits::DEFAULT).expect("valid command");
    let last: [f32; MAX_ACTION_DIM] = core::array::from_fn(|i| -(i as f32) - 1.0);
    // Three ticks of a trot: the clock reads (sin 60 deg, cos 60 deg, stepping).
    let mut gait = GaitClock::new();
    for _ in 0..3 {
        gait.advance([0.5, 0.0, 0.0]);
    }
    build(
        kind,
        &ObsInputs {
            frame: &valid,
            command: &cmd,
            last_action: &last,
            mode,
            gait: &gait,
        },
    )
    .as_slice()
    .to_vec()
}

fn check_common(obs: &[f32], joint_pos: &[usize], pose: &[f32; NUM_JOINTS], actions: usize) {
    assert_eq!(&obs[0..3], &[0.11, 0.12, 0.13], "base_lin_vel");
    assert_eq!(&obs[3..6], &[0.21, 0.22, 0.23], "base_ang_vel");
    assert_eq!(&obs[6..9], &[0.0, 0.6, -0.8], "projected_gravity");
    assert_eq!(&obs[9..12], &[0.31, 0.32, 0.33], "velocity_commands");
    let mut at = 12;
    for (n, &j) in joint_pos.iter().enumerate() {
        let want = INTERMEDIATE_POSE_RAD[j] + 0.001 * (j as f32 + 1.0) - pose[j];
        assert!(
            close(obs[at + n], want),
            "joint_pos {n} (joint {j}): {} vs {want}",
            obs[at + n]
        );
    }
    at += joint_pos.len();
    for i in 0..NUM_JOINTS {
        assert_eq!(obs[at + i], 0.5 + i as f32, "joint_vel {i}");
    }
    at += NUM_JOINTS;
    for i in 0..actions {
        assert_eq!(obs[at + i], -(i as f32) - 1.0, "actions {i}");
    }
    at += actions;
    assert_eq!(obs[at], 0.0, "height_scan 0");
    assert_eq!(obs[at + 1], -5.0, "height_scan 1 clipped");
    assert!(close(obs[at + 17], 0.17), "height_scan 17 is (ix 0, iy 1)");
    assert_eq!(
        obs[at + HEIGHT_SCAN_LEN - 1],
        5.0,
        "height_scan 186 clipped"
    );
}

#[test]
fn walking_teacher_observation_order() {
    let obs = observe(ActionKind::Walking, LocomotionMode::Walking);
    assert_eq!(obs.len(), 246);
    check_common(&obs, &WALKING_JOINTS, &WALKING_POSE_RAD, 12);
    check_gait_clock(&obs[243..246]);
}

fn check_gait_clock(clock: &[f32]) {
    assert!(close(clock[0], 0.866_025_4), "gait_clock sin: {}", clock[0]);
    assert!(close(clock[1], 0.5), "gait_clock cos: {}", clock[1]);
    assert_eq!(clock[2], 1.0, "gait_clock stepping");
}

#[test]
fn wheeled_teacher_observation_order() {
    let obs = observe(ActionKind::Wheeled, LocomotionMode::Wheeled);
    assert_eq!(obs.len(), 247);
    check_common(&obs, &WHEELED_POSITION_JOINTS, &WHEELED_POSE_RAD, 16);
}

#[test]
fn student_observation_order_and_mode_one_hot() {
    let obs = observe(ActionKind::Student, LocomotionMode::Wheeled);
    assert_eq!(obs.len(), 260);
    check_common(&obs, &STUDENT_JOINT_POS_JOINTS, &INTERMEDIATE_POSE_RAD, 20);
    check_gait_clock(&obs[255..258]);
    assert_eq!(&obs[258..], &[1.0, 0.0], "wheeled one-hot at the end");
    let obs = observe(ActionKind::Student, LocomotionMode::Walking);
    assert_eq!(&obs[258..], &[0.0, 1.0], "walking one-hot at the end");
}

#[test]
fn walking_action_mapping_hand_computed() {
    let mut a = [0.0; MAX_ACTION_DIM];
    a[..12].fill(1.0);
    a[4] = 2.0; // FL upper1
    a[8] = -3.0; // FL lower
    a[12..].fill(9.0); // beyond the walking action: ignored
    let t = map_action(ActionKind::Walking, LocomotionMode::Walking, &a);
    let want = [
        0.2, 0.0, 0.2, 0.0, // hips: 0.1 * 1 + 0.1 (left) / -0.1 (right)
        1.0, 0.9, 1.1, 1.1, // upper1: 0.1 a + 0.8 / 0.8 / 1.0 / 1.0
        0.0, 0.0, 0.0, 0.0, // steering fixed 0
        -1.8, -1.4, -1.4, -1.4, // lower: 0.1 a - 1.5
        0.0, 0.0, 0.0, 0.0, // wheels braked
    ];
    for i in 0..NUM_JOINTS {
        assert!(close(t[i], want[i]), "joint {i}: {} vs {}", t[i], want[i]);
    }
}

#[test]
fn wheeled_action_mapping_hand_computed() {
    let mut a = [0.0; MAX_ACTION_DIM];
    a[0] = 1.0; // FL hip: 0.05 + 0.1
    a[1] = 1.0; // FR hip: 0.05 - 0.1
    a[4] = -2.0; // FL upper1: -0.1 + 0
    a[8] = 2.0; // FL upper2: 0.2 rad per unit (steering scale) = 0.4
    a[12] = 2.5; // FL wheel 10 rad/s per unit: 25 rad/s
    a[13] = 10.0; // FR wheel 100 -> clipped 55
    a[14] = -7.0; // RL wheel -70 -> clipped -55
    a[16..].fill(9.0); // beyond the wheeled action: ignored
    let t = map_action(ActionKind::Wheeled, LocomotionMode::Wheeled, &a);
    let want = [
        0.15, -0.05, 0.1, -0.1, // hips
        -0.1, 0.0, 0.0, 0.0, // upper1
        0.4, 0.0, 0.0, 0.0, // upper2
        -2.0, -2.0, -2.0, -2.0, // calves fixed
        25.0, 55.0, -55.0, 0.0, // wheels, rad/s
    ];
    for i in 0..NUM_JOINTS {
        assert!(close(t[i], want[i]), "joint {i}: {} vs {}", t[i], want[i]);
    }
}

#[test]
fn student_action_mapping_is_absolute_and_brakes_wheels_when_walking() {
    let a: [f32; MAX_ACTION_DIM] =
        core::array::from_fn(|i| if i < 16 { 0.01 * i as f32 } else { 0.2 });
    let t = map_action(ActionKind::Student, LocomotionMode::Wheeled, &a);
    assert_eq!(&t[..16], &a[..16]);
    assert_eq!(&t[16..], &[2.0; 4], "0.2 x 10 rad/s per unit");
    let t = map_action(ActionKind::Student, LocomotionMode::Walking, &a);
    assert_eq!(&t[..16], &a[..16]);
    assert_eq!(&t[16..], &[0.0; 4]);
}

#[test]
fn soft_limits_and_rate_limit() {
    let mut t = [10.0; NUM_JOINTS];
    clip_to_limits(&mut t);
    assert!(close(t[0], 0.783), "hip soft upper = 0.87 * 0.9");
    assert!(close(t[12], -0.5495), "calf soft upper");
    assert_eq!(t[16], 10.0, "wheels untouched by the soft limits");
    let step = max_step_per_tick();
    assert!(
        close(step[0], 0.46)
            && close(step[12], 0.28)
            && close(step[8], 0.6)
            && close(step[16], 2.0)
    );
    let previous = [0.0; NUM_JOINTS];
    rate_limit(&mut t, &previous);
    assert!(close(t[0], 0.46) && close(t[16], 2.0));
}

#[test]
fn teacher_actions_as_student_labels() {
    use controller::actuate::as_student_action;
    let mut a = [0.0; MAX_ACTION_DIM];
    a[4] = 2.0; // walking: FL upper1 -> 0.1 * 2 + 0.8 = 1.0 absolute
    let s = as_student_action(ActionKind::Walking, LocomotionMode::Walking, &a);
    assert!(close(s[4], 1.0) && close(s[12], -1.5) && s[16..] == [0.0; 4]);
    let mut a = [0.0; MAX_ACTION_DIM];
    a[12] = 0.3; // wheeled: FL wheel raw value kept raw (the student's wheels are 100 a too)
    let s = as_student_action(ActionKind::Wheeled, LocomotionMode::Wheeled, &a);
    assert!(close(s[0], 0.1) && close(s[12], -2.0) && close(s[16], 0.3));
    // Mapping the label with the student's own mapping gives the teacher's targets.
    let t_student = map_action(ActionKind::Student, LocomotionMode::Wheeled, &s);
    let t_teacher = map_action(ActionKind::Wheeled, LocomotionMode::Wheeled, &a);
    assert!(t_student.iter().zip(&t_teacher).all(|(x, y)| close(*x, *y)));
}

/// `f32::clamp` panics on a NaN or reversed bound; the limits that bound the controller's outputs
/// use `max` then `min`, so a mis-configured limit or a NaN held target bounds nothing but panics
/// nothing (before, a negative velocity limit panicked `Command::check`).
#[test]
fn bad_bounds_clip_without_panicking() {
    let cmd = Command {
        vx_m_s: 0.5,
        ..Command::idle(LocomotionMode::Walking)
    };
    for limit in [-1.0, f32::NAN] {
        let limits = VelocityLimits {
            vx_m_s: limit,
            vy_m_s: limit,
            yaw_rate_rad_s: limit,
        };
        let checked = cmd.check(&limits).expect("a finite command passes");
        assert!(checked.velocity().iter().all(|v| v.is_finite()));
    }
    let mut t = [0.1; NUM_JOINTS];
    rate_limit(&mut t, &[f32::NAN; NUM_JOINTS]);
    assert!(t.iter().all(|v| v.is_finite()), "{t:?}");
}
