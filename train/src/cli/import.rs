//! `train import`: an rsl_rl / Isaac Lab checkpoint, or an exported ONNX policy, as a policy file,
//! with its parity report.

use std::path::PathBuf;

use crate::TrainError;
use crate::import::{
    CheckedLayout, ImportLayout, import_actor, parity, read_actor, read_onnx_actor,
};

/// Observations the parity report compares.
pub const PARITY_OBSERVATIONS: usize = 1000;

/// `train import`'s options.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["rsl_rl", "onnx"])))]
pub struct ImportArgs {
    /// The rsl_rl checkpoint (`model_N.pt`, PyTorch's zip format; `actor_state_dict` or
    /// `model_state_dict`).
    #[arg(
        long = "rsl-rl",
        required_unless_present = "onnx",
        conflicts_with = "onnx"
    )]
    pub rsl_rl: Option<PathBuf>,
    /// An exported ONNX policy (Isaac Lab's `exported/policy.onnx`, or `train export-onnx`'s): the
    /// normaliser, if any, as Sub and Div nodes (the layout's `normaliser_eps` is then not used:
    /// the graph divides by its own `std + eps`).
    #[arg(long)]
    pub onnx: Option<PathBuf>,
    /// The layout file mapping its observations and actions onto the controller's (TOML).
    #[arg(long)]
    pub layout: PathBuf,
    /// Output policy file; the parity report goes beside it (`<out>.parity.json`).
    #[arg(long)]
    pub out: PathBuf,
}

/// `train import`: reads, converts, writes, and reports the parity.
pub fn cmd_import(a: ImportArgs) -> Result<(), TrainError> {
    let text = std::fs::read_to_string(&a.layout).map_err(TrainError::io(&a.layout))?;
    let layout = ImportLayout::parse(&text)
        .and_then(|l| l.check())
        .map_err(|e| TrainError::malformed(&a.layout, e))?;
    let (source, actor, layout) = match (&a.rsl_rl, &a.onnx) {
        (Some(path), _) => (path, read_actor(path)?, layout),
        (None, Some(path)) => {
            let layout = CheckedLayout {
                normaliser_eps: 0.0,
                ..layout
            };
            (path, read_onnx_actor(path)?, layout)
        }
        (None, None) => unreachable!("clap requires one of --rsl-rl and --onnx"),
    };
    let imported = import_actor(&actor, &layout).map_err(|e| TrainError::malformed(source, e))?;
    std::fs::write(&a.out, &imported.bytes).map_err(TrainError::io(&a.out))?;
    let report = parity(&actor, &layout, &imported, PARITY_OBSERVATIONS, 1);
    let report_path = PathBuf::from(format!("{}.parity.json", a.out.display()));
    let json = serde_json::to_string_pretty(&report).expect("a report serialises");
    std::fs::write(&report_path, json + "\n").map_err(TrainError::io(&report_path))?;
    println!(
        "policy {} ({:?}, normaliser {}), from {}",
        a.out.display(),
        layout.kind,
        if actor.normaliser.is_some() {
            "in the file"
        } else {
            "none"
        },
        source.display()
    );
    println!(
        "parity over {} observations: max |imported - checkpoint| {:.2e} (largest action {:.2}); {}",
        report.observations,
        report.max_abs_error,
        report.max_output,
        report_path.display()
    );
    Ok(())
}
