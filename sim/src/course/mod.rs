//! The long course driven (REFERENCE 5.6; its geometry is `sim_core::terrain::course`): goal
//! tracking towards the far line, the stops and mode switches at the area thresholds, the time limit
//! and how a run ends, the course's part of a run's summary; its batch over seeds ([`batch`]) and the
//! paper's Table 5 ([`table5`]).

pub mod batch;
pub mod table5;

use controller::frame::{Command, ModeRequest};
use controller::layout::LocomotionMode;
use sim_core::closed_loop::{ClosedLoop, TraceRow};
use sim_core::terrain::{COURSE_AREAS, COURSE_GOAL_Y_M, SubTerrain};

use crate::comfort::course::AreaRide;

/// The course's time limit, s. The reference gives 75 s; a robot that is slow but does not fall must
/// not fail for it (the paper puts no fall above speed): 300 s takes the course's 40 m of walking
/// areas at 0.2 m/s, its 24 m of wheeled areas at 1 m/s and its 8 mode switches at up to 6 s each.
pub const COURSE_TIME_LIMIT_S: f64 = 300.0;

/// A latched safe stop held this long ends a course run (the scenario never sends the reset that
/// would release it, so the robot will not move on), s.
pub const COURSE_STOPPED_AFTER_S: f64 = 5.0;

/// How a course run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CourseEnd {
    /// The base crossed the goal line without a fall: success.
    Goal,
    /// The robot fell.
    Fell,
    /// A safe stop latched and held for [`COURSE_STOPPED_AFTER_S`].
    Stopped,
    /// [`COURSE_TIME_LIMIT_S`] ran out.
    TimeLimit,
}

/// The course's goal-tracking speed, m/s (REFERENCE 5.6, `max_speed`).
pub const COURSE_SPEED_M_S: f32 = 1.0;

/// The speed towards the goal in the course's walking areas that `sim --scenario course` uses by
/// default, m/s: half the reference's. The paper puts "no fall" above speed, and the walking expert
/// falls less on the course's stairs and boxes at half the speed (`docs/design.md`, "The long
/// course").
pub const COURSE_WALKING_SPEED_M_S: f32 = 0.5;

/// How the long course is driven: the speeds towards the goal per mode, and whether the robot
/// switches modes at all (the paper's Table 5 scenarios vary these).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CourseOptions {
    /// Speed towards the goal while walking, m/s.
    pub walking_speed_m_s: f32,
    /// Speed towards the goal while rolling, m/s.
    pub wheeled_speed_m_s: f32,
    /// Start walking and never switch (the robot still stops at each threshold, as the reference's
    /// walking-only run does).
    pub walking_only: bool,
    /// Leave the mode to the robot ([`controller::frame::ModeRequest::Auto`], the controller's
    /// mode selector): no stops at the thresholds, no requested mode, only the goal's direction
    /// and the speed of the mode the robot is in (`docs/design.md`, "Mode selection").
    pub autonomous: bool,
}

impl CourseOptions {
    /// The reference's course: both modes at [`COURSE_SPEED_M_S`], switching at the thresholds.
    pub const REFERENCE: CourseOptions = CourseOptions {
        walking_speed_m_s: COURSE_SPEED_M_S,
        wheeled_speed_m_s: COURSE_SPEED_M_S,
        walking_only: false,
        autonomous: false,
    };

    /// The product's course: walking areas at [`COURSE_WALKING_SPEED_M_S`], wheeled areas at the
    /// reference's [`COURSE_SPEED_M_S`], switching at the thresholds.
    pub const CAREFUL_WALKING: CourseOptions = CourseOptions {
        walking_speed_m_s: COURSE_WALKING_SPEED_M_S,
        ..CourseOptions::REFERENCE
    };
}

/// The course's part of a run's summary.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CourseSummary {
    /// The difficulty of its row of tiles (0-1; every walking area has it).
    pub difficulty: f32,
    /// Progress along +y from the start, m (the goal line is 64 m on).
    pub progress_m: f32,
    /// How the run ended.
    pub end: CourseEnd,
    /// When the base crossed the goal line, s.
    pub goal_time_s: Option<f64>,
    /// For a fall, the sub-terrain of the column where it happened (`None`: past the tiles).
    pub fall_terrain: Option<SubTerrain>,
    /// Per area, the fraction of its ticks spent in the recommended mode (NaN: none there).
    pub mode_agreement: Vec<f32>,
    /// The seat's ride per area, start and stop included ([`crate::comfort::course`]).
    pub ride: Vec<AreaRide>,
    /// Every transformation, in order.
    pub switches: Vec<ModeSwitch>,
}

/// One transformation on the course: where and when it started, how long it took, and how far
/// from the nearest area threshold. Driven autonomously, a switch into walking is the mode
/// selector's answer to ground ahead that is not rollable and one into rolling to flat ground
/// walked (`controller::mode_select`); scripted, both are the thresholds'.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ModeSwitch {
    /// When the transformation started, s.
    pub start_s: f64,
    /// The base's y there (along the course), m.
    pub y_m: f32,
    /// How long it took until the new mode's policy drove, s (`None`: the run ended first).
    pub duration_s: Option<f64>,
    /// The mode it transformed into.
    pub to: LocomotionMode,
    /// Its start's distance past the nearest area threshold, m (negative: before it).
    pub from_threshold_m: f32,
}

/// The transformations of a run's trace: each stretch of ticks in the transforming state.
pub fn mode_switches(rows: &[TraceRow]) -> Vec<ModeSwitch> {
    use controller::mode::ModeState;
    let mut out: Vec<ModeSwitch> = Vec::new();
    let mut open: Option<ModeSwitch> = None;
    for r in rows {
        let transforming = r.status.state == ModeState::Transforming;
        match (&mut open, transforming) {
            (None, true) => {
                let to = match r.status.mode {
                    LocomotionMode::Walking => LocomotionMode::Wheeled,
                    LocomotionMode::Wheeled => LocomotionMode::Walking,
                };
                let y_m = r.base_m[1];
                open = Some(ModeSwitch {
                    start_s: r.t_s,
                    y_m,
                    duration_s: None,
                    to,
                    from_threshold_m: from_nearest_threshold_m(y_m),
                });
            }
            (Some(s), false) => {
                s.duration_s = Some(r.t_s - s.start_s);
                out.push(*s);
                open = None;
            }
            _ => {}
        }
    }
    out.extend(open);
    out
}

/// `y_m`'s distance past the nearest area threshold of [`COURSE_AREAS`], m.
fn from_nearest_threshold_m(y_m: f32) -> f32 {
    COURSE_AREAS
        .iter()
        .map(|a| a.y_start_m)
        .filter(|y| y.is_finite())
        .map(|y| y_m - y)
        .fold(
            f32::INFINITY,
            |best, d| if d.abs() < best.abs() { d } else { best },
        )
}

/// How many area thresholds lie between `from_y_m` and `to_y_m` along the course.
pub fn thresholds_between(from_y_m: f32, to_y_m: f32) -> usize {
    let (lo, hi) = (from_y_m.min(to_y_m), from_y_m.max(to_y_m));
    COURSE_AREAS
        .iter()
        .filter(|a| a.y_start_m > lo && a.y_start_m <= hi)
        .count()
}

impl CourseSummary {
    /// Whether it succeeded: crossed the goal line without a fall.
    pub fn success(&self) -> bool {
        self.end == CourseEnd::Goal
    }
}

/// The course's mode-switch schedule (REFERENCE 5.6): when the robot is within 1 m of the next
/// threshold it stops; after 2 s the requested mode toggles; it goes on once the controller reports
/// the new mode and is no longer transforming, and at least 2 more s have passed (the reference
/// teleports; here the mode manager's transformation takes its time). A controller that cannot
/// switch (a single-mode teacher) goes on after [`CourseSwitcher::GIVE_UP_S`].
///
/// One departure from the reference: the robot stops [`CourseSwitcher::WALKING_LEAD_M`] earlier
/// before a walking area. The reference's thresholds into walking areas lie on the rough tiles'
/// edges, and its transformation is an instant reset on the spot; here the stop takes about 0.5 m
/// (the command ramp) and the unfolding legs reach ahead of the base, so stopping at the threshold
/// put the front feet on the first boxes and the stance check aborted the transformation
/// (`docs/design.md`, "The long course").
#[derive(Clone, Copy, Debug)]
pub(crate) struct CourseSwitcher {
    next: usize,
    stopped_at_s: Option<f64>,
    mode: LocomotionMode,
    /// Every area is walked ([`CourseOptions::walking_only`]).
    walking_only: bool,
}

impl CourseSwitcher {
    const PAUSE_S: f64 = 2.0;
    const TOLERANCE_M: f32 = 1.0;
    /// Longest wait at a threshold, s.
    const GIVE_UP_S: f64 = 12.0;
    /// How much earlier the robot stops before a walking area than the reference's threshold, m.
    const WALKING_LEAD_M: f32 = 1.0;

    /// A switcher at the course's start, in `mode`.
    pub(crate) fn new(mode: LocomotionMode, walking_only: bool) -> Self {
        Self {
            next: 0,
            stopped_at_s: None,
            mode,
            walking_only,
        }
    }

    /// The mode driven in area `area` of [`COURSE_AREAS`].
    fn area_mode(&self, area: usize) -> LocomotionMode {
        if self.walking_only {
            LocomotionMode::Walking
        } else {
            COURSE_AREAS[area].mode
        }
    }

    /// Where the robot stops for switch `next`: the threshold, [`Self::WALKING_LEAD_M`] short of
    /// it before a transformation into walking; `None` after the last.
    fn stop_line_m(&self, next: usize) -> Option<f32> {
        let area = COURSE_AREAS.get(next + 1)?;
        let transforms_to_walking = self.area_mode(next + 1) == LocomotionMode::Walking
            && self.area_mode(next) != LocomotionMode::Walking;
        Some(if transforms_to_walking {
            area.y_start_m - Self::WALKING_LEAD_M
        } else {
            area.y_start_m
        })
    }

    pub(crate) fn update(
        &mut self,
        t: f64,
        y: f32,
        status: Option<controller::status::Status>,
    ) -> (bool, LocomotionMode) {
        match self.stopped_at_s {
            None => {
                if let Some(line) = self.stop_line_m(self.next)
                    && (y - line).abs() <= Self::TOLERANCE_M
                {
                    self.stopped_at_s = Some(t);
                }
            }
            Some(t0) => {
                let next_mode = self.area_mode(self.next + 1);
                if t - t0 >= Self::PAUSE_S && self.mode != next_mode {
                    self.mode = next_mode;
                }
                let switched = status.is_some_and(|st| {
                    st.mode == self.mode && st.state != controller::mode::ModeState::Transforming
                });
                if (t - t0 >= 2.0 * Self::PAUSE_S && switched) || t - t0 >= Self::GIVE_UP_S {
                    self.stopped_at_s = None;
                    self.next += 1;
                }
            }
        }
        (self.stopped_at_s.is_some(), self.mode)
    }
}

fn wrap(a: f32) -> f32 {
    (a + core::f32::consts::PI).rem_euclid(2.0 * core::f32::consts::PI) - core::f32::consts::PI
}

/// The course's command this tick (REFERENCE 5.6): goal tracking at the mode's speed of `options`
/// towards the goal line (at `course_row_x`) in the body frame, yaw rate 1.5 x heading error clipped
/// to 2 rad/s, and the switcher's stop and mode.
pub(crate) fn goal_command(
    options: &CourseOptions,
    course_row_x: Option<f32>,
    switcher: &mut CourseSwitcher,
    cl: &ClosedLoop<'_>,
) -> Command {
    let pose = cl.world.base_pose();
    let p = pose.translation;
    let goal = [course_row_x.unwrap_or(0.0), COURSE_GOAL_Y_M];
    let (dx, dy) = (goal[0] - p.x, goal[1] - p.y);
    let yaw = sim_core::closed_loop::rpy(pose.rotation)[2];
    let dir_body = wrap(dy.atan2(dx) - yaw);
    let t = cl.world.time_s();
    let status = cl.last_output.map(|o| o.status);
    let (stop, mode, request) = if options.autonomous {
        // A transformation is into the other mode: its speed from the hand-over on, and the
        // lower of the two meanwhile (the new policy is blended in under this command).
        let mode = status.map_or(switcher.mode, |s| {
            if s.state == controller::mode::ModeState::Transforming {
                LocomotionMode::Walking
            } else {
                s.mode
            }
        });
        (false, mode, ModeRequest::Auto)
    } else {
        let (stop, mode) = switcher.update(t, p.y, status);
        (stop, mode, mode.into())
    };
    let speed_m_s = match mode {
        LocomotionMode::Walking => options.walking_speed_m_s,
        LocomotionMode::Wheeled => options.wheeled_speed_m_s,
    };
    Command {
        vx_m_s: speed_m_s * dir_body.cos(),
        vy_m_s: speed_m_s * dir_body.sin(),
        yaw_rate_rad_s: (1.5 * dir_body).clamp(-2.0, 2.0),
        requested_mode: request,
        stop,
        reset: false,
    }
}

/// The index into [`COURSE_AREAS`] of the area a base at `y_m` (along the course) is in.
pub fn area_at(y_m: f32) -> usize {
    COURSE_AREAS
        .iter()
        .rposition(|a| y_m >= a.y_start_m)
        .unwrap_or(0)
}

/// Per course area, the fraction of the ticks spent there in the area's recommended mode (NaN
/// where the run never was).
pub(crate) fn mode_agreement(rows: &[TraceRow]) -> Vec<f32> {
    let mut per_area = vec![(0u32, 0u32); COURSE_AREAS.len()];
    for r in rows {
        let area = area_at(r.base_m[1]);
        per_area[area].1 += 1;
        if r.status.mode == COURSE_AREAS[area].mode {
            per_area[area].0 += 1;
        }
    }
    per_area
        .iter()
        .map(|&(a, n)| {
            if n == 0 {
                f32::NAN
            } else {
                a as f32 / n as f32
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller::mode::ModeState;
    use controller::status::Status;

    fn status(mode: LocomotionMode, state: ModeState) -> Option<Status> {
        Some(Status {
            state,
            ..Status::running(mode)
        })
    }

    #[test]
    fn course_switcher_stops_toggles_and_waits_for_the_mode_manager() {
        let mut s = CourseSwitcher::new(COURSE_AREAS[0].mode, false);
        let first = s.stop_line_m(0).unwrap();
        let before = status(COURSE_AREAS[0].mode, ModeState::of(COURSE_AREAS[0].mode));
        // Far from the threshold: go.
        assert_eq!(
            s.update(0.0, first - 5.0, before),
            (false, COURSE_AREAS[0].mode)
        );
        // Within 1 m: stop, still in the old mode for 2 s.
        assert_eq!(
            s.update(1.0, first - 0.5, before),
            (true, COURSE_AREAS[0].mode)
        );
        assert_eq!(
            s.update(2.9, first - 0.5, before),
            (true, COURSE_AREAS[0].mode)
        );
        // After 2 s the request toggles; while the controller transforms, the robot waits.
        let new = COURSE_AREAS[1].mode;
        assert_eq!(s.update(3.0, first - 0.5, before), (true, new));
        assert_eq!(
            s.update(
                6.0,
                first - 0.5,
                status(COURSE_AREAS[0].mode, ModeState::Transforming)
            ),
            (true, new)
        );
        // Done transforming: go on.
        assert_eq!(
            s.update(6.5, first - 0.5, status(new, ModeState::of(new))),
            (false, new)
        );
        assert_eq!(s.next, 1);
    }

    #[test]
    fn course_switcher_stops_short_of_walking_areas_only() {
        assert_eq!(COURSE_AREAS[1].mode, LocomotionMode::Walking);
        assert_eq!(COURSE_AREAS[2].mode, LocomotionMode::Wheeled);
        let walking = COURSE_AREAS[1].y_start_m;
        let wheeled = COURSE_AREAS[2].y_start_m;
        let mut s = CourseSwitcher::new(LocomotionMode::Wheeled, false);
        let before = status(
            LocomotionMode::Wheeled,
            ModeState::of(LocomotionMode::Wheeled),
        );
        // 1.9 m short of the walking area: already stopped (the reference would go on to 1 m).
        assert!(s.update(0.0, walking - 1.9, before).0);
        assert_eq!(
            s.stop_line_m(0),
            Some(walking - CourseSwitcher::WALKING_LEAD_M)
        );
        // Before a wheeled area the stop line is the reference's threshold.
        assert_eq!(s.stop_line_m(1), Some(wheeled));
        assert_eq!(s.stop_line_m(COURSE_AREAS.len() - 1), None);
        // Walking everywhere: no transformation, so the reference's thresholds, and no toggle.
        let mut w = CourseSwitcher::new(LocomotionMode::Walking, true);
        assert_eq!(w.stop_line_m(0), Some(walking));
        let walking_status = status(
            LocomotionMode::Walking,
            ModeState::of(LocomotionMode::Walking),
        );
        assert!(w.update(0.0, walking - 0.5, walking_status).0);
        assert_eq!(
            w.update(3.0, walking - 0.5, walking_status),
            (true, LocomotionMode::Walking)
        );
        assert_eq!(
            w.update(4.0, walking - 0.5, walking_status),
            (false, LocomotionMode::Walking)
        );
        assert_eq!(w.next, 1);
    }

    #[test]
    fn course_switcher_gives_up_on_a_controller_that_cannot_switch() {
        let mut s = CourseSwitcher::new(COURSE_AREAS[0].mode, false);
        let first = s.stop_line_m(0).unwrap();
        let stuck = status(COURSE_AREAS[0].mode, ModeState::of(COURSE_AREAS[0].mode));
        s.update(0.0, first, stuck);
        assert!(s.update(11.9, first, stuck).0, "still waiting");
        assert!(!s.update(12.0, first, stuck).0, "gave up");
    }
}
