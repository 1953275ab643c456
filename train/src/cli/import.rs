//! `train import`: an rsl_rl / Isaac Lab checkpoint, or an exported TorchScript or ONNX policy, as a
//! policy file, with its parity report.

use std::path::PathBuf;

use crate::TrainError;
use sim_core::robot::RobotModel;

use crate::import::{
    CheckedLayout, ImportLayout, closed_loop_parity, import_actor, parity, read_actor,
    read_onnx_actor, read_torchscript_actor,
};

/// Observations the parity report compares.
pub const PARITY_OBSERVATIONS: usize = 1000;
/// Environments per mode of the closed-loop parity.
pub const CLOSED_LOOP_ENVS: usize = 20;
/// Ticks the imported policy drives them in the closed-loop parity (2 s).
pub const CLOSED_LOOP_TICKS: usize = 100;

/// `train import`'s options.
#[derive(clap::Args, Debug)]
#[command(group(
    clap::ArgGroup::new("source")
        .required(true)
        .args(["rsl_rl", "torchscript", "onnx"])
))]
pub struct ImportArgs {
    /// The rsl_rl checkpoint (`model_N.pt`, PyTorch's zip format; `actor_state_dict` or
    /// `model_state_dict`).
    #[arg(long = "rsl-rl")]
    pub rsl_rl: Option<PathBuf>,
    /// An exported TorchScript policy (Isaac Lab's `exported/policy.pt`, `export_policy_as_jit`):
    /// the normaliser, if any, with its own `eps` (the layout's `normaliser_eps` is then not used).
    #[arg(long)]
    pub torchscript: Option<PathBuf>,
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
pub fn cmd_import(model: RobotModel, a: ImportArgs) -> Result<(), TrainError> {
    let text = std::fs::read_to_string(&a.layout).map_err(TrainError::io(&a.layout))?;
    let layout = ImportLayout::parse(&text)
        .and_then(|l| l.check())
        .map_err(|e| TrainError::malformed(&a.layout, e))?;
    // An export's normaliser carries its own eps, folded into its standard deviation on reading.
    let exported = CheckedLayout {
        normaliser_eps: 0.0,
        ..layout.clone()
    };
    let (source, actor, layout) = match (&a.rsl_rl, &a.torchscript, &a.onnx) {
        (Some(path), _, _) => (path, read_actor(path)?, layout),
        (None, Some(path), _) => (path, read_torchscript_actor(path)?, exported),
        (None, None, Some(path)) => (path, read_onnx_actor(path)?, exported),
        (None, None, None) => {
            unreachable!("clap requires one of --rsl-rl, --torchscript and --onnx")
        }
    };
    let imported = import_actor(&actor, &layout).map_err(|e| TrainError::malformed(source, e))?;
    std::fs::write(&a.out, &imported.bytes).map_err(TrainError::io(&a.out))?;
    let report = parity(&actor, &layout, &imported, PARITY_OBSERVATIONS, 1);
    let in_loop = closed_loop_parity(
        &model,
        &actor,
        &layout,
        &imported,
        CLOSED_LOOP_ENVS,
        CLOSED_LOOP_TICKS,
        1,
    );
    let report_path = PathBuf::from(format!("{}.parity.json", a.out.display()));
    let mut json = serde_json::to_value(&report).expect("a report serialises");
    json["closed_loop"] = serde_json::to_value(&in_loop).expect("a report serialises");
    let json = serde_json::to_string_pretty(&json).expect("a report serialises");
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
    if !report.held_inputs.is_empty() {
        println!(
            "held inputs (the controller does not produce them): {}",
            report.held_inputs.join(", ")
        );
    }
    if !report.unused_terms.is_empty() {
        println!(
            "controller terms the source does not take (zero weights): {}",
            report.unused_terms.join(", ")
        );
    }
    println!(
        "parity over {} observations: max |imported - source| {:.2e}, relative {:.2e} (a plain f32 \
         pass of the source: {:.2e}; largest action {:.2}); {}",
        report.observations,
        report.max_abs_error,
        report.max_relative_error,
        report.f32_pass_relative_error,
        report.max_output,
        report_path.display()
    );
    println!(
        "parity in closed loop over {} observations (the imported policy driving {CLOSED_LOOP_ENVS} \
         environments per mode for {CLOSED_LOOP_TICKS} ticks): max {:.2e}, relative {:.2e} (a plain \
         f32 pass: {:.2e}; largest action {:.2})",
        in_loop.observations,
        in_loop.max_abs_error,
        in_loop.max_relative_error,
        in_loop.f32_pass_relative_error,
        in_loop.max_output
    );
    Ok(())
}
