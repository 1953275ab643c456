//! The stuck-joint check: a joint that does not move while its target does is jammed or seized,
//! however close to the target it happens to sit. The tracking check ([`super::checks`]) cannot see it:
//! a leg joint jammed mid-stride stays within 0.5 rad of its targets (`docs/design.md`, "Fault
//! injection"), and a locked wheel has no position target at all.
//!
//! The check looks at fixed windows of [`STUCK_WINDOW`], one after the other (no ring buffer: four
//! numbers per joint): a position joint is stuck when its target travelled at least
//! [`STUCK_TARGET_TRAVEL_RAD`] within the window while its measured position travelled at most
//! [`STUCK_POSITION_TRAVEL_RAD`]; a wheel is stuck when its speed target stayed above
//! [`STUCK_WHEEL_TARGET_RAD_S`] for the whole window while it never turned faster than
//! [`STUCK_WHEEL_SPEED_RAD_S`]. A position joint is found stuck by one window whose target swept a
//! whole stride ([`STUCK_STRIDE_TRAVEL_RAD`]), or by two windows in a row that asked less; a wheel by
//! one window; a joint found stuck stays reported until [`StuckJointCheck::clear`] (a reset): a jam
//! does not heal by itself. As the policy settles into a stand, a loaded calf pressing its foot into
//! the ground can be asked for a little over 0.3 rad within a window and not move (once in 1,000 runs
//! of the long course, `docs/design.md`, "Fault injection"); a joint jammed mid-stride is asked for a
//! whole stride, but not in every window once the policy limps on it, so two windows in a row would
//! miss some jams. Detection takes one to two windows, or two to three short of a stride.
//!
//! Not seen, by design: a joint jammed where it is asked to stay (a leg joint while rolling or
//! standing still, whose target does not move) - it is harmless until the joint is asked to move, and
//! then this check (or a transformation's abort) reports it.

use crate::frame::ValidFrame;
use crate::layout::{NUM_JOINTS, NUM_POSITION_JOINTS};
use crate::time::{Duration, Instant};

/// Length of one window, s (0.5 s): longer than a trot's cycle (0.36 s), so that a walking leg's
/// thigh and calf targets sweep their whole stride (0.3-0.6 rad) within every window.
pub const STUCK_WINDOW: Duration = Duration::from_millis(500);
/// A position target's travel (max - min within a window) above which its joint must move, rad:
/// below a walking thigh's or calf's sweep over a stride (0.33-0.56 rad for the shipped student on
/// the course), above its hips' (about 0.2 rad, which they follow by only 0.05-0.07 rad with the
/// feet on the ground: at 0.2 rad and 0.05 rad every course run stopped within 3 m).
pub const STUCK_TARGET_TRAVEL_RAD: f32 = 0.3;
/// A position target's travel within a window at or above which one window is enough, rad: a whole
/// stride of a walking calf or rear thigh (0.4-0.56 rad). A settling stand's loaded calf that did not
/// follow was asked for 0.303 rad (course seed 538); a window asking less than this needs the next
/// window's judgement too.
pub const STUCK_STRIDE_TRAVEL_RAD: f32 = 0.4;
/// A position joint whose measured travel within the window stays at or under this has not moved,
/// rad: the encoder noise (the reference's +-0.01 rad) plus a jammed joint's give under its drive
/// (`sim`'s jam: 10^4 N m/rad against up to 150 N m of PD effort, 0.015 rad).
pub const STUCK_POSITION_TRAVEL_RAD: f32 = 0.035;
/// A wheel asked to turn at least this fast for a whole window must turn, rad/s (3 rad/s: 0.3 m/s
/// of rolling on the 0.1 m wheels).
pub const STUCK_WHEEL_TARGET_RAD_S: f32 = 3.0;
/// A wheel that never turned faster than this within such a window is locked, rad/s.
pub const STUCK_WHEEL_SPEED_RAD_S: f32 = 0.5;

/// The least and the greatest of a value within the current window.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Span {
    min: f32,
    max: f32,
}

impl Span {
    const fn at(value: f32) -> Self {
        Self {
            min: value,
            max: value,
        }
    }

    fn extend(&mut self, value: f32) {
        self.min = self.min.min(value);
        self.max = self.max.max(value);
    }

    fn width(&self) -> f32 {
        self.max - self.min
    }
}

/// What one joint did within the current window, in the quantity it follows: a position joint's
/// position (rad), a wheel's speed magnitude (rad/s, either way round).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Followed {
    target: Span,
    measured: Span,
}

impl Followed {
    const fn at(target: f32, measured: f32) -> Self {
        Self {
            target: Span::at(target),
            measured: Span::at(measured),
        }
    }

    /// Joint `j`'s sample: its position against its target, or a wheel's speed magnitude against
    /// its target's.
    const fn sample(j: usize, target: f32, position_rad: f32, speed_rad_s: f32) -> Self {
        if j < NUM_POSITION_JOINTS {
            Self::at(target, position_rad)
        } else {
            Self::at(target.abs(), speed_rad_s.abs())
        }
    }

    fn extend(&mut self, other: Followed) {
        self.target.extend(other.target.min);
        self.target.extend(other.target.max);
        self.measured.extend(other.measured.min);
        self.measured.extend(other.measured.max);
    }

    /// A position joint whose target swept a whole stride.
    fn whole_stride(&self) -> bool {
        self.target.width() >= STUCK_STRIDE_TRAVEL_RAD
    }

    /// A position joint: its target swept, it did not.
    fn position_stuck(&self) -> bool {
        self.target.width() >= STUCK_TARGET_TRAVEL_RAD
            && self.measured.width() <= STUCK_POSITION_TRAVEL_RAD
    }

    /// A wheel: asked to turn throughout, it never did.
    fn wheel_stuck(&self) -> bool {
        self.target.min >= STUCK_WHEEL_TARGET_RAD_S && self.measured.max <= STUCK_WHEEL_SPEED_RAD_S
    }
}

/// The stuck-joint check's state: the current window, the joints the last window judged stuck, and
/// the joints found stuck.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StuckJointCheck {
    started: Option<Instant>,
    followed: [Followed; NUM_JOINTS],
    suspect: [bool; NUM_JOINTS],
    stuck: [bool; NUM_JOINTS],
}

impl Default for StuckJointCheck {
    fn default() -> Self {
        Self::new()
    }
}

impl StuckJointCheck {
    /// No window running, no joint found stuck.
    pub const fn new() -> Self {
        Self {
            started: None,
            followed: [Followed::at(0.0, 0.0); NUM_JOINTS],
            suspect: [false; NUM_JOINTS],
            stuck: [false; NUM_JOINTS],
        }
    }

    /// Adds the tick at `now`: the frame's joint positions and wheel speeds against the targets
    /// (position joints rad, wheels rad/s) that the joints are following. Returns whether any joint
    /// has been found stuck since the last [`Self::clear`].
    pub fn update(
        &mut self,
        now: Instant,
        frame: &ValidFrame<'_>,
        targets: &[f32; NUM_JOINTS],
    ) -> bool {
        let f = frame.frame();
        let samples = f
            .joint_position_rad
            .iter()
            .zip(&f.joint_velocity_rad_s)
            .zip(targets)
            .enumerate()
            .map(|(j, ((&q, &qd), &t))| Followed::sample(j, t, q, qd));
        match self.started {
            None => {
                for (followed, sample) in self.followed.iter_mut().zip(samples) {
                    *followed = sample;
                }
                self.started = Some(now);
            }
            Some(started) => {
                for (followed, sample) in self.followed.iter_mut().zip(samples) {
                    followed.extend(sample);
                }
                let elapsed = now.checked_since(started);
                if elapsed.is_some_and(|d| d.total_micros() >= STUCK_WINDOW.total_micros()) {
                    for (j, ((stuck, suspect), followed)) in self
                        .stuck
                        .iter_mut()
                        .zip(&mut self.suspect)
                        .zip(&self.followed)
                        .enumerate()
                    {
                        // A position joint asked for a whole stride at once, asked for less twice
                        // in a row; a wheel asked to turn throughout a window that never did is
                        // locked at once.
                        let (judged, confirmed) = if j < NUM_POSITION_JOINTS {
                            let judged = followed.position_stuck();
                            (judged, judged && (*suspect || followed.whole_stride()))
                        } else {
                            let judged = followed.wheel_stuck();
                            (judged, judged)
                        };
                        *stuck |= confirmed;
                        *suspect = judged;
                    }
                    self.started = None;
                } else if elapsed.is_none() {
                    // Time went backwards: start over.
                    self.interrupt();
                }
            }
        }
        self.any_stuck()
    }

    /// Ends the current window without judging it, and forgets the last window's judgement (the
    /// joints stopped following these targets: a stop, a damped robot, a missing frame).
    pub fn interrupt(&mut self) {
        self.started = None;
        self.suspect = [false; NUM_JOINTS];
    }

    /// Whether any joint has been found stuck.
    pub fn any_stuck(&self) -> bool {
        self.stuck.iter().any(|&s| s)
    }

    /// The joints found stuck (index as in [`crate::layout::JOINTS`]).
    pub fn stuck(&self) -> [bool; NUM_JOINTS] {
        self.stuck
    }

    /// Forgets the window and every finding (a reset).
    pub fn clear(&mut self) {
        *self = Self::new();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{FrameLimits, SensorFrame};
    use crate::layout::WALKING_POSE_RAD;

    const THIGH: usize = 4;
    const WHEEL: usize = 17;

    /// Runs `ticks` ticks of 20 ms: the targets sweep thigh `THIGH` by +-0.25 rad at 2.8 Hz (a
    /// whole stride) and ask every wheel for `wheel_target_rad_s`; `measure` gives each tick's
    /// measured (positions, wheel speeds) from the targets and the tick. Returns the first tick a
    /// joint was found stuck.
    fn run(
        ticks: u32,
        wheel_target_rad_s: f32,
        measure: impl Fn(&[f32; NUM_JOINTS], u32) -> ([f32; NUM_JOINTS], [f32; NUM_JOINTS]),
    ) -> (Option<u32>, StuckJointCheck) {
        run_sweeping(ticks, 0.25, wheel_target_rad_s, measure)
    }

    /// [`run`] with the thigh's target sweeping by `+-amplitude_rad`.
    fn run_sweeping(
        ticks: u32,
        amplitude_rad: f32,
        wheel_target_rad_s: f32,
        measure: impl Fn(&[f32; NUM_JOINTS], u32) -> ([f32; NUM_JOINTS], [f32; NUM_JOINTS]),
    ) -> (Option<u32>, StuckJointCheck) {
        let mut check = StuckJointCheck::new();
        let mut found = None;
        for k in 0..ticks {
            let mut targets = WALKING_POSE_RAD;
            targets[THIGH] +=
                amplitude_rad * libm::sinf(k as f32 * 0.02 * 2.8 * core::f32::consts::TAU);
            for t in &mut targets[NUM_POSITION_JOINTS..] {
                *t = wheel_target_rad_s;
            }
            let (q, qd) = measure(&targets, k);
            let now = Instant::from_micros(u64::from(k) * 20_000);
            let mut frame = SensorFrame::resting(k, now, q);
            frame.joint_velocity_rad_s = qd;
            let valid = ValidFrame::new(&frame, None, &FrameLimits::DEFAULT).unwrap();
            if check.update(now, &valid, &targets) && found.is_none() {
                found = Some(k);
            }
        }
        (found, check)
    }

    /// A deterministic +-0.01 rad noise.
    fn noise(k: u32, j: usize) -> f32 {
        0.01 * libm::sinf(k as f32 * 1.7 + j as f32 * 0.9)
    }

    fn following(targets: &[f32; NUM_JOINTS], k: u32) -> ([f32; NUM_JOINTS], [f32; NUM_JOINTS]) {
        let mut q = *targets;
        let mut qd = [0.0; NUM_JOINTS];
        for (j, (q, qd)) in q.iter_mut().zip(&mut qd).enumerate() {
            if j < NUM_POSITION_JOINTS {
                *q += noise(k, j);
            } else {
                *q = 0.0;
                *qd = targets[j] + noise(k, j);
            }
        }
        (q, qd)
    }

    #[test]
    fn joints_that_follow_are_never_stuck() {
        let (found, _) = run(500, 10.0, following);
        assert_eq!(found, None);
        let (found, _) = run(500, 0.0, following);
        assert_eq!(found, None);
    }

    #[test]
    fn a_jammed_thigh_asked_for_a_stride_is_found_by_its_first_whole_window_and_stays_found() {
        let (found, check) = run(200, 0.0, jammed_from_60);
        // The window of ticks 52-77 saw it move; the next (78-103) judges it.
        assert_eq!(found, Some(103));
        let stuck = check.stuck();
        assert!(stuck[THIGH]);
        assert_eq!(stuck.iter().filter(|&&s| s).count(), 1);
    }

    #[test]
    fn a_joint_jammed_where_its_target_stays_is_not_reported() {
        // The wheels' position is not a target; a hip with a fixed target jammed at it is fine.
        let (found, _) = run(200, 0.0, |t, k| {
            let (mut q, qd) = following(t, k);
            q[0] = WALKING_POSE_RAD[0];
            (q, qd)
        });
        assert_eq!(found, None);
    }

    #[test]
    fn a_locked_wheel_is_found_and_a_wheel_asked_to_stand_is_not() {
        let locked = |t: &[f32; NUM_JOINTS], k: u32| {
            let (q, mut qd) = following(t, k);
            if k >= 30 {
                qd[WHEEL] = noise(k, WHEEL);
            }
            (q, qd)
        };
        let (found, check) = run(200, 10.0, locked);
        let found = found.expect("found");
        assert!((30..=30 + 2 * 26).contains(&found), "tick {found}");
        assert!(check.stuck()[WHEEL]);
        let (found, _) = run(200, 0.0, locked);
        assert_eq!(found, None);
    }

    /// A thigh that stays put from tick 60 while its target sweeps `+-amplitude_rad`.
    fn jammed_from_60(t: &[f32; NUM_JOINTS], k: u32) -> ([f32; NUM_JOINTS], [f32; NUM_JOINTS]) {
        let (mut q, qd) = following(t, k);
        if k >= 60 {
            q[THIGH] = WALKING_POSE_RAD[THIGH] + 0.1 + 0.015 * libm::sinf(k as f32);
        }
        (q, qd)
    }

    #[test]
    fn one_window_short_of_a_stride_in_which_a_joint_did_not_follow_is_not_a_jam() {
        // A loaded calf asked for a little more than the travel limit as the robot settles into a
        // stand (course seed 538: 0.303 rad): its target sweeps +-0.16 rad while it stays for one
        // whole window (the second: ticks 26-51), then it follows again.
        let (found, _) = run_sweeping(300, 0.16, 0.0, |t, k| {
            let (mut q, qd) = following(t, k);
            if (26..52).contains(&k) {
                q[THIGH] = WALKING_POSE_RAD[THIGH];
            }
            (q, qd)
        });
        assert_eq!(found, None);
        // The same asked for a whole stride is a jam at once.
        let (found, _) = run(300, 0.0, |t, k| {
            let (mut q, qd) = following(t, k);
            if (26..52).contains(&k) {
                q[THIGH] = WALKING_POSE_RAD[THIGH];
            }
            (q, qd)
        });
        assert_eq!(found, Some(51));
    }

    #[test]
    fn a_jam_asked_for_less_than_a_stride_is_found_by_two_windows_in_a_row() {
        let (found, check) = run_sweeping(300, 0.16, 0.0, jammed_from_60);
        let found = found.expect("found");
        // The window of ticks 78-103 judges it, the next (104-129) confirms it.
        assert_eq!(found, 129);
        assert!(check.stuck()[THIGH]);
    }

    #[test]
    fn a_clear_forgets_and_an_interrupted_window_is_not_judged() {
        let mut check = StuckJointCheck::new();
        let targets = WALKING_POSE_RAD;
        let frame = SensorFrame::resting(0, Instant::ZERO, WALKING_POSE_RAD);
        let valid = ValidFrame::new(&frame, None, &FrameLimits::DEFAULT).unwrap();
        check.stuck[THIGH] = true;
        assert!(check.update(Instant::ZERO, &valid, &targets));
        check.clear();
        assert!(!check.any_stuck());
        check.update(Instant::ZERO, &valid, &targets);
        check.suspect[THIGH] = true;
        check.interrupt();
        assert_eq!(check.started, None);
        assert_eq!(check.suspect, [false; NUM_JOINTS]);
    }
}
