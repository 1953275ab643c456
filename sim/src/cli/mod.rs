//! The `sim` command line, one file per job: the default job runs a scenario or a batch of seeds
//! ([`scenario`]); the subcommands are the benchmark, the sway analysis, the golden traces, Table 5
//! and the fault campaign. Each takes only the options it uses; `--fixtures` is the one they share.

mod bench;
mod comfort;
mod conditions;
mod faults;
mod golden;
mod scenario;
mod sway;
mod table5;

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sim_core::SimError;
use sim_core::robot::{RobotModel, default_urdf_path};

/// `sim`'s command line.
#[derive(Parser, Debug)]
#[command(
    name = "sim",
    about = "Closed-loop simulation of the tqw controller on the transformable quadruped wheelchair",
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Cmd>,
    /// Without a subcommand: the scenario run.
    #[command(flatten)]
    scenario: scenario::ScenarioArgs,
    /// The repository's fixtures folder (URDF, policies, golden traces; default: the `fixtures/` of
    /// the working folder or of its nearest parent that has one, or `$TQW_FIXTURES`).
    #[arg(long, global = true)]
    fixtures: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Print physics and policy steps per second (one environment on one core, the untrained
    /// student).
    Bench,
    /// The passenger's sway in each mode on the two slopes (the paper's section 6.3): Welch spectra
    /// per axis, dominant frequencies, ISO 2631-1 ride comfort; writes sway.csv, sway.md, sway.json,
    /// the spectra's plots and report.md (default folder runs/sway).
    Sway(sway::SwayArgs),
    /// Check the golden traces (fixtures/golden) against the controller and the closed loop, or
    /// with `--bless` record them anew with the shipped student and print what changed (committing
    /// the new files is the reviewer's act).
    Golden(golden::GoldenArgs),
    /// The paper's Table 5: the long course walking only, walking + wheeled at 1.0 m/s, with the
    /// wheeled mode accelerated, and with both accelerated (1.5 m/s), over seeds 1..=runs each;
    /// writes table5.md, table5.csv, progress.svg/.png and report.md (default folder runs/table5).
    Table5(table5::Table5Args),
    /// Fault injection in closed loop: every fault kind (IMU NaN, IMU bias, frozen frames, link
    /// loss, a push, torque loss, a stuck joint, a saturated policy, a corrupted command) at a
    /// random tick while walking, rolling and transforming, with the passenger randomised; writes
    /// faults.md, faults.csv (per trial), faults_summary.csv and faults.json (default folder
    /// runs/faults). Needs a student policy.
    Faults(faults::FaultsArgs),
    /// The ride-comfort protocol: steady rides, crossings, stairs, transformations and stops with a
    /// nominal passenger and a seat accelerometer at the physics rate, judged as ISO 2631-1 judges
    /// a seated person's vibration; writes report.md, comfort.md, comfort.csv, comfort.json and one
    /// plot per condition (default folder runs/comfort).
    Comfort(comfort::ComfortArgs),
}

/// Runs the job `cli` names.
pub fn run(cli: Cli) -> Result<(), SimError> {
    if let Some(dir) = &cli.fixtures {
        sim_core::fixtures::set_dir(dir)?;
    }
    sim_core::fixtures::check()?;
    let model = RobotModel::from_urdf_file(&default_urdf_path())?;
    match cli.command {
        None => scenario::run(&model, &cli.scenario),
        Some(Cmd::Bench) => bench::run(&model),
        Some(Cmd::Sway(args)) => sway::run(&model, &args),
        Some(Cmd::Golden(args)) => golden::run(&model, &args),
        Some(Cmd::Table5(args)) => table5::run(&model, &args),
        Some(Cmd::Faults(args)) => faults::run(&model, &args),
        Some(Cmd::Comfort(args)) => comfort::run(&model, &args),
    }
}

/// A progress bar of `len` steps drawn with `template` (an indicatif template).
fn progress_bar(len: u64, template: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(ProgressStyle::with_template(template).expect("valid template"));
    bar
}
