//! Training for the tqw controller, laid out like rsl_rl: `modules` (trainable MLP, Gaussian policy,
//! Adam), `storage` (rollouts and GAE), `algorithms` (PPO), `runners` (the loop with the simulator,
//! logging and export), and the environment interface `env`.
//!
//! Every network here computes what `controller` computes at inference (the same ELU, the same layer
//! shapes and weight layout on export); `tests/parity.rs` holds them to it.

pub mod algorithms;
pub mod bench;
pub mod cli;
pub mod config;
pub mod env;
pub mod error;
pub mod eval;
pub mod expert;
pub mod import;
pub mod modules;
pub mod onnx;
pub mod policy_files;
pub mod provenance;
pub mod quantize;
pub mod reference;
pub mod runners;
pub mod storage;
pub mod table4;

pub use error::TrainError;
