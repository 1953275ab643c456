//! `cargo run --release -p sim`: run a scenario with the controller in the loop and write a run
//! folder; `cargo run --release -p sim -- bench`: simulator throughput.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sim::scenario::{CourseEnd, RunOptions, ScenarioKind, run_with_progress};
use sim_core::SimError;
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::{PolicyData, default_policy_path};
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::sensors::SensorNoise;
use sim_core::world::PhysicsConfig;

#[derive(Parser, Debug)]
#[command(
    name = "sim",
    about = "Closed-loop simulation of the tqw controller on the transformable quadruped wheelchair"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Cmd>,
    /// Scenario to run.
    #[arg(long, value_enum, default_value = "course")]
    scenario: ScenarioKind,
    /// Seed of every random choice (terrain, passenger, noise).
    #[arg(long, default_value_t = 1, global = true)]
    seed: u64,
    /// The course over a batch of seeds, `A..B` (both included): prints how each run ended, where
    /// the falls were and why, the progress, the goal times and the worst seeds, and writes
    /// `batch.md`, `batch.csv` and `batch.json` (no traces; run one seed alone for its trace).
    #[arg(long, conflicts_with = "seed")]
    seeds: Option<String>,
    /// Policy file (default: fixtures/policy/student.postcard, or the untrained student while none is shipped).
    #[arg(long, global = true)]
    policy: Option<PathBuf>,
    /// The repository's fixtures folder (URDF, policies, golden traces; default: the `fixtures/` of
    /// the working folder or of its nearest parent that has one, or `$TQW_FIXTURES`).
    #[arg(long, global = true)]
    fixtures: Option<PathBuf>,
    /// Run folder (default: runs/<scenario>-seed<seed>, or the subcommand's).
    #[arg(long, global = true)]
    out: Option<PathBuf>,
    /// Add the reference's sensor noise (off by default, as in evaluation).
    #[arg(long)]
    noise: bool,
    /// Nominal 50 kg passenger without disturbances (also for `sway`).
    #[arg(long, global = true)]
    nominal_passenger: bool,
    /// Use the reference's 200 Hz physics (four 5 ms steps with 4 solver iterations) instead of the
    /// default's four 5 ms steps with one.
    #[arg(long)]
    reference_physics: bool,
    /// Keep running after a fall.
    #[arg(long)]
    keep_going: bool,
    /// The course's speed towards the goal in its walking areas, m/s (the reference's is 1.0;
    /// wheeled areas keep it). `table5` uses the paper's speeds instead.
    #[arg(long, default_value_t = sim::scenario::COURSE_WALKING_SPEED_M_S, value_parser = walking_speed)]
    course_walking_speed: f32,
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
    #[arg(long, default_value_t = sim::scenario::COURSE_WALKING_SPEED_M_S, value_parser = walking_speed)]
    staircase_speed: f32,
    /// Drive with the privileged walking expert instead of the controller and its policy (walking
    /// scenarios: stand, walk-flat, stairs, staircase).
    #[arg(long)]
    expert: bool,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Print physics and policy steps per second.
    Bench,
    /// The passenger's sway in each mode on the two slopes (the paper's section 6.3): Welch spectra
    /// per axis, dominant frequencies, ISO 2631-1 ride comfort; writes sway.csv, sway.md, sway.json,
    /// the spectra's plots and report.md (default folder runs/sway).
    Sway {
        /// Environments (first episodes, at most 20 s each) per mode.
        #[arg(long, default_value_t = 100)]
        envs: usize,
        /// Measure the shipped walking and wheeled teachers, as the reference did, instead of the
        /// student (or of `--policy`).
        #[arg(long)]
        teachers: bool,
    },
    /// Check the golden traces (fixtures/golden) against the controller and the closed loop, or
    /// with `--bless` record them anew with the shipped student and print what changed (committing
    /// the new files is the reviewer's act).
    Golden {
        /// Record and write the traces instead of checking them.
        #[arg(long)]
        bless: bool,
    },
    /// The paper's Table 5: the long course walking only, walking + wheeled at 1.0 m/s, with the
    /// wheeled mode accelerated, and with both accelerated (1.5 m/s), over seeds 1..=runs each;
    /// writes table5.md, table5.csv, progress.svg/.png and report.md (default folder runs/table5).
    Table5 {
        /// Runs (seeds 1..=runs) per scenario.
        #[arg(long, default_value_t = 100)]
        runs: u64,
    },
    /// Fault injection in closed loop: every fault kind (IMU NaN, IMU bias, frozen frames, link
    /// loss, a push, torque loss, a stuck joint, a saturated policy, a corrupted command) at a
    /// random tick while walking, rolling and transforming, with the passenger randomised; writes
    /// faults.md, faults.csv (per trial), faults_summary.csv and faults.json (default folder
    /// runs/faults). Needs a student policy.
    Faults {
        /// Trials per fault kind and activity.
        #[arg(long, default_value_t = 100)]
        trials: u32,
        /// The fault kinds to run, comma-separated (default: all); a subset's rows are the whole
        /// table's.
        #[arg(long, value_enum, value_delimiter = ',')]
        kinds: Vec<sim::faults::FaultKind>,
    },
}

/// A course walking speed: finite, above zero and at most the reference's 1 m/s.
fn walking_speed(text: &str) -> Result<f32, String> {
    let v: f32 = text.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v > 0.0 && v <= sim::scenario::COURSE_SPEED_M_S {
        Ok(v)
    } else {
        Err(format!(
            "{v} m/s: must be above 0 and at most {} m/s",
            sim::scenario::COURSE_SPEED_M_S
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), SimError> {
    if let Some(dir) = &cli.fixtures {
        sim_core::fixtures::set_dir(dir)?;
    }
    sim_core::fixtures::check()?;
    let model = RobotModel::from_urdf_file(&default_urdf_path())?;
    let (policy_path, untrained) = match &cli.policy {
        Some(p) => (p.clone(), false),
        None => default_policy_path(),
    };
    let policy = PolicyData::load(&policy_path)?;
    if let Some(Cmd::Bench) = cli.command {
        sim::bench::print_bench(
            &model,
            &PolicyData::load(&sim_core::policy_io::fixture_policy(
                "untrained_student.postcard",
            ))?,
        );
        return Ok(());
    }
    if let Some(Cmd::Golden { bless }) = cli.command {
        return run_golden(&model, bless);
    }
    if let Some(Cmd::Faults { trials, kinds }) = &cli.command {
        let kinds = if kinds.is_empty() {
            sim::faults::FaultKind::ALL.to_vec()
        } else {
            kinds.clone()
        };
        return run_faults(&cli, &model, &policy, &policy_path, &kinds, *trials);
    }
    if let Some(Cmd::Sway { envs, teachers }) = cli.command {
        return run_sway(&cli, &model, &policy, envs, teachers);
    }
    if untrained {
        eprintln!(
            "note: no trained student in fixtures/policy yet; running the UNTRAINED seeded policy {}",
            policy_path.display()
        );
    }
    let options = RunOptions {
        seed: cli.seed,
        noise: if cli.noise {
            SensorNoise::REFERENCE
        } else {
            SensorNoise::NONE
        },
        passenger: if cli.nominal_passenger {
            PassengerConfig::NOMINAL
        } else {
            PassengerConfig::REFERENCE
        },
        physics: if cli.reference_physics {
            PhysicsConfig::REFERENCE_200HZ
        } else {
            PhysicsConfig::default()
        },
        stop_on_fall: !cli.keep_going,
        course: sim::scenario::CourseOptions {
            walking_speed_m_s: cli.course_walking_speed,
            ..sim::scenario::CourseOptions::CAREFUL_WALKING
        },
        staircase: sim::staircase::StaircaseOptions {
            riser_m: cli.riser,
            tread_m: cli.tread,
            speed_m_s: cli.staircase_speed,
        },
        driver: if cli.expert {
            sim::scenario::Driver::WalkingExpert
        } else {
            sim::scenario::Driver::Controller
        },
    };
    if cli.expert
        && matches!(
            cli.scenario,
            ScenarioKind::RollFlat | ScenarioKind::RollSlope | ScenarioKind::Course
        )
    {
        return Err(SimError::Config(
            "--expert walks: it drives stand, walk-flat, stairs and staircase only".into(),
        ));
    }
    if let Some(Cmd::Table5 { runs }) = cli.command {
        return run_table5(&cli, &model, &policy, &policy_path, &options, runs);
    }
    let name = serde_json::to_value(cli.scenario)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default();
    if let Some(seeds) = &cli.seeds {
        return run_batch(&cli, &name, seeds, &model, &policy, &policy_path, &options);
    }
    let out = cli
        .out
        .unwrap_or_else(|| PathBuf::from(format!("runs/{name}-seed{}", cli.seed)));
    let bar = ProgressBar::new(1);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ticks ({per_sec})")
            .expect("valid template"),
    );
    bar.set_message(format!("{name} seed {}", cli.seed));
    let started = std::time::Instant::now();
    let result = run_with_progress(
        cli.scenario,
        &model,
        &policy,
        &options,
        &mut |done, total| {
            if done == 0 {
                bar.set_length(total as u64);
            }
            bar.set_position(done as u64 + 1);
        },
    );
    bar.finish_and_clear();
    sim::report::write_run(&out, &result)?;
    let s = &result.summary;
    println!(
        "scenario      {name} (seed {}, policy {})",
        s.seed,
        policy_path.display()
    );
    println!(
        "simulated     {:.2} s in {:.2} s wall",
        s.time_s,
        started.elapsed().as_secs_f64()
    );
    println!(
        "distance      {:.2} m (displacement {:.2} m, mean speed {:.2} m/s)",
        s.distance_m, s.displacement_m, s.mean_speed_m_s
    );
    println!(
        "fell          {}",
        s.fall_time_s
            .map_or("no".to_string(), |t| format!("yes, at {t:.2} s"))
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
            sim::staircase::FlightPhase::FirstFlight.name(up),
            secs(o.first_flight_s),
            sim::staircase::FlightPhase::SecondFlight.name(up),
            secs(o.second_flight_s),
        );
    }
    if let (Some(p), Some(ok), Some(modes)) = (
        s.course_progress_m,
        s.course_success,
        &s.course_mode_agreement,
    ) {
        println!(
            "course        {p:.2} m along +y, {}",
            match (ok, s.course_goal_time_s) {
                (true, Some(t)) => format!("goal line crossed at {t:.2} s without a fall"),
                _ => format!(
                    "goal not reached ({})",
                    match s.course_end {
                        Some(CourseEnd::Fell) => "fell",
                        Some(CourseEnd::Stopped) => "stopped in a latched safe stop",
                        _ => "time limit",
                    }
                ),
            }
        );
        let m: Vec<String> = modes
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
    }
    println!("run folder    {}", out.display());
    Ok(())
}

/// `sim golden [--bless]`.
fn run_golden(model: &RobotModel, bless: bool) -> Result<(), SimError> {
    use sim::golden::{
        STORIES, compare_outputs, compare_recordings, golden_dir, load, record, replay_controller,
        save, summary, trace_path,
    };
    let path = sim_core::policy_io::fixture_policy("student.postcard");
    let bytes = std::fs::read(&path).map_err(|e| SimError::read(&path, e))?;
    let policy = PolicyData::from_bytes(bytes.clone())?;
    let dir = golden_dir();
    sim_core::error::create_dir(&dir)?;
    let mut failures = 0;
    for story in STORIES {
        let file = trace_path(&dir, story);
        let old = load(&file);
        let new = record(model, &policy, &bytes, story);
        if bless {
            let change = match &old {
                Ok(old) => {
                    let policy_note = if old.policy_crc == new.policy_crc {
                        ""
                    } else {
                        " (recorded with another student before)"
                    };
                    compare_recordings(old, &new).map_or("unchanged".to_string(), |d| {
                        format!("CHANGED{policy_note}\n{d}")
                    })
                }
                Err(e) => format!("new ({e})"),
            };
            save(&file, &new)?;
            println!("{}: {}; {change}", story.name(), summary(&new));
            continue;
        }
        let old = old?;
        let controller_only = compare_outputs(&old, &replay_controller(&old, &policy));
        let closed_loop = compare_recordings(&old, &new);
        for (what, d) in [
            ("controller only", &controller_only),
            ("closed loop", &closed_loop),
        ] {
            match d {
                None => println!("{} ({what}): matches bit for bit", story.name()),
                Some(d) => {
                    failures += 1;
                    println!("{} ({what}): MISMATCH\n{d}", story.name());
                }
            }
        }
    }
    if failures > 0 {
        return Err(SimError::GoldenMismatch(format!(
            "{failures} replays differ; if the change is intended, `sim golden --bless`"
        )));
    }
    Ok(())
}

/// `sim table5`: the four course scenarios over seeds `1..=runs`.
fn run_table5(
    cli: &Cli,
    model: &RobotModel,
    policy: &PolicyData,
    policy_path: &std::path::Path,
    options: &RunOptions,
    runs: u64,
) -> Result<(), SimError> {
    if runs == 0 {
        return Err(SimError::Config("--runs must be at least 1".into()));
    }
    let out = cli
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs/table5"));
    let bar = ProgressBar::new(4 * runs);
    bar.set_style(
        ProgressStyle::with_template("table5 [{bar:40}] {pos}/{len} runs ({elapsed})")
            .expect("valid template"),
    );
    let started = std::time::Instant::now();
    let results = sim::table5::run_table5(model, policy, options, 1..=runs, &|| bar.inc(1));
    bar.finish_and_clear();
    sim::table5::write_report(&out, &results, policy_path)?;
    print!("{}", sim::table5::markdown(&results));
    println!(
        "wall time {:.1} s; run folder {} (report.md)",
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

/// `sim sway`: one mode per teacher (`--teachers`), or both modes of a student.
fn run_sway(
    cli: &Cli,
    model: &RobotModel,
    policy: &PolicyData,
    envs: usize,
    teachers: bool,
) -> Result<(), SimError> {
    use controller::layout::{ActionKind, LocomotionMode};
    let cfg = sim::sway::SwayConfig {
        passenger: if cli.nominal_passenger {
            PassengerConfig::NOMINAL
        } else {
            PassengerConfig::REFERENCE
        },
        ..sim::sway::SwayConfig::reference(envs, cli.seed)
    };
    let fixture = |name: &str| PolicyData::load(&sim_core::policy_io::fixture_policy(name));
    let (walking, wheeled) = if teachers {
        (fixture("walking.postcard")?, fixture("wheeled.postcard")?)
    } else {
        (policy.clone(), policy.clone())
    };
    let mut runs = Vec::new();
    for (mode, data) in [
        (LocomotionMode::Walking, &walking),
        (LocomotionMode::Wheeled, &wheeled),
    ] {
        let p = data.policy();
        let fits = match p.kind() {
            ActionKind::Student => true,
            ActionKind::Walking => mode == LocomotionMode::Walking,
            ActionKind::Wheeled => mode == LocomotionMode::Wheeled,
        };
        if !fits {
            continue;
        }
        let started = std::time::Instant::now();
        let tracks = sim::sway::collect(model, &p, mode, &cfg);
        eprintln!(
            "{mode:?}: {} episodes in {:.1} s",
            tracks.len(),
            started.elapsed().as_secs_f64()
        );
        runs.push(sim::sway::analyse(mode, &tracks, &cfg));
    }
    let out = cli
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs/sway"));
    sim::sway::write_report(&out, &runs)?;
    print!("{}", sim::sway::markdown_table(&runs));
    println!("run folder {} (report.md)", out.display());
    Ok(())
}

/// `--seeds A..B`: the course over a batch of seeds.
fn run_faults(
    cli: &Cli,
    model: &RobotModel,
    policy: &PolicyData,
    policy_path: &std::path::Path,
    kinds: &[sim::faults::FaultKind],
    trials: u32,
) -> Result<(), SimError> {
    if policy.policy().kind() != controller::layout::ActionKind::Student {
        return Err(SimError::Config(
            "faults needs a student policy: the trials walk, roll and transform".into(),
        ));
    }
    let out = cli
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs/faults"));
    let total = trials as u64 * kinds.len() as u64 * sim::faults::Activity::ALL.len() as u64;
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("faults [{bar:40}] {pos}/{len} trials ({elapsed})")
            .expect("valid template"),
    );
    let started = std::time::Instant::now();
    let campaign =
        sim::faults::run_campaign(model, policy, kinds, trials, cli.seed, &|| bar.inc(1));
    bar.finish_and_clear();
    sim_core::error::create_dir(&out)?;
    let md = format!(
        "Policy {}.\n\n{}",
        sim_core::policy_io::shown_path(policy_path),
        campaign.to_markdown()
    );
    sim_core::error::write_file(&out.join("faults.md"), &md)?;
    sim_core::error::write_file(&out.join("faults.csv"), campaign.to_csv())?;
    sim_core::error::write_file(&out.join("faults_summary.csv"), campaign.summary_csv())?;
    sim_core::error::write_file(
        &out.join("faults.json"),
        serde_json::to_string_pretty(&campaign).map_err(|e| SimError::Config(e.to_string()))?,
    )?;
    println!("{md}");
    println!(
        "wall time {:.1} s; run folder {}",
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

/// The largest batch whose per-seed table is printed as well as written to `batch.md`.
const PRINTED_SEED_TABLE_MAX: usize = 100;

fn run_batch(
    cli: &Cli,
    name: &str,
    seeds: &str,
    model: &RobotModel,
    policy: &PolicyData,
    policy_path: &std::path::Path,
    options: &RunOptions,
) -> Result<(), SimError> {
    let range = sim::course_batch::parse_seeds(seeds).map_err(SimError::Config)?;
    if cli.scenario == ScenarioKind::Staircase {
        return run_staircase_batch(cli, name, seeds, range, model, policy, policy_path, options);
    }
    if cli.scenario != ScenarioKind::Course {
        return Err(SimError::Config(
            "--seeds runs the course and the staircase only".into(),
        ));
    }
    let out = cli.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "runs/{name}-seeds{}-{}",
            range.start(),
            range.end()
        ))
    });
    let bar = ProgressBar::new(range.end() - range.start() + 1);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} runs ({elapsed})")
            .expect("valid template"),
    );
    bar.set_message(format!("{name} seeds {seeds}"));
    let started = std::time::Instant::now();
    let batch = sim::course_batch::run_course_batch(model, policy, options, range, &|| bar.inc(1));
    bar.finish_and_clear();
    write_batch_files(&out, &batch.to_csv(), &batch)?;
    let heading = format!(
        "{name} over seeds {seeds}, policy {}",
        sim_core::policy_io::shown_path(policy_path)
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
    Ok(())
}

/// `sim --scenario staircase --seeds A..B [--risers R,...]`.
#[allow(clippy::too_many_arguments)]
fn run_staircase_batch(
    cli: &Cli,
    name: &str,
    seeds: &str,
    range: std::ops::RangeInclusive<u64>,
    model: &RobotModel,
    policy: &PolicyData,
    policy_path: &std::path::Path,
    options: &RunOptions,
) -> Result<(), SimError> {
    let risers = cli.risers.clone().unwrap_or_else(|| vec![cli.riser]);
    let driver = if cli.expert {
        "walking-expert".to_string()
    } else {
        sim_core::policy_io::shown_path(policy_path)
    };
    let out = cli.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "runs/{name}-seeds{}-{}{}",
            range.start(),
            range.end(),
            if cli.expert { "-expert" } else { "" }
        ))
    });
    let runs = (range.end() - range.start() + 1) * risers.len() as u64;
    let bar = ProgressBar::new(runs);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} runs ({elapsed})")
            .expect("valid template"),
    );
    bar.set_message(format!("{name} seeds {seeds}"));
    let started = std::time::Instant::now();
    let batch =
        sim::staircase::batch::run_staircase_batch(model, policy, options, &risers, range, &|| {
            bar.inc(1)
        });
    bar.finish_and_clear();
    write_batch_files(&out, &batch.to_csv(), &batch)?;
    let heading = format!(
        "{name} over seeds {seeds}, {driver}, {:.2} m/s asked, noise {}",
        options.staircase.speed_m_s,
        if cli.noise { "on" } else { "off" },
    );
    let table = batch.to_markdown(options.staircase.tread_m);
    sim_core::error::write_file(&out.join("batch.md"), format!("{heading}\n\n{table}"))?;
    println!("{heading}\n\n{table}");
    println!(
        "wall time {:.1} s; run folder {}",
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

/// Writes a batch's `batch.csv` and `batch.json` into `out` (created if missing).
fn write_batch_files(
    out: &std::path::Path,
    csv: &str,
    batch: &impl serde::Serialize,
) -> Result<(), SimError> {
    sim_core::error::create_dir(out)?;
    sim_core::error::write_file(&out.join("batch.csv"), csv)?;
    let json = serde_json::to_string_pretty(batch).map_err(|e| SimError::Config(e.to_string()))?;
    sim_core::error::write_file(&out.join("batch.json"), json)
}
