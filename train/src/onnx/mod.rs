//! ONNX export of a policy file (`train export-onnx`): the MLP as Gemm and Elu nodes with the
//! normaliser as explicit Sub and Div nodes, and the controller's contract as the model's metadata
//! properties (`docs/design.md`, "ONNX export").

mod graph;
mod metadata;
pub mod proto;

pub use graph::{INPUT_NAME, IR_VERSION, OPSET_VERSION, OUTPUT_NAME, OnnxExport, export_onnx};
pub use metadata::{action_joints, contract_properties, kind_name};
pub use proto::{ModelProto, StringStringEntryProto};
