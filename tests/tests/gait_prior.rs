//! The walking gait prior through the pipeline: what the walking teacher and the student add to their
//! actions, when the clock runs, and that a distillation label reproduces the teacher's targets at
//! every phase.

use controller::Pipeline;
use controller::actuate::as_student_action;
use controller::frame::{Command, SensorFrame};
use controller::gait::{GAIT_PERIOD_TICKS, GaitClock};
use controller::layout::{
    ActionKind, LocomotionMode, MAX_ACTION_DIM, NUM_POSITION_JOINTS, STUDENT_OBS_DIM,
    WALKING_OBS_DIM, WALKING_POSE_RAD,
};
use controller::time::Instant;

fn frame(tick: u32) -> SensorFrame {
    SensorFrame::resting(
        tick,
        Instant::from_millis(20 * u64::from(tick)),
        WALKING_POSE_RAD,
    )
}

fn walking_command() -> Command {
    Command {
        vx_m_s: 0.5,
        ..Command::idle(LocomotionMode::Walking)
    }
}

#[test]
fn zero_residual_follows_the_trot_and_repeats_every_period() {
    let mut teacher = Pipeline::new(ActionKind::Walking);
    let mut clock = GaitClock::default();
    let mut second_period = Vec::new();
    let period = u32::from(GAIT_PERIOD_TICKS);
    for tick in 0..3 * period {
        let obs = teacher.observe(&frame(tick), &walking_command()).unwrap();
        assert_eq!(
            &obs.as_slice()[WALKING_OBS_DIM - 2..],
            &clock.observation(),
            "phase observation at tick {tick}"
        );
        let out = teacher.act(&[0.0; MAX_ACTION_DIM]);
        let want: Vec<f32> = WALKING_POSE_RAD
            .iter()
            .zip(clock.offsets_rad([0.5, 0.0, 0.0]))
            .map(|(p, o)| p + o)
            .take(NUM_POSITION_JOINTS)
            .collect();
        for (j, (t, w)) in out.position_target_rad.iter().zip(&want).enumerate() {
            assert!((t - w).abs() < 1e-6, "tick {tick} joint {j}: {t} vs {w}");
        }
        // The first period holds the ramp-up; from then on the trajectory repeats.
        if (period..2 * period).contains(&tick) {
            second_period.push(out.position_target_rad);
        } else if tick >= 2 * period {
            let earlier = second_period[(tick - 2 * period) as usize];
            assert_eq!(out.position_target_rad, earlier, "periodic at tick {tick}");
        }
        clock.advance(true);
    }
}

#[test]
fn student_given_the_teachers_label_sends_the_teachers_targets_at_every_phase() {
    let mut teacher = Pipeline::new(ActionKind::Walking);
    let mut student = Pipeline::new(ActionKind::Student);
    for tick in 0..u32::from(GAIT_PERIOD_TICKS) + 7 {
        let f = frame(tick);
        teacher.observe(&f, &walking_command()).unwrap();
        let obs = student.observe(&f, &walking_command()).unwrap();
        assert_eq!(
            &obs.as_slice()[STUDENT_OBS_DIM - 4..STUDENT_OBS_DIM - 2],
            &teacher.gait().observation(),
            "same phase at tick {tick}"
        );
        let a: [f32; MAX_ACTION_DIM] = core::array::from_fn(|i| {
            if i < 12 {
                0.3 * (tick as f32 + i as f32).sin()
            } else {
                0.0
            }
        });
        let t = teacher.act(&a);
        let applied = *teacher.last_action();
        let s = student.act(&as_student_action(
            ActionKind::Walking,
            LocomotionMode::Walking,
            &applied,
        ));
        for (j, (x, y)) in t
            .position_target_rad
            .iter()
            .zip(&s.position_target_rad)
            .enumerate()
        {
            assert!((x - y).abs() < 1e-5, "tick {tick} joint {j}: {x} vs {y}");
        }
    }
}

#[test]
fn an_observing_pipeline_keeps_the_acting_pipelines_phase() {
    let mut teacher = Pipeline::new(ActionKind::Walking);
    let mut shadow = Pipeline::new(ActionKind::Student);
    for tick in 0..55 {
        let f = frame(tick);
        teacher.observe(&f, &walking_command()).unwrap();
        shadow.observe(&f, &walking_command()).unwrap();
        assert_eq!(teacher.gait(), shadow.gait(), "tick {tick}");
        teacher.act(&[0.0; MAX_ACTION_DIM]);
        shadow.follow(as_student_action(
            ActionKind::Walking,
            LocomotionMode::Walking,
            teacher.last_action(),
        ));
    }
}

#[test]
fn a_zero_command_stops_the_trot_and_the_robot_stands_in_its_posture() {
    let mut teacher = Pipeline::new(ActionKind::Walking);
    let stop = Command::idle(LocomotionMode::Walking);
    for tick in 0..100 {
        let cmd = if tick < 50 { walking_command() } else { stop };
        teacher.observe(&frame(tick), &cmd).unwrap();
        let out = teacher.act(&[0.0; MAX_ACTION_DIM]);
        if tick >= 50 + u32::from(controller::gait::GAIT_RAMP_TICKS) {
            assert_eq!(
                &out.position_target_rad[..],
                &WALKING_POSE_RAD[..NUM_POSITION_JOINTS],
                "tick {tick}: standing"
            );
        }
    }
    assert_eq!(*teacher.gait(), GaitClock::default());
}

#[test]
fn no_gait_in_wheeled_mode() {
    let mut student = Pipeline::new(ActionKind::Student);
    for tick in 0..10 {
        let obs = student
            .observe(&frame(tick), &Command::idle(LocomotionMode::Wheeled))
            .unwrap();
        assert_eq!(
            &obs.as_slice()[STUDENT_OBS_DIM - 4..],
            &[0.0, 0.0, 1.0, 0.0],
            "gait off, wheeled one-hot"
        );
        let mut a = [0.0; MAX_ACTION_DIM];
        a[..NUM_POSITION_JOINTS].copy_from_slice(&WALKING_POSE_RAD[..NUM_POSITION_JOINTS]);
        let out = student.act(&a);
        assert_eq!(
            &out.position_target_rad[..],
            &WALKING_POSE_RAD[..NUM_POSITION_JOINTS],
            "targets as sent, no offsets"
        );
        assert_eq!(*student.gait(), GaitClock::default());
    }
}
