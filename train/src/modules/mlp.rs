//! A trainable MLP: batched forward with a tape, backward, and export in the controller's layout.
//!
//! Samples are rows of a [`Batch`]. Each layer keeps `W^T` (`in x out`, nalgebra's column-major)
//! so that the forward pass is one product, `Z = A W^T + 1 b^T`; the activation is the controller's
//! own ELU. The products are [`super::gemm`]'s: parallel over fixed blocks of rows, so the bits do
//! not depend on the thread count. The `_into` forms reuse their buffers, so a training loop that
//! keeps its [`MlpTape`], [`MlpWorkspace`] and [`MlpGrads`] allocates nothing per mini-batch.

use controller::policy::elu;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, RngExt};

use super::Batch;
use super::gemm::{View, batch_gradients, matmul_rows};

/// Parameters of an MLP with ELU hidden layers and a linear output.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    /// Per layer, `W^T` (`in x out`).
    pub weights_t: Vec<DMatrix<f32>>,
    /// Per layer, the bias (`out`).
    pub biases: Vec<DVector<f32>>,
}

/// Gradients of an [`Mlp`]'s parameters, same shapes.
#[derive(Clone, Debug, PartialEq)]
pub struct MlpGrads {
    /// d loss / d `W^T`.
    pub weights_t: Vec<DMatrix<f32>>,
    /// d loss / d bias.
    pub biases: Vec<DVector<f32>>,
}

/// What the forward pass keeps for the backward pass: the activation after each hidden layer
/// (ELU's derivative is read off it, `1` where it is positive and `elu(z) + 1` elsewhere, so the
/// pre-activations need not be kept).
#[derive(Clone, Debug, Default)]
pub struct MlpTape {
    hidden: Vec<Batch>,
}

/// The backward pass's scratch: the gradient flowing back through the layers and the partial sums
/// of the weight gradients.
#[derive(Clone, Debug, Default)]
pub struct MlpWorkspace {
    grad: Batch,
    next: Batch,
    partial_sums: Vec<f32>,
}

/// `z = elu(z + b)` over rows as wide as `bias`: a hidden layer's epilogue. The controller's ELU is
/// branch-free; compiled for AVX2 where the processor has it (at run time), it runs about twice as
/// fast as the baseline SSE2 build, with the same bits: the same IEEE operations in the same
/// order, only wider (Rust never fuses a multiply and an add on its own).
fn bias_elu(block: &mut [f32], bias: &[f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor was just found to have AVX2, the only feature the function enables.
        unsafe { bias_elu_avx2(block, bias) };
        return;
    }
    bias_elu_portable(block, bias);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn bias_elu_avx2(block: &mut [f32], bias: &[f32]) {
    bias_elu_portable(block, bias);
}

#[inline(always)]
fn bias_elu_portable(block: &mut [f32], bias: &[f32]) {
    for row in block.chunks_exact_mut(bias.len()) {
        row.iter_mut().zip(bias).for_each(|(z, b)| *z = elu(*z + b));
    }
}

/// ELU's derivative from its output `a = elu(z)`: `1` for `z > 0` (where `a = z > 0`), else
/// `exp(z) = a + 1`.
fn elu_slope(a: f32) -> f32 {
    if a > 0.0 { 1.0 } else { a + 1.0 }
}

impl Mlp {
    /// Sizes `dims = [in, h1, ..., out]`, PyTorch's default initialisation: weights and biases
    /// uniform in `+-1/sqrt(fan_in)`, the output layer's weights scaled by `output_gain`.
    pub fn new(dims: &[usize], output_gain: f32, rng: &mut impl Rng) -> Self {
        let mut weights_t = Vec::new();
        let mut biases = Vec::new();
        for (l, w) in dims.windows(2).enumerate() {
            let bound = 1.0 / (w[0] as f32).sqrt();
            let gain = if l + 2 == dims.len() {
                output_gain
            } else {
                1.0
            };
            weights_t.push(DMatrix::from_fn(w[0], w[1], |_, _| {
                gain * rng.random_range(-bound..bound)
            }));
            biases.push(DVector::from_fn(w[1], |_, _| {
                rng.random_range(-bound..bound)
            }));
        }
        Self { weights_t, biases }
    }

    /// Layer sizes `[in, h1, ..., out]`.
    pub fn dims(&self) -> Vec<usize> {
        let mut d = vec![self.weights_t[0].nrows()];
        d.extend(self.weights_t.iter().map(|w| w.ncols()));
        d
    }

    /// Output for a batch (`batch x in` to `batch x out`).
    pub fn forward(&self, x: &Batch) -> Batch {
        self.forward_tape(x).0
    }

    /// Output and the tape for [`Self::backward`].
    pub fn forward_tape(&self, x: &Batch) -> (Batch, MlpTape) {
        let (mut out, mut tape) = (Batch::default(), MlpTape::default());
        self.forward_into(x, &mut tape, &mut out);
        (out, tape)
    }

    /// [`Self::forward_tape`] into reused buffers.
    ///
    /// # Panics
    /// If `x` is not `in` wide.
    pub fn forward_into(&self, x: &Batch, tape: &mut MlpTape, out: &mut Batch) {
        let layers = self.weights_t.len();
        tape.hidden.resize_with(layers - 1, Batch::default);
        for (l, (wt, b)) in self.weights_t.iter().zip(&self.biases).enumerate() {
            let (done, rest) = tape.hidden.split_at_mut(l);
            let input = if l == 0 { x } else { &done[l - 1] };
            let w = View::col_major(wt.as_slice(), wt.nrows(), wt.ncols());
            let bias = b.as_slice();
            if l + 1 == layers {
                matmul_rows(input, w, out, |_, block| {
                    for row in block.chunks_exact_mut(bias.len()) {
                        row.iter_mut().zip(bias).for_each(|(z, b)| *z += b);
                    }
                });
            } else {
                matmul_rows(input, w, &mut rest[0], |_, block| bias_elu(block, bias));
            }
        }
    }

    /// Gradients of the parameters given the batch `x`, its forward tape and `d loss / d output`
    /// (`batch x out`).
    pub fn backward(&self, x: &Batch, tape: &MlpTape, d_out: &Batch) -> MlpGrads {
        let mut grads = MlpGrads::zeros_like(self);
        self.backward_into(x, tape, d_out, &mut MlpWorkspace::default(), &mut grads);
        grads
    }

    /// [`Self::backward`] into reused buffers; `grads` must have this network's shapes
    /// ([`MlpGrads::zeros_like`]).
    ///
    /// # Panics
    /// If the shapes do not agree.
    pub fn backward_into(
        &self,
        x: &Batch,
        tape: &MlpTape,
        d_out: &Batch,
        ws: &mut MlpWorkspace,
        grads: &mut MlpGrads,
    ) {
        let layers = self.weights_t.len();
        assert_eq!(tape.hidden.len(), layers - 1, "a tape of another network");
        ws.grad.copy_from(d_out);
        for l in (0..layers).rev() {
            let input = if l == 0 { x } else { &tape.hidden[l - 1] };
            batch_gradients(
                input,
                &ws.grad,
                grads.weights_t[l].as_mut_slice(),
                grads.biases[l].as_mut_slice(),
                &mut ws.partial_sums,
            );
            if l > 0 {
                // dA = G W, then through ELU': dZ = dA * elu'(z), in the same pass.
                let wt = &self.weights_t[l];
                let w = View::col_major(wt.as_slice(), wt.nrows(), wt.ncols()).t();
                let act = input.as_slice();
                let width = input.cols();
                matmul_rows(&ws.grad, w, &mut ws.next, |first, block| {
                    let a = &act[first * width..first * width + block.len()];
                    block
                        .iter_mut()
                        .zip(a)
                        .for_each(|(d, &a)| *d *= elu_slope(a));
                });
                std::mem::swap(&mut ws.grad, &mut ws.next);
            }
        }
    }

    /// Parameters flattened in the controller's policy-file order: per layer the weights in 32-output
    /// panels (`controller::policy::pack_linear` of the row-major `out x in` matrix), then the biases.
    pub fn export_params(&self) -> Vec<f32> {
        let mut out = Vec::new();
        for (wt, b) in self.weights_t.iter().zip(&self.biases) {
            let (n_in, n_out) = (wt.nrows(), wt.ncols());
            // Row-major out x in: element (o, i) is W^T(i, o).
            let row_major: Vec<f32> = (0..n_out)
                .flat_map(|o| (0..n_in).map(move |i| (o, i)))
                .map(|(o, i)| wt[(i, o)])
                .collect();
            let mut packed = vec![0.0; n_in * n_out];
            controller::policy::pack_linear(&row_major, n_in, n_out, &mut packed);
            out.extend(packed);
            out.extend(b.iter());
        }
        out
    }

    /// The network of sizes `dims` whose parameters are `params` in the controller's policy-file
    /// order (the inverse of [`Self::export_params`]), or `None` if the count does not fit `dims`.
    pub fn from_params(dims: &[usize], params: &[f32]) -> Option<Self> {
        let mut weights_t = Vec::new();
        let mut biases = Vec::new();
        let mut rest = params;
        for d in dims.windows(2) {
            let (n_in, n_out) = (d[0], d[1]);
            let n_w = n_in.checked_mul(n_out)?;
            if rest.len() < n_w + n_out {
                return None;
            }
            let (packed, tail) = rest.split_at(n_w);
            let (bias, tail) = tail.split_at(n_out);
            rest = tail;
            let mut row_major = vec![0.0; n_w];
            if !controller::policy::unpack_linear(packed, n_in, n_out, &mut row_major) {
                return None;
            }
            // Row-major out x in: W^T(i, o) is element (o, i).
            weights_t.push(DMatrix::from_fn(n_in, n_out, |i, o| {
                row_major[o * n_in + i]
            }));
            biases.push(DVector::from_column_slice(bias));
        }
        (rest.is_empty() && !weights_t.is_empty()).then_some(Self { weights_t, biases })
    }

    /// Every parameter tensor as a mutable slice, per layer weights then bias (the order of
    /// [`MlpGrads::slices`] and [`Self::param_lengths`]).
    pub fn param_slices_mut(&mut self) -> Vec<&mut [f32]> {
        self.weights_t
            .iter_mut()
            .zip(self.biases.iter_mut())
            .flat_map(|(w, b)| [w.as_mut_slice(), b.as_mut_slice()])
            .collect()
    }

    /// Lengths of the tensors of [`Self::param_slices_mut`].
    pub fn param_lengths(&self) -> Vec<usize> {
        self.weights_t
            .iter()
            .zip(&self.biases)
            .flat_map(|(w, b)| [w.len(), b.len()])
            .collect()
    }

    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        self.weights_t.iter().map(|w| w.len()).sum::<usize>()
            + self.biases.iter().map(|b| b.len()).sum::<usize>()
    }
}

impl MlpGrads {
    /// Zero gradients in the shapes of `mlp`'s parameters.
    pub fn zeros_like(mlp: &Mlp) -> Self {
        Self {
            weights_t: mlp
                .weights_t
                .iter()
                .map(|w| DMatrix::zeros(w.nrows(), w.ncols()))
                .collect(),
            biases: mlp.biases.iter().map(|b| DVector::zeros(b.len())).collect(),
        }
    }

    /// Every gradient as a slice, in [`Mlp::param_slices_mut`] order.
    pub fn slices(&self) -> Vec<&[f32]> {
        self.weights_t
            .iter()
            .zip(&self.biases)
            .flat_map(|(w, b)| [w.as_slice(), b.as_slice()])
            .collect()
    }

    /// Sum of squares of every gradient.
    pub fn norm_sq(&self) -> f32 {
        self.weights_t.iter().map(|w| w.norm_squared()).sum::<f32>()
            + self.biases.iter().map(|b| b.norm_squared()).sum::<f32>()
    }

    /// Multiplies every gradient by `s`.
    pub fn scale(&mut self, s: f32) {
        self.weights_t.iter_mut().for_each(|w| *w *= s);
        self.biases.iter_mut().for_each(|b| *b *= s);
    }
}

/// An [`Mlp`] as plain numbers, for checkpoints.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MlpState {
    /// Layer sizes.
    pub dims: Vec<usize>,
    /// Per layer, `W^T` column-major, then the bias.
    pub layers: Vec<(Vec<f32>, Vec<f32>)>,
}

impl From<&Mlp> for MlpState {
    fn from(m: &Mlp) -> Self {
        Self {
            dims: m.dims(),
            layers: m
                .weights_t
                .iter()
                .zip(&m.biases)
                .map(|(w, b)| (w.as_slice().to_vec(), b.as_slice().to_vec()))
                .collect(),
        }
    }
}

impl MlpState {
    /// The network, or `None` if the numbers do not fit the sizes.
    pub fn to_mlp(&self) -> Option<Mlp> {
        if self.dims.len() != self.layers.len() + 1 {
            return None;
        }
        let mut weights_t = Vec::new();
        let mut biases = Vec::new();
        for (d, (w, b)) in self.dims.windows(2).zip(&self.layers) {
            if w.len() != d[0] * d[1] || b.len() != d[1] {
                return None;
            }
            weights_t.push(DMatrix::from_column_slice(d[0], d[1], w));
            biases.push(DVector::from_column_slice(b));
        }
        Some(Mlp { weights_t, biases })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_dispatched_epilogue_gives_the_portable_bits() {
        // 4,089 values over [-96, 55] and 7 special ones: 512 rows of 8.
        let special = [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            1e-40,
            -1e-40,
            -87.5,
        ];
        let z: Vec<f32> = (0..4089)
            .map(|i| (i as f32 - 2600.0) * 0.037)
            .chain(special)
            .collect();
        assert_eq!(z.len() % 8, 0);
        let bias: Vec<f32> = (0..8).map(|i| i as f32 * 0.1 - 0.35).collect();
        let (mut fast, mut portable) = (z.clone(), z);
        bias_elu(&mut fast, &bias);
        bias_elu_portable(&mut portable, &bias);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&fast), bits(&portable));
    }
}
