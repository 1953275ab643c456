//! The mode selector: walking or rolling, chosen by the robot from its height scan when the
//! operator leaves the mode to it ([`crate::frame::ModeRequest::Auto`]; `docs/design.md`, "Mode
//! selection").
//!
//! A transparent rule on a few named features of the ground ([`ground`]):
//! - **rolling**, the robot rolls no faster than it can stop from, with the rider's ramp, at
//!   [`STOP_CLEARANCE_M`] short of the first ground ahead that is not rollable (the scan sees
//!   0.8 m ahead, so on open flat ground that is [`max_rolling_speed_m_s`]`(0.8)`, 0.44 m/s;
//!   0.41 m/s behind the [`filter`] of a scan with the reference's +-0.1 m noise).
//!   Ground that is not rollable within the scan for [`CONFIRM_TICKS`] ticks in a row stops the
//!   robot; it then backs up at [`BACK_UP_SPEED_M_S`] until the scan sees no such ground and
//!   [`BACK_UP_EXTRA_M`] more (at most [`MAX_BACK_UP_M`] or [`MAX_BACK_UP_TIME`]), and only then
//!   asks for walking: the
//!   unfolding legs reach ahead and slide, and a transformation 0.5 m from a pit's edge ran the
//!   robot into it;
//! - **walking**, the robot asks for rolling once it has walked [`FLAT_BEFORE_ROLLING_M`] with the
//!   whole scan (under the body and 0.8 m ahead) rollable, and at least [`MIN_DWELL`] after its
//!   last switch: a flat platform on a pyramid of stairs is not worth two transformations, and
//!   the distance is the hysteresis that keeps the robot from flapping between modes;
//! - it never changes its choice during a transformation, nor while the base moves faster than
//!   [`SWITCH_SPEED_LIMIT_M_S`].
//!
//! Deterministic (the same frames give the same choices on every target), allocation-free, and
//! panic-free: a scan that is not finite counts as ground that is not rollable.

pub mod filter;
pub mod ground;

use crate::layout::LocomotionMode;
use crate::ramp::RIDE_LIMITS;
use crate::time::{CONTROL_PERIOD, Duration};
use filter::ScanFilter;
use ground::{GroundFeatures, Scan, ground_features, rollable_ahead_m};

/// How far short of the first ground that is not rollable a rolling robot must come to rest,
/// from its base, m: the walking posture's front feet reach 0.38 m ahead of the base, their
/// balls 0.032 m more, and the unfolding legs must land clear of the edge.
pub const STOP_CLEARANCE_M: f32 = 0.45;

/// Ticks in a row that ground ahead must be seen not rollable before the selector asks for
/// walking (3, 60 ms): one odd frame does not stop the robot.
pub const CONFIRM_TICKS: u16 = 3;

/// How far the robot walks over rollable ground before it asks for rolling, m (4.0): half a course
/// tile. With 2 m, 6 of 30 autonomous course runs rolled stretches of a boxes tile and transformed
/// again a metre on; with 4 m, none (`docs/design.md`, "Mode selection"). Walking at 0.5 m/s is no
/// slower than the selector's rolling (0.44 m/s); it is the ride that rolling smooths.
pub const FLAT_BEFORE_ROLLING_M: f32 = 4.0;

/// The least time between two switches the selector asks for (3 s), rough ground ahead of a
/// rolling robot excepted: a stop for a step is never put off.
pub const MIN_DWELL: Duration = Duration::from_millis(3000);

/// How fast a rolling robot backs away from ground it cannot roll before it transforms, m/s.
pub const BACK_UP_SPEED_M_S: f32 = 0.2;

/// How far it backs up once the scan no longer sees that ground, m (the ground is then at least
/// 0.8 m + this ahead of the base).
pub const BACK_UP_EXTRA_M: f32 = 0.2;

/// The most it backs up in all, m: ground behind that it cannot leave does not keep it backing.
pub const MAX_BACK_UP_M: f32 = 1.5;

/// The longest it backs up, however far it got: 8 s, the time of [`MAX_BACK_UP_M`] at
/// [`BACK_UP_SPEED_M_S`] and a half second of ramp. Wheels held against a box's edge moved one
/// robot back at 0.02 m/s, and it backed up for 68 s.
pub const MAX_BACK_UP_TIME: Duration = Duration::from_millis(8000);

/// A rolling robot slower than this counts as stopped for the back-up, m/s.
const STOPPED_SPEED_M_S: f32 = 0.05;

/// The selector changes its choice only while the base is slower than this, m/s: above the
/// course's walking speed (0.5 m/s) and the selector's own rolling speed, so a robot that was
/// driven faster in a pinned mode first slows down under the selector's speed limit.
pub const SWITCH_SPEED_LIMIT_M_S: f32 = 0.6;

/// The fastest a rolling robot may go with `clear_m` of rollable ground seen ahead of its base,
/// m/s: the speed from which the rider's ramp ([`RIDE_LIMITS`]) stops it [`STOP_CLEARANCE_M`]
/// short of that ground's end, after the selector's confirmation and one tick of latency. The
/// stop of an S-curve from `v` covers `v^2 / (2 a) + v a / (2 j)`; the latency adds `v t`.
pub fn max_rolling_speed_m_s(clear_m: f32) -> f32 {
    max_rolling_speed_after_m_s(clear_m, 0.0)
}

/// [`max_rolling_speed_m_s`] with `lag_ticks` more of latency (the scan filter's,
/// [`filter::lag_ticks`]).
pub fn max_rolling_speed_after_m_s(clear_m: f32, lag_ticks: f32) -> f32 {
    let d = clear_m - STOP_CLEARANCE_M;
    if d.is_nan() || d <= 0.0 {
        return 0.0;
    }
    let (a, j) = (RIDE_LIMITS.linear_accel_m_s2, RIDE_LIMITS.linear_jerk_m_s3);
    let latency_s =
        (f32::from(CONFIRM_TICKS + 2) + lag_ticks.max(0.0)) * CONTROL_PERIOD.as_secs_f32();
    let quadratic = 1.0 / (2.0 * a);
    let linear = a / (2.0 * j) + latency_s;
    (-linear + libm::sqrtf(linear * linear + 4.0 * quadratic * d)) / (2.0 * quadratic)
}

/// Why the selector chose what it did this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SelectReason {
    /// Nothing changed.
    Keep,
    /// Ground ahead of the rolling robot is not rollable: walk.
    RoughAhead,
    /// The walking robot has walked [`FLAT_BEFORE_ROLLING_M`] over rollable ground: roll.
    FlatGround,
    /// A transformation is running: the choice waits.
    Transforming,
    /// The operator pins the mode.
    Pinned,
}

/// What the selector asks of the controller this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeAdvice {
    /// The mode to request from the mode manager.
    pub mode: LocomotionMode,
    /// The planar speed the command is capped to, m/s (infinite: no cap).
    pub speed_limit_m_s: f32,
    /// Back up at this speed instead of following the command, m/s (0: no back-up).
    pub back_up_m_s: f32,
    /// Why.
    pub reason: SelectReason,
}

/// What the selector reads each tick.
#[derive(Clone, Copy, Debug)]
pub struct SelectorInput<'a> {
    /// The frame's height scan.
    pub scan: &'a Scan,
    /// Half-width of the scan's per-ray noise, m: its variance is taken off the roughness, and
    /// above [`filter::FILTERED_NOISE_M`] the scan is low-passed first ([`filter`]).
    pub scan_noise_m: f32,
    /// The mode the mode manager is in.
    pub mode: LocomotionMode,
    /// Whether it is transforming.
    pub transforming: bool,
    /// The base's planar speed, m/s.
    pub planar_speed_m_s: f32,
    /// Whether the operator's command asks for motion (the back-up's time counts only then: a
    /// robot told to stand does not back up, and must not run out of back-up time).
    pub motion_asked: bool,
}

/// Where a rolling robot is in its approach to ground it cannot roll.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Approach {
    /// Rolling under the speed limit.
    Rolling,
    /// Braking to a stop.
    Stopping,
    /// Backing up: `backed_m` in all, `clear_m` of it with the scan clear.
    BackingUp {
        /// Distance backed up, m.
        backed_m: f32,
        /// Distance backed up since the scan saw no ground it cannot roll, m.
        clear_m: f32,
        /// Time spent backing up.
        time: Duration,
    },
}

/// The selector's state between ticks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeSelector {
    choice: LocomotionMode,
    approach: Approach,
    rough_ticks: u16,
    flat_walked_m: f32,
    since_switch: Duration,
    filter: ScanFilter,
}

impl ModeSelector {
    /// A selector that starts by choosing `mode` (the controller's initial mode).
    pub const fn new(mode: LocomotionMode) -> Self {
        Self {
            choice: mode,
            approach: Approach::Rolling,
            rough_ticks: 0,
            flat_walked_m: 0.0,
            since_switch: Duration::ZERO,
            filter: ScanFilter::new(),
        }
    }

    /// The mode it chooses now.
    pub fn choice(&self) -> LocomotionMode {
        self.choice
    }

    /// Where a rolling robot is in its approach to ground it cannot roll.
    pub fn approach(&self) -> Approach {
        self.approach
    }

    /// The distance walked over rollable ground so far, m.
    pub fn flat_walked_m(&self) -> f32 {
        self.flat_walked_m
    }

    /// The operator pins `mode`: the selector follows it, so that a later
    /// [`crate::frame::ModeRequest::Auto`] starts from the mode the robot is in.
    pub fn pin(&mut self, mode: LocomotionMode) -> ModeAdvice {
        if mode != self.choice {
            *self = Self::new(mode);
        }
        // What the filter holds goes stale while the mode is pinned.
        self.filter = ScanFilter::new();
        ModeAdvice {
            mode,
            speed_limit_m_s: f32::INFINITY,
            back_up_m_s: 0.0,
            reason: SelectReason::Pinned,
        }
    }

    /// One tick of the rule (module docs).
    pub fn update(&mut self, input: &SelectorInput<'_>) -> ModeAdvice {
        self.since_switch = self.since_switch + CONTROL_PERIOD;
        let gain = filter::filter_gain(input.scan_noise_m);
        let noise_m = filter::filtered_noise_m(input.scan_noise_m);
        let lag_ticks = filter::lag_ticks(gain);
        // What the scan says, for the mode chosen: how far the rolling robot may roll, whether the
        // walking robot walks on ground it could roll.
        let (clear_m, footprint_rollable) = {
            let scan = self.filter.update(input.scan, gain);
            match self.choice {
                LocomotionMode::Wheeled => (rollable_ahead_m(scan, noise_m), false),
                LocomotionMode::Walking => (0.0, footprint(scan, noise_m).rollable()),
            }
        };
        let speed = if input.planar_speed_m_s.is_finite() {
            input.planar_speed_m_s.abs()
        } else {
            f32::INFINITY
        };
        let settled = !input.transforming && input.mode == self.choice;
        let mut reason = if input.transforming {
            SelectReason::Transforming
        } else {
            SelectReason::Keep
        };
        let mut speed_limit_m_s = f32::INFINITY;
        let mut back_up_m_s = 0.0;
        let tick_s = CONTROL_PERIOD.as_secs_f32();
        match self.choice {
            LocomotionMode::Wheeled => {
                self.flat_walked_m = 0.0;
                let rough_ahead = clear_m < far_edge_m() - 1e-3;
                self.rough_ticks = if rough_ahead {
                    self.rough_ticks.saturating_add(1)
                } else {
                    0
                };
                if settled {
                    match self.approach {
                        Approach::Rolling => {
                            speed_limit_m_s = max_rolling_speed_after_m_s(clear_m, lag_ticks);
                            if self.rough_ticks >= CONFIRM_TICKS {
                                self.approach = Approach::Stopping;
                                speed_limit_m_s = 0.0;
                            }
                        }
                        Approach::Stopping => {
                            speed_limit_m_s = 0.0;
                            if self.rough_ticks == 0 {
                                // What was seen is gone (a transient): roll on.
                                self.approach = Approach::Rolling;
                            } else if speed < STOPPED_SPEED_M_S {
                                self.approach = Approach::BackingUp {
                                    backed_m: 0.0,
                                    clear_m: 0.0,
                                    time: Duration::ZERO,
                                };
                            }
                        }
                        Approach::BackingUp {
                            backed_m,
                            clear_m: clear_backed_m,
                            time,
                        } => {
                            let time = if input.motion_asked {
                                time + CONTROL_PERIOD
                            } else {
                                time
                            };
                            let step_m = speed.min(1.0) * tick_s;
                            let backed_m = backed_m + step_m;
                            let clear_backed_m = if rough_ahead {
                                0.0
                            } else {
                                clear_backed_m + step_m
                            };
                            let done = clear_backed_m >= BACK_UP_EXTRA_M
                                || backed_m >= MAX_BACK_UP_M
                                || time >= MAX_BACK_UP_TIME;
                            if done && speed < SWITCH_SPEED_LIMIT_M_S {
                                self.switch_to(LocomotionMode::Walking);
                                reason = SelectReason::RoughAhead;
                            } else {
                                self.approach = Approach::BackingUp {
                                    backed_m,
                                    clear_m: clear_backed_m,
                                    time,
                                };
                                speed_limit_m_s = 0.0;
                                back_up_m_s = BACK_UP_SPEED_M_S;
                            }
                        }
                    }
                }
            }
            LocomotionMode::Walking => {
                self.rough_ticks = 0;
                if settled {
                    if footprint_rollable {
                        self.flat_walked_m += speed.min(SWITCH_SPEED_LIMIT_M_S) * tick_s;
                    } else {
                        self.flat_walked_m = 0.0;
                    }
                }
                if settled
                    && self.flat_walked_m >= FLAT_BEFORE_ROLLING_M
                    && self.since_switch >= MIN_DWELL
                    && speed < SWITCH_SPEED_LIMIT_M_S
                {
                    self.switch_to(LocomotionMode::Wheeled);
                    reason = SelectReason::FlatGround;
                }
            }
        }
        ModeAdvice {
            mode: self.choice,
            speed_limit_m_s,
            back_up_m_s,
            reason,
        }
    }

    fn switch_to(&mut self, mode: LocomotionMode) {
        let filter = self.filter;
        *self = Self::new(mode);
        self.filter = filter;
    }
}

/// The scan's far edge ahead of the base, m (0.8).
fn far_edge_m() -> f32 {
    crate::layout::HEIGHT_SCAN_ORIGIN_M[0]
        + crate::layout::HEIGHT_SCAN_RESOLUTION_M * (crate::layout::HEIGHT_SCAN_NX - 1) as f32
}

/// The ground under the whole scan: under the body and as far ahead as it sees.
fn footprint(scan: &Scan, noise_m: f32) -> GroundFeatures {
    ground_features(scan, -far_edge_m(), far_edge_m(), noise_m)
}

#[cfg(test)]
mod tests {
    use super::ground::tests::scan_of;
    use super::*;

    fn input(scan: &Scan, mode: LocomotionMode, speed: f32) -> SelectorInput<'_> {
        SelectorInput {
            scan,
            scan_noise_m: 0.0,
            mode,
            transforming: false,
            planar_speed_m_s: speed,
            motion_asked: true,
        }
    }

    #[test]
    fn the_rolling_speed_stops_the_robot_short_of_what_the_scan_sees() {
        let v = max_rolling_speed_m_s(0.8);
        assert!((v - 0.442).abs() < 0.002, "{v}");
        // The stop from v (the S-curve plus the latency) ends STOP_CLEARANCE_M short.
        let (a, j) = (RIDE_LIMITS.linear_accel_m_s2, RIDE_LIMITS.linear_jerk_m_s3);
        let stop = v * v / (2.0 * a) + v * a / (2.0 * j) + v * 5.0 * 0.02;
        assert!((stop - (0.8 - STOP_CLEARANCE_M)).abs() < 1e-4, "{stop}");
        assert_eq!(max_rolling_speed_m_s(STOP_CLEARANCE_M), 0.0);
        assert_eq!(max_rolling_speed_m_s(f32::NAN), 0.0);
        assert!(max_rolling_speed_m_s(0.6) < v);
    }

    #[test]
    fn a_rolling_robot_stops_backs_up_and_then_asks_to_walk() {
        let flat = scan_of(|_, _| 0.0);
        let step = scan_of(|x, _| if x > 0.75 { 0.12 } else { 0.0 });
        let mut s = ModeSelector::new(LocomotionMode::Wheeled);
        let advice = s.update(&input(&flat, LocomotionMode::Wheeled, 0.4));
        assert_eq!(advice.mode, LocomotionMode::Wheeled);
        assert!((advice.speed_limit_m_s - max_rolling_speed_m_s(0.8)).abs() < 1e-6);
        // A single frame with a step does not stop the robot; three in a row do.
        s.update(&input(&step, LocomotionMode::Wheeled, 0.4));
        s.update(&input(&flat, LocomotionMode::Wheeled, 0.4));
        for k in 0..CONFIRM_TICKS {
            let a = s.update(&input(&step, LocomotionMode::Wheeled, 0.4));
            assert_eq!(a.mode, LocomotionMode::Wheeled);
            if k + 1 == CONFIRM_TICKS {
                assert_eq!((s.approach(), a.speed_limit_m_s), (Approach::Stopping, 0.0));
            } else {
                assert!(
                    a.speed_limit_m_s > 0.0 && a.speed_limit_m_s < 0.44,
                    "tick {k}"
                );
            }
        }
        // Braking; once stopped it backs up while the step is in view, and 0.2 m more.
        let a = s.update(&input(&step, LocomotionMode::Wheeled, 0.2));
        assert_eq!((a.speed_limit_m_s, a.back_up_m_s), (0.0, 0.0));
        s.update(&input(&step, LocomotionMode::Wheeled, 0.0));
        for _ in 0..20 {
            let a = s.update(&input(&step, LocomotionMode::Wheeled, BACK_UP_SPEED_M_S));
            assert_eq!(
                (a.mode, a.back_up_m_s),
                (LocomotionMode::Wheeled, BACK_UP_SPEED_M_S)
            );
        }
        let mut asked_after = None;
        for k in 1..=100 {
            let a = s.update(&input(&flat, LocomotionMode::Wheeled, BACK_UP_SPEED_M_S));
            if a.mode == LocomotionMode::Walking {
                assert_eq!((a.reason, a.back_up_m_s), (SelectReason::RoughAhead, 0.0));
                asked_after = Some(k);
                break;
            }
        }
        // 0.2 m at 0.2 m/s: 50 ticks, to the f32 sum's rounding.
        let k = asked_after.expect("asks to walk");
        assert!((49..=51).contains(&k), "{k}");
    }

    #[test]
    fn backing_up_ends_after_its_longest_distance() {
        let step = scan_of(|x, _| if x > 0.35 { 0.12 } else { 0.0 });
        let mut s = ModeSelector::new(LocomotionMode::Wheeled);
        for _ in 0..CONFIRM_TICKS + 1 {
            s.update(&input(&step, LocomotionMode::Wheeled, 0.0));
        }
        assert!(matches!(s.approach(), Approach::BackingUp { .. }));
        // 1.5 m at 0.2 m/s: 375 ticks with the step always in view.
        let n = (0..1000)
            .take_while(|_| {
                s.update(&input(&step, LocomotionMode::Wheeled, BACK_UP_SPEED_M_S))
                    .mode
                    == LocomotionMode::Wheeled
            })
            .count();
        assert!((373..=377).contains(&n), "{n}");
    }

    #[test]
    fn backing_up_ends_after_its_longest_time_when_the_robot_hardly_moves() {
        let step = scan_of(|x, _| if x > 0.35 { 0.12 } else { 0.0 });
        let mut s = ModeSelector::new(LocomotionMode::Wheeled);
        for _ in 0..CONFIRM_TICKS + 1 {
            s.update(&input(&step, LocomotionMode::Wheeled, 0.0));
        }
        // Held against an edge at 0.02 m/s: 8 s, 400 ticks.
        let n = (0..1000)
            .take_while(|_| {
                s.update(&input(&step, LocomotionMode::Wheeled, 0.02)).mode
                    == LocomotionMode::Wheeled
            })
            .count();
        assert_eq!(n, 399);
    }

    #[test]
    fn a_walking_robot_rolls_only_after_four_metres_of_flat_ground() {
        let flat = scan_of(|_, _| 0.0);
        let rough = scan_of(|x, _| if x > 0.3 { 0.08 } else { 0.0 });
        let mut s = ModeSelector::new(LocomotionMode::Walking);
        // 0.5 m/s: 4 m in 400 ticks; a step in the scan starts the count again.
        for _ in 0..350 {
            assert_eq!(
                s.update(&input(&flat, LocomotionMode::Walking, 0.5)).mode,
                LocomotionMode::Walking
            );
        }
        s.update(&input(&rough, LocomotionMode::Walking, 0.5));
        assert_eq!(s.flat_walked_m(), 0.0);
        let mut switched_after = None;
        for k in 1..=500 {
            let a = s.update(&input(&flat, LocomotionMode::Walking, 0.5));
            if a.mode == LocomotionMode::Wheeled {
                assert_eq!(a.reason, SelectReason::FlatGround);
                switched_after = Some(k);
                break;
            }
        }
        // 4 m at 0.01 m a tick, to the f32 sum's rounding.
        let k = switched_after.expect("switches within 5 m");
        assert!((398..=402).contains(&k), "{k}");
    }

    #[test]
    fn no_choice_changes_while_transforming_or_moving_fast() {
        let step = scan_of(|x, _| if x > 0.5 { 0.15 } else { 0.0 });
        let mut s = ModeSelector::new(LocomotionMode::Wheeled);
        for _ in 0..10 {
            let a = s.update(&input(&step, LocomotionMode::Wheeled, 1.0));
            assert_eq!(a.mode, LocomotionMode::Wheeled);
            assert!(a.speed_limit_m_s < 0.3, "{}", a.speed_limit_m_s);
        }
        assert_eq!(s.approach(), Approach::Stopping);
        let mut transforming = input(&step, LocomotionMode::Wheeled, 0.0);
        transforming.transforming = true;
        for _ in 0..10 {
            let a = s.update(&transforming);
            assert_eq!(
                (a.mode, a.reason),
                (LocomotionMode::Wheeled, SelectReason::Transforming)
            );
            assert_eq!((a.speed_limit_m_s, a.back_up_m_s), (f32::INFINITY, 0.0));
        }
        assert_eq!(s.approach(), Approach::Stopping);
        // A walking robot on flat ground walking fast does not ask to roll.
        let flat = scan_of(|_, _| 0.0);
        let mut w = ModeSelector::new(LocomotionMode::Walking);
        for _ in 0..1000 {
            assert_eq!(
                w.update(&input(&flat, LocomotionMode::Walking, 0.9)).mode,
                LocomotionMode::Walking
            );
        }
        assert_eq!(
            w.update(&input(&flat, LocomotionMode::Walking, 0.5)).mode,
            LocomotionMode::Wheeled
        );
    }

    #[test]
    fn pinning_a_mode_restarts_the_selector_in_it() {
        let mut s = ModeSelector::new(LocomotionMode::Wheeled);
        let a = s.pin(LocomotionMode::Walking);
        assert_eq!(
            (a.mode, a.reason),
            (LocomotionMode::Walking, SelectReason::Pinned)
        );
        assert_eq!(s, ModeSelector::new(LocomotionMode::Walking));
    }

    #[test]
    fn a_switch_is_never_asked_for_while_transforming_or_moving_fast() {
        use proptest::prelude::*;
        use proptest::test_runner::{Config, TestRunner};
        let scans = [
            scan_of(|_, _| 0.0),
            scan_of(|x, _| if x > 0.5 { 0.15 } else { 0.0 }),
            scan_of(|x, _| if x > 0.2 { -0.3 } else { 0.0 }),
            scan_of(|x, _| 0.4 * x),
        ];
        // A stretch of ticks alike: which scan, the base's speed, whether transforming, whether
        // motion is asked, how many ticks.
        let stretch = (
            0usize..4,
            prop_oneof![Just(0.0f32), 0.0f32..0.1, 0.1f32..0.6, 0.6f32..1.5],
            proptest::bool::weighted(0.2),
            any::<bool>(),
            1usize..150,
        );
        let mut runner = TestRunner::new(Config {
            cases: 200,
            ..Config::default()
        });
        runner
            .run(
                &(any::<bool>(), proptest::collection::vec(stretch, 1..30)),
                |(start_wheeled, stretches)| {
                    let start = if start_wheeled {
                        LocomotionMode::Wheeled
                    } else {
                        LocomotionMode::Walking
                    };
                    let mut s = ModeSelector::new(start);
                    // The mode manager follows a request only once it is not transforming.
                    let mut mode = start;
                    let ticks = stretches
                        .into_iter()
                        .flat_map(|(k, v, t, m, n)| core::iter::repeat_n((k, v, t, m), n));
                    for (k, speed, transforming, motion_asked) in ticks {
                        let before = s.choice();
                        let a = s.update(&SelectorInput {
                            scan: &scans[k],
                            scan_noise_m: 0.0,
                            mode,
                            transforming,
                            planar_speed_m_s: speed,
                            motion_asked,
                        });
                        if a.mode != before {
                            prop_assert!(!transforming, "asked while transforming");
                            prop_assert!(speed < SWITCH_SPEED_LIMIT_M_S, "asked at {speed} m/s");
                        }
                        if !transforming {
                            mode = a.mode;
                        }
                    }
                    Ok(())
                },
            )
            .unwrap();
    }
}
