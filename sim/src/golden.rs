//! Golden traces (`fixtures/golden/*.postcard`; `docs/design.md`, "Golden traces"): short closed-loop
//! runs with the shipped student and fixed seeds, stored tick by tick, so that a change of behaviour
//! between commits fails a test instead of passing unseen.
//!
//! A trace holds, per control tick, the time, the sensor frame the controller was given, the
//! operator's command, the controller's output and a CRC-32 of that output's wire form. Two replays
//! check it:
//! - **controller only** ([`replay_controller`]): the recorded frames and commands into a fresh
//!   [`controller::Controller`]; the outputs must match bit for bit on every target (the HIL bench
//!   replays one through the firmware too);
//! - **closed loop** ([`record`] again): the simulator and the controller together; the frames and
//!   outputs must match bit for bit on the same target (rapier's floating point is not pinned across
//!   CPUs).
//!
//! `cargo run --release -p sim -- golden --bless` writes them anew and prints what changed.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use controller::frame::{ActuatorFrame, Command};
use controller::layout::LocomotionMode;
use controller::time::Instant;

pub use sim_core::golden_trace::{
    GOLDEN_FORMAT_VERSION, GoldenTick, GoldenTrace, crc32, load, save,
};
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::PolicyData;
use sim_core::robot::RobotModel;
use sim_core::sensors::SensorNoise;
use sim_core::spawn::flat_closed_loop;

/// The stories the traces tell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Story {
    /// Stand 2 s in the walking posture.
    Stand,
    /// Walk forward at 0.5 m/s for 5 s.
    WalkFlat,
    /// Roll forward at 1.0 m/s for 5 s.
    RollFlat,
    /// Transform from wheeled to walking (5 s).
    ToWalking,
    /// Transform from walking to wheeled (5 s).
    ToWheeled,
    /// Walk at 0.5 m/s; from 1 s on the IMU's rate reads NaN: the fail-safe stops (2 s).
    NanImuWalk,
    /// Walk at 0.5 m/s; at 1 s one frame's yaw rate reads 5 rad/s: a latched stop in which the
    /// policy keeps balancing at zero command (4 s).
    SpinStopWalk,
}

/// Every story, in file order.
pub const STORIES: [Story; 7] = [
    Story::Stand,
    Story::WalkFlat,
    Story::RollFlat,
    Story::ToWalking,
    Story::ToWheeled,
    Story::NanImuWalk,
    Story::SpinStopWalk,
];

/// The tick of the [`Story::SpinStopWalk`] frame whose yaw rate reads [`SPIN_RATE_RAD_S`].
pub const SPIN_AT_TICK: u64 = 50;

/// The yaw rate of that frame, rad/s (above the 4 rad/s at which the fail-safe stops).
pub const SPIN_RATE_RAD_S: f32 = 5.0;

/// The tick from which the [`Story::NanImuWalk`] IMU fails.
pub const NAN_IMU_FROM_TICK: u64 = 50;

/// Seed of every story (terrain is flat; the seed draws the passenger and its pushes).
const STORY_SEED: u64 = 11;

impl Story {
    /// File stem.
    pub fn name(self) -> &'static str {
        match self {
            Story::Stand => "stand",
            Story::WalkFlat => "walk_flat",
            Story::RollFlat => "roll_flat",
            Story::ToWalking => "to_walking",
            Story::ToWheeled => "to_wheeled",
            Story::NanImuWalk => "nan_imu_walk",
            Story::SpinStopWalk => "spin_stop_walk",
        }
    }

    /// One sentence for the file.
    pub fn description(self) -> &'static str {
        match self {
            Story::Stand => "stand 2 s in the walking posture on flat ground",
            Story::WalkFlat => "walk forward at 0.5 m/s for 5 s on flat ground",
            Story::RollFlat => "roll forward at 1.0 m/s for 5 s on flat ground",
            Story::ToWalking => "wheeled at rest, walking requested: the transformation (5 s)",
            Story::ToWheeled => "walking at rest, wheeled requested: the transformation (6 s)",
            Story::NanImuWalk => {
                "walk at 0.5 m/s; from 1 s on the IMU's rate is NaN: frames rejected, a latched stop (2 s)"
            }
            Story::SpinStopWalk => {
                "walk at 0.5 m/s; at 1 s one frame reads a 5 rad/s yaw rate: a latched stop, the policy balancing at zero command (4 s)"
            }
        }
    }

    fn start_mode(self) -> LocomotionMode {
        match self {
            Story::RollFlat | Story::ToWalking => LocomotionMode::Wheeled,
            _ => LocomotionMode::Walking,
        }
    }

    fn ticks(self) -> usize {
        match self {
            Story::Stand | Story::NanImuWalk => 100,
            Story::SpinStopWalk => 200,
            // The student of 2026-12-25 stands still later before its settle: 5 s ended mid-move.
            Story::ToWheeled => 300,
            _ => 250,
        }
    }

    fn command(self) -> Command {
        let idle = Command::idle;
        match self {
            Story::Stand => idle(LocomotionMode::Walking),
            Story::WalkFlat | Story::NanImuWalk | Story::SpinStopWalk => Command {
                vx_m_s: 0.5,
                ..idle(LocomotionMode::Walking)
            },
            Story::RollFlat => Command {
                vx_m_s: 1.0,
                ..idle(LocomotionMode::Wheeled)
            },
            Story::ToWalking => idle(LocomotionMode::Walking),
            Story::ToWheeled => idle(LocomotionMode::Wheeled),
        }
    }
}

fn output_crc(out: &ActuatorFrame) -> u32 {
    crc32(&postcard::to_allocvec(out).unwrap_or_default())
}

/// Whether `a` and `b` have the same postcard form: equal bit for bit, NaN payloads included
/// (`PartialEq` calls no NaN equal to itself).
fn same_bits<T: serde::Serialize>(a: &T, b: &T) -> bool {
    postcard::to_allocvec(a).ok() == postcard::to_allocvec(b).ok()
}

/// Runs `story` in the simulator with `policy` (its file `policy_bytes`) and records it.
pub fn record(
    model: &RobotModel,
    policy: &PolicyData,
    policy_bytes: &[u8],
    story: Story,
) -> GoldenTrace {
    let mode = story.start_mode();
    let masses = PassengerConfig::REFERENCE.draw_masses(&mut rand_seed(STORY_SEED));
    let mut cl = flat_closed_loop(
        model,
        policy,
        mode,
        masses,
        SensorNoise::REFERENCE,
        STORY_SEED,
    );
    if story == Story::NanImuWalk {
        cl.frame_filter = Some(Box::new(|tick, frame| {
            if tick >= NAN_IMU_FROM_TICK {
                frame.imu.angular_velocity_rad_s[0] = f32::NAN;
            }
            true
        }));
    }
    if story == Story::SpinStopWalk {
        cl.frame_filter = Some(Box::new(|tick, frame| {
            if tick == SPIN_AT_TICK {
                frame.imu.angular_velocity_rad_s[2] = SPIN_RATE_RAD_S;
            }
            true
        }));
    }
    let command = story.command();
    let ticks = (0..story.ticks())
        .map(|_| {
            let now_us = cl.world.ticks() * controller::time::CONTROL_PERIOD.total_micros();
            cl.tick(&command);
            let output = cl.last_output.expect("a tick has an output");
            GoldenTick {
                now_us,
                frame: cl.last_frame.filter(|_| cl.last_delivered),
                command,
                output,
                output_crc: output_crc(&output),
            }
        })
        .collect();
    GoldenTrace {
        format: GOLDEN_FORMAT_VERSION,
        name: story.name().into(),
        description: story.description().into(),
        initial_mode: mode,
        policy_crc: crc32(policy_bytes),
        ticks,
    }
}

fn rand_seed(seed: u64) -> rand_chacha::ChaCha8Rng {
    rand::SeedableRng::seed_from_u64(seed)
}

/// Feeds the trace's frames and commands into a fresh controller running `policy` and returns its
/// outputs.
pub fn replay_controller(trace: &GoldenTrace, policy: &PolicyData) -> Vec<ActuatorFrame> {
    let mut c = controller::Controller::new(policy.policy()).with_initial_mode(trace.initial_mode);
    trace
        .ticks
        .iter()
        .map(|t| c.step(Instant::from_micros(t.now_us), t.frame.as_ref(), &t.command))
        .collect()
}

/// The folder of the shipped traces.
pub fn golden_dir() -> PathBuf {
    sim_core::fixtures::path("golden")
}

/// The file of `story` in `dir`.
pub fn trace_path(dir: &Path, story: Story) -> PathBuf {
    dir.join(format!("{}.postcard", story.name()))
}

/// The output columns compared, by name, as `f64` values of one output.
fn output_columns(out: &ActuatorFrame) -> Vec<(String, f64)> {
    let mut cols = Vec::new();
    for (i, j) in controller::layout::JOINTS.iter().enumerate() {
        let name = j.name;
        if let Some(target) = out.position_target_rad.get(i) {
            cols.push((format!("position_target_rad[{name}]"), f64::from(*target)));
        }
        cols.push((format!("kp_nm_rad[{name}]"), f64::from(out.kp_nm_rad[i])));
        cols.push((
            format!("kd_nm_s_rad[{name}]"),
            f64::from(out.kd_nm_s_rad[i]),
        ));
    }
    for (w, v) in out.wheel_velocity_target_rad_s.iter().enumerate() {
        cols.push((format!("wheel_velocity_target_rad_s[{w}]"), f64::from(*v)));
    }
    cols.push((
        "status.stance_margin_m".into(),
        f64::from(out.status.stance_margin_m),
    ));
    cols
}

/// Where `got` departs from the trace's outputs: the first differing tick and field, and the
/// largest deviation per column over the trace; `None` when every output matches bit for bit.
pub fn compare_outputs(trace: &GoldenTrace, got: &[ActuatorFrame]) -> Option<String> {
    if got.len() != trace.ticks.len() {
        return Some(format!(
            "{}: {} ticks, the trace has {}",
            trace.name,
            got.len(),
            trace.ticks.len()
        ));
    }
    let first = trace
        .ticks
        .iter()
        .zip(got)
        .position(|(t, g)| output_crc(g) != t.output_crc || !same_bits(g, &t.output))?;
    let (expected, actual) = (&trace.ticks[first].output, &got[first]);
    let mut s = String::new();
    let _ = writeln!(s, "{}: first differing tick {first}", trace.name);
    if expected.status != actual.status {
        let _ = writeln!(
            s,
            "  status: {:?}\n     got: {:?}",
            expected.status, actual.status
        );
    }
    let (e_cols, a_cols) = (output_columns(expected), output_columns(actual));
    if let Some(((name, e), (_, a))) = e_cols
        .iter()
        .zip(&a_cols)
        .find(|((_, e), (_, a))| e.to_bits() != a.to_bits())
    {
        let _ = writeln!(s, "  first field: {name}: {e} in the trace, {a} now");
    }
    let mut worst: Vec<(String, f64)> = Vec::new();
    for (t, g) in trace.ticks.iter().zip(got) {
        for ((name, e), (_, a)) in output_columns(&t.output).into_iter().zip(output_columns(g)) {
            let d = if e.to_bits() == a.to_bits() {
                0.0
            } else {
                (e - a).abs()
            };
            match worst.iter_mut().find(|(n, _)| *n == name) {
                Some((_, w)) => *w = w.max(if d.is_nan() { f64::INFINITY } else { d }),
                None => worst.push((name, d)),
            }
        }
    }
    let _ = writeln!(s, "  largest deviation per column (columns that differ):");
    for (name, d) in worst.iter().filter(|(_, d)| *d != 0.0) {
        let _ = writeln!(s, "    {name}: {d:.3e}");
    }
    Some(s)
}

/// Where a new recording departs from the stored trace: its inputs (the closed loop's frames) first,
/// then its outputs; `None` when both match bit for bit.
pub fn compare_recordings(stored: &GoldenTrace, new: &GoldenTrace) -> Option<String> {
    if stored.ticks.len() != new.ticks.len() {
        return Some(format!(
            "{}: {} ticks recorded, the trace has {}",
            stored.name,
            new.ticks.len(),
            stored.ticks.len()
        ));
    }
    if let Some(k) = stored.ticks.iter().zip(&new.ticks).position(|(a, b)| {
        !same_bits(&a.frame, &b.frame) || !same_bits(&a.command, &b.command) || a.now_us != b.now_us
    }) {
        return Some(format!(
            "{}: the closed loop's inputs differ from tick {k} on (the simulator or the controller \
             changed behaviour); outputs:\n{}",
            stored.name,
            compare_outputs(
                stored,
                &new.ticks.iter().map(|t| t.output).collect::<Vec<_>>()
            )
            .unwrap_or_else(|| "  (outputs equal)".into())
        ));
    }
    compare_outputs(
        stored,
        &new.ticks.iter().map(|t| t.output).collect::<Vec<_>>(),
    )
}

/// A one-line summary of `trace`: ticks, the final state, safe-stop ticks.
pub fn summary(trace: &GoldenTrace) -> String {
    let last = trace.ticks.last().map(|t| t.output.status);
    let stops = trace
        .ticks
        .iter()
        .filter(|t| t.output.status.action >= controller::failsafe::Action::SafeStop)
        .count();
    format!(
        "{} ticks, ends {:?}/{:?}, {stops} ticks in a stop",
        trace.ticks.len(),
        last.map(|s| s.mode),
        last.map(|s| s.state)
    )
}
