//! The policy file: round trips, one typed error per kind of corruption, and no panic on any bytes.
//!
//! `assemble` below re-implements the documented layout independently of the controller's writer, so
//! these tests also pin the format itself.

use controller::layout::{ActionKind, LAYOUT_HASH};
use controller::policy::{
    FORMAT_VERSION, MAGIC, NetworkShape, Policy, PolicyError, PolicyFile, PolicyHeader,
    encode_policy, encoded_len,
};
use proptest::prelude::*;
use tqw_tests::LoadedPolicy;
use tqw_tests::untrained::{untrained_params, untrained_policy_bytes};

const CRC32: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// Writes `header` and `params` in the documented layout, without any of the writer's checks.
fn assemble(header: &PolicyHeader, params: &[f32], version: u16) -> Vec<u8> {
    let h = postcard::to_allocvec(header).unwrap();
    let mut out = Vec::new();
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(&h);
    while out.len() % 4 != 0 {
        out.push(0);
    }
    for p in params {
        out.extend_from_slice(&p.to_le_bytes());
    }
    let crc = CRC32.checksum(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

fn walking() -> (PolicyHeader, Vec<f32>) {
    let header = PolicyHeader::for_kind(ActionKind::Walking, false);
    let params = untrained_params(&header, 3);
    (header, params)
}

fn reseal(bytes: &mut [u8]) {
    let end = bytes.len() - 4;
    let crc = CRC32.checksum(&bytes[..end]);
    bytes[end..].copy_from_slice(&crc.to_le_bytes());
}

#[test]
fn writer_output_equals_independent_assembly_and_round_trips() {
    for kind in [
        ActionKind::Walking,
        ActionKind::Wheeled,
        ActionKind::Student,
    ] {
        for normaliser in [false, true] {
            let header = PolicyHeader::for_kind(kind, normaliser);
            let params = untrained_params(&header, 11);
            let written = untrained_policy_bytes(kind, normaliser, 11);
            assert_eq!(
                written,
                assemble(&header, &params, FORMAT_VERSION),
                "{kind:?}"
            );
            let file = PolicyFile::parse(&written).expect("parses");
            assert_eq!(*file.header(), header);
            assert!(file.params_match(&params));
            let mut back = vec![0.0; params.len()];
            file.read_params(&mut back).unwrap();
            assert!(
                back.iter()
                    .zip(&params)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
            let start = written.len() - 4 - 4 * params.len();
            assert_eq!(start % 4, 0, "parameters 4-aligned");
        }
    }
}

#[test]
fn shipped_untrained_fixtures_parse_and_match_their_generator() {
    for (name, kind) in [
        ("student", ActionKind::Student),
        ("walking", ActionKind::Walking),
        ("wheeled", ActionKind::Wheeled),
    ] {
        let loaded = LoadedPolicy::fixture(&format!("policy/untrained_{name}.postcard"));
        assert_eq!(
            loaded.bytes,
            untrained_policy_bytes(kind, false, 1),
            "regenerate with the make_untrained_policy example"
        );
        assert_eq!(loaded.controller().policy().map(|p| p.kind()), Some(kind));
    }
}

#[test]
fn each_corruption_has_its_own_error() {
    let (header, params) = walking();
    let good = assemble(&header, &params, FORMAT_VERSION);
    assert!(PolicyFile::parse(&good).is_ok());
    let parse = |b: &[u8]| PolicyFile::parse(b).err();

    assert_eq!(
        parse(&good[..3]),
        Some(PolicyError::Truncated),
        "shorter than the prefix"
    );
    assert_eq!(
        parse(&good[..20]),
        Some(PolicyError::Truncated),
        "header cut"
    );
    assert_eq!(
        parse(&good[..good.len() - 1]),
        Some(PolicyError::Truncated),
        "trailer cut"
    );
    assert_eq!(parse(&[]), Some(PolicyError::Truncated));

    let mut b = good.clone();
    b[0] = b'X';
    assert_eq!(parse(&b), Some(PolicyError::BadMagic));

    let other = FORMAT_VERSION + 1;
    assert_eq!(
        parse(&assemble(&header, &params, other)),
        Some(PolicyError::UnsupportedVersion(other))
    );
    // Version 1 files (before the steering scale joined the header) are refused too.
    assert_eq!(
        parse(&assemble(&header, &params, 1)),
        Some(PolicyError::UnsupportedVersion(1))
    );

    let mut b = good.clone();
    b.push(0);
    assert_eq!(parse(&b), Some(PolicyError::TrailingBytes));

    let mut b = good.clone();
    let mid = b.len() / 2;
    b[mid] ^= 0x01;
    assert_eq!(
        parse(&b),
        Some(PolicyError::BadChecksum),
        "one flipped weight bit"
    );
    let mut b = good.clone();
    let last = b.len() - 1;
    b[last] ^= 0x80;
    assert_eq!(parse(&b), Some(PolicyError::BadChecksum), "flipped CRC bit");

    let mut b = good.clone();
    b[8] = 0xff; // first header byte (layout_version varint) made an unterminated varint
    b[9] = 0xff;
    b[10] = 0xff;
    reseal(&mut b);
    assert_eq!(parse(&b), Some(PolicyError::MalformedHeader));

    let other = PolicyHeader {
        layout_hash: LAYOUT_HASH ^ 1,
        ..header
    };
    assert_eq!(
        parse(&assemble(&other, &params, FORMAT_VERSION)),
        Some(PolicyError::LayoutMismatch)
    );
    let other = PolicyHeader {
        layout_version: header.layout_version + 1,
        ..header
    };
    assert_eq!(
        parse(&assemble(&other, &params, FORMAT_VERSION)),
        Some(PolicyError::LayoutMismatch)
    );

    // A consistent file of another shape (64 hidden units): complete and intact, but not compiled here.
    let small = PolicyHeader {
        shape: NetworkShape {
            hidden: [64, 64, 64],
            ..header.shape
        },
        ..header
    };
    let small_params = vec![0.01; small.param_count()];
    assert_eq!(
        parse(&assemble(&small, &small_params, FORMAT_VERSION)),
        Some(PolicyError::ShapeMismatch)
    );
    // The student's shape with a walking action kind.
    let wrong = PolicyHeader {
        shape: NetworkShape::for_kind(ActionKind::Student),
        ..header
    };
    let wrong_params = vec![0.01; wrong.param_count()];
    assert_eq!(
        parse(&assemble(&wrong, &wrong_params, FORMAT_VERSION)),
        Some(PolicyError::ShapeMismatch)
    );

    let mut other = header;
    other.offsets_rad[4] += 0.1;
    assert_eq!(
        parse(&assemble(&other, &params, FORMAT_VERSION)),
        Some(PolicyError::ContractMismatch),
        "offsets"
    );
    let other = PolicyHeader {
        position_scale: 0.05,
        steering_scale: 0.05,
        ..header
    };
    assert_eq!(
        parse(&assemble(&other, &params, FORMAT_VERSION)),
        Some(PolicyError::ContractMismatch),
        "scale"
    );
    let mut other = header;
    other.default_pose_rad[12] = -2.0;
    assert_eq!(
        parse(&assemble(&other, &params, FORMAT_VERSION)),
        Some(PolicyError::ContractMismatch),
        "pose"
    );

    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut p = params.clone();
        p[1234] = bad;
        assert_eq!(
            parse(&assemble(&header, &p, FORMAT_VERSION)),
            Some(PolicyError::NonFiniteParams)
        );
    }

    let normalised = PolicyHeader {
        normaliser: true,
        ..header
    };
    let mut p = untrained_params(&normalised, 3);
    p[controller::layout::WALKING_OBS_DIM + 5] = 0.0; // a std of zero (the stds follow the means)
    assert_eq!(
        parse(&assemble(&normalised, &p, FORMAT_VERSION)),
        Some(PolicyError::InvalidNormaliser)
    );
}

#[test]
fn the_stored_checksum_tells_files_apart_where_a_whole_file_crc_cannot() {
    let (header, params) = walking();
    let mut other = params.clone();
    other[0] += 1.0;
    let (a, b) = (
        assemble(&header, &params, FORMAT_VERSION),
        assemble(&header, &other, FORMAT_VERSION),
    );
    let (fa, fb) = (
        PolicyFile::parse(&a).unwrap(),
        PolicyFile::parse(&b).unwrap(),
    );
    assert_eq!(fa.checksum(), CRC32.checksum(&a[..a.len() - 4]));
    assert_ne!(fa.checksum(), fb.checksum());
    // The CRC-32 residue: over a message and its own CRC, every valid file gives the same value (the
    // HIL bench once compared these, which never told two policies apart).
    assert_eq!(CRC32.checksum(&a), 0x2144_DF1C);
    assert_eq!(CRC32.checksum(&b), 0x2144_DF1C);
}

#[test]
fn writer_refuses_what_the_reader_would_reject() {
    let (header, mut params) = walking();
    let mut buf = vec![0u8; encoded_len(&header).unwrap()];
    assert_eq!(
        encode_policy(&header, &params, &mut buf[..100]),
        Err(PolicyError::BufferTooSmall)
    );
    assert_eq!(
        encode_policy(&header, &params[1..], &mut buf),
        Err(PolicyError::ShapeMismatch)
    );
    let other = PolicyHeader {
        layout_hash: 0,
        ..header
    };
    assert_eq!(
        encode_policy(&other, &params, &mut buf),
        Err(PolicyError::LayoutMismatch)
    );
    params[0] = f32::NAN;
    assert_eq!(
        encode_policy(&header, &params, &mut buf),
        Err(PolicyError::NonFiniteParams)
    );
}

#[test]
fn policy_refuses_params_of_another_file() {
    let (header, params) = walking();
    let bytes = assemble(&header, &params, FORMAT_VERSION);
    let file = PolicyFile::parse(&bytes).unwrap();
    let mut other = params.clone();
    other[7] += 1.0;
    assert_eq!(
        Policy::new(&file, &other).err(),
        Some(PolicyError::ParamsMismatch)
    );
    assert_eq!(
        Policy::new(&file, &params[1..]).err(),
        Some(PolicyError::ParamsMismatch)
    );
    assert!(Policy::new(&file, &params).is_ok());
    let mut small = vec![0.0; 10];
    assert_eq!(
        file.read_params(&mut small).err(),
        Some(PolicyError::BufferTooSmall)
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Arbitrary bytes (sometimes behind a valid prefix) never panic, and whatever parses re-encodes to
    /// exactly the same bytes.
    #[test]
    fn arbitrary_bytes_never_panic(tail in proptest::collection::vec(any::<u8>(), 0..600), with_prefix in any::<bool>()) {
        let mut bytes = Vec::new();
        if with_prefix {
            bytes.extend_from_slice(&MAGIC);
            bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        }
        bytes.extend_from_slice(&tail);
        if let Ok(file) = PolicyFile::parse(&bytes) {
            let mut params = vec![0.0; file.param_count()];
            file.read_params(&mut params).unwrap();
            let mut out = vec![0u8; encoded_len(file.header()).unwrap()];
            let n = encode_policy(file.header(), &params, &mut out).unwrap();
            prop_assert_eq!(&out[..n], &bytes[..]);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any single flipped bit of a valid file is rejected.
    #[test]
    fn any_flipped_bit_is_rejected(pos in any::<prop::sample::Index>(), bit in 0u8..8) {
        let (header, params) = walking();
        let mut bytes = assemble(&header, &params, FORMAT_VERSION);
        let i = pos.index(bytes.len());
        bytes[i] ^= 1 << bit;
        prop_assert!(PolicyFile::parse(&bytes).is_err());
    }
}
