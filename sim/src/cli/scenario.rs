//! The default job: one scenario with the controller (or the walking expert) in the loop, written
//! to a run folder, or the course or the staircase over a batch of seeds.

use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

use sim::course::CourseEnd;
use sim::scenario::{Driver, RunOptions, ScenarioKind, Summary, TickObserver, run_observed};
use sim::staircase::{FlightPhase, StaircaseOptions};
use sim_core::SimError;
use sim_core::policy_io::shown_path;
use sim_core::robot::RobotModel;

use super::conditions::{ConditionsArgs, LoadedPolicy, PolicyArgs};
use super::progress_bar;

/// The largest batch whose per-seed table is printed as well as written to `batch.md`.
const PRINTED_SEED_TABLE_MAX: usize = 100;

/// The scenario run's options.
#[derive(clap::Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Scenario to run.
    #[arg(long, value_enum, default_value = "course")]
    scenario: ScenarioKind,
    /// Seed of every random choice (terrain, passenger, noise).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The course or the staircase over a batch of seeds, `A..B` (both included): prints how each
    /// run ended, where the falls were and why, the progress and the times, and writes `batch.md`,
    /// `batch.csv` and `batch.json` (no traces; run one seed alone for its trace).
    #[arg(long, conflicts_with = "seed")]
    seeds: Option<String>,
    #[command(flatten)]
    policy: PolicyArgs,
    /// Run folder (default: runs/<scenario>-seed<seed>, or runs/<scenario>-seeds<A>-<B>).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    conditions: ConditionsArgs,
    /// The course's speed towards the goal in its walking areas, m/s (the reference's is 1.0;
    /// wheeled areas keep it).
    #[arg(long, default_value_t = sim::course::COURSE_WALKING_SPEED_M_S, value_parser = walking_speed)]
    course_walking_speed: f32,
    /// The course with the mode left to the robot (`--scenario course`): no stops at the area
    /// thresholds and no requested mode, the controller's mode selector chooses from the height
    /// scan (`docs/design.md`, "Mode selection").
    #[arg(long)]
    autonomous: bool,
    /// The staircase's riser, m (`--scenario staircase`; negative: a sunken landing, down first).
    #[arg(long, default_value_t = 0.18, allow_hyphen_values = true, value_parser = riser)]
    riser: f32,
    /// The staircase batch's risers, m, comma-separated (`--scenario staircase --seeds A..B`;
    /// default: `--riser` alone).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = riser)]
    risers: Option<Vec<f32>>,
    /// The staircase's tread, m (`--scenario staircase`).
    #[arg(long, default_value_t = 0.28, value_parser = tread)]
    tread: f32,
    /// The staircase's forward speed, m/s (`--scenario staircase`).
    #[arg(long, default_value_t = sim::course::COURSE_WALKING_SPEED_M_S, value_parser = walking_speed)]
    staircase_speed: f32,
    /// Drive with the privileged walking expert instead of the controller and its policy (walking
    /// scenarios: stand, walk-flat, stairs, staircase).
    #[arg(long)]
    expert: bool,
    /// Also write a Rerun recording of the run to this file (one seed; open it with `rerun FILE`).
    /// Needs the lab built with its `record` feature (`cargo run --profile record -p sim --features
    /// record -- ...`).
    #[arg(long, conflicts_with = "seeds")]
    record: Option<PathBuf>,
    /// With `--scenario course --seeds A..B`: replay the batch's N worst runs (as `batch.md` lists
    /// them) with a Rerun recording each, `worst/seed<S>.rrd` in the run folder (feature `record`).
    #[arg(long, value_name = "N", requires = "seeds")]
    record_worst: Option<usize>,
}

/// A course walking speed: finite, above zero and at most the reference's 1 m/s.
fn walking_speed(text: &str) -> Result<f32, String> {
    let v: f32 = text.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v > 0.0 && v <= sim::course::COURSE_SPEED_M_S {
        Ok(v)
    } else {
        Err(format!(
            "{v} m/s: must be above 0 and at most {} m/s",
            sim::course::COURSE_SPEED_M_S
        ))
    }
}

/// A staircase riser: finite, at most 0.30 m either way and at least 0.01 m.
fn riser(text: &str) -> Result<f32, String> {
    let v: f32 = text.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && (0.01..=0.30).contains(&v.abs()) {
        Ok(v)
    } else {
        Err(format!(
            "{v} m: a riser is 0.01-0.30 m (negative: down first)"
        ))
    }
}

/// A staircase tread: within the range the tile holds.
fn tread(text: &str) -> Result<f32, String> {
    let v: f32 = text.parse().map_err(|e| format!("{e}"))?;
    let [lo, hi] = sim_core::terrain::TREAD_RANGE_M;
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} m: a tread is {lo}-{hi} m"))
    }
}

impl ScenarioArgs {
    /// The scenario's name as the command line and the run folders spell it.
    fn name(&self) -> String {
        serde_json::to_value(self.scenario)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default()
    }

    /// The run's options.
    fn options(&self) -> Result<RunOptions, SimError> {
        if self.expert
            && matches!(
                self.scenario,
                ScenarioKind::RollFlat | ScenarioKind::RollSlope | ScenarioKind::Course
            )
        {
            return Err(SimError::Config(
                "--expert walks: it drives stand, walk-flat, stairs and staircase only".into(),
            ));
        }
        Ok(RunOptions {
            course: sim::course::CourseOptions {
                walking_speed_m_s: self.course_walking_speed,
                autonomous: self.autonomous,
                ..sim::course::CourseOptions::CAREFUL_WALKING
            },
            staircase: StaircaseOptions {
                riser_m: self.riser,
                tread_m: self.tread,
                speed_m_s: self.staircase_speed,
            },
            driver: if self.expert {
                Driver::WalkingExpert
            } else {
                Driver::Controller
            },
            ..self.conditions.run_options(self.seed)
        })
    }
}

/// Runs the scenario of `args`, or its batch of seeds.
pub fn run(model: &RobotModel, args: &ScenarioArgs) -> Result<(), SimError> {
    if (args.record.is_some() || args.record_worst.is_some()) && !sim::record::AVAILABLE {
        return Err(sim::record::unavailable());
    }
    let policy = args.policy.load()?;
    let options = args.options()?;
    if let Some(seeds) = &args.seeds {
        let range = sim::course::batch::parse_seeds(seeds).map_err(SimError::Config)?;
        return match args.scenario {
            ScenarioKind::Course => run_course_batch(model, args, seeds, range, &policy, &options),
            ScenarioKind::Staircase => {
                run_staircase_batch(model, args, seeds, range, &policy, &options)
            }
            _ => Err(SimError::Config(
                "--seeds runs the course and the staircase only".into(),
            )),
        };
    }
    if policy.untrained {
        eprintln!(
            "note: no trained student in fixtures/policy yet; running the UNTRAINED seeded policy {}",
            policy.path.display()
        );
    }
    let name = args.name();
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("runs/{name}-seed{}", args.seed)));
    let bar = progress_bar(1, "{msg} [{bar:40}] {pos}/{len} ticks ({per_sec})");
    bar.set_message(format!("{name} seed {}", args.seed));
    let started = std::time::Instant::now();
    let mut recorder = args
        .record
        .as_deref()
        .map(|p| sim::record::Recorder::create(p, model))
        .transpose()?;
    let mut unrecorded = sim::scenario::Unobserved;
    let observer: &mut dyn TickObserver = match recorder.as_mut() {
        Some(r) => r,
        None => &mut unrecorded,
    };
    let result = run_observed(
        args.scenario,
        model,
        &policy.data,
        &options,
        &mut |done, total| {
            if done == 0 {
                bar.set_length(total as u64);
            }
            bar.set_position(done as u64 + 1);
        },
        observer,
    );
    let recorded = recorder.map(sim::record::Recorder::close).transpose()?;
    bar.finish_and_clear();
    sim::report::write_run(&out, &result)?;
    print_summary(
        &name,
        &policy.path,
        &result.summary,
        started.elapsed().as_secs_f64(),
    );
    println!("run folder    {}", out.display());
    if let Some(path) = recorded {
        println!(
            "recording     {} (open it: rerun {})",
            path.display(),
            path.display()
        );
    }
    Ok(())
}

/// Prints a run's summary, one figure per line.
fn print_summary(name: &str, policy_path: &Path, s: &Summary, wall_s: f64) {
    println!(
        "scenario      {name} (seed {}, policy {})",
        s.seed,
        policy_path.display()
    );
    println!("simulated     {:.2} s in {wall_s:.2} s wall", s.time_s);
    println!(
        "distance      {:.2} m (displacement {:.2} m, mean speed {:.2} m/s)",
        s.distance_m, s.displacement_m, s.mean_speed_m_s
    );
    println!(
        "fell          {}",
        s.fall
            .map_or("no".to_string(), |f| format!("yes, at {:.2} s", f.time_s))
    );
    println!(
        "tracking RMS  {:.3} m/s, yaw rate {:.3} rad/s; fault ticks {}",
        s.tracking_rms_m_s, s.yaw_rate_rms_rad_s, s.fault_ticks
    );
    let a = s.action_ticks;
    println!(
        "fail-safe     ticks none {} / warn {} / hold {} / safe stop {} / damp {}; {} transformations",
        a[0], a[1], a[2], a[3], a[4], s.transformations
    );
    println!("passenger     {:.1} kg", s.passenger_kg);
    if let Some(o) = &s.staircase {
        let up = o.riser_m >= 0.0;
        let secs = |t: Option<f64>| t.map_or("not finished".to_string(), |t| format!("{t:.1} s"));
        println!(
            "staircase     riser {:.2} m, tread {:.2} m: {} ({}); {} {}, {} {}",
            o.riser_m,
            o.tread_m,
            o.end.name(),
            o.end_phase.name(up),
            FlightPhase::FirstFlight.name(up),
            secs(o.first_flight_s),
            FlightPhase::SecondFlight.name(up),
            secs(o.second_flight_s),
        );
    }
    print_course_summary(s);
}

/// Prints the course's lines of a run's summary (none for other scenarios).
fn print_course_summary(s: &Summary) {
    let Some(c) = &s.course else {
        return;
    };
    println!(
        "course        {:.2} m along +y, {}",
        c.progress_m,
        match (c.success(), c.goal_time_s) {
            (true, Some(t)) => format!("goal line crossed at {t:.2} s without a fall"),
            _ => format!(
                "goal not reached ({})",
                match c.end {
                    CourseEnd::Fell => "fell",
                    CourseEnd::Stopped => "stopped in a latched safe stop",
                    _ => "time limit",
                }
            ),
        }
    );
    let m: Vec<String> = c
        .mode_agreement
        .iter()
        .map(|f| {
            if f.is_nan() {
                "-".into()
            } else {
                format!("{:.0}%", 100.0 * f)
            }
        })
        .collect();
    println!(
        "mode per area {} (ticks in the recommended mode)",
        m.join(" ")
    );
    let ride: Vec<String> = c
        .ride
        .iter()
        .map(|r| format!("{} {:?} {:.2}", r.area, r.mode, r.a_v_m_s2))
        .collect();
    println!(
        "seat a_v      {} m/s^2 (area, mode, ISO 2631-1 vibration total over the area's ride, its start and stop included)",
        ride.join(", ")
    );
}

/// `--seeds A..B`: the course over a batch of seeds.
fn run_course_batch(
    model: &RobotModel,
    args: &ScenarioArgs,
    seeds: &str,
    range: RangeInclusive<u64>,
    policy: &LoadedPolicy,
    options: &RunOptions,
) -> Result<(), SimError> {
    let name = args.name();
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "runs/{name}-seeds{}-{}",
            range.start(),
            range.end()
        ))
    });
    let bar = progress_bar(
        range.end() - range.start() + 1,
        "{msg} [{bar:40}] {pos}/{len} runs ({elapsed})",
    );
    bar.set_message(format!("{name} seeds {seeds}"));
    let started = std::time::Instant::now();
    let batch =
        sim::course::batch::run_course_batch(model, &policy.data, options, range, &|| bar.inc(1));
    bar.finish_and_clear();
    write_batch_files(&out, &batch.to_csv(), &batch)?;
    let heading = format!(
        "{name} over seeds {seeds}, policy {}",
        shown_path(&policy.path)
    );
    sim_core::error::write_file(&out.join("batch.md"), format!("{heading}\n\n{batch}\n"))?;
    println!("{heading}");
    if batch.runs.len() <= PRINTED_SEED_TABLE_MAX {
        println!("{batch}");
    } else {
        println!("(the per-seed table is in batch.md)\n{}", batch.figures());
    }
    println!(
        "wall time            {:.1} s; run folder {}",
        started.elapsed().as_secs_f64(),
        out.display()
    );
    let mut recorded = Vec::new();
    for run in batch.worst_runs(args.record_worst.unwrap_or(0)) {
        let name = format!("worst/seed{}.rrd", run.seed);
        let path = out.join(&name);
        let options = RunOptions {
            seed: run.seed,
            ..*options
        };
        record_run(ScenarioKind::Course, model, policy, &options, &path)?;
        println!(
            "recording            {} (open it: rerun {})",
            path.display(),
            path.display()
        );
        recorded.push(format!("[seed {}]({name})", run.seed));
    }
    let recordings = if recorded.is_empty() {
        "No recordings (`--record-worst N` replays the N worst runs with one each).".to_string()
    } else {
        format!(
            "Recordings of the worst runs (open one with `rerun FILE`): {}.",
            recorded.join(", ")
        )
    };
    let markdown = format!(
        "# {heading}\n\n```text\n{}\n```\n\n{recordings}\n\n## Every run\n\n{}\n",
        batch.figures(),
        batch.seed_table()
    );
    sim::html::write_report(&out, &heading, &markdown)?;
    Ok(())
}

/// One run of `kind` recorded to `path` (the batches' replays of chosen seeds).
fn record_run(
    kind: ScenarioKind,
    model: &RobotModel,
    policy: &LoadedPolicy,
    options: &RunOptions,
    path: &Path,
) -> Result<PathBuf, SimError> {
    let mut recorder = sim::record::Recorder::create(path, model)?;
    run_observed(
        kind,
        model,
        &policy.data,
        options,
        &mut |_, _| {},
        &mut recorder,
    );
    recorder.close()
}

/// `--scenario staircase --seeds A..B [--risers R,...]`.
fn run_staircase_batch(
    model: &RobotModel,
    args: &ScenarioArgs,
    seeds: &str,
    range: RangeInclusive<u64>,
    policy: &LoadedPolicy,
    options: &RunOptions,
) -> Result<(), SimError> {
    let name = args.name();
    let risers = args.risers.clone().unwrap_or_else(|| vec![args.riser]);
    let driver = if args.expert {
        "walking-expert".to_string()
    } else {
        shown_path(&policy.path)
    };
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "runs/{name}-seeds{}-{}{}",
            range.start(),
            range.end(),
            if args.expert { "-expert" } else { "" }
        ))
    });
    let runs = (range.end() - range.start() + 1) * risers.len() as u64;
    let bar = progress_bar(runs, "{msg} [{bar:40}] {pos}/{len} runs ({elapsed})");
    bar.set_message(format!("{name} seeds {seeds}"));
    let started = std::time::Instant::now();
    let batch = sim::staircase::batch::run_staircase_batch(
        model,
        &policy.data,
        options,
        &risers,
        range,
        &|| bar.inc(1),
    );
    bar.finish_and_clear();
    write_batch_files(&out, &batch.to_csv(), &batch)?;
    let heading = format!(
        "{name} over seeds {seeds}, {driver}, {:.2} m/s asked, noise {}",
        options.staircase.speed_m_s,
        if args.conditions.noise { "on" } else { "off" },
    );
    let table = batch.to_markdown(options.staircase.tread_m);
    sim_core::error::write_file(&out.join("batch.md"), format!("{heading}\n\n{table}"))?;
    sim::html::write_report(&out, &heading, &format!("# {heading}\n\n{table}"))?;
    println!("{heading}\n\n{table}");
    println!(
        "wall time {:.1} s; run folder {}",
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

/// Writes a batch's `batch.csv` and `batch.json` into `out` (created if missing).
fn write_batch_files(out: &Path, csv: &str, batch: &impl serde::Serialize) -> Result<(), SimError> {
    sim_core::error::create_dir(out)?;
    sim_core::error::write_file(&out.join("batch.csv"), csv)?;
    let json =
        serde_json::to_string_pretty(batch).map_err(|e| SimError::encode("batch.json", e))?;
    sim_core::error::write_file(&out.join("batch.json"), json)
}
