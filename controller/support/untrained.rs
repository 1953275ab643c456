// Seeded, untrained policy files for fixtures, benchmarks and tests (std side only).
//
// Included with `#[path]` by the `make_untrained_policy` example, the benchmark and the `tqw-tests`
// crate, so that all three make the very same files.

use controller::layout::{ActionKind, INTERMEDIATE_POSE_RAD, NUM_POSITION_JOINTS};
use controller::policy::{PolicyHeader, encode_policy, encoded_len};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Parameters of an untrained `header` network: PyTorch's default `nn.Linear` initialisation,
/// weights and biases uniform in `+-1/sqrt(fan_in)`, except that the output layer's weights are scaled
/// by 0.01 and, for the student, its biases are the intermediate pose, so the untrained student holds
/// a posture instead of folding. A normaliser, if asked for, is the identity (mean 0, std 1).
pub fn untrained_params(header: &PolicyHeader, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let dims = header.shape.dims();
    let mut params = Vec::with_capacity(header.param_count());
    if header.normaliser {
        params.extend(std::iter::repeat_n(0.0, dims[0]));
        params.extend(std::iter::repeat_n(1.0, dims[0]));
    }
    for (layer, w) in dims.windows(2).enumerate() {
        let (fan_in, fan_out) = (w[0], w[1]);
        let bound = 1.0 / (fan_in as f32).sqrt();
        let is_output = layer == 3;
        let scale = if is_output { 0.01 } else { 1.0 };
        for _ in 0..fan_in * fan_out {
            params.push(scale * rng.random_range(-bound..bound));
        }
        for o in 0..fan_out {
            let b = rng.random_range(-bound..bound);
            let pose = INTERMEDIATE_POSE_RAD
                .get(o)
                .filter(|_| o < NUM_POSITION_JOINTS);
            params.push(match pose {
                Some(&q) if is_output && header.action_kind == ActionKind::Student => q,
                _ if is_output => 0.01 * b,
                _ => b,
            });
        }
    }
    params
}

/// A complete untrained policy file of `kind`.
pub fn untrained_policy_bytes(kind: ActionKind, normaliser: bool, seed: u64) -> Vec<u8> {
    let header = PolicyHeader::for_kind(kind, normaliser);
    let params = untrained_params(&header, seed);
    let mut out = vec![0u8; encoded_len(&header).expect("header encodes")];
    let n = encode_policy(&header, &params, &mut out).expect("untrained policy encodes");
    out.truncate(n);
    out
}
