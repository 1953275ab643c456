//! The staircase scenario (`cargo run --release -p sim -- --scenario staircase --riser 0.18 --tread
//! 0.28`): one straight building staircase, walked from its approach up a flight, across the
//! landing, down the other flight and off onto the exit, with the passenger randomised
//! (`docs/design.md`, "Staircase"). A run succeeds when the base reaches the exit without a fall;
//! [`FlightTracker`] times each flight and says where a run ended. The batch over seeds and risers
//! is [`batch`].

pub mod batch;

use controller::mode::ModeState;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use sim_core::terrain::{RISERS_PER_FLIGHT, Staircase, SubTerrain, Terrain, Tile, TileGeometry};

/// How the staircase scenario is laid out and driven.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StaircaseOptions {
    /// Riser height, m (positive: the first flight climbs).
    pub riser_m: f32,
    /// Tread depth, m.
    pub tread_m: f32,
    /// The forward speed asked for, m/s (a driver that picks its own speed on stairs may go slower).
    pub speed_m_s: f32,
}

impl Default for StaircaseOptions {
    /// A 0.18 m riser on a 0.28 m tread (a common building stair) at 0.5 m/s, the course's walking
    /// speed.
    fn default() -> Self {
        Self {
            riser_m: 0.18,
            tread_m: 0.28,
            speed_m_s: crate::course::COURSE_WALKING_SPEED_M_S,
        }
    }
}

/// The longest a staircase run may take, s: 6.3-7.5 m of walking at a tenth of a metre per second
/// is 75 s.
pub const STAIRCASE_TIME_LIMIT_S: f64 = 90.0;

/// How far past the lower flight's foot the base must get for a run to count as done, m (the
/// hind feet then stand on the exit).
pub const EXIT_PAST_FOOT_M: f32 = 0.6;

/// How far before the first flight's foot the base starts, m (the front feet a body length short
/// of the first riser).
pub const START_BEFORE_FOOT_M: f32 = 0.6;

/// The part of the staircase a run is on, by the base's x.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FlightPhase {
    /// Before the first flight.
    Approach,
    /// On the first flight (up, for a positive riser).
    FirstFlight,
    /// On the landing.
    Landing,
    /// On the second flight (down, for a positive riser).
    SecondFlight,
    /// Past the second flight's foot.
    Exit,
}

impl FlightPhase {
    /// The phase in words, for tables.
    pub fn name(self, climbing_first: bool) -> &'static str {
        match (self, climbing_first) {
            (Self::Approach, _) => "approach",
            (Self::FirstFlight, true) | (Self::SecondFlight, false) => "ascent",
            (Self::FirstFlight, false) | (Self::SecondFlight, true) => "descent",
            (Self::Landing, _) => "landing",
            (Self::Exit, _) => "exit",
        }
    }
}

/// How a staircase run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StaircaseEnd {
    /// The base reached the exit without a fall.
    Exit,
    /// The robot fell.
    Fell,
    /// A safe stop latched and held for [`crate::course::COURSE_STOPPED_AFTER_S`].
    Stopped,
    /// [`STAIRCASE_TIME_LIMIT_S`] ran out.
    TimeLimit,
}

impl StaircaseEnd {
    /// The end in words, as in `batch.csv` and the JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Exit => "exit",
            Self::Fell => "fell",
            Self::Stopped => "stopped",
            Self::TimeLimit => "time-limit",
        }
    }
}

/// What a staircase run measured.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StaircaseOutcome {
    /// Riser, m (signed as laid).
    pub riser_m: f32,
    /// Tread, m.
    pub tread_m: f32,
    /// How the run ended.
    pub end: StaircaseEnd,
    /// Where it ended (for a fall, where the base was when it fell).
    pub end_phase: FlightPhase,
    /// Time on the first flight, s (from its foot to the landing's edge), if it was finished.
    pub first_flight_s: Option<f64>,
    /// Time on the second flight, s (from the landing's edge to its foot), if it was finished.
    pub second_flight_s: Option<f64>,
    /// For a fall, the controller's state when it happened (walking, or a safe stop driving).
    pub fall_state: Option<ModeState>,
}

/// The staircase tile of `options` at the origin, its difficulty set from the riser over
/// [`sim_core::terrain::RISER_RANGE_M`].
pub fn staircase_terrain(options: &StaircaseOptions) -> (Terrain, Staircase) {
    let stairs = Staircase {
        riser_m: options.riser_m,
        tread_m: options.tread_m,
        risers: RISERS_PER_FLIGHT,
    };
    let [lo, hi] = sim_core::terrain::RISER_RANGE_M;
    let tile = Tile {
        kind: if options.riser_m >= 0.0 {
            SubTerrain::Staircase
        } else {
            SubTerrain::SunkenStaircase
        },
        difficulty: ((options.riser_m.abs() - lo) / (hi - lo)).clamp(0.0, 1.0),
        center_m: [0.0, 0.0],
        geometry: TileGeometry::Staircase(stairs),
    };
    (Terrain::single(tile), stairs)
}

/// A world on the staircase of `options` with the robot standing in the walking posture on the
/// approach, [`START_BEFORE_FOOT_M`] before the first riser and facing up it (no jitter), carrying
/// `masses`, at the default physics.
pub fn world_on_approach(
    model: &sim_core::robot::RobotModel,
    options: &StaircaseOptions,
    masses: sim_core::robot::MassRandomisation,
) -> (sim_core::world::SimWorld, Staircase) {
    let (terrain, stairs) = staircase_terrain(options);
    let q = sim_core::spawn::posture(controller::layout::LocomotionMode::Walking);
    let mut world = sim_core::world::SimWorld::new(
        model,
        terrain,
        rapier3d::math::Pose::IDENTITY,
        &q,
        masses,
        sim_core::world::PhysicsConfig::default(),
    );
    sim_core::spawn::place_on_ground(
        &mut world,
        -stairs.flight_foot_m() - START_BEFORE_FOOT_M,
        0.0,
        0.0,
        &q,
    );
    (world, stairs)
}

/// The start `(x m, y m, yaw rad)`: [`START_BEFORE_FOOT_M`] before the first flight, facing +x,
/// jittered by up to 0.1 m along x, 0.5 m across and 0.05 rad of yaw.
pub fn staircase_start(stairs: &Staircase, rng: &mut ChaCha8Rng) -> [f32; 3] {
    let dx = rng.random_range(-0.1f32..0.1);
    let dy = rng.random_range(-0.5f32..0.5);
    let yaw = rng.random_range(-0.05f32..0.05);
    [-stairs.flight_foot_m() - START_BEFORE_FOOT_M + dx, dy, yaw]
}

/// The command of a tick: `speed_m_s` forward, the yaw rate turning the base back to +x
/// (1.5 x the heading error, at most 0.5 rad/s).
pub fn staircase_command(speed_m_s: f32, yaw_rad: f32) -> [f32; 3] {
    [speed_m_s, 0.0, (-1.5 * yaw_rad).clamp(-0.5, 0.5)]
}

/// Ticks the walking expert stands before it walks when it drives alone ([`expert_step`]): 0.5 s.
pub const EXPERT_STAND_TICKS: usize = 25;

/// Tick `tick` of the walking expert driving alone (no controller): it stands for
/// [`EXPERT_STAND_TICKS`], then walks at `speed_m_s` along the staircase ([`staircase_command`]);
/// the world steps one tick under its targets. Returns what the expert decided. For the traces and
/// tests that watch the expert's own steps (`walk_diag`, `staircase_steps`).
pub fn expert_step(
    world: &mut sim_core::world::SimWorld,
    expert: &mut experts::walking::WalkingExpert,
    tick: usize,
    speed_m_s: f32,
) -> experts::walking::WalkingTick {
    let yaw = sim_core::closed_loop::rpy(world.base_pose().rotation)[2];
    let command = if tick < EXPERT_STAND_TICKS {
        [0.0; 3]
    } else {
        staircase_command(speed_m_s, yaw)
    };
    let decided = expert.tick(
        world,
        command,
        controller::time::CONTROL_PERIOD.as_secs_f32(),
    );
    world.set_command(sim_core::spawn::actuator_frame(
        &decided.targets,
        controller::layout::LocomotionMode::Walking,
    ));
    world.step_tick();
    decided
}

/// Follows the base along the staircase: which phase it is in, when it entered each, and whether
/// the run is done.
#[derive(Clone, Copy, Debug)]
pub struct FlightTracker {
    stairs: Staircase,
    phase: FlightPhase,
    first_from_s: Option<f64>,
    first_s: Option<f64>,
    second_from_s: Option<f64>,
    second_s: Option<f64>,
}

impl FlightTracker {
    /// A tracker on `stairs`, on the approach.
    pub fn new(stairs: Staircase) -> Self {
        Self {
            stairs,
            phase: FlightPhase::Approach,
            first_from_s: None,
            first_s: None,
            second_from_s: None,
            second_s: None,
        }
    }

    /// The phase of a base at `x_m`.
    pub fn phase_at(&self, x_m: f32) -> FlightPhase {
        let (foot, edge) = (self.stairs.flight_foot_m(), self.stairs.landing_edge_m());
        if x_m < -foot {
            FlightPhase::Approach
        } else if x_m < -edge {
            FlightPhase::FirstFlight
        } else if x_m <= edge {
            FlightPhase::Landing
        } else if x_m <= foot {
            FlightPhase::SecondFlight
        } else {
            FlightPhase::Exit
        }
    }

    /// One tick with the base at `x_m` at time `t_s`; returns whether the run reached the exit
    /// ([`EXIT_PAST_FOOT_M`] past the second flight's foot).
    pub fn update(&mut self, t_s: f64, x_m: f32) -> bool {
        let phase = self.phase_at(x_m);
        // Phases only move forward: a base that steps back onto a flight does not restart its clock.
        if phase > self.phase {
            if phase >= FlightPhase::FirstFlight {
                self.first_from_s.get_or_insert(t_s);
            }
            if phase >= FlightPhase::Landing {
                self.first_s
                    .get_or_insert_with(|| t_s - self.first_from_s.unwrap_or(t_s));
            }
            if phase >= FlightPhase::SecondFlight {
                self.second_from_s.get_or_insert(t_s);
            }
            if phase >= FlightPhase::Exit {
                self.second_s
                    .get_or_insert_with(|| t_s - self.second_from_s.unwrap_or(t_s));
            }
            self.phase = phase;
        }
        x_m > self.stairs.flight_foot_m() + EXIT_PAST_FOOT_M
    }

    /// The outcome of a run that ended with `end`, its base last at `x_m` (for a fall, with
    /// `fall_state` the controller's state then).
    pub fn outcome(
        &self,
        end: StaircaseEnd,
        x_m: f32,
        fall_state: Option<ModeState>,
    ) -> StaircaseOutcome {
        StaircaseOutcome {
            riser_m: self.stairs.riser_m,
            tread_m: self.stairs.tread_m,
            end,
            end_phase: self.phase_at(x_m),
            first_flight_s: self.first_s,
            second_flight_s: self.second_s,
            fall_state,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tracker_times_each_flight_and_finds_the_exit() {
        let stairs = Staircase {
            riser_m: 0.18,
            tread_m: 0.28,
            risers: RISERS_PER_FLIGHT,
        };
        let foot = stairs.flight_foot_m();
        let mut t = FlightTracker::new(stairs);
        let mut done = false;
        let mut x = -foot - 0.6;
        let mut time = 0.0;
        while !done && time < 100.0 {
            done = t.update(time, x);
            x += 0.01;
            time += 0.02;
        }
        assert!(done);
        let o = t.outcome(StaircaseEnd::Exit, x, None);
        // 7 treads of 0.28 m at 0.5 m/s: 3.92 s per flight.
        let flight = (foot - stairs.landing_edge_m()) as f64 / 0.5;
        assert!((o.first_flight_s.unwrap() - flight).abs() < 0.05, "{o:?}");
        assert!((o.second_flight_s.unwrap() - flight).abs() < 0.05, "{o:?}");
        assert_eq!(o.end_phase, FlightPhase::Exit);
        assert_eq!(t.phase_at(0.0), FlightPhase::Landing);
        assert_eq!(FlightPhase::SecondFlight.name(true), "descent");
        for end in [
            StaircaseEnd::Exit,
            StaircaseEnd::Fell,
            StaircaseEnd::Stopped,
            StaircaseEnd::TimeLimit,
        ] {
            assert_eq!(serde_json::to_value(end).unwrap(), end.name());
        }
    }
}
