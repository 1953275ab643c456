//! The gait clock: a deterministic gait phase that the walking policies observe and that the
//! simulator's walking expert steps by (`docs/design.md`, "Gait clock").
//!
//! Two gaits ([`Gait`]). A trot puts each diagonal pair of feet down for [`STANCE_TICKS`] of a
//! [`PERIOD_TICKS`] cycle, the pairs half a cycle apart, so both pairs stand together for two ticks
//! twice a cycle. A walk, for stairs, lifts one foot at a time (hind left, fore left, hind right, fore
//! right), so three feet are always down; the clock switches gait only at a moment when all four
//! feet stand in both gaits ([`GaitClock::switch_to`]). The clock
//! counts whole control ticks, so it has no rounding drift and gives the same bits on every target:
//! it runs while the command moves the robot, and when the command stops it runs on to the next
//! moment at which all four feet stand, and stops there. A policy observes it as
//! [`GaitClock::observation`]; a walking expert that plans its steps by the same clock labels the
//! gait the policy is walking, whoever drives (DAgger needs that).
//!
//! The clock knows nothing of the robot's state: it follows the command and time alone.

use crate::layout::NUM_LEGS;

/// Control ticks in one trot cycle: 18, 0.36 s at the 50 Hz policy rate, the cycle at which the
/// walking expert fell least without climbing stairs worse (`docs/design.md`, "The walking expert's
/// parameters").
pub const PERIOD_TICKS: u8 = 18;

/// Ticks of a trot cycle each foot is on the ground: 11 of 18, a duty factor of 0.61 (unitree_guide's
/// trot stands 0.5; 0.6 gives the expert's stance legs a moment of four-foot support at each switch).
pub const STANCE_TICKS: u8 = 11;

/// Where in the trot cycle each leg (FL, FR, RL, RR) starts its stance, in ticks: the diagonal
/// pairs FL+RR and FR+RL half a cycle apart.
pub const LEG_OFFSET_TICKS: [u8; NUM_LEGS] = [0, 9, 9, 0];

/// Control ticks in one walk cycle: 48, 0.96 s at 50 Hz (a tread of 0.28 m per cycle is 0.29 m/s).
pub const WALK_PERIOD_TICKS: u8 = 48;

/// Ticks of a walk cycle each foot is on the ground: 41 of 48 (a duty factor of 0.85), so each
/// swing lasts 7 ticks, as the trot's does.
pub const WALK_STANCE_TICKS: u8 = 41;

/// Leg (FL, FR, RL, RR) offsets of the walk, in ticks: the hind left swings at ticks 5-11, the fore
/// left at 13-19, the hind right at 29-35 and the fore right at 37-43. Between the two swings of a
/// side one tick stands on four feet; between the sides, nine (20-28 and 44-4): the time the body
/// needs to carry its centre of mass across the diagonal from one side's support triangles to the
/// other's. Tick 0, where a walk starts, is the middle of such a pause (a leg's offset is
/// `WALK_STANCE_TICKS - swing start`, modulo the cycle).
pub const WALK_LEG_OFFSET_TICKS: [u8; NUM_LEGS] = [28, 4, 36, 12];

/// A command slower than this, m/s, with a yaw rate below [`STAND_BELOW_RAD_S`], stands still.
pub const STAND_BELOW_M_S: f32 = 0.05;

/// See [`STAND_BELOW_M_S`]; rad/s.
pub const STAND_BELOW_RAD_S: f32 = 0.1;

/// With a standing command, the clock steps while the base moves faster than this, m/s.
pub const RECOVER_ABOVE_M_S: f32 = 0.25;

/// With a standing command, a stepping clock stops only once the base is slower than this, m/s.
pub const STILL_BELOW_M_S: f32 = 0.1;

/// Entries of [`GaitClock::observation`].
pub const GAIT_OBS_DIM: usize = 3;

/// `(sin, cos)` of `2 pi k / 18` for each tick `k` of the trot cycle (checked against `std` in a
/// test): a table, so the observation needs no floating-point transcendental and is exact on every
/// target.
const PHASE_SIN_COS: [[f32; 2]; PERIOD_TICKS as usize] = [
    [0.0, 1.0],
    [0.342_020_14, 0.939_692_6],
    [0.642_787_6, 0.766_044_4],
    [0.866_025_4, 0.5],
    [0.984_807_8, 0.173_648_18],
    [0.984_807_8, -0.173_648_18],
    [0.866_025_4, -0.5],
    [0.642_787_6, -0.766_044_4],
    [0.342_020_14, -0.939_692_6],
    [0.0, -1.0],
    [-0.342_020_14, -0.939_692_6],
    [-0.642_787_6, -0.766_044_4],
    [-0.866_025_4, -0.5],
    [-0.984_807_8, -0.173_648_18],
    [-0.984_807_8, 0.173_648_18],
    [-0.866_025_4, 0.5],
    [-0.642_787_6, 0.766_044_4],
    [-0.342_020_14, 0.939_692_6],
];

/// [`PHASE_SIN_COS`] for the walk's 48 ticks.
const WALK_PHASE_SIN_COS: [[f32; 2]; WALK_PERIOD_TICKS as usize] = [
    [0.0, 1.0],
    [0.130_526_19, 0.991_444_9],
    [0.258_819_04, 0.965_925_8],
    [0.382_683_43, 0.923_879_5],
    [0.5, 0.866_025_4],
    [0.608_761_4, 0.793_353_3],
    [0.707_106_77, 0.707_106_77],
    [0.793_353_3, 0.608_761_4],
    [0.866_025_4, 0.5],
    [0.923_879_5, 0.382_683_43],
    [0.965_925_8, 0.258_819_04],
    [0.991_444_9, 0.130_526_19],
    [1.0, 0.0],
    [0.991_444_9, -0.130_526_19],
    [0.965_925_8, -0.258_819_04],
    [0.923_879_5, -0.382_683_43],
    [0.866_025_4, -0.5],
    [0.793_353_3, -0.608_761_4],
    [0.707_106_77, -0.707_106_77],
    [0.608_761_4, -0.793_353_3],
    [0.5, -0.866_025_4],
    [0.382_683_43, -0.923_879_5],
    [0.258_819_04, -0.965_925_8],
    [0.130_526_19, -0.991_444_9],
    [0.0, -1.0],
    [-0.130_526_19, -0.991_444_9],
    [-0.258_819_04, -0.965_925_8],
    [-0.382_683_43, -0.923_879_5],
    [-0.5, -0.866_025_4],
    [-0.608_761_4, -0.793_353_3],
    [-0.707_106_77, -0.707_106_77],
    [-0.793_353_3, -0.608_761_4],
    [-0.866_025_4, -0.5],
    [-0.923_879_5, -0.382_683_43],
    [-0.965_925_8, -0.258_819_04],
    [-0.991_444_9, -0.130_526_19],
    [-1.0, 0.0],
    [-0.991_444_9, 0.130_526_19],
    [-0.965_925_8, 0.258_819_04],
    [-0.923_879_5, 0.382_683_43],
    [-0.866_025_4, 0.5],
    [-0.793_353_3, 0.608_761_4],
    [-0.707_106_77, 0.707_106_77],
    [-0.608_761_4, 0.793_353_3],
    [-0.5, 0.866_025_4],
    [-0.382_683_43, 0.923_879_5],
    [-0.258_819_04, 0.965_925_8],
    [-0.130_526_19, 0.991_444_9],
];

/// A gait the clock steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Gait {
    /// Diagonal pairs together, half a cycle apart ([`PERIOD_TICKS`]): flat and rough ground.
    #[default]
    Trot,
    /// One foot at a time, three always down ([`WALK_PERIOD_TICKS`]): stairs.
    Walk,
}

/// A gait's timing: its cycle, each foot's stance, and where each leg's stance starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitTiming {
    /// Control ticks in one cycle.
    pub period_ticks: u8,
    /// Ticks of a cycle each foot is on the ground (the rest it swings).
    pub stance_ticks: u8,
    /// Per leg (FL, FR, RL, RR), the cycle tick at which its own cycle, which starts with its
    /// stance, is at `period_ticks - offset`.
    pub leg_offset_ticks: [u8; NUM_LEGS],
    phase_sin_cos: &'static [[f32; 2]],
}

impl Gait {
    /// The gait's timing.
    pub const fn timing(self) -> GaitTiming {
        match self {
            Self::Trot => GaitTiming {
                period_ticks: PERIOD_TICKS,
                stance_ticks: STANCE_TICKS,
                leg_offset_ticks: LEG_OFFSET_TICKS,
                phase_sin_cos: &PHASE_SIN_COS,
            },
            Self::Walk => GaitTiming {
                period_ticks: WALK_PERIOD_TICKS,
                stance_ticks: WALK_STANCE_TICKS,
                leg_offset_ticks: WALK_LEG_OFFSET_TICKS,
                phase_sin_cos: &WALK_PHASE_SIN_COS,
            },
        }
    }
}

/// The gait clock: which gait, which tick of its cycle it is, and whether the gait is stepping.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct GaitClock {
    tick: u8,
    stepping: bool,
    gait: Gait,
}

impl GaitClock {
    /// A clock at the start of its cycle, standing.
    pub const fn new() -> Self {
        Self {
            tick: 0,
            stepping: false,
            gait: Gait::Trot,
        }
    }

    /// The gait the clock steps.
    pub fn gait(&self) -> Gait {
        self.gait
    }

    /// The timing of the gait the clock steps.
    pub fn timing(&self) -> GaitTiming {
        self.gait.timing()
    }

    /// Asks for `gait`: the clock takes it now if all four feet stand (a standing clock, or a
    /// four-foot moment of the gait it steps), at the new gait's tick 0 (a four-foot moment of
    /// both), and returns whether it steps `gait` now; otherwise it keeps its gait this tick.
    pub fn switch_to(&mut self, gait: Gait) -> bool {
        if gait == self.gait {
            return true;
        }
        if self.stepping && !self.all_in_stance() {
            return false;
        }
        self.gait = gait;
        self.tick = 0;
        true
    }

    /// Whether a body-frame velocity command `(vx m/s, vy m/s, yaw rate rad/s)` asks the gait to step.
    pub fn commands_motion(command: [f32; 3]) -> bool {
        let [vx, vy, yaw_rate] = command;
        vx * vx + vy * vy > STAND_BELOW_M_S * STAND_BELOW_M_S || yaw_rate.abs() > STAND_BELOW_RAD_S
    }

    /// One control tick under `command` (see [`Self::commands_motion`]): a moving command steps the
    /// clock; a standing one steps it on to the next four-foot moment, where it stops.
    pub fn advance(&mut self, command: [f32; 3]) {
        self.advance_recovering(command, 0.0);
    }

    /// [`Self::advance`], and with a standing command the clock also steps while the base moves
    /// faster than [`RECOVER_ABOVE_M_S`] (a push: the feet must step to catch it), and stops only
    /// once it is slower than [`STILL_BELOW_M_S`] at a four-foot moment.
    pub fn advance_recovering(&mut self, command: [f32; 3], planar_speed_m_s: f32) {
        if Self::commands_motion(command) || planar_speed_m_s > RECOVER_ABOVE_M_S {
            self.stepping = true;
        } else if self.stepping && self.all_in_stance() && planar_speed_m_s < STILL_BELOW_M_S {
            self.stepping = false;
        }
        if self.stepping {
            self.tick = (self.tick + 1) % self.timing().period_ticks;
        }
    }

    /// The tick of the cycle, `0..period_ticks`.
    pub fn tick(&self) -> u8 {
        self.tick
    }

    /// Whether the gait is stepping (it stands on four feet otherwise).
    pub fn stepping(&self) -> bool {
        self.stepping
    }

    /// The cycle's phase, `tick / period_ticks` in `[0, 1)`.
    pub fn phase(&self) -> f32 {
        f32::from(self.tick) / f32::from(self.timing().period_ticks)
    }

    /// Leg `leg`'s tick in its own cycle, which starts with its stance (`0..period_ticks`).
    pub fn leg_tick(&self, leg: usize) -> u8 {
        let timing = self.timing();
        let offset = timing.leg_offset_ticks.get(leg).copied().unwrap_or(0);
        (self.tick + offset) % timing.period_ticks
    }

    /// Whether leg `leg` is meant to be on the ground now: always while standing, and for the first
    /// `stance_ticks` of its cycle while stepping.
    pub fn in_stance(&self, leg: usize) -> bool {
        !self.stepping || self.leg_tick(leg) < self.timing().stance_ticks
    }

    /// How far leg `leg`'s swing has come at the start of this tick, `0..1` (0 outside swing), and the
    /// fraction one tick adds.
    pub fn swing_progress(&self, leg: usize) -> (f32, f32) {
        let timing = self.timing();
        let swing_ticks = f32::from(timing.period_ticks - timing.stance_ticks);
        let into = self.leg_tick(leg).saturating_sub(timing.stance_ticks);
        if self.in_stance(leg) {
            (0.0, 1.0 / swing_ticks)
        } else {
            (f32::from(into) / swing_ticks, 1.0 / swing_ticks)
        }
    }

    fn all_in_stance(&self) -> bool {
        let stance_ticks = self.timing().stance_ticks;
        (0..NUM_LEGS).all(|l| self.leg_tick(l) < stance_ticks)
    }

    /// What a policy observes: `(sin, cos)` of the phase and 1 while stepping, 0 while standing.
    pub fn observation(&self) -> [f32; GAIT_OBS_DIM] {
        let [s, c] = self
            .timing()
            .phase_sin_cos
            .get(usize::from(self.tick))
            .copied()
            .unwrap_or([0.0, 1.0]);
        [s, c, if self.stepping { 1.0 } else { 0.0 }]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WALK: [f32; 3] = [0.5, 0.0, 0.0];
    const STAND: [f32; 3] = [0.0; 3];

    #[test]
    fn the_tables_are_the_phase_s_sine_and_cosine() {
        for gait in [Gait::Trot, Gait::Walk] {
            let timing = gait.timing();
            assert_eq!(timing.phase_sin_cos.len(), usize::from(timing.period_ticks));
            for (k, [s, c]) in timing.phase_sin_cos.iter().enumerate() {
                let a = 2.0 * core::f64::consts::PI * k as f64 / f64::from(timing.period_ticks);
                assert!(
                    (f64::from(*s) - a.sin()).abs() < 1e-7,
                    "{gait:?} sin at {k}"
                );
                assert!(
                    (f64::from(*c) - a.cos()).abs() < 1e-7,
                    "{gait:?} cos at {k}"
                );
            }
        }
    }

    #[test]
    fn a_walk_lifts_one_foot_at_a_time_hind_left_fore_left_hind_right_fore_right() {
        let mut clock = GaitClock::new();
        assert!(
            clock.switch_to(Gait::Walk),
            "a standing clock switches at once"
        );
        let mut lifts = [0u8; NUM_LEGS];
        let mut order = [usize::MAX; NUM_LEGS];
        let mut n = 0;
        let mut four_foot = 0;
        let mut was = [true; NUM_LEGS];
        for _ in 0..WALK_PERIOD_TICKS {
            clock.advance(WALK);
            let stance: [bool; NUM_LEGS] = core::array::from_fn(|l| clock.in_stance(l));
            assert!(
                stance.iter().filter(|&&s| !s).count() <= 1,
                "three feet down"
            );
            four_foot += usize::from(stance.iter().all(|&s| s));
            for l in 0..NUM_LEGS {
                lifts[l] += u8::from(!stance[l]);
                if was[l] && !stance[l] {
                    order[n] = l;
                    n += 1;
                }
            }
            was = stance;
        }
        assert_eq!(clock.tick(), 0, "one cycle is {WALK_PERIOD_TICKS} ticks");
        assert_eq!(order, [2, 0, 3, 1], "RL, FL, RR, FR");
        assert_eq!(lifts, [WALK_PERIOD_TICKS - WALK_STANCE_TICKS; NUM_LEGS]);
        assert_eq!(
            four_foot, 20,
            "one tick between a side's swings, nine between the sides"
        );
        assert_eq!(clock.observation()[2], 1.0);
    }

    #[test]
    fn the_clock_changes_gait_only_when_all_four_feet_stand() {
        let mut clock = GaitClock::new();
        for _ in 0..5 {
            clock.advance(WALK);
        }
        assert!(!clock.in_stance(1), "FR swings at tick 5");
        assert!(!clock.switch_to(Gait::Walk), "not mid-swing");
        assert_eq!(clock.gait(), Gait::Trot);
        let mut ticks = 0;
        while !clock.switch_to(Gait::Walk) {
            clock.advance(WALK);
            ticks += 1;
            assert!(ticks < PERIOD_TICKS);
        }
        assert_eq!((clock.gait(), clock.tick()), (Gait::Walk, 0));
        assert!((0..NUM_LEGS).all(|l| clock.in_stance(l)));
        assert!(clock.switch_to(Gait::Walk), "asking again keeps it");
        for _ in 0..8 {
            clock.advance(WALK);
        }
        assert!(!clock.in_stance(2), "RL swings at walk tick 8");
        assert!(!clock.switch_to(Gait::Trot));
    }

    #[test]
    fn a_standing_clock_does_not_move() {
        let mut clock = GaitClock::new();
        for _ in 0..100 {
            clock.advance(STAND);
        }
        assert_eq!(clock, GaitClock::new());
        assert!((0..NUM_LEGS).all(|l| clock.in_stance(l)));
        assert_eq!(clock.observation(), [0.0, 1.0, 0.0]);
    }

    #[test]
    fn a_trot_swings_the_diagonals_in_turn_with_four_foot_moments_between() {
        let mut clock = GaitClock::new();
        let mut pattern = [[false; NUM_LEGS]; PERIOD_TICKS as usize];
        for p in pattern.iter_mut() {
            clock.advance(WALK);
            *p = core::array::from_fn(|l| clock.in_stance(l));
        }
        assert_eq!(clock.tick(), 0, "one cycle is {PERIOD_TICKS} ticks");
        for p in pattern {
            // The diagonals move together, and never both in the air.
            assert_eq!(p[0], p[3]);
            assert_eq!(p[1], p[2]);
            assert!(p[0] || p[1]);
        }
        let swings = pattern.iter().filter(|p| !p[0]).count();
        assert_eq!(swings, usize::from(PERIOD_TICKS - STANCE_TICKS));
        let four_foot = pattern.iter().filter(|p| p.iter().all(|&s| s)).count();
        assert_eq!(four_foot, usize::from(2 * STANCE_TICKS - PERIOD_TICKS));
    }

    #[test]
    fn a_stop_runs_on_to_four_feet_and_stands_there() {
        let mut clock = GaitClock::new();
        for _ in 0..5 {
            clock.advance(WALK);
        }
        assert!(!clock.in_stance(1), "FR swings at tick 5");
        let mut ticks = 0;
        while clock.stepping() {
            clock.advance(STAND);
            ticks += 1;
            assert!(ticks < PERIOD_TICKS, "it stops within a cycle");
        }
        assert!((0..NUM_LEGS).all(|l| clock.in_stance(l)));
        let stopped = clock;
        clock.advance(STAND);
        assert_eq!(clock, stopped, "it stays stopped");
        clock.advance(WALK);
        assert!(clock.stepping(), "and steps again with the command");
    }

    #[test]
    fn a_swing_runs_from_zero_to_one_over_its_ticks() {
        let mut clock = GaitClock::new();
        let mut seen = [0.0f32; 8];
        let mut n = 0;
        for _ in 0..PERIOD_TICKS {
            clock.advance(WALK);
            if !clock.in_stance(0) {
                let (s, ds) = clock.swing_progress(0);
                seen[n] = s + ds;
                n += 1;
            }
        }
        assert_eq!(n, usize::from(PERIOD_TICKS - STANCE_TICKS));
        assert!(
            (seen[n - 1] - 1.0).abs() < 1e-6,
            "touch-down at the swing's last tick"
        );
        assert!(seen[..n].windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn a_pushed_standing_clock_steps_until_the_base_is_still() {
        let mut clock = GaitClock::new();
        clock.advance_recovering(STAND, 0.2);
        assert!(!clock.stepping(), "a slow drift does not step");
        clock.advance_recovering(STAND, 0.4);
        assert!(clock.stepping(), "a push steps");
        for _ in 0..3 * PERIOD_TICKS {
            clock.advance_recovering(STAND, 0.15);
        }
        assert!(
            clock.stepping(),
            "still moving: it keeps stepping at a four-foot moment"
        );
        let mut ticks = 0;
        while clock.stepping() {
            clock.advance_recovering(STAND, 0.05);
            ticks += 1;
            assert!(ticks <= PERIOD_TICKS);
        }
        assert!(
            (0..NUM_LEGS).all(|l| clock.in_stance(l)),
            "it stops on four feet"
        );
    }

    #[test]
    fn slow_commands_stand_and_turning_steps() {
        assert!(!GaitClock::commands_motion([0.04, 0.0, 0.05]));
        assert!(GaitClock::commands_motion([0.04, 0.04, 0.0]));
        assert!(GaitClock::commands_motion([0.0, 0.0, -0.2]));
    }
}
