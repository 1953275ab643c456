//! `train export-onnx`: a policy file as an ONNX model with the controller's contract in its
//! metadata.

use std::path::PathBuf;

use crate::TrainError;

/// `train export-onnx`'s options.
#[derive(clap::Args, Debug)]
pub struct ExportOnnxArgs {
    /// The policy file (default: the shipped student).
    #[arg(long, default_value = "fixtures/policy/student.postcard")]
    pub policy: PathBuf,
    /// Output ONNX file.
    #[arg(long)]
    pub out: PathBuf,
}

/// `train export-onnx`: writes the model and prints its metadata.
pub fn cmd_export_onnx(a: ExportOnnxArgs) -> Result<(), TrainError> {
    let bytes = std::fs::read(&a.policy).map_err(TrainError::io(&a.policy))?;
    let export = crate::onnx::export_onnx(&bytes).map_err(TrainError::policy(&a.policy))?;
    std::fs::write(&a.out, &export.bytes).map_err(TrainError::io(&a.out))?;
    println!(
        "onnx {} ({} bytes, opset {}), from {}",
        a.out.display(),
        export.bytes.len(),
        crate::onnx::OPSET_VERSION,
        a.policy.display()
    );
    for p in &export.model.metadata_props {
        println!("  {} = {}", p.key, p.value);
    }
    Ok(())
}
