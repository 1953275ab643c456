//! `sim golden [--bless]`: the golden traces checked against the controller and the closed loop,
//! or recorded anew.

use sim::golden::{
    STORIES, compare_outputs, compare_recordings, golden_dir, load, record, replay_controller,
    save, summary, trace_path,
};
use sim_core::SimError;
use sim_core::golden_trace::GoldenTrace;
use sim_core::policy_io::PolicyData;
use sim_core::robot::RobotModel;

/// `sim golden`'s options.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct GoldenArgs {
    /// Record and write the traces instead of checking them.
    #[arg(long)]
    bless: bool,
}

/// Checks (or with `--bless` records) every story with the shipped student.
pub fn run(model: &RobotModel, args: &GoldenArgs) -> Result<(), SimError> {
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
        if args.bless {
            let change = match &old {
                Ok(old) => change_note(old, &new),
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

/// What a blessing changes in a trace.
fn change_note(old: &GoldenTrace, new: &GoldenTrace) -> String {
    let policy_note = if old.policy_crc == new.policy_crc {
        ""
    } else {
        " (recorded with another student before)"
    };
    compare_recordings(old, new).map_or("unchanged".to_string(), |d| {
        format!("CHANGED{policy_note}\n{d}")
    })
}
