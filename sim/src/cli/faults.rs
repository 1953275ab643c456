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
    /// Replay the first N trials that fell (in the table's order) with a Rerun recording each,
    /// `falls/<kind>-<activity>-<trial>.rrd` in the run folder, linked from `report.html` (the lab
    /// built with its `record` feature).
    #[arg(long, value_name = "N")]
    record_falls: Option<usize>,
}

/// Runs the campaign and writes its tables.
pub fn run(model: &RobotModel, args: &FaultsArgs) -> Result<(), SimError> {
    if args.record_falls.is_some() && !sim::record::AVAILABLE {
        return Err(sim::record::unavailable());
    }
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
    let mut recorded = Vec::new();
    let falls = campaign.trials.iter().filter(|t| t.fall.is_some());
    for t in falls.take(args.record_falls.unwrap_or(0)) {
        let name = format!(
            "falls/{}-{}-{}.rrd",
            slug(t.kind.name()),
            slug(t.activity.name()),
            t.trial
        );
        let mut recorder = sim::record::Recorder::create(&out.join(&name), model)?;
        let again = sim::faults::run_trial_observed(
            model,
            &policy.data,
            t.kind,
            t.activity,
            t.trial,
            args.seed,
            &mut recorder,
        );
        recorder.close()?;
        if &again != t {
            return Err(SimError::Config(format!(
                "{name}: the replayed trial differs from the campaign's (a determinism bug)"
            )));
        }
        println!(
            "recording {} (open it: rerun {})",
            name,
            out.join(&name).display()
        );
        recorded.push(format!(
            "- [{} {} #{}]({name})",
            t.kind.name(),
            t.activity.name(),
            t.trial
        ));
    }
    let html = if recorded.is_empty() {
        md.clone()
    } else {
        format!(
            "{md}\n\n## Recordings of falls (open one with `rerun FILE`)\n\n{}\n",
            recorded.join("\n")
        )
    };
    sim::html::write_report(&out, "Fault injection", &html)?;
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

/// `text` as a file name: lower case, words joined by `-`.
fn slug(text: &str) -> String {
    text.split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_ascii_lowercase)
        .collect::<Vec<_>>()
        .join("-")
}
