//! The policy: a fixed-size MLP, its file format, and the three compiled network shapes, in f32
//! or in int8 ([`int8`]).
//!
//! A policy file is parsed and fully checked by [`PolicyFile::parse`]; a [`Policy`] is then built from
//! the file and a `&[f32]` view of its parameters, which may live in RAM (copied with
//! [`PolicyFile::read_params`]) or in flash (a firmware's aligned view of the file's own bytes).

mod activation;
mod file;
pub mod int8;
mod mlp;
mod network;
mod writer;

pub use activation::elu;
pub use file::{
    FORMAT_VERSION, MAGIC, NetworkShape, PolicyError, PolicyFile, PolicyHeader, STUDENT_HIDDEN,
    TEACHER_HIDDEN,
};
pub use mlp::{Layer, Mlp, PANEL_WIDTH, pack_linear, unpack_linear};
pub use network::{
    Normaliser, Policy, Precision, StudentInt8Mlp, StudentMlp, WalkingInt8Mlp, WalkingMlp,
    WheeledInt8Mlp, WheeledMlp,
};
pub use writer::{encode_policy, encoded_len};
