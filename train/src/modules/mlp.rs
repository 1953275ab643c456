//! A trainable MLP on nalgebra matrices: batched forward with a tape, backward, and export in the
//! controller's layout.
//!
//! Samples are rows (`batch x features`). Each layer keeps `W^T` (`in x out`) so that the forward
//! pass is one gemm, `Z = A W^T + 1 b^T`; the activation is the controller's own ELU.

use controller::policy::elu;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, RngExt};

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

/// What the forward pass keeps for the backward pass.
#[derive(Clone, Debug)]
pub struct MlpTape {
    /// Layer inputs: `inputs[0]` is the batch, `inputs[l]` the activation after layer `l - 1`.
    inputs: Vec<DMatrix<f32>>,
    /// Pre-activations of the hidden layers.
    pre: Vec<DMatrix<f32>>,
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
    pub fn forward(&self, x: &DMatrix<f32>) -> DMatrix<f32> {
        self.forward_tape(x).0
    }

    /// Output and the tape for [`Self::backward`].
    pub fn forward_tape(&self, x: &DMatrix<f32>) -> (DMatrix<f32>, MlpTape) {
        let mut inputs = vec![x.clone()];
        let mut pre = Vec::new();
        let last = self.weights_t.len() - 1;
        let mut a = x.clone();
        for (l, (wt, b)) in self.weights_t.iter().zip(&self.biases).enumerate() {
            let mut z = &a * wt;
            for mut row in z.row_iter_mut() {
                row += b.transpose();
            }
            if l == last {
                return (z, MlpTape { inputs, pre });
            }
            a = z.map(elu);
            pre.push(z);
            inputs.push(a.clone());
        }
        unreachable!("an MLP has at least one layer")
    }

    /// Gradients of the parameters given `d loss / d output` (`batch x out`) and the forward tape.
    pub fn backward(&self, tape: &MlpTape, d_out: &DMatrix<f32>) -> MlpGrads {
        let n = self.weights_t.len();
        let mut weights_t = vec![DMatrix::zeros(0, 0); n];
        let mut biases = vec![DVector::zeros(0); n];
        let mut g = d_out.clone();
        for l in (0..n).rev() {
            // An explicit transpose routes the product through the blocked sgemm kernel (nalgebra's
            // `tr_mul` is a loop of dot products, measured 4x slower here).
            weights_t[l] = tape.inputs[l].transpose() * &g;
            biases[l] = g.row_sum().transpose();
            if l > 0 {
                let mut da = &g * self.weights_t[l].transpose();
                // ELU'(z) = 1 for z > 0, exp(z) = elu(z) + 1 otherwise.
                da.zip_apply(&tape.pre[l - 1], |d, z| {
                    *d *= if z > 0.0 { 1.0 } else { elu(z) + 1.0 }
                });
                g = da;
            }
        }
        MlpGrads { weights_t, biases }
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
