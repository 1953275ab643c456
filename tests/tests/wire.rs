//! postcard wire forms of the frames: exact round trips, bounded lengths, no panic on any bytes.

use controller::frame::{
    ActuatorFrame, Command, MAX_ACTUATOR_WIRE_LEN, MAX_COMMAND_WIRE_LEN, MAX_SENSOR_WIRE_LEN,
    SensorFrame, WireError,
};
use controller::layout::INTERMEDIATE_POSE_RAD;
use controller::time::Instant;
use proptest::prelude::*;
use tqw_tests::LoadedPolicy;
use tqw_tests::strategies::{command, sensor_frame};

fn bits(f: &SensorFrame) -> Vec<u8> {
    postcard::to_allocvec(f).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn sensor_frame_round_trips_bit_exactly(f in sensor_frame(2)) {
        let mut buf = [0u8; MAX_SENSOR_WIRE_LEN];
        let n = f.to_wire(&mut buf).unwrap().len();
        prop_assert!(n <= MAX_SENSOR_WIRE_LEN);
        let back = SensorFrame::from_wire(&buf[..n]).unwrap();
        prop_assert_eq!(bits(&back), bits(&f)); // NaN payloads included
        prop_assert_eq!(SensorFrame::from_wire(&buf[..n - 1]), Err(WireError::Truncated));
    }

    #[test]
    fn command_round_trips(c in command(2)) {
        let mut buf = [0u8; MAX_COMMAND_WIRE_LEN];
        let n = c.to_wire(&mut buf).unwrap().len();
        let back = Command::from_wire(&buf[..n]).unwrap();
        prop_assert_eq!(postcard::to_allocvec(&back).unwrap(), postcard::to_allocvec(&c).unwrap());
    }

    #[test]
    fn actuator_frames_from_the_controller_round_trip(frames in proptest::collection::vec((sensor_frame(10), command(10)), 1..6)) {
        let loaded = LoadedPolicy::fixture("policy/untrained_wheeled.postcard");
        let mut c = loaded.controller();
        for (f, cmd) in &frames {
            let out = c.step(f.time, Some(f), cmd);
            let mut buf = [0u8; MAX_ACTUATOR_WIRE_LEN];
            let n = out.to_wire(&mut buf).unwrap().len();
            prop_assert_eq!(ActuatorFrame::from_wire(&buf[..n]).unwrap(), out);
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..1100)) {
        let _ = SensorFrame::from_wire(&bytes);
        let _ = Command::from_wire(&bytes);
        let _ = ActuatorFrame::from_wire(&bytes);
    }

    /// Valid encodings with a few bytes overwritten (random bytes alone rarely get past the first
    /// field): whatever still decodes re-encodes to exactly the bytes it came from, so the wire
    /// form has one encoding per value and a decoder cannot be fooled into reading two values
    /// from one frame.
    #[test]
    fn whatever_decodes_re_encodes_to_the_same_bytes(
        f in sensor_frame(2),
        c in command(2),
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..4),
    ) {
        let mut sensor = postcard::to_allocvec(&f).unwrap();
        let mut cmd = postcard::to_allocvec(&c).unwrap();
        for (at, byte) in &edits {
            let i = at.index(sensor.len());
            sensor[i] = *byte;
            let j = at.index(cmd.len());
            cmd[j] = *byte;
        }
        if let Ok(back) = SensorFrame::from_wire(&sensor) {
            let mut buf = [0u8; MAX_SENSOR_WIRE_LEN];
            prop_assert_eq!(back.to_wire(&mut buf).unwrap(), &sensor[..]);
        }
        if let Ok(back) = Command::from_wire(&cmd) {
            let mut buf = [0u8; MAX_COMMAND_WIRE_LEN];
            prop_assert_eq!(back.to_wire(&mut buf).unwrap(), &cmd[..]);
        }
    }
}

#[test]
fn errors_are_typed() {
    let f = SensorFrame::resting(1, Instant::from_millis(1), INTERMEDIATE_POSE_RAD);
    let mut small = [0u8; 16];
    assert_eq!(f.to_wire(&mut small).err(), Some(WireError::BufferTooSmall));
    let mut buf = [0u8; MAX_SENSOR_WIRE_LEN + 1];
    let n = f.to_wire(&mut buf).unwrap().len();
    assert_eq!(
        SensorFrame::from_wire(&buf[..n + 1]).err(),
        Some(WireError::TrailingBytes)
    );
    // An invalid enum tag for the requested mode.
    let mut cbuf = [0u8; MAX_COMMAND_WIRE_LEN];
    let m = Command::idle(controller::layout::LocomotionMode::Walking)
        .to_wire(&mut cbuf)
        .unwrap()
        .len();
    cbuf[12] = 7;
    assert_eq!(
        Command::from_wire(&cbuf[..m]).err(),
        Some(WireError::Malformed)
    );
}

/// Found by the `wire` fuzz target: postcard's decoder reads an overlong varint (0x81 0x00 for 1) as
/// the shorter one's value, so one frame had two wire forms. Decoding now rejects every encoding
/// but the canonical one.
#[test]
fn an_overlong_varint_is_not_the_frame_s_encoding() {
    let f = SensorFrame::resting(1, Instant::from_micros(20_000), INTERMEDIATE_POSE_RAD);
    let mut buf = [0u8; MAX_SENSOR_WIRE_LEN];
    let canonical = f.to_wire(&mut buf).unwrap().to_vec();
    assert_eq!(canonical[0], 0x01, "seq 1 is one varint byte");
    let overlong = [&[0x81, 0x00][..], &canonical[1..]].concat();
    assert_eq!(
        SensorFrame::from_wire(&overlong),
        Err(WireError::NonCanonical)
    );
    assert_eq!(
        SensorFrame::from_wire(&canonical).map(|g| bits(&g)),
        Ok(bits(&f))
    );
    let c = Command::idle(controller::layout::LocomotionMode::Walking);
    let mut buf = [0u8; MAX_COMMAND_WIRE_LEN];
    let canonical = c.to_wire(&mut buf).unwrap().to_vec();
    // The mode is a varint enum tag (1 for walking): 0x81 0x00 is it, overlong.
    let tag = canonical.len() - 3;
    assert_eq!(canonical[tag], 0x01);
    let overlong = [&canonical[..tag], &[0x81, 0x00][..], &canonical[tag + 1..]].concat();
    assert_eq!(Command::from_wire(&overlong), Err(WireError::NonCanonical));
}
