//! The golden traces of `fixtures/golden` (`sim golden --bless` writes them): each replayed through
//! the controller alone and through the closed loop must match bit for bit. A failure prints the
//! first differing tick and field and the largest deviation per column; if the change is intended,
//! bless the traces and commit them.

use sim::golden::{
    GOLDEN_FORMAT_VERSION, STORIES, Story, compare_outputs, compare_recordings, crc32, golden_dir,
    load, record, replay_controller, trace_path,
};
use sim_core::policy_io::{PolicyData, fixture_policy};
use sim_core::robot::{RobotModel, default_urdf_path};

fn student() -> (Vec<u8>, PolicyData) {
    let bytes = std::fs::read(fixture_policy("student.postcard")).unwrap();
    (bytes.clone(), PolicyData::from_bytes(bytes).unwrap())
}

#[test]
fn golden_traces_replay_bit_for_bit_through_the_controller() {
    let (bytes, policy) = student();
    for story in STORIES {
        let trace = load(&trace_path(&golden_dir(), story)).unwrap();
        assert_eq!(trace.format, GOLDEN_FORMAT_VERSION);
        assert_eq!(
            trace.policy_crc,
            crc32(&bytes),
            "{}: recorded with another student; `sim golden --bless`",
            trace.name
        );
        if let Some(diff) = compare_outputs(&trace, &replay_controller(&trace, &policy)) {
            panic!("{diff}");
        }
    }
}

#[test]
fn golden_traces_replay_bit_for_bit_in_the_closed_loop() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let (bytes, policy) = student();
    for story in STORIES {
        let stored = load(&trace_path(&golden_dir(), story)).unwrap();
        if let Some(diff) = compare_recordings(&stored, &record(&model, &policy, &bytes, story)) {
            panic!("{diff}");
        }
    }
}

#[test]
fn the_stories_do_what_they_say() {
    use controller::failsafe::{Action, Condition};
    use controller::layout::LocomotionMode;
    use controller::mode::ModeState;
    let trace = |s: Story| load(&trace_path(&golden_dir(), s)).unwrap();
    let last = |s: Story| trace(s).ticks.last().unwrap().output.status;
    assert_eq!(last(Story::ToWalking).mode, LocomotionMode::Walking);
    assert_eq!(last(Story::ToWheeled).mode, LocomotionMode::Wheeled);
    for s in [Story::Stand, Story::WalkFlat, Story::RollFlat] {
        assert!(
            trace(s)
                .ticks
                .iter()
                .all(|t| t.output.status.action <= Action::Warn)
        );
    }
    // The failed IMU: its frames are rejected and the stop latches.
    let nan = trace(Story::NanImuWalk);
    let first_nan = sim::golden::NAN_IMU_FROM_TICK as usize;
    assert!(
        nan.ticks[..first_nan]
            .iter()
            .all(|t| t.output.status.action <= Action::Warn)
    );
    let end = nan.ticks.last().unwrap().output.status;
    assert_eq!(end.state, ModeState::SafeStop);
    assert!(
        nan.ticks[first_nan..]
            .iter()
            .any(|t| t.output.status.reason == Some(Condition::FrameRejected))
    );
    // One spinning frame: a latched stop from that tick on, in which the policy keeps driving the
    // legs (its targets move tick by tick; a posture hold's would settle on the posture).
    let spin = trace(Story::SpinStopWalk);
    let at = sim::golden::SPIN_AT_TICK as usize;
    assert!(
        spin.ticks[..at]
            .iter()
            .all(|t| t.output.status.action <= Action::Warn)
    );
    for t in &spin.ticks[at..] {
        assert_eq!(t.output.status.state, ModeState::SafeStop);
        assert_eq!(
            t.output.status.reason,
            Some(Condition::AngularRateExcessive)
        );
    }
    let posture = controller::layout::WALKING_POSE_RAD;
    let late = &spin.ticks[spin.ticks.len() - 50..];
    assert!(
        late.iter().any(|t| t
            .output
            .position_target_rad
            .iter()
            .zip(&posture)
            .any(|(a, b)| (a - b).abs() > 0.02)),
        "the stop's last second holds the posture: the policy no longer balances"
    );
}

#[test]
fn a_changed_output_is_reported_with_its_tick_and_field() {
    let (_, policy) = student();
    let trace = load(&trace_path(&golden_dir(), Story::WalkFlat)).unwrap();
    let mut outputs = replay_controller(&trace, &policy);
    outputs[17].position_target_rad[4] += 1e-3;
    let report = compare_outputs(&trace, &outputs).expect("a difference");
    assert!(report.contains("first differing tick 17"), "{report}");
    assert!(
        report.contains("position_target_rad[FL_upper1]"),
        "{report}"
    );
    assert!(report.contains("largest deviation per column"), "{report}");
}
