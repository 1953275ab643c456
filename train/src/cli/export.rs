//! `train export` and `train provenance`: policy files from checkpoints, and their provenance.

use std::path::PathBuf;

use super::Mode;
use crate::TrainError;

/// `train export`'s options.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// Runner checkpoint (`checkpoint.postcard` of a `ppo` run).
    #[arg(long)]
    pub checkpoint: PathBuf,
    /// Which teacher it is.
    #[arg(long, value_enum)]
    pub mode: Mode,
    /// Output policy file.
    #[arg(long)]
    pub out: PathBuf,
}

/// `train provenance`'s options.
#[derive(clap::Args, Debug)]
pub struct ProvenanceArgs {
    /// The policy file described.
    #[arg(long)]
    pub policy: PathBuf,
    /// Its run folder (log.csv or distill_log.csv, config.toml).
    #[arg(long)]
    pub run: PathBuf,
    /// The command that reproduces it.
    #[arg(long)]
    pub command: String,
    /// `train eval` JSON files to include; repeatable.
    #[arg(long)]
    pub eval: Vec<PathBuf>,
    /// Output JSON file.
    #[arg(long)]
    pub out: PathBuf,
}

/// `train export`: the teacher of a PPO checkpoint as a policy file.
pub fn cmd_export(a: ExportArgs) -> Result<(), TrainError> {
    let bytes = crate::runners::export_checkpoint(&a.checkpoint, a.mode.teacher())?;
    std::fs::write(&a.out, bytes).map_err(TrainError::io(&a.out))?;
    println!("policy {}", a.out.display());
    Ok(())
}

/// `train provenance`: the provenance JSON of a policy file.
pub fn cmd_provenance(a: ProvenanceArgs) -> Result<(), TrainError> {
    let p = crate::provenance::collect(&a.policy, &a.run, &a.command, &a.eval)?;
    let text = serde_json::to_string_pretty(&p).expect("a provenance serialises");
    std::fs::write(&a.out, text + "\n").map_err(TrainError::io(&a.out))?;
    println!("provenance {}", a.out.display());
    Ok(())
}
