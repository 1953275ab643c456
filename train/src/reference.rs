//! An exact (f64) forward pass of an ELU MLP: the yardstick the checkpoint import's parity report
//! and the ONNX export's parity test measure the controller's f32 inference against; and a plain f32
//! pass, which says how far float32 arithmetic alone strays from it on a given network.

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

/// The same network as [`elu_mlp_f64`] in f32, summed in input order as a plain loop (PyTorch's CPU
/// kernels also accumulate in f32): the float32 floor a parity figure is read against.
pub fn elu_mlp_f32(layers: &[(&[f32], &[f32])], x: Vec<f32>) -> Vec<f32> {
    let last = layers.len().saturating_sub(1);
    layers.iter().enumerate().fold(x, |act, (l, (w, b))| {
        let n_in = act.len();
        b.iter()
            .enumerate()
            .map(|(o, &bias)| {
                let s = bias + (0..n_in).map(|i| w[o * n_in + i] * act[i]).sum::<f32>();
                if l < last && s <= 0.0 { s.exp_m1() } else { s }
            })
            .collect()
    })
}
