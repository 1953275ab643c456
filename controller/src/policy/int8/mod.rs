//! The int8 policy: the same four-layer MLP with int8 weights, int16 activations and int32
//! accumulation (`docs/design.md`, "The int8 policy").
//!
//! # Arithmetic
//! Each layer `y = W x + b` is computed as
//!
//! ```text
//! s_x   = max_i |x_i| / 32767                     (0 when x is all zero)
//! q_i   = round_ties_even(x_i * (32767 / max_i |x_i|)) as i16   (within -32767..=32767)
//! acc_o = sum_i w_oi q_i                          (i32; w_oi in -127..=127, int8)
//! y_o   = (acc_o as f32) * (s_o * s_x) + b_o      (s_o: the row's weight scale)
//! ```
//!
//! then ELU in f32 between layers, as in the f32 policy. The activations' scale is taken from each
//! vector itself (dynamic, per vector), so an input far outside the training range saturates
//! nothing; the observation first goes through the file's normaliser, which `train quantize`
//! calibrates so that its entries span about the same range. The weights' scale is one per output
//! row, chosen when the file is written (symmetric, from the row's largest weight, with the
//! rounding errors compensated as GPTQ does; `docs/design.md`, "The int8 policy").
//!
//! An int16 activation times an int8 weight fits the Cortex-M4's `SMLAD` (two 16 x 16 products a
//! cycle) and x86's `PMADDWD` as well as int8 activations would, at 256 times the resolution. The
//! sum cannot overflow: `|q_i w_oi| <= 32767 * 127`, and a layer has at most
//! [`MAX_LAYER_INPUTS`] inputs, so `|acc_o| < 2^31`. Integer sums are exact in any order, so every
//! kernel ([`Int8Kernel`]) gives the same bits; the float steps are the same few IEEE operations on
//! every target.
//!
//! # Weight layout
//! A layer's inputs are padded with zeros to a multiple of 8 ([`padded_inputs`]), its outputs
//! come in groups of 4 rows (every compiled output size is a multiple of 4). For each group, for
//! each chunk of 4 inputs, the 4 rows' 4 weights of that chunk, row after row: 16 bytes a chunk,
//! `4 * padded_inputs` bytes a group. One load then feeds four rows on every kernel.

mod file;
mod kernel;
mod layer;
mod quantise;

pub use file::{INT8_FORMAT_VERSION, INT8_MAGIC, Int8PolicyFile};
pub use kernel::Int8Kernel;
pub use layer::{Int8Layer, Int8Mlp, MAX_LAYER_INPUTS, padded_inputs};
pub use quantise::{Int8LayerRef, encode_int8_policy, int8_encoded_len};

/// Rows of a weight group (see the module docs).
pub const GROUP_ROWS: usize = 4;
/// Inputs of a weight chunk (see the module docs).
pub const CHUNK_INPUTS: usize = 4;
/// The largest magnitude of a quantised activation.
pub const ACTIVATION_MAX: f32 = 32767.0;
/// The largest magnitude of a quantised weight (-128 is never written, and refused).
pub const WEIGHT_MAX: f32 = 127.0;
