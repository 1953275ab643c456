//! One ride of the comfort protocol: the condition's ground built, the robot driven by the
//! controller through the condition's manoeuvre, and the seat accelerometer's samples kept for the
//! measured part of it (`docs/design.md`, "Ride comfort").

use controller::Controller;
use controller::failsafe::Action;
use controller::frame::Command;
use controller::layout::LocomotionMode;
use controller::mode::ModeState;
use experts::walking::WalkingExpert;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::protocol::{Condition, Ground, Manoeuvre};
use crate::scenario::{Driver, drive};
use crate::staircase::{
    START_BEFORE_FOOT_M, StaircaseOptions, staircase_command, staircase_terrain,
};
use sim_core::closed_loop::{ClosedLoop, rpy};
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::PolicyData;
use sim_core::robot::RobotModel;
use sim_core::seat::{SeatAccelerometer, SeatSample};
use sim_core::sensors::SensorNoise;
use sim_core::spawn::world_at;
use sim_core::terrain::{
    ROUGH_SET, Road, Staircase, SubTerrain, TILE_SIZE_M, Terrain, TerrainSet, Tile, TileGeometry,
};
use sim_core::world::PhysicsConfig;

/// A steady ride's record, s: ISO 2631-1 weights from 0.5 Hz, and the one-third-octave band there
/// (0.45-0.56 Hz) estimated over 120 s has a normalised random error of `1 / sqrt(B T)` = 0.27 in
/// its mean square, about 1 dB in its r.m.s. (`docs/design.md`, "Ride comfort").
pub const STEADY_RECORD_S: f64 = 120.0;
/// Standing still before any command, s: the drop onto the ground at the start and its settling.
pub const SETTLE_S: f64 = 2.0;
/// From the first command to the start of a steady record, s: the controller's 1 m/s^2 ramp reaches
/// 1.5 m/s in 1.5 s, and the gait or the roll settles in the rest.
pub const RUN_UP_S: f64 = 4.0;
/// How far before and after a feature (the ramp, the threshold) a crossing is measured, m.
pub const FEATURE_MARGIN_M: f32 = 1.5;
/// Where a feature's tile is centred along x, m; the robot starts at x = 0.
const FEATURE_AT_X_M: f32 = 8.0;
/// A 1:12 ramp's slope, rise over run.
pub const RAMP_SLOPE: f32 = 1.0 / 12.0;
/// The threshold's height, m.
pub const THRESHOLD_M: f32 = 0.02;
/// Time from the settle to a transformation request, s.
const TRANSFORM_AFTER_S: f64 = 1.0;
/// How long after the new mode is reported a transformation's record goes on, s.
const TRANSFORM_TAIL_S: f64 = 1.0;
/// Longest a transformation may take before the ride ends at its time limit, s.
const TRANSFORM_LIMIT_S: f64 = 20.0;
/// How long at speed before a stop request, s (after the run-up).
const STOP_AFTER_S: f64 = 4.0;
/// A stop's record before and after its request, s.
const STOP_RECORD_S: [f64; 2] = [2.0, 5.0];
/// Longest a crossing of a feature or a flight may take, s.
const CROSSING_LIMIT_S: f64 = 90.0;
/// How long a fail-safe stop may hold before the ride counts as stopped, s.
const STOPPED_AFTER_S: f64 = 2.0;

/// How the protocol's rides are set up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RideOptions {
    /// Seed of the ground's randomness, the passenger and the sensors.
    pub seed: u64,
    /// Length of a steady ride's record, s.
    pub record_s: f64,
    /// The passenger (nominal: 50 kg, no disturbances).
    pub passenger: PassengerConfig,
    /// Sensor noise (none: evaluation).
    pub noise: SensorNoise,
    /// Physics settings (the seat is sampled at their physics rate).
    pub physics: PhysicsConfig,
    /// What drives the robot: the controller with the policy, or the privileged walking expert
    /// (walking conditions only: it cannot transform, [`Condition::expert_can_ride`]).
    pub driver: Driver,
}

impl Default for RideOptions {
    /// Seed 1, [`STEADY_RECORD_S`] records, the nominal passenger, no sensor noise, the default
    /// physics, the controller driving.
    fn default() -> Self {
        Self {
            seed: 1,
            record_s: STEADY_RECORD_S,
            passenger: PassengerConfig::NOMINAL,
            noise: SensorNoise::NONE,
            physics: PhysicsConfig::default(),
            driver: Driver::Controller,
        }
    }
}

/// How a ride ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RideEnd {
    /// The measured part was ridden to its end.
    Done,
    /// The robot fell.
    Fell,
    /// The fail-safe stopped the robot and held it.
    Stopped,
    /// The time limit came first.
    TimeLimit,
}

/// A ride's measured part.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Ride {
    /// The condition ridden.
    pub condition: Condition,
    /// Its seed.
    pub seed: u64,
    /// How it ended.
    pub end: RideEnd,
    /// The seat accelerometer's rate, Hz (the physics rate).
    pub sample_rate_hz: f64,
    /// When the record started and ended, s of simulated time.
    pub window_s: [f64; 2],
    /// The seat's samples over the record, oldest first.
    #[serde(skip)]
    pub samples: Vec<SeatSample>,
    /// Mean forward speed over the record, m/s (the base's path length over the time).
    pub mean_speed_m_s: f64,
}

/// The ground of `ground` with the robot's start `(x, y, yaw)`, for a ride of `distance_m`.
fn build_ground(ground: Ground, distance_m: f32, rng: &mut ChaCha8Rng) -> (Terrain, [f32; 3]) {
    let tiles = (distance_m / TILE_SIZE_M).ceil() as usize + 1;
    let along = |make: &mut dyn FnMut([f32; 2]) -> Tile| Terrain {
        tiles: (0..tiles)
            .map(|i| make([TILE_SIZE_M / 2.0 + i as f32 * TILE_SIZE_M - 2.0, 0.0]))
            .collect(),
    };
    match ground {
        Ground::Smooth => (
            along(&mut |c| Tile::generate(SubTerrain::Flat, 0.0, c, &ROUGH_SET, rng)),
            [0.0; 3],
        ),
        Ground::Road(class) => {
            let road = Road::iso8608(class, rng);
            (along(&mut |c| road.tile(c)), [0.0; 3])
        }
        Ground::Rough => (
            along(&mut |c| Tile::generate(SubTerrain::RandomRough, 0.5, c, &ROUGH_SET, rng)),
            [0.0; 3],
        ),
        Ground::Ramp => {
            let ramp = TerrainSet {
                slope: [RAMP_SLOPE, RAMP_SLOPE],
                ..ROUGH_SET
            };
            let tile = Tile::generate(
                SubTerrain::PyramidSlope,
                1.0,
                [FEATURE_AT_X_M, 0.0],
                &ramp,
                rng,
            );
            (Terrain::single(tile), [0.0; 3])
        }
        Ground::Threshold => {
            let plate = Staircase {
                riser_m: THRESHOLD_M,
                tread_m: 0.3,
                risers: 1,
            };
            let tile = Tile {
                kind: SubTerrain::Staircase,
                difficulty: 0.0,
                center_m: [FEATURE_AT_X_M, 0.0],
                geometry: TileGeometry::Staircase(plate),
            };
            (Terrain::single(tile), [0.0; 3])
        }
        Ground::Staircase => {
            let (terrain, stairs) = staircase_terrain(&StaircaseOptions::default());
            let x = -stairs.flight_foot_m() - START_BEFORE_FOOT_M;
            (terrain, [x, 0.0, 0.0])
        }
    }
}

/// The x interval a crossing of `ground` is measured over, m.
fn crossing_m(ground: Ground, manoeuvre: Manoeuvre) -> [f32; 2] {
    let stairs = staircase_terrain(&StaircaseOptions::default()).1;
    let half = TILE_SIZE_M / 2.0;
    match (ground, manoeuvre) {
        (Ground::Staircase, Manoeuvre::Climb) => {
            [-stairs.flight_foot_m(), -stairs.landing_edge_m()]
        }
        (Ground::Staircase, _) => [stairs.landing_edge_m(), stairs.flight_foot_m()],
        (Ground::Threshold, _) => [
            FEATURE_AT_X_M - 0.75 - FEATURE_MARGIN_M,
            FEATURE_AT_X_M + 0.75 + FEATURE_MARGIN_M,
        ],
        _ => [
            FEATURE_AT_X_M - half + 0.25 - FEATURE_MARGIN_M,
            FEATURE_AT_X_M + half - 0.25 + FEATURE_MARGIN_M,
        ],
    }
}

/// Keeps a straight ride on the line `y = 0`, heading +x: a heading towards the line (at most 0.3
/// rad off), turned to at up to 0.5 rad/s.
fn lane_command(mode: LocomotionMode, speed_m_s: f32, y_m: f32, yaw_rad: f32) -> Command {
    let heading = (-0.5 * y_m).clamp(-0.3, 0.3);
    Command {
        vx_m_s: speed_m_s,
        yaw_rate_rad_s: (1.5 * (heading - yaw_rad)).clamp(-0.5, 0.5),
        ..Command::idle(mode)
    }
}

/// The other mode.
fn other(mode: LocomotionMode) -> LocomotionMode {
    match mode {
        LocomotionMode::Walking => LocomotionMode::Wheeled,
        LocomotionMode::Wheeled => LocomotionMode::Walking,
    }
}

/// Where a ride is in its manoeuvre: what to command, whether to record, whether it is over.
struct Schedule {
    condition: Condition,
    record_s: f64,
    crossing_m: [f32; 2],
    transformed_at_s: Option<f64>,
}

impl Schedule {
    /// The command at `t_s` with the base at `y` heading `yaw`.
    fn command(&self, t_s: f64, y: f32, yaw: f32) -> Command {
        let c = &self.condition;
        if t_s < SETTLE_S {
            return Command::idle(c.mode);
        }
        match c.manoeuvre {
            Manoeuvre::Transform if t_s >= SETTLE_S + TRANSFORM_AFTER_S => {
                Command::idle(other(c.mode))
            }
            Manoeuvre::Transform => Command::idle(c.mode),
            Manoeuvre::Climb | Manoeuvre::Descend => {
                let [vx_m_s, vy_m_s, yaw_rate_rad_s] = staircase_command(c.speed_m_s, yaw);
                Command {
                    vx_m_s,
                    vy_m_s,
                    yaw_rate_rad_s,
                    ..Command::idle(c.mode)
                }
            }
            Manoeuvre::Stop if t_s >= self.stop_at_s() => Command {
                stop: true,
                ..lane_command(c.mode, c.speed_m_s, y, yaw)
            },
            _ => lane_command(c.mode, c.speed_m_s, y, yaw),
        }
    }

    fn stop_at_s(&self) -> f64 {
        SETTLE_S + RUN_UP_S + STOP_AFTER_S
    }

    /// Whether the tick at `t_s` with the base at `x` is recorded.
    fn records(&self, t_s: f64, x: f32) -> bool {
        match self.condition.manoeuvre {
            Manoeuvre::Steady => {
                let from = SETTLE_S + RUN_UP_S;
                (from..from + self.record_s).contains(&t_s)
            }
            Manoeuvre::Across | Manoeuvre::Climb | Manoeuvre::Descend => {
                (self.crossing_m[0]..self.crossing_m[1]).contains(&x)
            }
            Manoeuvre::Transform => {
                let from = SETTLE_S + TRANSFORM_AFTER_S;
                t_s >= from
                    && self
                        .transformed_at_s
                        .is_none_or(|done| t_s < done + TRANSFORM_TAIL_S)
            }
            Manoeuvre::Stop => {
                let stop = self.stop_at_s();
                (stop - STOP_RECORD_S[0]..stop + STOP_RECORD_S[1]).contains(&t_s)
            }
        }
    }

    /// Whether the measured part is over at `t_s` with the base at `x`.
    fn done(&self, t_s: f64, x: f32) -> bool {
        match self.condition.manoeuvre {
            Manoeuvre::Steady => t_s >= SETTLE_S + RUN_UP_S + self.record_s,
            Manoeuvre::Across | Manoeuvre::Climb | Manoeuvre::Descend => x >= self.crossing_m[1],
            Manoeuvre::Transform => self
                .transformed_at_s
                .is_some_and(|done| t_s >= done + TRANSFORM_TAIL_S),
            Manoeuvre::Stop => t_s >= self.stop_at_s() + STOP_RECORD_S[1],
        }
    }

    /// The ride's time limit, s.
    fn limit_s(&self) -> f64 {
        match self.condition.manoeuvre {
            Manoeuvre::Steady => SETTLE_S + RUN_UP_S + self.record_s + 1.0,
            Manoeuvre::Across | Manoeuvre::Climb | Manoeuvre::Descend => CROSSING_LIMIT_S,
            Manoeuvre::Transform => SETTLE_S + TRANSFORM_AFTER_S + TRANSFORM_LIMIT_S,
            Manoeuvre::Stop => self.stop_at_s() + STOP_RECORD_S[1] + 1.0,
        }
    }

    /// The distance a ride covers at most, m (the ground is built that long).
    fn distance_m(&self) -> f32 {
        let c = &self.condition;
        (f64::from(c.speed_m_s) * self.limit_s()) as f32 + 4.0
    }
}

/// Rides `condition` with `policy` on `model`.
pub fn ride(
    model: &RobotModel,
    policy: &PolicyData,
    condition: &Condition,
    options: &RideOptions,
) -> Ride {
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut schedule = Schedule {
        condition: *condition,
        record_s: options.record_s,
        crossing_m: crossing_m(condition.ground, condition.manoeuvre),
        transformed_at_s: None,
    };
    let (terrain, start) = build_ground(condition.ground, schedule.distance_m(), &mut rng);
    let masses = options.passenger.draw_masses(&mut rng);
    let mut world = world_at(
        model,
        terrain,
        condition.mode,
        start,
        masses,
        options.physics,
    );
    world.seat = Some(SeatAccelerometer::new());
    let controller = Controller::new(policy.policy()).with_initial_mode(condition.mode);
    let mut cl = ClosedLoop::new(
        world,
        controller,
        options.noise,
        options.passenger,
        options.seed,
    );
    let mut expert = WalkingExpert::default();
    let mut samples = Vec::new();
    let mut window_s = [f64::NAN; 2];
    let mut path_m = 0.0f64;
    let mut stopped_s = 0.0;
    let tick_s = cl.world.tick_us() as f64 * 1e-6;
    let sample_rate_hz = f64::from(options.physics.substeps) / tick_s;
    let end = loop {
        let t_s = cl.world.time_s();
        let pose = cl.world.base_pose();
        let (x, y) = (pose.translation.x, pose.translation.y);
        let yaw = rpy(pose.rotation)[2];
        if schedule.done(t_s, x) {
            break RideEnd::Done;
        }
        if t_s >= schedule.limit_s() {
            break RideEnd::TimeLimit;
        }
        let command = schedule.command(t_s, y, yaw);
        let (row, _) = drive(&mut cl, options.driver, &mut expert, &command, tick_s);
        let tick_samples = cl
            .world
            .seat
            .as_mut()
            .map(SeatAccelerometer::take)
            .unwrap_or_default();
        if schedule.records(t_s, x) {
            if samples.is_empty() {
                window_s[0] = t_s;
            }
            window_s[1] = t_s + tick_s;
            samples.extend(tick_samples);
            let after = cl.world.base_pose().translation;
            path_m += f64::from(((after.x - x).powi(2) + (after.y - y).powi(2)).sqrt());
        }
        let target = other(condition.mode);
        if condition.manoeuvre == Manoeuvre::Transform
            && schedule.transformed_at_s.is_none()
            && row.status.mode == target
            && row.status.state == ModeState::of(target)
        {
            schedule.transformed_at_s = Some(cl.world.time_s());
        }
        if cl.fallen() {
            break RideEnd::Fell;
        }
        stopped_s = if row.status.action >= Action::SafeStop {
            stopped_s + tick_s
        } else {
            0.0
        };
        if stopped_s >= STOPPED_AFTER_S {
            break RideEnd::Stopped;
        }
    };
    let duration_s = window_s[1] - window_s[0];
    Ride {
        condition: *condition,
        seed: options.seed,
        end,
        sample_rate_hz,
        window_s,
        samples,
        mean_speed_m_s: if duration_s > 0.0 {
            path_m / duration_s
        } else {
            0.0
        },
    }
}
