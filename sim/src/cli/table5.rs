//! `sim table5`: the paper's Table 5, the four course scenarios over seeds `1..=runs`.

use std::path::PathBuf;

use sim_core::SimError;
use sim_core::robot::RobotModel;

use super::conditions::{ConditionsArgs, PolicyArgs};
use super::progress_bar;

/// `sim table5`'s options.
#[derive(clap::Args, Debug, Clone)]
pub struct Table5Args {
    /// Runs (seeds 1..=runs) per scenario.
    #[arg(long, default_value_t = 100)]
    runs: u64,
    #[command(flatten)]
    policy: PolicyArgs,
    /// Run folder (default: runs/table5).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    conditions: ConditionsArgs,
}

/// Runs the table and writes its report.
pub fn run(model: &RobotModel, args: &Table5Args) -> Result<(), SimError> {
    if args.runs == 0 {
        return Err(SimError::Config("--runs must be at least 1".into()));
    }
    let policy = args.policy.load()?;
    let options = args.conditions.run_options(1);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs/table5"));
    let bar = progress_bar(
        4 * args.runs,
        "table5 [{bar:40}] {pos}/{len} runs ({elapsed})",
    );
    let started = std::time::Instant::now();
    let results =
        sim::course::table5::run_table5(model, &policy.data, &options, 1..=args.runs, &|| {
            bar.inc(1)
        });
    bar.finish_and_clear();
    sim::course::table5::write_report(&out, &results, &policy.path)?;
    print!("{}", sim::course::table5::markdown(&results));
    println!(
        "wall time {:.1} s; run folder {} (report.md)",
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}
