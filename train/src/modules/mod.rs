//! Trainable building blocks.

mod adam;
mod batch;
mod gaussian;
pub mod gemm;
mod mlp;

pub use adam::Adam;
pub use batch::Batch;
pub use gaussian::{GaussianPolicy, LOG_2PI, standard_normal};
pub use mlp::{Mlp, MlpGrads, MlpState, MlpTape, MlpWorkspace};
