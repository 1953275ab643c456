//! Fail-safe and mode-manager stories in the PX4 style (`failsafe_test.cpp`): time is advanced
//! explicitly, one 20 ms tick at a time, and each step says what happens and why.
//!
//! The plant is ideal: every joint reaches last tick's target exactly (so its drive reports no
//! torque), and the robot rests upright on flat ground with all feet and wheels loaded, unless a
//! story changes that: a blocked joint's drive reports the torque its PD law pushes with, a dead
//! drive none.

use controller::Controller;
use controller::failsafe::{Action, Condition, HOLD_DELAY, checks};
use controller::frame::{ActuatorFrame, Command, SensorFrame};
use controller::layout::WHEELED_CALF_RAD;
use controller::layout::{
    JOINTS, LocomotionMode, NUM_JOINTS, NUM_LEGS, NUM_POSITION_JOINTS, WALKING_POSE_RAD,
    WHEELED_POSE_RAD,
};
use controller::mode::{
    CROSSOVER_POSE_RAD, FEET_MOVE_TIME, HANDOVER_TIME, LOAD_SHIFT_TIME, ModeState, STILL_TIME,
    UNSUPPORTED_PAUSE_LIMIT, WHEELS_MOVE_TIME,
};
use controller::time::{CONTROL_PERIOD, Duration, Instant};
use controller::{
    DAMP_KD_NM_S_RAD, DEAD_KNEE_UPPER1_RAD, KNEEL_TIME, SAFE_STOP_BRAKE_TIME,
    TRANSFORM_WHEEL_KD_NM_S_RAD,
};
use tqw_tests::LoadedPolicy;

/// A loaded robot's share per contact, N (107 kg over four corners).
const CORNER_LOAD_N: f32 = 262.0;

/// One story: a controller, a clock, and the next frame's contents.
struct Story<'p> {
    c: Controller<'p>,
    now: Instant,
    seq: u32,
    /// Joint positions of the next frame (the ideal plant copies the targets into it).
    q: [f32; NUM_JOINTS],
    /// Applied to each frame before it is sent.
    edit: Box<dyn FnMut(&mut SensorFrame)>,
    /// `false`: no frame arrives.
    deliver: bool,
    /// Joints that ignore their targets (blocked: their drives push as the PD law asks).
    stuck: Vec<usize>,
    /// Joints whose drives give no torque (they ignore their targets too).
    dead: Vec<usize>,
    /// The last output, whose PD law the blocked joints' drives follow.
    last: Option<ActuatorFrame>,
}

impl<'p> Story<'p> {
    fn new(c: Controller<'p>, pose: [f32; NUM_JOINTS]) -> Self {
        Self {
            c,
            now: Instant::from_millis(1000),
            seq: 0,
            q: pose,
            edit: Box::new(|_| {}),
            deliver: true,
            stuck: Vec::new(),
            dead: Vec::new(),
            last: None,
        }
    }

    fn frame(&mut self) -> SensorFrame {
        let mut f = SensorFrame::resting(self.seq, self.now, self.q);
        f.foot_contact_force_n = [CORNER_LOAD_N; NUM_LEGS];
        f.wheel_contact_force_n = [CORNER_LOAD_N; NUM_LEGS];
        if let Some(last) = self.last {
            let targets = last.targets();
            for &i in &self.stuck {
                f.joint_torque_nm[i] = JOINTS[i].drive_torque_nm(
                    targets[i],
                    last.kp_nm_rad[i],
                    last.kd_nm_s_rad[i],
                    self.q[i],
                    0.0,
                );
            }
        }
        (self.edit)(&mut f);
        f
    }

    /// One tick with `cmd`; the clock then advances by one period.
    fn tick(&mut self, cmd: &Command) -> ActuatorFrame {
        let f = self.frame();
        let out = self.c.step(self.now, self.deliver.then_some(&f), cmd);
        for i in 0..NUM_POSITION_JOINTS {
            if !self.stuck.contains(&i) && !self.dead.contains(&i) {
                self.q[i] = out.position_target_rad[i];
            }
        }
        self.last = Some(out);
        self.seq += 1;
        self.now = Instant::from_micros(self.now.total_micros() + CONTROL_PERIOD.total_micros());
        out
    }

    /// Ticks for `d` with `cmd`; returns the last output.
    fn run_for(&mut self, d: Duration, cmd: &Command) -> ActuatorFrame {
        let n = d
            .total_micros()
            .div_ceil(CONTROL_PERIOD.total_micros())
            .max(1);
        let mut out = self.tick(cmd);
        for _ in 1..n {
            out = self.tick(cmd);
        }
        out
    }
}

/// Steps `ticks` ticks of `cmd` and checks each: in `state` and `mode`, with at most a warning.
fn stays(s: &mut Story, cmd: &Command, ticks: u32, state: ModeState, mode: LocomotionMode) {
    for k in 0..ticks {
        let out = s.tick(cmd);
        assert_eq!(
            (out.status.state, out.status.mode),
            (state, mode),
            "tick {k}"
        );
        assert!(
            out.status.action <= Action::Warn,
            "tick {k}: {:?}",
            out.status
        );
    }
}

/// Every position-joint entry of `a` within `tol` of `b`'s.
fn assert_near(a: &[f32], b: &[f32], tol: f32) {
    for (i, (x, y)) in a.iter().zip(b).take(NUM_POSITION_JOINTS).enumerate() {
        assert!((x - y).abs() < tol, "joint {i}: {x} vs {y}");
    }
}

fn student() -> LoadedPolicy {
    LoadedPolicy::untrained_student()
}

/// The untrained student with every layer parameter (not the normaliser) multiplied by `gain`, as a
/// valid policy file.
fn scaled_student(gain: f32) -> LoadedPolicy {
    let p = student();
    let file = controller::policy::PolicyFile::parse(&p.bytes).unwrap();
    let skip = if file.header().normaliser {
        2 * controller::layout::STUDENT_OBS_DIM
    } else {
        0
    };
    let params: Vec<f32> = p
        .params
        .iter()
        .enumerate()
        .map(|(i, w)| if i < skip { *w } else { w * gain })
        .collect();
    let mut out = vec![0u8; p.bytes.len()];
    let n = controller::policy::encode_policy(file.header(), &params, &mut out).unwrap();
    out.truncate(n);
    LoadedPolicy::from_bytes(out).unwrap()
}

fn idle(mode: LocomotionMode) -> Command {
    Command::idle(mode)
}

fn reset(mode: LocomotionMode) -> Command {
    Command {
        reset: true,
        ..Command::idle(mode)
    }
}

const WHEELED: LocomotionMode = LocomotionMode::Wheeled;
const WALKING: LocomotionMode = LocomotionMode::Walking;

fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

#[test]
fn frames_stop_arriving_then_hold_then_safe_stop_then_only_a_reset_releases() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    // Rolling along normally: nothing is wrong.
    let out = s.run_for(ms(200), &idle(WHEELED));
    assert_eq!(out.status.action, Action::None);
    // The sensor link dies: the first tick without a frame holds.
    s.deliver = false;
    let out = s.tick(&idle(WHEELED));
    assert_eq!(out.status.action, Action::Hold);
    assert_eq!(out.status.reason, Some(Condition::FrameMissing));
    // Still holding just before the hold delay runs out...
    let out = s.run_for(HOLD_DELAY - ms(60), &idle(WHEELED));
    assert_eq!(out.status.action, Action::Hold);
    // ...and stopped once it has.
    let out = s.run_for(ms(60), &idle(WHEELED));
    assert_eq!(out.status.action, Action::SafeStop);
    assert_eq!(out.status.state, ModeState::SafeStop);
    assert_eq!(out.wheel_velocity_target_rad_s, [0.0; 4], "wheels braked");
    // Frames come back: the stop stays latched.
    s.deliver = true;
    let out = s.run_for(ms(500), &idle(WHEELED));
    assert_eq!(out.status.action, Action::SafeStop);
    assert_eq!(
        out.status.reason,
        Some(Condition::FrameMissing),
        "latched reason"
    );
    // A reset while everything is clear releases it.
    let out = s.tick(&reset(WHEELED));
    assert_eq!(out.status.action, Action::None);
    assert_eq!(out.status.state, ModeState::Wheeled);
    let out = s.run_for(ms(100), &idle(WHEELED));
    assert_eq!(out.status.action, Action::None);
}

#[test]
fn nan_imu_holds_at_once_and_stops_after_the_hold_delay() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(100), &idle(WHEELED));
    let before = s.tick(&idle(WHEELED));
    // The gyro returns NaN from now on.
    s.edit = Box::new(|f| f.imu.angular_velocity_rad_s[2] = f32::NAN);
    let out = s.tick(&idle(WHEELED));
    assert_eq!(out.status.action, Action::Hold);
    assert_eq!(out.status.reason, Some(Condition::FrameRejected));
    assert!(out.status.fault.is_some());
    assert_eq!(
        out.position_target_rad, before.position_target_rad,
        "hold keeps targets"
    );
    let out = s.run_for(HOLD_DELAY, &idle(WHEELED));
    assert_eq!(out.status.action, Action::SafeStop);
    // Without a valid frame the stop holds the posture (no policy runs on garbage): the targets
    // move to the wheeled posture at the rate limit and stay there, wheels braked.
    let held = s.run_for(ms(2000), &idle(WHEELED));
    assert_eq!(held.status.action, Action::SafeStop);
    assert_near(&held.position_target_rad, &WHEELED_POSE_RAD, 1e-6);
    assert_eq!(held.wheel_velocity_target_rad_s, [0.0; 4]);
}

#[test]
fn a_frozen_sender_is_a_rejected_frame() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(100), &idle(WHEELED));
    // The sender keeps repeating sequence number 1000 and its timestamp.
    let frozen_at = s.now;
    s.edit = Box::new(move |f| {
        f.seq = 1000;
        f.time = frozen_at;
    });
    let first = s.tick(&idle(WHEELED));
    assert_eq!(first.status.action, Action::None, "the first copy is new");
    let out = s.tick(&idle(WHEELED));
    assert_eq!(out.status.action, Action::Hold);
    assert_eq!(out.status.reason, Some(Condition::FrameRejected));
    let out = s.run_for(HOLD_DELAY, &idle(WHEELED));
    assert_eq!(out.status.action, Action::SafeStop);
}

#[test]
fn a_flickering_link_cannot_postpone_the_stop() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(100), &idle(WHEELED));
    // Every other frame is lost: each loss holds, the delay drains faster than it refills.
    let mut stopped = None;
    for k in 0..200 {
        s.deliver = k % 2 == 1;
        let out = s.tick(&idle(WHEELED));
        if out.status.action == Action::SafeStop {
            stopped = Some(k);
            break;
        }
        assert!(out.status.action <= Action::Hold);
    }
    // 20 ms drained per lost frame, 5 ms refilled per good one: 200 ms last 2 x 200 / 15 ticks.
    let k = stopped.expect("a 50 % loss must end in a stop");
    assert!((20..=30).contains(&k), "stopped after {k} ticks");
}

#[test]
fn tilt_warns_then_stops_and_the_stop_outlives_the_tilt() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    let tilt = std::rc::Rc::new(std::cell::Cell::new(0.0f32));
    let t = tilt.clone();
    s.edit = Box::new(move |f| {
        let a = t.get();
        f.imu.projected_gravity = [a.sin(), 0.0, -a.cos()];
    });
    assert_eq!(s.tick(&idle(WHEELED)).status.action, Action::None);
    // Leaning beyond the warning threshold: the policy keeps control.
    tilt.set(checks::TILT_WARN_RAD + 0.05);
    let out = s.tick(&idle(WHEELED));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::Warn, Some(Condition::TiltHigh))
    );
    // Beyond the stop threshold: stop at once (not deferrable).
    tilt.set(checks::TILT_STOP_RAD + 0.05);
    let out = s.tick(&idle(WHEELED));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::SafeStop, Some(Condition::TiltExcessive))
    );
    // Upright again: still stopped, a reset is needed.
    tilt.set(0.0);
    assert_eq!(
        s.run_for(ms(1000), &idle(WHEELED)).status.action,
        Action::SafeStop
    );
    // A reset while tilted beyond the stop threshold is refused.
    tilt.set(checks::TILT_STOP_RAD + 0.05);
    assert_eq!(s.tick(&reset(WHEELED)).status.action, Action::SafeStop);
    // Upright: the reset is accepted.
    tilt.set(0.0);
    assert_eq!(s.tick(&reset(WHEELED)).status.action, Action::None);
}

#[test]
fn a_fallen_robot_is_damped_and_stays_damped() {
    let p = student();
    let mut s = Story::new(p.controller(), WALKING_POSE_RAD);
    s.run_for(ms(100), &idle(WHEELED));
    // On its side.
    s.edit = Box::new(|f| f.imu.projected_gravity = [0.0, -1.0, 0.0]);
    let out = s.tick(&idle(WHEELED));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::Damp, Some(Condition::Fallen))
    );
    for i in 0..NUM_POSITION_JOINTS {
        assert_eq!(out.kp_nm_rad[i], 0.0, "no stiffness");
        assert_eq!(out.kd_nm_s_rad[i], DAMP_KD_NM_S_RAD);
    }
    assert_eq!(out.wheel_velocity_target_rad_s, [0.0; 4]);
    // A reset while lying there changes nothing.
    assert_eq!(s.tick(&reset(WHEELED)).status.action, Action::Damp);
    // Set upright again (by people): still damped until a reset.
    s.edit = Box::new(|_| {});
    assert_eq!(
        s.run_for(ms(500), &idle(WHEELED)).status.action,
        Action::Damp
    );
    assert_eq!(s.tick(&reset(WHEELED)).status.action, Action::None);
}

#[test]
fn spinning_stops_at_once() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(100), &idle(WHEELED));
    // A push: above the warning rate, below the stop rate.
    s.edit = Box::new(|f| f.imu.angular_velocity_rad_s = [0.0, 2.0, 0.0]);
    let out = s.tick(&idle(WHEELED));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::Warn, Some(Condition::AngularRateHigh))
    );
    // A tumble.
    s.edit = Box::new(|f| f.imu.angular_velocity_rad_s = [5.0, 0.0, 0.0]);
    let out = s.tick(&idle(WHEELED));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::SafeStop, Some(Condition::AngularRateExcessive))
    );
}

/// A story of `p` at rest in the wheeled posture for 0.1 s.
fn at_rest_wheeled(p: &LoadedPolicy) -> Story<'_> {
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(100), &idle(WHEELED));
    s
}

#[test]
fn a_joint_that_stops_following_stops_the_robot_after_its_persistence_time() {
    let p = student();
    let mut s = at_rest_wheeled(&p);
    // The front-left calf is blocked 1 rad away from its target (its drive pushes at full torque,
    // so the dead-drive check sees nothing wrong with the drive).
    s.stuck = vec![12];
    s.q[12] = WHEELED_POSE_RAD[12] + 1.0;
    let out = s.run_for(checks::TRACKING_ERROR_TIME - ms(20), &idle(WHEELED));
    assert!(out.status.action < Action::SafeStop, "not before its time");
    let out = s.run_for(ms(40), &idle(WHEELED));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::SafeStop, Some(Condition::TrackingError))
    );
}

#[test]
fn a_dead_drive_stops_the_robot_within_a_few_ticks_and_stays_stopped() {
    use controller::failsafe::drive::{DRIVE_COMMANDS_KEPT, DRIVE_DEAD_TICKS};
    let p = student();
    let mut s = at_rest_wheeled(&p);
    // The front-left calf's drive dies; the calf drops 0.3 rad under the body and stays there.
    s.dead = vec![12];
    s.q[12] = WHEELED_POSE_RAD[12] + 0.3;
    let (stopped_after, _) = stop_by_drive_fault(&mut s, &idle(WHEELED));
    // Every remembered command (the posture, held for the 5 ticks of the rest, more than
    // DRIVE_COMMANDS_KEPT) asks for torque that never comes: dead after DRIVE_DEAD_TICKS ticks.
    const _: () = assert!(DRIVE_COMMANDS_KEPT <= 5);
    assert_eq!(stopped_after, u32::from(DRIVE_DEAD_TICKS));
    // The stop latches: the drive's reading coming back does not release it, only a reset can.
    s.dead.clear();
    s.q[12] = WHEELED_POSE_RAD[12];
    let out = s.run_for(ms(500), &idle(WHEELED));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::SafeStop, Some(Condition::DriveFault))
    );
    let out = s.tick(&reset(WHEELED));
    assert!(out.status.action < Action::SafeStop, "{:?}", out.status);
}

#[test]
fn walking_on_a_dead_knee_the_stop_stands_that_corner_on_its_knee_wheel() {
    let p = student();
    let mut s = Story::new(p.controller().with_initial_mode(WALKING), WALKING_POSE_RAD);
    s.run_for(ms(200), &idle(WALKING));
    // The front-left calf's drive dies and the knee folds 0.3 rad under the body.
    const CALF: usize = 12;
    const THIGH: usize = 4;
    s.dead = vec![CALF];
    s.q[CALF] = WALKING_POSE_RAD[CALF] - 0.3;
    let stop = stop_by_drive_fault(&mut s, &idle(WALKING)).1;
    // From the stop on, that leg's thigh swings to put the knee wheel under the hip, at the rate
    // limit (not in one tick), while the policy keeps balancing on the other joints.
    assert!(
        stop.position_target_rad[THIGH] > DEAD_KNEE_UPPER1_RAD + 0.1,
        "rate-limited: {}",
        stop.position_target_rad[THIGH]
    );
    for k in 0..100 {
        let out = s.tick(&idle(WALKING));
        assert_eq!(out.status.reason, Some(Condition::DriveFault), "tick {k}");
        if k >= 5 {
            assert_eq!(
                out.position_target_rad[THIGH], DEAD_KNEE_UPPER1_RAD,
                "tick {k}"
            );
        }
        assert_eq!(
            out.kd_nm_s_rad, stop.kd_nm_s_rad,
            "the policy's gains, tick {k}"
        );
        for (thigh, pose) in WALKING_POSE_RAD.iter().enumerate().take(8).skip(5) {
            let t = out.position_target_rad[thigh];
            assert!((t - pose).abs() < 0.3, "thigh {thigh}: {t}, tick {k}");
        }
    }
    // Once the policy cannot be used, the posture is held, with the same thigh on the dead knee.
    s.edit = Box::new(|f| f.imu.angular_velocity_rad_s[0] = f32::NAN);
    let held = s.run_for(ms(1000), &idle(WALKING));
    assert_eq!(held.status.action, Action::SafeStop);
    let mut expected = WALKING_POSE_RAD;
    expected[THIGH] = DEAD_KNEE_UPPER1_RAD;
    assert_near(&held.position_target_rad, &expected, 1e-6);
}

#[test]
fn walking_on_a_dead_hip_the_stop_holds_the_walking_posture() {
    let p = student();
    let mut s = Story::new(p.controller().with_initial_mode(WALKING), WALKING_POSE_RAD);
    s.run_for(ms(200), &idle(WALKING));
    // The front-left hip's (abduction's) drive dies and the leg swings 0.3 rad out.
    const HIP: usize = 0;
    s.dead = vec![HIP];
    s.q[HIP] = WALKING_POSE_RAD[HIP] + 0.3;
    stop_by_drive_fault(&mut s, &idle(WALKING));
    // The policy, healthy, is not asked to balance: it would step, and the free leg land splayed.
    // The targets go to the walking posture at the rate limit and stay there.
    let held = s.run_for(ms(1000), &idle(WALKING));
    assert_eq!(
        (held.status.action, held.status.reason),
        (Action::SafeStop, Some(Condition::DriveFault))
    );
    assert_near(&held.position_target_rad, &WALKING_POSE_RAD, 1e-6);
    for k in 0..50 {
        let out = s.tick(&idle(WALKING));
        assert_near(&out.position_target_rad, &WALKING_POSE_RAD, 1e-6);
        assert_eq!(out.status.reason, Some(Condition::DriveFault), "tick {k}");
    }
}

#[test]
fn a_drive_that_reports_the_torque_it_is_asked_for_is_not_dead() {
    let p = student();
    let mut s = at_rest_wheeled(&p);
    // The same 0.3 rad sag, but the drive pushes back as its PD law asks (it is blocked, not dead).
    s.stuck = vec![12];
    s.q[12] = WHEELED_POSE_RAD[12] + 0.3;
    let out = s.run_for(ms(400), &idle(WHEELED));
    assert!(out.status.action < Action::SafeStop, "{:?}", out.status);
}

#[test]
fn a_policy_that_overflows_holds_then_stops() {
    // Weights scaled so far that the forward pass overflows to infinity.
    let p = scaled_student(1.0e30);
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    let out = s.tick(&idle(WHEELED));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::Hold, Some(Condition::PolicyNonFinite))
    );
    let out = s.run_for(HOLD_DELAY, &idle(WHEELED));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::SafeStop, Some(Condition::PolicyNonFinite))
    );
    // The stop does not trust the policy: it holds the wheeled posture.
    let out = s.run_for(ms(2000), &idle(WHEELED));
    assert_near(&out.position_target_rad, &WHEELED_POSE_RAD, 1e-6);
}

#[test]
fn a_saturated_policy_holds_at_once_then_stops_in_the_posture() {
    // Weights scaled so the outputs sit at the action clip but stay finite.
    let p = scaled_student(1.0e3);
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    // The first saturated output is not applied: Hold, on the posture the robot started in.
    let out = s.tick(&idle(WHEELED));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::Hold, Some(Condition::PolicySaturated)),
        "{:?}",
        out.status
    );
    assert_near(&out.position_target_rad, &WHEELED_POSE_RAD, 1e-6);
    // Still saturated when the hold delay has run out: a latched stop that holds the posture (the
    // policy does not brake).
    let out = s.run_for(HOLD_DELAY, &idle(WHEELED));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::SafeStop, Some(Condition::PolicySaturated))
    );
    assert_near(&out.position_target_rad, &WHEELED_POSE_RAD, 1e-6);
    assert!(out.wheel_velocity_target_rad_s.iter().all(|w| *w == 0.0));
}

#[test]
fn a_policy_swapped_in_mid_run_keeps_the_state_and_its_saturation_is_caught() {
    let healthy = student();
    let saturated = scaled_student(1.0e3);
    let mut s = Story::new(healthy.controller(), WHEELED_POSE_RAD);
    let before = s.run_for(ms(500), &idle(WHEELED));
    let last_action = s.c.last_action()[..4].to_vec();
    assert!(s.c.replace_policy(saturated.policy()).is_ok());
    // Nothing restarts: the previous action is still the healthy policy's.
    assert_eq!(s.c.last_action()[..4], last_action[..]);
    let out = s.tick(&idle(WHEELED));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::Hold, Some(Condition::PolicySaturated))
    );
    assert_eq!(out.status.state, ModeState::Wheeled);
    // Hold keeps the healthy policy's last targets.
    assert_near(&out.position_target_rad, &before.position_target_rad, 1e-6);
    // The healthy weights back within the hold delay: the policy drives again, nothing latched.
    assert!(s.c.replace_policy(healthy.policy()).is_ok());
    let out = s.run_for(ms(100), &idle(WHEELED));
    assert_eq!(out.status.action, Action::None, "{:?}", out.status);
}

#[test]
fn a_policy_of_another_kind_is_not_swapped_in() {
    let healthy = student();
    let teacher = LoadedPolicy::fixture("policy/untrained_wheeled.postcard");
    let mut c = healthy.controller();
    assert_eq!(
        c.replace_policy(teacher.policy()),
        Err(controller::policy::PolicyError::ShapeMismatch)
    );
    assert_eq!(
        c.policy().map(|p| p.kind()),
        Some(controller::layout::ActionKind::Student)
    );
    let mut empty = Controller::without_policy(WALKING);
    assert!(empty.replace_policy(healthy.policy()).is_err());
    assert!(empty.policy().is_none());
}

#[test]
fn without_a_policy_the_robot_holds_its_posture_forever() {
    let mut s = Story::new(Controller::without_policy(WALKING), WALKING_POSE_RAD);
    let out = s.tick(&idle(WALKING));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::SafeStop, Some(Condition::InvalidPolicy))
    );
    let out = s.run_for(ms(1000), &reset(WALKING));
    assert_eq!(out.status.action, Action::SafeStop, "no reset helps");
    assert_near(&out.position_target_rad, &WALKING_POSE_RAD, 1e-6);
}

#[test]
fn a_non_finite_command_holds_then_stops() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(100), &idle(WHEELED));
    let bad = Command {
        vx_m_s: f32::NAN,
        ..idle(WHEELED)
    };
    assert_eq!(s.tick(&bad).status.action, Action::Hold);
    let out = s.run_for(HOLD_DELAY, &bad);
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::SafeStop, Some(Condition::CommandRejected))
    );
}

#[test]
fn a_safe_stop_lets_a_healthy_policy_brake_then_holds_the_posture() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    // Rolling at 0.8 m/s when a spin is detected.
    s.edit = Box::new(|f| f.base_linear_velocity_m_s = [0.8, 0.0, 0.0]);
    s.run_for(ms(100), &idle(WHEELED));
    let spin = |f: &mut SensorFrame| {
        f.base_linear_velocity_m_s = [0.8, 0.0, 0.0];
        f.imu.angular_velocity_rad_s = [0.0, 0.0, 5.0];
    };
    s.edit = Box::new(spin);
    let stop = s.tick(&idle(WHEELED));
    assert_eq!(stop.status.action, Action::SafeStop);
    // Still rolling: the policy brakes (at zero velocity command) for up to the brake time. Its
    // action drives the joints then, so the targets are the policy's, not the posture's, and the
    // wheels are not simply braked.
    s.edit = Box::new(|f| f.base_linear_velocity_m_s = [0.8, 0.0, 0.0]);
    let braking = s.run_for(SAFE_STOP_BRAKE_TIME - ms(100), &idle(WHEELED));
    assert_eq!(braking.status.state, ModeState::SafeStop);
    assert_eq!(
        braking.kp_nm_rad, stop.kp_nm_rad,
        "the policy's gains while braking"
    );
    let off_posture = braking
        .position_target_rad
        .iter()
        .zip(&WHEELED_POSE_RAD)
        .take(NUM_POSITION_JOINTS)
        .any(|(t, p)| (t - p).abs() > 1e-3);
    assert!(
        off_posture || braking.wheel_velocity_target_rad_s != [0.0; 4],
        "braking must run the policy, not hold the posture: {:?}",
        braking.position_target_rad
    );
    // After the brake time the posture is held with braked wheels, rolling or not.
    let held = s.run_for(ms(2000), &idle(WHEELED));
    assert_eq!(held.wheel_velocity_target_rad_s, [0.0; 4]);
    assert_near(&held.position_target_rad, &WHEELED_POSE_RAD, 1e-6);
}

#[test]
fn a_walking_stop_keeps_a_healthy_policy_balancing_past_the_brake_time() {
    let p = student();
    let mut s = Story::new(p.controller().with_initial_mode(WALKING), WALKING_POSE_RAD);
    s.run_for(ms(200), &idle(WALKING));
    // One spinning frame latches a stop; the robot is still, and the policy and its inputs healthy.
    s.edit = Box::new(|f| f.imu.angular_velocity_rad_s = [0.0, 0.0, 5.0]);
    let stop = s.tick(&idle(WALKING));
    assert_eq!(
        (stop.status.action, stop.status.reason),
        (Action::SafeStop, Some(Condition::AngularRateExcessive))
    );
    s.edit = Box::new(|_| {});
    // Twice the wheeled brake time later it is still the policy's action that drives the legs, with
    // the policy's gains, not the posture held with the posture damping (on a step, that posture
    // tips the robot over: `sim/tests/stair_stop.rs`).
    let later = s.run_for(
        Duration::from_micros(2 * SAFE_STOP_BRAKE_TIME.total_micros()),
        &idle(WALKING),
    );
    assert_eq!(later.status.state, ModeState::SafeStop);
    assert_eq!(later.kd_nm_s_rad, stop.kd_nm_s_rad, "the policy's gains");
    let off_posture = later
        .position_target_rad
        .iter()
        .zip(&WALKING_POSE_RAD)
        .take(NUM_POSITION_JOINTS)
        .any(|(t, p)| (t - p).abs() > 1e-3);
    assert!(off_posture, "the policy's targets, not the posture's");
    // Once the policy fails, the posture is held.
    s.edit = Box::new(|f| f.imu.angular_velocity_rad_s[0] = f32::NAN);
    let held = s.run_for(ms(1000), &idle(WALKING));
    assert_eq!(held.status.action, Action::SafeStop);
    assert_near(&held.position_target_rad, &WALKING_POSE_RAD, 1e-6);
}

#[test]
fn the_wheels_roll_with_the_legs_while_a_transformation_moves_them() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(200), &idle(WHEELED));
    // Settling: the wheels are braked.
    let out = s.tick(&idle(WALKING));
    assert_eq!(out.status.state, ModeState::Transforming);
    assert_eq!(out.wheel_velocity_target_rad_s, [0.0; 4]);
    let start = out.position_target_rad;
    // The move to the crossover pose swings each thigh from where the policy left it, under a body
    // held in place: its knee and its wheel's centre move the other way over the ground, so each
    // wheel's joint turns against its thigh's swing, on a light damping, and stops at the pose.
    let swing: [f32; NUM_LEGS] =
        core::array::from_fn(|l| (CROSSOVER_POSE_RAD[4 + l] - start[4 + l]).signum());
    let mut fastest = 0.0f32;
    let mut ticks = 0u64;
    while ticks < 200 {
        let out = s.tick(&idle(WALKING));
        ticks += 1;
        let w = out.wheel_velocity_target_rad_s;
        for (r, dir) in w.iter().zip(swing) {
            assert!(r * dir <= 1e-6, "tick {ticks}: {w:?}");
            fastest = fastest.max(r.abs());
        }
        if fastest > 0.0 && w.iter().all(|&r| r.abs() < 1e-3) {
            break;
        }
        let kd = &out.kd_nm_s_rad[NUM_POSITION_JOINTS..];
        if fastest > 0.0 {
            assert_eq!(kd, &[TRANSFORM_WHEEL_KD_NM_S_RAD; 4]);
        }
    }
    assert!(fastest > 0.5, "{fastest} rad/s at most");
    let planned = (STILL_TIME + WHEELS_MOVE_TIME).total_micros() / CONTROL_PERIOD.total_micros();
    assert!(
        ticks.abs_diff(planned) <= 3,
        "still after {ticks} ticks, the settle and the move take {planned}"
    );
}

#[test]
fn a_mode_request_transforms_once_still_and_switches_the_one_hot_at_the_end() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(200), &idle(WHEELED));
    // Walking is requested: the robot is slow and supported, so the transformation starts at once:
    // settle into the wheeled posture, stay still for the still time, then move.
    let out = s.tick(&idle(WALKING));
    assert_eq!(out.status.state, ModeState::Transforming);
    let mut started = None;
    let mut finished = None;
    for k in 1..300u32 {
        let out = s.tick(&idle(WALKING));
        assert!(out.status.action <= Action::Warn, "{:?}", out.status);
        if started.is_none() && out.status.state == ModeState::Transforming {
            started = Some(k);
        }
        if started.is_some() && out.status.state != ModeState::Transforming {
            finished = Some(k);
            break;
        }
        if out.status.state == ModeState::Transforming {
            assert_eq!(out.status.mode, WHEELED, "one-hot switches only at the end");
        }
    }
    let (a, b) = (started.unwrap(), finished.unwrap());
    let ticks = |d: Duration| (d.total_micros() / CONTROL_PERIOD.total_micros()) as u32;
    assert_eq!(a, 1, "transforming from the request on");
    let planned = ticks(STILL_TIME + FEET_MOVE_TIME + LOAD_SHIFT_TIME + WHEELS_MOVE_TIME);
    assert!(
        b.abs_diff(planned) <= 3,
        "took {b} ticks, planned {planned}"
    );
    let out = s.tick(&idle(WALKING));
    assert_eq!(out.status.mode, WALKING);
    assert_eq!(out.status.state, ModeState::Walking);
    // The joints arrived at the walking posture (the ideal plant followed the trajectory).
    assert_near(&s.q, &WALKING_POSE_RAD, 0.35);
}

#[test]
fn the_new_modes_policy_is_blended_in_from_its_posture_after_a_transformation() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(200), &idle(WHEELED));
    let finished =
        (0..300).find(|_| s.tick(&idle(WALKING)).status.state != ModeState::Transforming);
    assert!(finished.is_some(), "the transformation finished");
    // Each tick of the hand-over, how far the targets are from the walking posture: at first almost
    // nowhere, the (untrained) policy's own targets after HANDOVER_TIME.
    let ticks = (HANDOVER_TIME.total_micros() / CONTROL_PERIOD.total_micros()) as usize;
    let gaps: Vec<f32> = (0..ticks + 10)
        .map(|_| {
            let out = s.tick(&idle(WALKING));
            assert_eq!(out.status.state, ModeState::Walking);
            max_gap(
                &out.position_target_rad,
                &WALKING_POSE_RAD[..NUM_POSITION_JOINTS],
            )
        })
        .collect();
    // min_jerk(k / 25) for the first ticks: under 0.3 % of the way.
    assert!(gaps[..2].iter().all(|g| *g < 0.01), "{:?}", &gaps[..4]);
    assert!(gaps[ticks / 4] < gaps[ticks - 1], "{gaps:?}");
    assert!(
        gaps[ticks + 5] > 0.2,
        "the policy drives after the hand-over: {gaps:?}"
    );
}

#[test]
fn a_mode_request_waits_while_the_robot_moves() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    // Rolling at 0.5 m/s, walking is asked for: for 3 s, every tick stays wheeled.
    s.edit = Box::new(|f| f.base_linear_velocity_m_s = [0.5, 0.0, 0.0]);
    stays(&mut s, &idle(WALKING), 150, ModeState::Wheeled, WHEELED);
    // Once the robot is still, the waiting request is served: the transformation starts.
    s.edit = Box::new(|_| {});
    let started = (0..100).find(|_| s.tick(&idle(WALKING)).status.state == ModeState::Transforming);
    assert!(started.is_some(), "the request was never served");
}

/// The largest difference between two joint target vectors, rad.
fn max_gap(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

#[test]
fn a_transient_fault_mid_transformation_pauses_it_and_it_finishes_late() {
    // Three corrupt commands while the legs move to the crossover pose, then three missing frames on
    // the way to the walking posture: each burst holds the targets (the trajectory waits) and the
    // transformation resumes where it stopped. It ends six ticks later than planned, in the new
    // mode, and nothing latches.
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(200), &idle(WHEELED));
    let ticks = |d: Duration| (d.total_micros() / CONTROL_PERIOD.total_micros()) as u32;
    let bad = Command {
        vx_m_s: f32::NAN,
        ..idle(WALKING)
    };
    let good = idle(WALKING);
    let mut last = s.tick(&good).position_target_rad;
    let mut finished = None;
    let mut held = 0;
    let (mut resumed, mut resume_step, mut largest_step) = (false, 0.0f32, 0.0f32);
    for k in 1..400u32 {
        let burst = k / 10;
        let faulty = (burst == 5 || burst == 12) && k % 10 < 3;
        s.deliver = !(faulty && burst == 12);
        let out = s.tick(if faulty && burst == 5 { &bad } else { &good });
        if faulty {
            held += 1;
            assert_eq!(out.status.action, Action::Hold, "tick {k}");
            assert_eq!(out.status.state, ModeState::Transforming, "tick {k}");
            assert_near(&out.position_target_rad, &last, 1e-6);
        } else {
            assert!(
                out.status.action <= Action::Warn,
                "tick {k}: {:?}",
                out.status
            );
            let step = max_gap(&out.position_target_rad, &last);
            if resumed {
                resume_step = resume_step.max(step);
            } else {
                largest_step = largest_step.max(step);
            }
        }
        resumed = faulty;
        last = out.position_target_rad;
        if out.status.state != ModeState::Transforming {
            finished = Some(k);
            break;
        }
    }
    assert_eq!(held, 6);
    // The trajectory goes on from the held targets: a step no larger than its own, not a jump.
    assert!(
        resume_step <= largest_step && resume_step > 0.0,
        "{resume_step} rad after a pause, {largest_step} rad at most otherwise"
    );
    let planned = ticks(STILL_TIME + FEET_MOVE_TIME + LOAD_SHIFT_TIME + WHEELS_MOVE_TIME);
    let b = finished.expect("the transformation finished");
    assert!(
        b.abs_diff(planned + 6) <= 3,
        "took {b} ticks, planned {planned} + 6 held"
    );
    let out = s.tick(&idle(WALKING));
    assert_eq!(
        (out.status.mode, out.status.state),
        (WALKING, ModeState::Walking)
    );
    assert!(s.c.failsafe().latched().is_none());
    assert_near(&s.q, &WALKING_POSE_RAD, 0.35);
}

#[test]
fn a_fault_that_outlasts_the_hold_mid_transformation_stops_in_the_pose_held() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(100), &idle(WHEELED));
    s.run_for(STILL_TIME + ms(500), &idle(WALKING));
    let held = s.tick(&idle(WALKING)).position_target_rad;
    s.deliver = false;
    let out = s.tick(&idle(WALKING));
    assert_eq!(out.status.action, Action::Hold);
    assert_near(&out.position_target_rad, &held, 1e-6);
    let out = s.run_for(HOLD_DELAY + ms(100), &idle(WALKING));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::SafeStop, Some(Condition::FrameMissing))
    );
    assert_near(&out.position_target_rad, &held, 1e-6);
    // Frames return: the stop stays latched in the same pose, the one-hot still wheeled.
    s.deliver = true;
    let out = s.run_for(ms(500), &idle(WALKING));
    assert_eq!(
        (out.status.action, out.status.mode),
        (Action::SafeStop, WHEELED)
    );
    assert_near(&out.position_target_rad, &held, 1e-6);
}

/// The front contacts lifted off (the robot pitches backwards onto its rear legs).
fn front_lifted(f: &mut SensorFrame) {
    for l in 0..2 {
        f.foot_contact_force_n[l] = 0.0;
        f.wheel_contact_force_n[l] = 0.0;
    }
}

#[test]
fn support_lost_briefly_mid_transformation_pauses_it_and_it_resumes() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(100), &idle(WHEELED));
    let out = s.run_for(STILL_TIME + ms(500), &idle(WALKING));
    assert_eq!(out.status.state, ModeState::Transforming);
    // A push lifts the front contacts for 0.3 s: the move waits at the targets held, no stop.
    s.edit = Box::new(front_lifted);
    let held = out.position_target_rad;
    for k in 0..15 {
        let out = s.tick(&idle(WALKING));
        assert_eq!(out.status.state, ModeState::Transforming, "tick {k}");
        assert!(
            out.status.action < Action::Hold,
            "tick {k}: {:?}",
            out.status
        );
        assert!(out.status.stance_margin_m < 0.0, "tick {k}");
        assert_near(&out.position_target_rad, &held, 1e-6);
    }
    // Support back: the move resumes from where it waited and finishes in the walking posture.
    s.edit = Box::new(|_| {});
    let out = s.tick(&idle(WALKING));
    assert!(
        max_gap(&out.position_target_rad, &held) > 0.0,
        "moving again"
    );
    let out = s.run_for(
        FEET_MOVE_TIME + LOAD_SHIFT_TIME + WHEELS_MOVE_TIME,
        &idle(WALKING),
    );
    assert_eq!(
        (out.status.state, out.status.mode),
        (ModeState::Walking, WALKING)
    );
    assert!(out.status.action < Action::Hold);
}

#[test]
fn a_push_early_in_a_transformation_from_walking_hands_the_robot_back_to_the_policy() {
    let p = student();
    let mut s = Story::new(p.controller().with_initial_mode(WALKING), WALKING_POSE_RAD);
    s.run_for(ms(100), &idle(WALKING));
    let out = s.tick(&idle(WHEELED));
    assert_eq!(out.status.state, ModeState::Transforming, "settling");
    // A push sets the robot moving at 0.5 m/s: the walking policy takes it back at once (it can
    // step; the settle's stiff posture cannot), with the velocity command held at zero.
    s.edit = Box::new(|f| f.base_linear_velocity_m_s = [0.5, 0.0, 0.0]);
    let out = s.tick(&idle(WHEELED));
    assert_eq!(
        (out.status.state, out.status.mode),
        (ModeState::Walking, WALKING)
    );
    assert!(out.status.action <= Action::Warn, "{:?}", out.status);
    // Still again: the request, pending all along, starts the transformation over.
    s.edit = Box::new(|_| {});
    let out = s.tick(&idle(WHEELED));
    assert_eq!(out.status.state, ModeState::Transforming);
}

/// Ticks until the first stop; checks that a dead drive made it. Returns the ticks it took (the
/// stopping one included) and its output.
fn stop_by_drive_fault(s: &mut Story, cmd: &Command) -> (u32, ActuatorFrame) {
    for k in 1..=20 {
        let out = s.tick(cmd);
        if out.status.action >= Action::SafeStop {
            assert_eq!(out.status.reason, Some(Condition::DriveFault), "tick {k}");
            return (k, out);
        }
    }
    panic!("no stop in 20 ticks");
}

#[test]
fn a_dead_drive_early_in_a_transformation_from_walking_hands_the_robot_to_the_walking_stop() {
    let p = student();
    let mut s = Story::new(p.controller().with_initial_mode(WALKING), WALKING_POSE_RAD);
    s.run_for(ms(100), &idle(WALKING));
    let out = s.tick(&idle(WHEELED));
    assert_eq!(out.status.state, ModeState::Transforming, "settling");
    // The front-left calf dies while the legs settle; its knee folds 0.3 rad.
    s.dead = vec![12];
    s.q[12] -= 0.3;
    let stop = stop_by_drive_fault(&mut s, &idle(WHEELED)).1;
    assert_eq!(stop.status.mode, WALKING);
    // No kneel: past the kneel's time the walking policy still drives the legs near the walking
    // posture (its gains), the dead knee's thigh on its wheel.
    let later = s.run_for(KNEEL_TIME + ms(500), &idle(WHEELED));
    assert_eq!(
        (later.status.state, later.status.reason),
        (ModeState::SafeStop, Some(Condition::DriveFault))
    );
    let policy_gains = JOINTS.map(|j| j.kd_nm_s_rad);
    assert_eq!(
        later.kd_nm_s_rad, policy_gains,
        "the policy's gains, not the posture's"
    );
    assert_eq!(later.position_target_rad[4], DEAD_KNEE_UPPER1_RAD);
    for (thigh, pose) in WALKING_POSE_RAD.iter().enumerate().take(8).skip(5) {
        let t = later.position_target_rad[thigh];
        assert!((t - pose).abs() < 0.3, "thigh {thigh}: {t}, not kneeling");
    }
}

#[test]
fn a_dead_drive_late_in_a_transformation_kneels_into_the_wheeled_posture() {
    let p = student();
    let mut s = at_rest_wheeled(&p);
    // From wheeled, on the move to the crossover pose, the front-right thigh dies 0.3 rad off.
    let out = s.run_for(STILL_TIME + ms(400), &idle(WALKING));
    assert_eq!(out.status.state, ModeState::Transforming);
    s.dead = vec![5];
    s.q[5] = out.position_target_rad[5] + 0.3;
    let stop = stop_by_drive_fault(&mut s, &idle(WALKING)).1;
    assert_eq!(stop.status.mode, WHEELED);
    // The healthy legs fold down into the wheeled posture within the kneel's time, and stay there.
    let knelt = s.run_for(KNEEL_TIME + ms(100), &idle(WALKING));
    let mut expected = WHEELED_POSE_RAD;
    expected[5] = knelt.position_target_rad[5];
    assert_near(&knelt.position_target_rad, &expected, 1e-3);
    assert_eq!(knelt.position_target_rad[12], WHEELED_CALF_RAD);
    let held = s.run_for(ms(1000), &idle(WALKING));
    assert_eq!(held.status.reason, Some(Condition::DriveFault));
    assert_near(&held.position_target_rad, &expected, 1e-3);
}

#[test]
fn support_lost_for_the_pause_limit_mid_transformation_aborts_into_a_latched_stop() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(100), &idle(WHEELED));
    let out = s.run_for(STILL_TIME + ms(500), &idle(WALKING));
    assert_eq!(out.status.state, ModeState::Transforming);
    s.edit = Box::new(front_lifted);
    let ticks = (UNSUPPORTED_PAUSE_LIMIT.total_micros() / CONTROL_PERIOD.total_micros()) as u32;
    for k in 0..ticks {
        let out = s.tick(&idle(WALKING));
        assert!(
            out.status.action < Action::SafeStop,
            "tick {k}: not before the limit"
        );
    }
    let out = s.tick(&idle(WALKING));
    assert_eq!(
        (out.status.action, out.status.reason),
        (Action::SafeStop, Some(Condition::TransformAborted))
    );
    assert!(out.status.stance_margin_m < 0.0);
    let frozen = out.position_target_rad;
    // The posture is frozen where the abort happened, and the one-hot is still wheeled.
    s.edit = Box::new(|_| {});
    let out = s.run_for(ms(1000), &idle(WALKING));
    assert_eq!(out.status.action, Action::SafeStop);
    assert_eq!(out.status.mode, WHEELED);
    assert_near(&out.position_target_rad, &frozen, 1e-6);
    // A reset releases the stop (support is back).
    assert_eq!(s.tick(&reset(WHEELED)).status.action, Action::None);
}

#[test]
fn a_joint_not_following_the_trajectory_aborts_it() {
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(100), &idle(WHEELED));
    // The rear-right thigh is blocked: it stays at the wheeled posture while the trajectory moves.
    s.q[7] = WHEELED_POSE_RAD[7];
    s.stuck = vec![7];
    let mut aborted = false;
    for _ in 0..250 {
        let out = s.tick(&idle(WALKING));
        if out.status.reason == Some(Condition::TransformAborted) {
            aborted = true;
            assert_eq!(out.status.action, Action::SafeStop);
            break;
        }
    }
    assert!(aborted);
}

#[test]
fn a_teacher_ignores_mode_requests() {
    let p = LoadedPolicy::fixture("policy/untrained_wheeled.postcard");
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    let out = s.run_for(ms(5000), &idle(WALKING));
    assert_eq!(out.status.mode, WHEELED);
    assert_eq!(out.status.state, ModeState::Wheeled);
}

#[test]
fn a_mode_request_waits_for_a_stance_that_holds_the_robot_up() {
    let p = student();
    let mut s = Story::new(p.controller().with_initial_mode(WALKING), WALKING_POSE_RAD);
    s.run_for(ms(100), &idle(WALKING));
    // Two diagonal feet down (a trot's stance): the centre of mass sits on the line between them,
    // so freezing the policy's balancing now would tip the robot. The request waits, the policy
    // still running with the command held at zero.
    s.edit = Box::new(|f| {
        f.foot_contact_force_n = [2.0 * CORNER_LOAD_N, 0.0, 0.0, 2.0 * CORNER_LOAD_N];
        f.wheel_contact_force_n = [0.0; NUM_LEGS];
    });
    stays(&mut s, &idle(WHEELED), 50, ModeState::Walking, WALKING);
    // All four feet down: the transformation starts.
    s.edit = Box::new(|f| f.wheel_contact_force_n = [0.0; NUM_LEGS]);
    let out = s.tick(&idle(WHEELED));
    assert_eq!(out.status.state, ModeState::Transforming);
}

#[test]
fn a_request_that_never_finds_stillness_times_out_and_is_refused_until_withdrawn() {
    use controller::mode::SETTLE_TIMEOUT;
    let p = student();
    let mut s = Story::new(p.controller(), WHEELED_POSE_RAD);
    s.run_for(ms(200), &idle(WHEELED));
    // A yaw-rate bias of 0.5 rad/s: below the settle's start threshold (1 rad/s), so the settle
    // starts, and above its stillness threshold (0.3 rad/s), so it never finds the robot still.
    s.edit = Box::new(|f| f.imu.angular_velocity_rad_s[2] = 0.5);
    assert_eq!(s.tick(&idle(WALKING)).status.state, ModeState::Transforming);
    let out = s.run_for(SETTLE_TIMEOUT + ms(40), &idle(WALKING));
    let timed_out = (
        ModeState::Wheeled,
        Action::Warn,
        Some(Condition::TransformTimedOut),
    );
    assert_eq!(
        (out.status.state, out.status.action, out.status.reason),
        timed_out
    );
    // Refused while the request stands: 5 s more, warned every tick, never transforming again.
    for k in 0..250 {
        let out = s.tick(&idle(WALKING));
        assert_eq!(
            (out.status.state, out.status.action, out.status.reason),
            timed_out,
            "tick {k}"
        );
        assert_eq!(out.status.mode, WHEELED, "tick {k}");
    }
    // Withdrawn, the warning ends; asked again with the bias gone, the request is served.
    s.edit = Box::new(|_| {});
    let out = s.tick(&idle(WHEELED));
    assert_eq!((out.status.action, out.status.reason), (Action::None, None));
    let started = (0..100).find(|_| s.tick(&idle(WALKING)).status.state == ModeState::Transforming);
    assert!(started.is_some(), "the request was never served again");
}
