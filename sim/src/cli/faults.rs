//! `sim faults`: the fault-injection campaign in closed loop.

use std::path::PathBuf;

use sim::faults::{Activity, FaultKind};
use sim_core::SimError;
use sim_core::error::write_file;
use sim_core::robot::RobotModel;

use super::conditions::PolicyArgs;
use super::progress_bar;

/// `sim faults`' options.
#[derive(clap::Args, Debug, Clone)]
pub struct FaultsArgs {
    /// Trials per fault kind and activity.
    #[arg(long, default_value_t = 100)]
    trials: u32,
    /// The fault kinds to run, comma-separated (default: all); a subset's rows are the whole
    /// table's.
    #[arg(long, value_enum, value_delimiter = ',')]
    kinds: Vec<FaultKind>,
    #[command(flatten)]
    policy: PolicyArgs,
    /// Seed of the campaign (each trial's draws derive from it).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run folder (default: runs/faults).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs the campaign and writes its tables.
pub fn run(model: &RobotModel, args: &FaultsArgs) -> Result<(), SimError> {
    let policy = args.policy.load()?;
    if policy.data.policy().kind() != controller::layout::ActionKind::Student {
        return Err(SimError::Config(
            "faults needs a student policy: the trials walk, roll and transform".into(),
        ));
    }
    let kinds = if args.kinds.is_empty() {
        FaultKind::ALL.to_vec()
    } else {
        args.kinds.clone()
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs/faults"));
    let total = u64::from(args.trials) * kinds.len() as u64 * Activity::ALL.len() as u64;
    let bar = progress_bar(total, "faults [{bar:40}] {pos}/{len} trials ({elapsed})");
    let started = std::time::Instant::now();
    let campaign =
        sim::faults::run_campaign(model, &policy.data, &kinds, args.trials, args.seed, &|| {
            bar.inc(1)
        });
    bar.finish_and_clear();
    sim_core::error::create_dir(&out)?;
    let md = format!(
        "Policy {}.\n\n{}",
        sim_core::policy_io::shown_path(&policy.path),
        campaign.to_markdown()
    );
    write_file(&out.join("faults.md"), &md)?;
    sim::html::write_report(&out, "Fault injection", &md)?;
    write_file(&out.join("faults.csv"), campaign.to_csv())?;
    write_file(&out.join("faults_summary.csv"), campaign.summary_csv())?;
    let json =
        serde_json::to_string_pretty(&campaign).map_err(|e| SimError::encode("faults.json", e))?;
    write_file(&out.join("faults.json"), json)?;
    println!("{md}");
    println!(
        "wall time {:.1} s; run folder {}",
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}
