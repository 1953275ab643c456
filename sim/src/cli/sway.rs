//! `sim sway`: the passenger's sway in each mode on the two slopes, one mode per teacher
//! (`--teachers`) or both modes of a student.

use std::path::PathBuf;

use controller::layout::{ActionKind, LocomotionMode};
use sim_core::SimError;
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::{PolicyData, fixture_policy};
use sim_core::robot::RobotModel;

use super::conditions::PolicyArgs;

/// `sim sway`'s options.
#[derive(clap::Args, Debug, Clone)]
pub struct SwayArgs {
    /// Environments (first episodes, at most 20 s each) per mode.
    #[arg(long, default_value_t = 100)]
    envs: usize,
    /// Measure the shipped walking and wheeled teachers, as the reference did, instead of the
    /// student (or of `--policy`).
    #[arg(long, conflicts_with = "policy")]
    teachers: bool,
    #[command(flatten)]
    policy: PolicyArgs,
    /// Seed of the environments.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Nominal 50 kg passenger without disturbances.
    #[arg(long)]
    nominal_passenger: bool,
    /// Run folder (default: runs/sway).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Measures and writes the report.
pub fn run(model: &RobotModel, args: &SwayArgs) -> Result<(), SimError> {
    let cfg = sim::sway::SwayConfig {
        passenger: if args.nominal_passenger {
            PassengerConfig::NOMINAL
        } else {
            PassengerConfig::REFERENCE
        },
        ..sim::sway::SwayConfig::reference(args.envs, args.seed)
    };
    let (walking, wheeled) = if args.teachers {
        let fixture = |name: &str| PolicyData::load(&fixture_policy(name));
        (fixture("walking.postcard")?, fixture("wheeled.postcard")?)
    } else {
        let student = args.policy.load()?.data;
        (student.clone(), student)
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
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs/sway"));
    sim::sway::write_report(&out, &runs, &cfg)?;
    print!("{}", sim::sway::markdown_table(&runs));
    println!("run folder {} (report.md)", out.display());
    Ok(())
}
