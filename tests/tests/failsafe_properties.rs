//! Properties of the fail-safe and the mode manager over arbitrary input sequences: a latched stop
//! never ends without a reset, the mode never changes while the robot moves, and the outputs stay
//! finite and inside the limits whatever arrives (or does not).

use controller::failsafe::Action;
use controller::frame::{Command, SensorFrame};
use controller::mode::{ModeState, SETTLE_START_SPEED_M_S, STILL_SPEED_M_S};
use controller::time::{CONTROL_PERIOD, Instant};
use proptest::prelude::*;
use tqw_tests::strategies::{command, sensor_frame};
use tqw_tests::{LoadedPolicy, assert_output_within_limits};

fn student() -> LoadedPolicy {
    LoadedPolicy::untrained_student()
}

/// Tick `k`'s time on a regular clock.
fn at(k: usize) -> Instant {
    Instant::from_micros((k as u64 + 1) * CONTROL_PERIOD.total_micros())
}

/// A frame of the strategy restamped as the `k`-th of a regular stream, sometimes set upright on
/// loaded contacts (so that not every tick is a tilt fault).
fn stream_frame(mut f: SensorFrame, k: usize, upright: bool) -> SensorFrame {
    f.seq = k as u32;
    f.time = at(k);
    if upright {
        f.imu.projected_gravity = [0.0, 0.0, -1.0];
        f.imu.angular_velocity_rad_s = [0.0; 3];
        f.foot_contact_force_n = [262.0; 4];
        f.wheel_contact_force_n = [262.0; 4];
    }
    f
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Once the action is SafeStop or Damp, it stays at least SafeStop for as long as no reset is
    /// asked, whatever the frames, commands and gaps.
    #[test]
    fn a_latched_stop_never_ends_without_a_reset(
        ticks in proptest::collection::vec(
            (sensor_frame(30), command(30), prop::bool::weighted(0.9), prop::bool::weighted(0.6)),
            2..60,
        ),
    ) {
        let loaded = student();
        let mut c = loaded.controller();
        let mut latched = false;
        for (k, (f, cmd, delivered, upright)) in ticks.into_iter().enumerate() {
            let f = stream_frame(f, k, upright);
            let cmd = Command { reset: cmd.reset && !latched, ..cmd };
            let out = c.step(at(k), delivered.then_some(&f), &cmd);
            if latched {
                prop_assert!(out.status.action >= Action::SafeStop, "released at tick {} without a reset", k);
                prop_assert_eq!(out.status.state, ModeState::SafeStop);
            }
            latched |= out.status.action >= Action::SafeStop;
        }
    }

    /// A robot moving faster than the still threshold never changes mode (the one-hot), and one
    /// faster than the settle threshold never starts transforming, whatever mode is requested (a
    /// transformation started in a slow tick may go on, or wait paused through a Hold, in a fast one).
    #[test]
    fn the_mode_never_changes_while_moving(
        ticks in proptest::collection::vec(
            (sensor_frame(50), command(50), prop::bool::weighted(0.8), STILL_SPEED_M_S..2.0, 0.0f32..6.3),
            1..200,
        ),
    ) {
        let loaded = student();
        let mut c = loaded.controller();
        let mut first = None;
        let mut was_transforming = false;
        for (k, (f, cmd, upright, speed, heading)) in ticks.into_iter().enumerate() {
            let mut f = stream_frame(f, k, upright);
            f.base_linear_velocity_m_s = [speed * heading.cos(), speed * heading.sin(), 0.0];
            let out = c.step(at(k), Some(&f), &cmd);
            let transforming = out.status.state == ModeState::Transforming;
            if speed >= SETTLE_START_SPEED_M_S {
                prop_assert!(!transforming || was_transforming, "started at {} m/s", speed);
            }
            was_transforming = transforming;
            let mode = *first.get_or_insert(out.status.mode);
            prop_assert_eq!(out.status.mode, mode);
        }
    }

    /// Frames that come, go, repeat or carry garbage, and a clock that jumps or stands still: the
    /// output is always finite, inside the joint and wheel limits, with non-negative gains.
    #[test]
    fn outputs_stay_finite_and_inside_limits(
        ticks in proptest::collection::vec(
            (sensor_frame(10), command(10), prop::bool::weighted(0.8), 0u64..100_000),
            1..60,
        ),
    ) {
        let loaded = student();
        let mut c = loaded.controller();
        let mut now = 0u64;
        for (f, cmd, delivered, dt) in ticks {
            now += dt;
            let out = c.step(Instant::from_micros(now), delivered.then_some(&f), &cmd);
            assert_output_within_limits(&out);
        }
    }
}
