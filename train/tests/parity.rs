//! The trainable MLP's forward pass equals the controller's inference on the same weights, and its
//! gradients equal finite differences.

use controller::layout::{ActionKind, MAX_ACTION_DIM};
use controller::policy::{Policy, PolicyFile, PolicyHeader, encode_policy, encoded_len};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use train::modules::{Batch, Mlp};

/// Largest accepted |train - controller| on outputs of magnitude about 1: the two sum in different
/// orders (gemm blocks against input order). Measured 1.2e-7 to 1.8e-7.
const PARITY_TOLERANCE: f32 = 2e-6;

#[test]
fn trainable_mlp_equals_controller_inference() {
    for (kind, seed) in [
        (ActionKind::Walking, 1),
        (ActionKind::Wheeled, 2),
        (ActionKind::Student, 3),
    ] {
        let header = PolicyHeader::for_kind(kind, false);
        let dims = header.shape.dims();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mlp = Mlp::new(&dims, 1.0, &mut rng);
        let params = mlp.export_params();
        let mut bytes = vec![0u8; encoded_len(&header).unwrap()];
        encode_policy(&header, &params, &mut bytes).unwrap();
        let file = PolicyFile::parse(&bytes).unwrap();
        let policy = Policy::new(&file, &params).unwrap();
        let batch = 16;
        let x = Batch::from_fn(batch, dims[0], |_, _| rng.random_range(-2.0..2.0f32));
        let y = mlp.forward(&x);
        let mut worst = 0.0f32;
        for r in 0..batch {
            let obs: Vec<f32> = (0..dims[0]).map(|c| x[(r, c)]).collect();
            let mut out = [0.0; MAX_ACTION_DIM];
            assert!(policy.infer(&obs, &mut out));
            for c in 0..dims[4] {
                worst = worst.max((out[c] - y[(r, c)]).abs());
            }
        }
        println!("{kind:?}: max |train - controller| = {worst:.2e}");
        assert!(worst < PARITY_TOLERANCE, "{kind:?}: {worst}");
    }
}

#[test]
fn policy_file_parameters_read_back_into_the_same_network() {
    // Output widths off and on the 32-wide panel: a tail panel and full panels.
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for dims in [vec![277, 512, 256, 128, 20], vec![7, 33, 5]] {
        let mlp = Mlp::new(&dims, 1.0, &mut rng);
        let back = Mlp::from_params(&dims, &mlp.export_params()).unwrap();
        assert_eq!(back, mlp, "{dims:?}");
    }
    let mlp = Mlp::new(&[7, 33, 5], 1.0, &mut rng);
    let mut params = mlp.export_params();
    assert!(Mlp::from_params(&[7, 33, 6], &params).is_none());
    params.push(0.0);
    assert!(Mlp::from_params(&[7, 33, 5], &params).is_none());
    assert!(Mlp::from_params(&[7], &[]).is_none());
}

#[test]
fn gradients_match_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mlp = Mlp::new(&[5, 7, 6, 4, 3], 1.0, &mut rng);
    let x = Batch::from_fn(4, 5, |_, _| rng.random_range(-1.5..1.5f32));
    let target = Batch::from_fn(4, 3, |_, _| rng.random_range(-1.0..1.0f32));
    let minus_target = |y: &Batch| Batch::from_fn(4, 3, |r, c| y[(r, c)] - target[(r, c)]);
    // loss = 0.5 |y - target|^2, d loss / d y = y - target.
    let loss = |m: &Mlp| 0.5 * minus_target(&m.forward(&x)).norm_squared();
    let (y, tape) = mlp.forward_tape(&x);
    let grads = mlp.backward(&x, &tape, &minus_target(&y));
    let h = 1e-2;
    for l in 0..4 {
        for k in [0, mlp.weights_t[l].len() / 2, mlp.weights_t[l].len() - 1] {
            let mut plus = mlp.clone();
            plus.weights_t[l].as_mut_slice()[k] += h;
            let mut minus = mlp.clone();
            minus.weights_t[l].as_mut_slice()[k] -= h;
            let numeric = (loss(&plus) - loss(&minus)) / (2.0 * h);
            let analytic = grads.weights_t[l].as_slice()[k];
            assert!(
                (numeric - analytic).abs() < 2e-3 + 2e-2 * analytic.abs(),
                "layer {l} weight {k}: {numeric} vs {analytic}"
            );
        }
        let mut plus = mlp.clone();
        plus.biases[l][0] += h;
        let mut minus = mlp.clone();
        minus.biases[l][0] -= h;
        let numeric = (loss(&plus) - loss(&minus)) / (2.0 * h);
        assert!(
            (numeric - grads.biases[l][0]).abs() < 2e-3 + 2e-2 * numeric.abs(),
            "layer {l} bias"
        );
    }
}
