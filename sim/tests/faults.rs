//! The fault-injection campaign (`sim -- faults`) with the shipped student: the faults a check is
//! made for are caught in their tick with the fail-safe table's answer and no fall, and a campaign
//! gives the same bytes on one and two threads.

use controller::failsafe::Action;
use sim::faults::{Activity, FaultKind, run_campaign, run_trial};
use sim::policy_io::{PolicyData, fixture_policy};
use sim::robot::{RobotModel, default_urdf_path};

fn setup() -> (RobotModel, PolicyData) {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy = PolicyData::load(&fixture_policy("student.postcard")).unwrap();
    (model, policy)
}

#[test]
fn frame_command_and_policy_faults_are_caught_in_their_tick_with_the_tables_answer() {
    let (model, policy) = setup();
    let kinds = [
        FaultKind::ImuNan,
        FaultKind::FrozenFrames,
        FaultKind::LinkLoss,
        FaultKind::SaturatedPolicy,
        FaultKind::CorruptCommand,
    ];
    for kind in kinds {
        for activity in [Activity::Walking, Activity::Rolling] {
            let t = run_trial(&model, &policy, kind, activity, 0, 5);
            let what = format!("{kind:?} {activity:?}: {t:?}");
            // A frozen frame is new once: the second copy is the first stale one.
            let latest = if kind == FaultKind::FrozenFrames {
                1
            } else {
                0
            };
            assert_eq!(t.detected_after_ticks, Some(latest), "{what}");
            assert_eq!(t.action_as_expected, Some(true), "{what}");
            assert!(t.fall.is_none(), "{what}");
            let expected = kind.expected().unwrap();
            if expected.latches {
                assert_eq!(t.latched, Some(Action::SafeStop), "{what}");
                assert!(t.standstill_after_s.is_some(), "{what}: still moving");
            } else {
                // A burst of corrupt commands is held through, and the policy drives on.
                assert_eq!(t.latched, None, "{what}");
                assert_eq!(t.peak_action, Action::Hold, "{what}");
            }
        }
    }
}

#[test]
fn a_campaign_gives_the_same_bytes_on_one_and_two_threads() {
    let (model, policy) = setup();
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run_campaign(&model, &policy, 1, 3, &|| {}))
    };
    let (one, two) = (on(1), on(2));
    assert_eq!(one.trials.len(), FaultKind::ALL.len() * Activity::ALL.len());
    assert_eq!(one.to_csv(), two.to_csv());
    assert_eq!(one.summary_csv(), two.summary_csv());
    assert_eq!(one.to_markdown(), two.to_markdown());
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&two).unwrap()
    );
}

/// Frames that come 1-3 ticks late: the ticks at the onset that bring no frame are held (frame
/// missing), then the late frames are accepted as they come (no check looks at a frame's age), and
/// the student walks and rolls on: no stop, no fall.
#[test]
fn late_frames_are_held_at_their_onset_and_then_ridden_through() {
    use controller::failsafe::Condition;
    let (model, policy) = setup();
    for activity in [Activity::Walking, Activity::Rolling] {
        let t = run_trial(&model, &policy, FaultKind::DelayedFrames, activity, 0, 5);
        let what = format!("{activity:?}: {t:?}");
        assert_eq!(t.detected_after_ticks, Some(0), "{what}");
        assert_eq!(
            t.first_reaction,
            Some((Condition::FrameMissing, Action::Hold)),
            "{what}"
        );
        assert_eq!(t.peak_action, Action::Hold, "{what}");
        assert_eq!(t.latched, None, "{what}");
        assert!(t.fall.is_none(), "{what}");
    }
}
