//! Import of rsl_rl / Isaac Lab checkpoints (`train import --rsl-rl model_N.pt --layout import.toml`)
//! and of exported policies (`--torchscript policy.pt`, `--onnx policy.onnx`):
//! the actor's tensors read from PyTorch's, TorchScript's or ONNX's format without Python, mapped onto the controller's
//! observation and action contract by a layout file, written as a policy file, with a parity report
//! against a forward pass over the checkpoint's own tensors (`docs/design.md`, "Checkpoint import").

mod checkpoint;
mod convert;
mod layout;
mod onnx;
mod pickle;
mod torchscript;

pub use checkpoint::{Actor, LinearLayer, read_actor};
pub use convert::{Imported, ParityReport, closed_loop_parity, import_actor, parity};
pub use layout::{ActionTarget, CheckedLayout, ImportLayout, ObsEntry, ObsSource, PerValue};
pub use onnx::{actor_of, read_onnx_actor};
pub use torchscript::read_torchscript_actor;

/// Why an import was refused.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The layout file is not a layout, or contradicts the controller's contract.
    #[error("layout: {0}")]
    Layout(String),
    /// The checkpoint's network does not fit the layout or the controller's network.
    #[error("network: {0}")]
    Shape(String),
    /// The imported policy file does not pass the controller's checks.
    #[error("the imported file does not check: {0}")]
    Policy(controller::policy::PolicyError),
}
