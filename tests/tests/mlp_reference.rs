//! The controller's MLP against a plain reference written here: f64 accumulation, `f64::exp`.

use controller::layout::{ActionKind, MAX_ACTION_DIM};
use controller::policy::{
    Policy, PolicyFile, PolicyHeader, encode_policy, encoded_len, pack_linear, unpack_linear,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Largest |controller - reference| accepted, over outputs of magnitude about 1. Measured: 4.8e-7 to 5.8e-7
/// (f32 rounding of 512-term sums and of `expf`); the bound leaves a margin of about 17x.
const MAX_ABS_DIFF: f64 = 1e-5;

/// `params` in the reference's own order: per layer, row-major `out x in` weights then biases.
fn reference_forward(dims: &[usize; 5], params: &[f32], x: &[f32]) -> Vec<f64> {
    let mut act: Vec<f64> = x.iter().map(|&v| v as f64).collect();
    let mut at = 0;
    for (layer, w) in dims.windows(2).enumerate() {
        let (n_in, n_out) = (w[0], w[1]);
        let weights = &params[at..at + n_in * n_out];
        let bias = &params[at + n_in * n_out..at + n_in * n_out + n_out];
        at += n_in * n_out + n_out;
        let mut next = vec![0.0f64; n_out];
        for o in 0..n_out {
            let mut s = bias[o] as f64;
            for i in 0..n_in {
                s += weights[o * n_in + i] as f64 * act[i];
            }
            next[o] = if layer < 3 && s <= 0.0 {
                s.exp() - 1.0
            } else {
                s
            };
        }
        act = next;
    }
    act
}

fn check_kind(kind: ActionKind, seed: u64) -> f64 {
    let header = PolicyHeader::for_kind(kind, false);
    let dims = header.shape.dims();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Full-size random weights (no output scaling) so the output layer is exercised at magnitude ~1.
    let mut params = Vec::with_capacity(header.param_count());
    for w in dims.windows(2) {
        let bound = 1.0 / (w[0] as f32).sqrt() * 1.7;
        params.extend((0..w[1] * (w[0] + 1)).map(|_| rng.random_range(-bound..bound)));
    }
    // The file wants each layer's weights in panels.
    let mut file_params = params.clone();
    let mut at = 0;
    for w in dims.windows(2) {
        let n = w[0] * w[1];
        assert!(pack_linear(
            &params[at..at + n],
            w[0],
            w[1],
            &mut file_params[at..at + n]
        ));
        let mut back = vec![0.0; n];
        assert!(unpack_linear(
            &file_params[at..at + n],
            w[0],
            w[1],
            &mut back
        ));
        assert_eq!(back, params[at..at + n]);
        at += n + w[1];
    }
    let mut bytes = vec![0u8; encoded_len(&header).unwrap()];
    encode_policy(&header, &file_params, &mut bytes).unwrap();
    let file = PolicyFile::parse(&bytes).unwrap();
    let policy = Policy::new(&file, &file_params).unwrap();
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let x: Vec<f32> = (0..dims[0]).map(|_| rng.random_range(-3.0..3.0)).collect();
        let mut out = [0.0; MAX_ACTION_DIM];
        assert!(policy.infer(&x, &mut out));
        let want = reference_forward(&dims, &params, &x);
        for (o, w) in out.iter().zip(&want) {
            worst = worst.max((*o as f64 - w).abs());
        }
        assert!(
            out[dims[4]..].iter().all(|&v| v == 0.0),
            "unused outputs zeroed"
        );
    }
    worst
}

#[test]
fn mlp_matches_f64_reference_for_every_compiled_shape() {
    for (kind, seed) in [
        (ActionKind::Walking, 1),
        (ActionKind::Wheeled, 2),
        (ActionKind::Student, 3),
    ] {
        let worst = check_kind(kind, seed);
        println!("{kind:?}: max |controller - f64 reference| = {worst:.3e}");
        assert!(worst < MAX_ABS_DIFF, "{kind:?}: {worst:e}");
    }
}

#[test]
fn infer_rejects_short_observation_without_panicking() {
    let header = PolicyHeader::for_kind(ActionKind::Walking, false);
    let params = tqw_tests::untrained::untrained_params(&header, 5);
    let mut bytes = vec![0u8; encoded_len(&header).unwrap()];
    encode_policy(&header, &params, &mut bytes).unwrap();
    let file = PolicyFile::parse(&bytes).unwrap();
    let policy = Policy::new(&file, &params).unwrap();
    let mut out = [1.0; MAX_ACTION_DIM];
    assert!(!policy.infer(&[0.0; 10], &mut out));
    assert_eq!(out, [0.0; MAX_ACTION_DIM]);
}

#[test]
fn normaliser_is_applied_before_the_network() {
    // A file with normaliser (mean m, std s) on input x must equal the plain network on (x - m) / s.
    let plain = PolicyHeader::for_kind(ActionKind::Wheeled, false);
    let layers = tqw_tests::untrained::untrained_params(&plain, 9);
    let normed = PolicyHeader {
        normaliser: true,
        ..plain
    };
    let n = plain.shape.input as usize;
    let mean: Vec<f32> = (0..n).map(|i| 0.01 * i as f32).collect();
    let std: Vec<f32> = (0..n).map(|i| 0.5 + 0.001 * i as f32).collect();
    let params: Vec<f32> = mean.iter().chain(&std).chain(&layers).copied().collect();
    let enc = |h: &PolicyHeader, p: &[f32]| {
        let mut b = vec![0u8; encoded_len(h).unwrap()];
        encode_policy(h, p, &mut b).unwrap();
        b
    };
    let (b1, b2) = (enc(&plain, &layers), enc(&normed, &params));
    let (f1, f2) = (
        PolicyFile::parse(&b1).unwrap(),
        PolicyFile::parse(&b2).unwrap(),
    );
    let (p1, p2) = (
        Policy::new(&f1, &layers).unwrap(),
        Policy::new(&f2, &params).unwrap(),
    );
    let x: Vec<f32> = (0..n).map(|i| (i as f32 * 0.37).sin()).collect();
    let xn: Vec<f32> = x
        .iter()
        .zip(&mean)
        .zip(&std)
        .map(|((x, m), s)| (x - m) / s)
        .collect();
    let (mut o1, mut o2) = ([0.0; MAX_ACTION_DIM], [0.0; MAX_ACTION_DIM]);
    assert!(p1.infer(&xn, &mut o1) && p2.infer(&x, &mut o2));
    assert_eq!(o1.map(f32::to_bits), o2.map(f32::to_bits));
}
