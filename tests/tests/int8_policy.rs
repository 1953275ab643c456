//! The int8 policy: the file's layout and arithmetic pinned by an independent reading of the
//! documentation, every kernel giving the same bits, one typed error per kind of corruption, no
//! panic on any bytes (the shipped student's accuracy in int8: `train/tests/quantize.rs`).

use controller::layout::{ActionKind, MAX_ACTION_DIM};
use controller::policy::int8::{
    INT8_FORMAT_VERSION, INT8_MAGIC, Int8Kernel, Int8LayerRef, Int8PolicyFile, encode_int8_policy,
    int8_encoded_len, padded_inputs,
};
use controller::policy::{Policy, PolicyError, PolicyFile, PolicyHeader, Precision, elu};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use tqw_tests::LoadedPolicy;
use tqw_tests::untrained::untrained_policy_bytes;

const CRC32: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// The int8 file of an f32 policy's bytes, each weight rounded to the nearest step of its row's
/// `max |w| / 127` (what `train quantize --round-to-nearest` writes, without its calibrated
/// normaliser: the file's own is kept).
fn quantised(f32_bytes: &[u8]) -> Vec<u8> {
    let loaded = LoadedPolicy::from_bytes(f32_bytes.to_vec()).unwrap();
    let file = PolicyFile::parse(&loaded.bytes).unwrap();
    let tensors = sim_core::policy_io::policy_tensors(&file, &loaded.params).unwrap();
    let layers: Vec<(Vec<f32>, Vec<f32>, Vec<i8>)> = tensors
        .layers
        .iter()
        .map(|l| {
            let scales: Vec<f32> = l
                .weight
                .chunks(l.n_in)
                .map(|row| row.iter().fold(0.0f32, |m, w| m.max(w.abs())) / 127.0)
                .collect();
            let q = l
                .weight
                .iter()
                .enumerate()
                .map(|(k, w)| {
                    (w / scales[k / l.n_in])
                        .round_ties_even()
                        .clamp(-127.0, 127.0) as i8
                })
                .collect();
            (scales, l.bias.clone(), q)
        })
        .collect();
    let refs: [Int8LayerRef<'_>; 4] = std::array::from_fn(|l| Int8LayerRef {
        scales: &layers[l].0,
        biases: &layers[l].1,
        weights: &layers[l].2,
    });
    let normaliser = tensors.normaliser.as_ref().map(|(m, s)| (&m[..], &s[..]));
    let mut out = vec![0u8; int8_encoded_len(file.header()).unwrap()];
    let n = encode_int8_policy(file.header(), normaliser, &refs, &mut out).unwrap();
    assert_eq!(n, out.len());
    out
}

fn untrained_int8(kind: ActionKind, normaliser: bool) -> Vec<u8> {
    quantised(&untrained_policy_bytes(kind, normaliser, 7))
}

/// Where the parameters start: after the 8-byte prefix, the header and the padding to 4.
fn params_start(bytes: &[u8]) -> usize {
    let h = u16::from_le_bytes([bytes[6], bytes[7]]) as usize;
    (8 + h).div_ceil(4) * 4
}

fn f32_le(b: &[u8]) -> f32 {
    f32::from_le_bytes(b.try_into().unwrap())
}

/// The network read from the documented layout and run as the documentation writes it, one
/// value at a time (nothing of the controller's but `elu`).
fn documented_forward(bytes: &[u8], obs: &[f32]) -> Vec<f32> {
    let h = u16::from_le_bytes([bytes[6], bytes[7]]) as usize;
    let header: PolicyHeader = postcard::from_bytes(&bytes[8..8 + h]).unwrap();
    let dims = header.shape.dims();
    let mut at = params_start(bytes);
    let mut x: Vec<f32> = obs[..dims[0]].to_vec();
    if header.normaliser {
        let n = dims[0];
        for (i, v) in x.iter_mut().enumerate() {
            let mean = f32_le(&bytes[at + 4 * i..at + 4 * i + 4]);
            let std = f32_le(&bytes[at + 4 * (n + i)..at + 4 * (n + i) + 4]);
            *v = (*v - mean) / std;
        }
        at += 8 * n;
    }
    for (l, d) in dims.windows(2).enumerate() {
        let (n_in, n_out) = (d[0], d[1]);
        let padded = padded_inputs(n_in);
        let max = x.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        let (q, s_x): (Vec<i32>, f32) = if max == 0.0 {
            (vec![0; n_in], 0.0)
        } else {
            let inv = 32767.0 / max;
            let q = x
                .iter()
                .map(|v| ((v * inv).clamp(-32767.0, 32767.0)).round_ties_even() as i32)
                .collect();
            (q, max / 32767.0)
        };
        let weights = at + 8 * n_out;
        let mut y = Vec::with_capacity(n_out);
        for o in 0..n_out {
            let (g, r) = (o / 4, o % 4);
            let acc: i32 = (0..n_in)
                .map(|i| {
                    let w = bytes[weights + g * 4 * padded + (i / 4) * 16 + r * 4 + i % 4] as i8;
                    i32::from(w) * q[i]
                })
                .sum();
            let scale = f32_le(&bytes[at + 4 * o..at + 4 * o + 4]);
            let bias = f32_le(&bytes[at + 4 * (n_out + o)..at + 4 * (n_out + o) + 4]);
            y.push((acc as f32) * (scale * s_x) + bias);
        }
        at = weights + n_out * padded;
        x = if l < 3 {
            y.into_iter().map(elu).collect()
        } else {
            y
        };
    }
    assert_eq!(at, bytes.len() - 4, "the layers end at the CRC");
    x
}

fn random_obs(rng: &mut impl rand::Rng, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-3.0f32..3.0)).collect()
}

fn infer(policy: &Policy<'_>, obs: &[f32]) -> [f32; MAX_ACTION_DIM] {
    let mut out = [0.0; MAX_ACTION_DIM];
    assert!(policy.infer(obs, &mut out));
    out
}

#[test]
fn the_file_and_its_arithmetic_are_what_the_documentation_says() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
    for kind in [
        ActionKind::Walking,
        ActionKind::Wheeled,
        ActionKind::Student,
    ] {
        for normaliser in [false, true] {
            let bytes = untrained_int8(kind, normaliser);
            assert_eq!(&bytes[..4], &INT8_MAGIC);
            assert_eq!(
                u16::from_le_bytes([bytes[4], bytes[5]]),
                INT8_FORMAT_VERSION
            );
            let stored = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().unwrap());
            assert_eq!(CRC32.checksum(&bytes[..bytes.len() - 4]), stored);
            let file = Int8PolicyFile::parse(&bytes).expect("parses");
            assert_eq!(*file.header(), PolicyHeader::for_kind(kind, normaliser));
            assert_eq!(file.checksum(), stored);
            let policy = Policy::from_int8(&file).unwrap();
            assert_eq!((policy.kind(), policy.precision()), (kind, Precision::Int8));
            for _ in 0..5 {
                let obs = random_obs(&mut rng, kind.obs_dim());
                let got = infer(&policy, &obs);
                let want = documented_forward(&bytes, &obs);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got[..kind.action_dim()]), bits(&want), "{kind:?}");
                assert!(got[kind.action_dim()..].iter().all(|&v| v == 0.0));
            }
        }
    }
}

#[test]
fn every_kernel_gives_the_same_bits_on_the_whole_network() {
    let bytes = untrained_int8(ActionKind::Student, true);
    let file = Int8PolicyFile::parse(&bytes).unwrap();
    let portable = Policy::from_int8(&file)
        .unwrap()
        .with_int8_kernel(Int8Kernel::Portable);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let kernels: Vec<_> = Int8Kernel::available().collect();
    assert!(
        kernels.len() >= 2,
        "the host has a kernel besides the portable one"
    );
    for _ in 0..20 {
        let obs = random_obs(&mut rng, ActionKind::Student.obs_dim());
        let want = infer(&portable, &obs);
        for &kernel in &kernels {
            let policy = Policy::from_int8(&file).unwrap().with_int8_kernel(kernel);
            let got = infer(&policy, &obs);
            assert!(
                got.iter()
                    .zip(&want)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{kernel:?}"
            );
        }
    }
}

#[test]
fn an_f32_reader_and_an_int8_reader_refuse_each_others_files() {
    let f32_bytes = untrained_policy_bytes(ActionKind::Walking, false, 7);
    let int8 = quantised(&f32_bytes);
    assert!(Int8PolicyFile::is_int8(&int8) && !Int8PolicyFile::is_int8(&f32_bytes));
    assert_eq!(PolicyFile::parse(&int8).unwrap_err(), PolicyError::BadMagic);
    assert_eq!(
        Int8PolicyFile::parse(&f32_bytes).unwrap_err(),
        PolicyError::BadMagic
    );
}

fn reseal(bytes: &mut [u8]) {
    let end = bytes.len() - 4;
    let crc = CRC32.checksum(&bytes[..end]);
    bytes[end..].copy_from_slice(&crc.to_le_bytes());
}

#[test]
fn each_corruption_has_its_own_error() {
    let good = untrained_int8(ActionKind::Walking, true);
    let start = params_start(&good);
    let n_in = ActionKind::Walking.obs_dim();
    let layer1 = start + 8 * n_in;
    let weights1 = layer1 + 8 * 128;
    let parse = |b: &[u8]| Int8PolicyFile::parse(b).map(|_| ()).unwrap_err();
    let edited = |at: usize, value: &[u8]| {
        let mut b = good.clone();
        b[at..at + value.len()].copy_from_slice(value);
        reseal(&mut b);
        b
    };
    assert_eq!(parse(&good[..3]), PolicyError::Truncated);
    assert_eq!(parse(b"TQWPxxxxxxxx"), PolicyError::BadMagic);
    assert_eq!(
        parse(&edited(4, &7u16.to_le_bytes())),
        PolicyError::UnsupportedVersion(7)
    );
    assert_eq!(parse(&good[..good.len() - 1]), PolicyError::Truncated);
    let mut longer = good.clone();
    longer.push(0);
    assert_eq!(parse(&longer), PolicyError::TrailingBytes);
    let mut flipped = good.clone();
    flipped[weights1] ^= 1;
    assert_eq!(parse(&flipped), PolicyError::BadChecksum);
    // A header made for another layout: its version field, re-encoded.
    let h = u16::from_le_bytes([good[6], good[7]]) as usize;
    let mut header: PolicyHeader = postcard::from_bytes(&good[8..8 + h]).unwrap();
    header.layout_version += 1;
    let other = postcard::to_allocvec(&header).unwrap();
    assert_eq!(other.len(), h);
    assert_eq!(parse(&edited(8, &other)), PolicyError::LayoutMismatch);
    assert_eq!(
        parse(&edited(start, &f32::NAN.to_le_bytes())),
        PolicyError::NonFiniteParams
    );
    assert_eq!(
        parse(&edited(start + 4 * n_in, &0.0f32.to_le_bytes())),
        PolicyError::InvalidNormaliser
    );
    assert_eq!(
        parse(&edited(layer1, &f32::INFINITY.to_le_bytes())),
        PolicyError::NonFiniteParams
    );
    assert_eq!(
        parse(&edited(layer1, &(-1.0f32).to_le_bytes())),
        PolicyError::InvalidQuantisation
    );
    assert_eq!(
        parse(&edited(weights1, &[0x80])),
        PolicyError::InvalidQuantisation
    );
    // Input 246 of the walking teacher's first layer is padding (246 -> 248): its weight in the
    // first group's last chunk (inputs 244-247), row 0, third place.
    let pad = weights1 + 61 * 16 + 2;
    assert_eq!(good[pad], 0);
    assert_eq!(parse(&edited(pad, &[1])), PolicyError::InvalidQuantisation);
    assert!(
        Int8PolicyFile::parse(&edited(pad - 1, &[1])).is_ok(),
        "input 245 is real"
    );
}

#[test]
fn the_writer_refuses_what_the_reader_would_reject() {
    let header = PolicyHeader::for_kind(ActionKind::Walking, false);
    let dims = header.shape.dims();
    let rows: Vec<(Vec<f32>, Vec<f32>, Vec<i8>)> = dims
        .windows(2)
        .map(|d| (vec![0.01; d[1]], vec![0.0; d[1]], vec![1; d[0] * d[1]]))
        .collect();
    let write = |rows: &[(Vec<f32>, Vec<f32>, Vec<i8>)], normaliser: Option<(&[f32], &[f32])>| {
        let refs: [Int8LayerRef<'_>; 4] = std::array::from_fn(|l| Int8LayerRef {
            scales: &rows[l].0,
            biases: &rows[l].1,
            weights: &rows[l].2,
        });
        let mut out = vec![0u8; int8_encoded_len(&header).unwrap()];
        encode_int8_policy(&header, normaliser, &refs, &mut out).map(|n| out[..n].to_vec())
    };
    let good = write(&rows, None).unwrap();
    assert!(Int8PolicyFile::parse(&good).is_ok());
    let mut bad = rows.clone();
    bad[1].2[5] = i8::MIN;
    assert_eq!(
        write(&bad, None).unwrap_err(),
        PolicyError::InvalidQuantisation
    );
    let mut bad = rows.clone();
    bad[2].0[0] = -1.0;
    assert_eq!(
        write(&bad, None).unwrap_err(),
        PolicyError::InvalidQuantisation
    );
    let mut bad = rows.clone();
    bad[3].1[0] = f32::NAN;
    assert_eq!(write(&bad, None).unwrap_err(), PolicyError::NonFiniteParams);
    let mut bad = rows.clone();
    bad[0].2.pop();
    assert_eq!(write(&bad, None).unwrap_err(), PolicyError::ShapeMismatch);
    let n = dims[0];
    let (mean, std) = (vec![0.0; n], vec![1.0; n]);
    assert_eq!(
        write(&rows, Some((&mean, &std))).unwrap_err(),
        PolicyError::ShapeMismatch,
        "a normaliser the header does not announce"
    );
    let mut out = vec![0u8; 100];
    let refs: [Int8LayerRef<'_>; 4] = std::array::from_fn(|l| Int8LayerRef {
        scales: &rows[l].0,
        biases: &rows[l].1,
        weights: &rows[l].2,
    });
    assert_eq!(
        encode_int8_policy(&header, None, &refs, &mut out).unwrap_err(),
        PolicyError::BufferTooSmall
    );
}

#[test]
fn the_int8_student_is_a_quarter_of_the_f32_one() {
    let f32_bytes = untrained_policy_bytes(ActionKind::Student, true, 7);
    let int8 = quantised(&f32_bytes);
    let ratio = int8.len() as f64 / f32_bytes.len() as f64;
    assert!((0.25..0.26).contains(&ratio), "{ratio}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn arbitrary_bytes_never_panic(tail in proptest::collection::vec(any::<u8>(), 0..600), with_prefix in any::<bool>()) {
        let mut bytes = Vec::new();
        if with_prefix {
            bytes.extend_from_slice(&INT8_MAGIC);
            bytes.extend_from_slice(&INT8_FORMAT_VERSION.to_le_bytes());
        }
        bytes.extend_from_slice(&tail);
        prop_assert!(Int8PolicyFile::parse(&bytes).is_err());
    }

    #[test]
    fn any_flipped_bit_is_rejected(pos in any::<prop::sample::Index>(), bit in 0u8..8) {
        let good = untrained_int8(ActionKind::Wheeled, false);
        let mut bytes = good.clone();
        let at = pos.index(bytes.len());
        bytes[at] ^= 1 << bit;
        prop_assert!(Int8PolicyFile::parse(&bytes).is_err());
    }
}
