//! Named, seeded, reproducible scenarios: terrain, start, command schedule, duration, metrics.

use controller::frame::Command;
use controller::layout::LocomotionMode;
use controller::mode::ModeState;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::comfort::course::area_rides;
use crate::course::{
    COURSE_STOPPED_AFTER_S, COURSE_TIME_LIMIT_S, CourseEnd, CourseOptions, CourseSummary,
    CourseSwitcher, goal_command, mode_agreement,
};
use crate::staircase::{
    FlightTracker, STAIRCASE_TIME_LIMIT_S, StaircaseEnd, StaircaseOptions, StaircaseOutcome,
    staircase_command, staircase_start, staircase_terrain,
};
use experts::walking::{WalkingExpert, WalkingTick};
use sim_core::closed_loop::{ClosedLoop, FallCause, TraceRow};
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::PolicyData;
use sim_core::robot::RobotModel;
use sim_core::seat::SeatAccelerometer;
use sim_core::sensors::SensorNoise;
use sim_core::spawn::{actuator_frame, world_at};
use sim_core::terrain::{
    COURSE_GOAL_Y_M, COURSE_START_Y_M, ROUGH_SET, Staircase, SubTerrain, Terrain, Tile,
    course_column_at, course_terrain,
};
use sim_core::world::{PhysicsConfig, SimWorld};

/// The scenarios `cargo run -p sim -- --scenario NAME` knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScenarioKind {
    /// Stand still in the walking posture on flat ground, 10 s.
    Stand,
    /// Walk forward at 0.5 m/s on flat ground, 20 s.
    WalkFlat,
    /// Roll forward at 1.0 m/s on flat ground, 20 s.
    RollFlat,
    /// Roll up a 0.3 pyramid slope at 0.5 m/s, 20 s.
    RollSlope,
    /// Walk out of an inverted pyramid of 0.10 m stairs at 0.3 m/s, 20 s.
    Stairs,
    /// A straight building staircase (`--riser`, `--tread`): up a flight of eight risers, across the
    /// landing, down the other flight; success when the base reaches the exit without a fall
    /// ([`crate::staircase`]).
    Staircase,
    /// The long course (REFERENCE 5.6): goal tracking at 1.0 m/s, mode switches at the area
    /// boundaries; success when the robot crosses the goal line (y = 36 m) without a fall, within
    /// [`COURSE_TIME_LIMIT_S`].
    Course,
}

/// How a run is set up besides the scenario.
#[derive(Clone, Copy, Debug)]
pub struct RunOptions {
    /// Seed of every random choice (terrain, passenger, noise).
    pub seed: u64,
    /// Sensor noise.
    pub noise: SensorNoise,
    /// Passenger randomisation and disturbances.
    pub passenger: PassengerConfig,
    /// Physics settings.
    pub physics: PhysicsConfig,
    /// Stop at the first fall.
    pub stop_on_fall: bool,
    /// How the course is driven (the reference's way by default).
    pub course: CourseOptions,
    /// The staircase scenario's stairs and speed.
    pub staircase: StaircaseOptions,
    /// What drives the robot: the controller with its policy, or the privileged walking expert.
    pub driver: Driver,
}

/// What drives the robot in a scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Driver {
    /// The controller with the policy file (the product).
    Controller,
    /// The privileged walking expert ([`experts::walking::WalkingExpert`]) in the
    /// controller's place, reading the true state; walking scenarios only (it cannot transform).
    WalkingExpert,
}

impl Default for RunOptions {
    /// Seed 1, no sensor noise (evaluation), the reference passenger randomisation and disturbances,
    /// the course with its walking areas at [`crate::course::COURSE_WALKING_SPEED_M_S`].
    fn default() -> Self {
        Self {
            seed: 1,
            noise: SensorNoise::NONE,
            passenger: PassengerConfig::REFERENCE,
            physics: PhysicsConfig::default(),
            stop_on_fall: true,
            course: CourseOptions::CAREFUL_WALKING,
            staircase: StaircaseOptions::default(),
            driver: Driver::Controller,
        }
    }
}

/// What a run measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Scenario.
    pub scenario: ScenarioKind,
    /// Seed.
    pub seed: u64,
    /// Simulated time, s.
    pub time_s: f64,
    /// Path length of the base in the plane, m.
    pub distance_m: f32,
    /// Straight-line displacement in the plane, m.
    pub displacement_m: f32,
    /// The fall, if the robot fell.
    pub fall: Option<Fall>,
    /// Mean planar speed, m/s.
    pub mean_speed_m_s: f32,
    /// RMS of the planar velocity tracking error while a non-zero command was given, m/s.
    pub tracking_rms_m_s: f32,
    /// RMS of the yaw-rate tracking error, rad/s.
    pub yaw_rate_rms_rad_s: f32,
    /// Ticks with a controller fault.
    pub fault_ticks: u32,
    /// Ticks per fail-safe action (none, warn, hold, safe stop, damp).
    pub action_ticks: [u32; 5],
    /// The first tick on which the fail-safe stopped the robot (a safe stop or worse), if any.
    pub first_stop: Option<StopEvent>,
    /// Transformations the mode manager completed.
    pub transformations: u32,
    /// Passenger mass, kg.
    pub passenger_kg: f32,
    /// For the course: its row, progress, end and modes.
    pub course: Option<CourseSummary>,
    /// For the staircase: how far it got, how it ended and the time per flight.
    pub staircase: Option<StaircaseOutcome>,
}

impl Summary {
    /// Whether the robot fell.
    pub fn fell(&self) -> bool {
        self.fall.is_some()
    }
}

/// A fall: when, why, where, and what was driving.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Fall {
    /// When the fall check first held, s.
    pub time_s: f64,
    /// Why: the first test of [`ClosedLoop::fallen`] that held.
    pub cause: FallCause,
    /// The base's position in the plane then, m.
    pub base_xy_m: [f32; 2],
    /// The mode the robot was in.
    pub mode: LocomotionMode,
    /// What drove the joints (the fail-safe's stop often starts just before the body lands).
    pub state: ModeState,
}

/// The fail-safe's first stop in a run: when, and the condition that raised it. The stop latches,
/// so this is the stop a latched-stop ending (or a fall that follows a stop) comes from.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StopEvent {
    /// Simulated time of the first tick at [`controller::failsafe::Action::SafeStop`] or above, s.
    pub time_s: f64,
    /// The condition reported with it (`None` when the controller reported none).
    pub reason: Option<controller::failsafe::Condition>,
}

impl StopEvent {
    /// The condition by its name in the controller (`unreported` for none).
    pub fn reason_name(&self) -> String {
        self.reason
            .map_or_else(|| "unreported".into(), |c| format!("{c:?}"))
    }
}

/// A finished run.
pub struct RunResult {
    /// Per-tick trace.
    pub rows: Vec<TraceRow>,
    /// Measurements.
    pub summary: Summary,
}

struct Setup {
    terrain: Terrain,
    start: [f32; 3],
    mode: LocomotionMode,
    duration_s: f64,
    course_row_x: Option<f32>,
    course_difficulty: Option<f32>,
    stairs: Option<Staircase>,
}

fn setup(kind: ScenarioKind, options: &RunOptions, rng: &mut ChaCha8Rng) -> Setup {
    let flat = |mode, duration_s| Setup {
        terrain: Terrain::flat(),
        start: [0.0, 0.0, 0.0],
        mode,
        duration_s,
        course_row_x: None,
        course_difficulty: None,
        stairs: None,
    };
    match kind {
        ScenarioKind::Stand => flat(LocomotionMode::Walking, 10.0),
        ScenarioKind::WalkFlat => flat(LocomotionMode::Walking, 20.0),
        ScenarioKind::RollFlat => flat(LocomotionMode::Wheeled, 20.0),
        ScenarioKind::RollSlope => Setup {
            terrain: Terrain::single(Tile::generate(
                SubTerrain::PyramidSlope,
                0.75,
                [0.0, 0.0],
                &ROUGH_SET,
                rng,
            )),
            start: [-4.6, 0.0, 0.0],
            mode: LocomotionMode::Wheeled,
            duration_s: 20.0,
            course_row_x: None,
            course_difficulty: None,
            stairs: None,
        },
        ScenarioKind::Stairs => {
            // Step height 0.01 + d 0.11 = 0.10 m at d = 0.818.
            let tile = Tile::generate(
                SubTerrain::InvertedPyramidStairs,
                0.818,
                [0.0, 0.0],
                &ROUGH_SET,
                rng,
            );
            Setup {
                terrain: Terrain::single(tile),
                start: [0.0, 0.0, 0.0],
                mode: LocomotionMode::Walking,
                duration_s: 20.0,
                course_row_x: None,
                course_difficulty: None,
                stairs: None,
            }
        }
        ScenarioKind::Staircase => {
            let (terrain, stairs) = staircase_terrain(&options.staircase);
            Setup {
                terrain,
                start: staircase_start(&stairs, rng),
                mode: LocomotionMode::Walking,
                duration_s: STAIRCASE_TIME_LIMIT_S,
                course_row_x: None,
                course_difficulty: None,
                stairs: Some(stairs),
            }
        }
        ScenarioKind::Course => {
            let row = rand::RngExt::random_range(rng, 0..10u32);
            let (terrain, x, difficulty) = course_terrain(row, rng);
            let jitter = |rng: &mut ChaCha8Rng| rand::RngExt::random_range(rng, -0.5f32..0.5);
            let (dx, dy) = (jitter(rng), jitter(rng));
            Setup {
                terrain,
                start: [x + dx, COURSE_START_Y_M + dy, core::f32::consts::FRAC_PI_2],
                mode: LocomotionMode::Wheeled,
                duration_s: COURSE_TIME_LIMIT_S,
                course_row_x: Some(x),
                course_difficulty: Some(difficulty),
                stairs: None,
            }
        }
    }
}

/// Runs `kind` with `policy` on `model`.
pub fn run(
    kind: ScenarioKind,
    model: &RobotModel,
    policy: &PolicyData,
    options: &RunOptions,
) -> RunResult {
    run_with_progress(kind, model, policy, options, &mut |_, _| {})
}

/// How a scenario run ended, as its loop saw it.
#[derive(Default)]
struct Ending {
    fall_time_s: Option<f64>,
    fall_cause: Option<FallCause>,
    course_end: Option<CourseEnd>,
    goal_time_s: Option<f64>,
    staircase_end: Option<StaircaseEnd>,
}

/// The operator's command of `kind` at this tick (the course's goal tracking and area switches,
/// the staircase's heading hold, or a scenario's fixed command).
fn command_now(
    kind: ScenarioKind,
    options: &RunOptions,
    course_row_x: Option<f32>,
    switcher: &mut CourseSwitcher,
    cl: &ClosedLoop<'_>,
) -> Command {
    let pose = cl.world.base_pose();
    let walking = |vx_m_s| Command {
        vx_m_s,
        ..Command::idle(LocomotionMode::Walking)
    };
    let wheeled = |vx_m_s| Command {
        vx_m_s,
        ..Command::idle(LocomotionMode::Wheeled)
    };
    match kind {
        ScenarioKind::Stand => Command::idle(LocomotionMode::Walking),
        ScenarioKind::WalkFlat => walking(0.5),
        ScenarioKind::RollFlat => wheeled(1.0),
        ScenarioKind::RollSlope => wheeled(0.5),
        ScenarioKind::Stairs => walking(0.3),
        ScenarioKind::Staircase => {
            let yaw = sim_core::closed_loop::rpy(pose.rotation)[2];
            let [vx_m_s, vy_m_s, yaw_rate_rad_s] =
                staircase_command(options.staircase.speed_m_s, yaw);
            Command {
                vx_m_s,
                vy_m_s,
                yaw_rate_rad_s,
                ..Command::idle(LocomotionMode::Walking)
            }
        }
        ScenarioKind::Course => goal_command(&options.course, course_row_x, switcher, cl),
    }
}

/// One tick under `command`, driven by the controller or, for [`Driver::WalkingExpert`], by
/// `expert` in its place; the expert's decisions (its footholds) with it.
pub(crate) fn drive(
    cl: &mut ClosedLoop<'_>,
    driver: Driver,
    expert: &mut WalkingExpert,
    command: &Command,
    tick_s: f64,
) -> (TraceRow, Option<WalkingTick>) {
    match driver {
        Driver::Controller => (cl.tick(command), None),
        Driver::WalkingExpert => {
            let mut decided = None;
            let row = cl.tick_driven(command, &mut |world, c| {
                let v = if c.stop {
                    [0.0; 3]
                } else {
                    [c.vx_m_s, c.vy_m_s, c.yaw_rate_rad_s]
                };
                let tick = expert.tick(world, v, tick_s as f32);
                decided = Some(tick);
                actuator_frame(&tick.targets, LocomotionMode::Walking)
            });
            (row, decided)
        }
    }
}

/// Sees a closed-loop run as it goes (a scenario, a fault trial; the recorder of `sim::record`):
/// the world as built, then every tick.
pub trait TickObserver {
    /// Before the first tick, with the world as built and what the run is (a line of text).
    fn start(&mut self, world: &SimWorld, what: &str);
    /// After each tick: the loop, the tick's trace row and, where the walking expert drives, what
    /// it decided.
    fn tick(&mut self, cl: &ClosedLoop<'_>, row: &TraceRow, expert: Option<&WalkingTick>);
    /// After the last tick, with the run's summary as JSON.
    fn finish(&mut self, summary_json: &str);
}

/// Observes nothing.
pub struct Unobserved;

impl TickObserver for Unobserved {
    fn start(&mut self, _: &SimWorld, _: &str) {}
    fn tick(&mut self, _: &ClosedLoop<'_>, _: &TraceRow, _: Option<&WalkingTick>) {}
    fn finish(&mut self, _: &str) {}
}

/// [`run`], calling `progress(done, total)` every tick.
pub fn run_with_progress(
    kind: ScenarioKind,
    model: &RobotModel,
    policy: &PolicyData,
    options: &RunOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> RunResult {
    run_observed(kind, model, policy, options, progress, &mut Unobserved)
}

/// [`run_with_progress`], showing the run to `observer` as it goes.
pub fn run_observed(
    kind: ScenarioKind,
    model: &RobotModel,
    policy: &PolicyData,
    options: &RunOptions,
    progress: &mut dyn FnMut(usize, usize),
    observer: &mut dyn TickObserver,
) -> RunResult {
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut s = setup(kind, options, &mut rng);
    let walking_only = kind == ScenarioKind::Course && options.course.walking_only;
    if walking_only {
        s.mode = LocomotionMode::Walking;
    }
    let masses = options.passenger.draw_masses(&mut rng);
    let mut world = world_at(model, s.terrain, s.mode, s.start, masses, options.physics);
    // The course's ride is measured at the seat, per area (`comfort::course`).
    if kind == ScenarioKind::Course {
        world.seat = Some(SeatAccelerometer::new());
    }
    // The mode selector is told the scan's noise (it low-passes a noisy scan).
    let controller = controller::Controller::new(policy.policy())
        .with_initial_mode(s.mode)
        .with_scan_noise_m(options.noise.height_m);
    let mut cl = ClosedLoop::new(
        world,
        controller,
        options.noise,
        options.passenger,
        options.seed,
    );
    let tick_s = f64::from(options.physics.dt_s) * f64::from(options.physics.substeps);
    let ticks = (s.duration_s / tick_s).round() as usize;
    let mut switcher = CourseSwitcher::new(s.mode, walking_only);
    let mut rows = Vec::with_capacity(ticks);
    let mut seat = Vec::new();
    let mut ending = Ending::default();
    let mut stopped_ticks = 0usize;
    let mut flights = s.stairs.map(FlightTracker::new);
    let mut expert = WalkingExpert::default();
    let what = format!(
        "scenario {kind:?}, seed {}, driver {:?}",
        options.seed, options.driver
    );
    observer.start(&cl.world, &what);
    for tick in 0..ticks {
        progress(tick, ticks);
        let command = command_now(kind, options, s.course_row_x, &mut switcher, &cl);
        let (row, decided) = drive(&mut cl, options.driver, &mut expert, &command, tick_s);
        observer.tick(&cl, &row, decided.as_ref());
        if let Some(accelerometer) = cl.world.seat.as_mut() {
            seat.push(accelerometer.take());
        }
        let stopped = row.status.action >= controller::failsafe::Action::SafeStop;
        stopped_ticks = if stopped { stopped_ticks + 1 } else { 0 };
        let stopped_long = stopped_ticks as f64 * tick_s >= COURSE_STOPPED_AFTER_S;
        rows.push(row);
        if ending.fall_time_s.is_none()
            && let Some(cause) = cl.fall_cause()
        {
            ending.fall_time_s = Some(cl.world.time_s());
            ending.fall_cause = Some(cause);
            ending.course_end.get_or_insert(CourseEnd::Fell);
            if options.stop_on_fall {
                break;
            }
        }
        if let Some(tracker) = flights.as_mut() {
            if tracker.update(cl.world.time_s(), cl.world.base_pose().translation.x) {
                ending.staircase_end = Some(StaircaseEnd::Exit);
                break;
            } else if stopped_long {
                ending.staircase_end = Some(StaircaseEnd::Stopped);
                break;
            }
        }
        if kind == ScenarioKind::Course && ending.course_end.is_none() {
            if cl.world.base_pose().translation.y >= COURSE_GOAL_Y_M {
                ending.goal_time_s = Some(cl.world.time_s());
                ending.course_end = Some(CourseEnd::Goal);
                break;
            }
            if stopped_long {
                ending.course_end = Some(CourseEnd::Stopped);
                break;
            }
        }
    }
    let start_y = s.course_row_x.map(|_| s.start[1]);
    let context = RunContext {
        kind,
        seed: options.seed,
        course_start_y: start_y,
        course_difficulty: s.course_difficulty,
        passenger_kg: masses.passenger_kg,
    };
    let seat_rate_hz = f64::from(options.physics.substeps) / tick_s;
    let mut summary = context.summary(&rows, ending, flights.as_ref());
    if let Some(course) = summary.course.as_mut() {
        course.ride = area_rides(&rows, &seat, seat_rate_hz);
    }
    observer.finish(&serde_json::to_string_pretty(&summary).unwrap_or_default());
    RunResult { rows, summary }
}

/// What a run's summary needs besides its trace and its ending.
struct RunContext {
    kind: ScenarioKind,
    seed: u64,
    course_start_y: Option<f32>,
    course_difficulty: Option<f32>,
    passenger_kg: f32,
}

impl RunContext {
    /// The summary of a run that ended as `ending` says.
    fn summary(
        &self,
        rows: &[TraceRow],
        ending: Ending,
        flights: Option<&FlightTracker>,
    ) -> Summary {
        let mut summary = summarise(self.kind, self.seed, rows, self.passenger_kg);
        let fall_row = ending
            .fall_time_s
            .and_then(|t| rows.iter().rev().find(|r| r.t_s <= t));
        summary.fall = match (ending.fall_time_s, ending.fall_cause, fall_row) {
            (Some(time_s), Some(cause), Some(r)) => Some(Fall {
                time_s,
                cause,
                base_xy_m: [r.base_m[0], r.base_m[1]],
                mode: r.status.mode,
                state: r.status.state,
            }),
            _ => None,
        };
        if let Some(tracker) = flights {
            let x = fall_row.or(rows.last()).map_or(0.0, |r| r.base_m[0]);
            let end = match (ending.fall_time_s, ending.staircase_end) {
                (Some(_), _) => StaircaseEnd::Fell,
                (None, Some(end)) => end,
                (None, None) => StaircaseEnd::TimeLimit,
            };
            summary.staircase = Some(tracker.outcome(end, x, fall_row.map(|r| r.status.state)));
        }
        if let (ScenarioKind::Course, Some(start_y)) = (self.kind, self.course_start_y) {
            summary.course = Some(CourseSummary {
                difficulty: self.course_difficulty.unwrap_or(0.0),
                progress_m: rows.last().map_or(0.0, |r| r.base_m[1]) - start_y,
                end: ending.course_end.unwrap_or(CourseEnd::TimeLimit),
                goal_time_s: ending.goal_time_s,
                fall_terrain: fall_row.and_then(|r| course_column_at(r.base_m[1])),
                mode_agreement: mode_agreement(rows),
                ride: Vec::new(),
                switches: crate::course::mode_switches(rows),
            });
        }
        summary
    }
}

fn summarise(kind: ScenarioKind, seed: u64, rows: &[TraceRow], passenger_kg: f32) -> Summary {
    let mut distance = 0.0;
    for w in rows.windows(2) {
        distance += ((w[1].base_m[0] - w[0].base_m[0]).powi(2)
            + (w[1].base_m[1] - w[0].base_m[1]).powi(2))
        .sqrt();
    }
    let (first, last) = (rows.first(), rows.last());
    let displacement = match (first, last) {
        (Some(a), Some(b)) => {
            ((b.base_m[0] - a.base_m[0]).powi(2) + (b.base_m[1] - a.base_m[1]).powi(2)).sqrt()
        }
        _ => 0.0,
    };
    let time_s = last.map_or(0.0, |r| r.t_s);
    let moving: Vec<&TraceRow> = rows
        .iter()
        .filter(|r| r.command.iter().any(|c| c.abs() > 1e-6))
        .collect();
    let rms = |f: &dyn Fn(&TraceRow) -> f32| {
        if moving.is_empty() {
            0.0
        } else {
            (moving.iter().map(|r| f(r).powi(2)).sum::<f32>() / moving.len() as f32).sqrt()
        }
    };
    let tracking = rms(&|r| {
        ((r.body_vel[0] - r.command[0]).powi(2) + (r.body_vel[1] - r.command[1]).powi(2)).sqrt()
    });
    let yaw = rms(&|r| r.body_vel[2] - r.command[2]);
    Summary {
        scenario: kind,
        seed,
        time_s,
        distance_m: distance,
        displacement_m: displacement,
        fall: None,
        mean_speed_m_s: if time_s > 0.0 {
            distance / time_s as f32
        } else {
            0.0
        },
        tracking_rms_m_s: tracking,
        yaw_rate_rms_rad_s: yaw,
        fault_ticks: rows.iter().filter(|r| r.status.fault.is_some()).count() as u32,
        action_ticks: core::array::from_fn(|a| {
            rows.iter()
                .filter(|r| r.status.action as usize == a)
                .count() as u32
        }),
        first_stop: rows
            .iter()
            .find(|r| r.status.action >= controller::failsafe::Action::SafeStop)
            .map(|r| StopEvent {
                time_s: r.t_s,
                reason: r.status.reason,
            }),
        transformations: rows
            .windows(2)
            .filter(|w| w[0].status.mode != w[1].status.mode)
            .count() as u32,
        course: None,
        passenger_kg,
        staircase: None,
    }
}
