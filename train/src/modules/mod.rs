//! Trainable building blocks.

mod adam;
mod gaussian;
mod mlp;

pub use adam::Adam;
pub use gaussian::{GaussianPolicy, LOG_2PI, standard_normal};
pub use mlp::{Mlp, MlpGrads, MlpState, MlpTape};
