//! An exact (f64) forward pass of an ELU MLP: the yardstick the checkpoint import's parity report
//! and the ONNX export's parity test measure the controller's f32 inference against.

/// `y = W_L elu(... elu(W_1 x + b_1)) + b_L` in f64, with `layers` input first as `(weights, biases)`:
/// the weights row-major `n_out x n_in` (PyTorch's `nn.Linear.weight`), `n_out` the biases' length
/// and `n_in` the previous layer's output (or `x`'s length).
pub fn elu_mlp_f64(layers: &[(&[f32], &[f32])], x: Vec<f64>) -> Vec<f64> {
    let last = layers.len().saturating_sub(1);
    layers.iter().enumerate().fold(x, |act, (l, (w, b))| {
        let n_in = act.len();
        b.iter()
            .enumerate()
            .map(|(o, &bias)| {
                let s = f64::from(bias)
                    + (0..n_in)
                        .map(|i| f64::from(w[o * n_in + i]) * act[i])
                        .sum::<f64>();
                if l < last && s <= 0.0 { s.exp_m1() } else { s }
            })
            .collect()
    })
}
