//! The four fuzz targets. Each takes any bytes and panics only on a broken property.

use controller::frame::{
    Command, FrameLimits, MAX_COMMAND_WIRE_LEN, MAX_SENSOR_WIRE_LEN, SensorFrame, ValidFrame,
    VelocityLimits,
};
use controller::layout::MAX_ACTION_DIM;
use controller::policy::{Policy, PolicyFile};
use controller::time::Instant;
use hil_proto::{Deframer, LinkClock, MAX_FRAME, SeqCheck, ToFirmware};

use crate::status_check::check_status;
use crate::step_input;
use crate::student::student_controller;

/// `PolicyFile::parse` on a file made from `data`: its first byte's lowest bit set means "mend the
/// CRC trailer" (so that mutations reach the header and parameter checks behind the checksum), the
/// rest is the file. An accepted file's parameters read back bit for bit, are finite, and build a
/// policy whose inference runs on a zero observation.
pub fn policy_file(data: &[u8]) {
    let Some((&flags, bytes)) = data.split_first() else {
        return;
    };
    let mut file_bytes = bytes.to_vec();
    if flags & 1 == 1 && file_bytes.len() >= 4 {
        let end = file_bytes.len() - 4;
        let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC).checksum(&file_bytes[..end]);
        file_bytes[end..].copy_from_slice(&crc.to_le_bytes());
    }
    let Ok(file) = PolicyFile::parse(&file_bytes) else {
        return;
    };
    let mut params = vec![0.0f32; file.param_count()];
    let read = file
        .read_params(&mut params)
        .expect("an accepted file's parameters fit their own count");
    assert!(
        read.iter().all(|p| p.is_finite()),
        "non-finite parameters accepted"
    );
    assert!(file.params_match(&params));
    let policy = Policy::new(&file, &params).expect("an accepted file builds its policy");
    let obs = vec![0.0f32; policy.kind().obs_dim()];
    let mut out = [0.0f32; MAX_ACTION_DIM];
    // Finite weights can still overflow on some observation; the controller checks each output, so
    // the property here is only that inference runs.
    let _ = policy.infer(&obs, &mut out);
}

/// The sensor frame and command decoders on `data`, then validation of what decodes: a decoded
/// value re-encodes to exactly the bytes it came from, and validation answers without panicking.
pub fn wire(data: &[u8]) {
    if let Ok(frame) = SensorFrame::from_wire(data) {
        let mut buf = [0u8; MAX_SENSOR_WIRE_LEN];
        let bytes = frame.to_wire(&mut buf).expect("a decoded frame encodes");
        assert_eq!(&bytes[..], data, "a frame with two encodings");
        if let Ok(valid) = ValidFrame::new(&frame, None, &FrameLimits::DEFAULT) {
            // A valid frame is finite everywhere (validation rejects any non-finite float).
            assert!(valid.frame().planar_speed_m_s().is_finite());
            // The same frame again is stale.
            assert!(
                frame.check(Some(frame.stamp())).is_err(),
                "a repeated frame accepted"
            );
        }
    }
    if let Ok(command) = Command::from_wire(data) {
        let mut buf = [0u8; MAX_COMMAND_WIRE_LEN];
        let bytes = command
            .to_wire(&mut buf)
            .expect("a decoded command encodes");
        assert_eq!(&bytes[..], data, "a command with two encodings");
        if let Ok(valid) = command.check(&VelocityLimits::DEFAULT) {
            assert!(valid.velocity().iter().all(|v| v.is_finite()));
        }
    }
}

/// The HIL link on `data` as a byte stream: deframing, COBS and CRC, message decoding, the sequence
/// check and the link clock. Every message accepted re-encodes into a frame that decodes to it.
pub fn hil_link(data: &[u8]) {
    let mut deframer = Deframer::new();
    let mut seq = SeqCheck::default();
    let mut clock = LinkClock::default();
    for &byte in data {
        let frame = match deframer.push(byte) {
            Ok(Some(frame)) => frame,
            Ok(None) | Err(_) => continue,
        };
        let Ok(message) = hil_proto::decode::<ToFirmware>(frame) else {
            continue;
        };
        let mut out = [0u8; MAX_FRAME];
        let n = hil_proto::encode(&message, &mut out).expect("a decoded message encodes");
        assert_eq!(out[n - 1], 0, "a frame ends with its delimiter");
        assert!(
            out[..n - 1].iter().all(|&b| b != 0),
            "a zero inside a frame"
        );
        let back: ToFirmware =
            hil_proto::decode(&mut out[..n - 1]).expect("an encoded message decodes");
        assert_eq!(
            postcard::to_allocvec(&back).ok(),
            postcard::to_allocvec(&message).ok(),
            "the message changed on its round trip"
        );
        if let ToFirmware::Tick { seq: s, now_us, .. } = message
            && seq.accept(s).is_ok()
            && let Some(gap) = clock.observe(Instant::from_micros(now_us))
        {
            assert!(gap.total_micros() < now_us, "a gap tick after its tick");
        }
    }
}

/// The shipped student's `Controller::step` over the ticks of `data` ([`step_input`]): every output
/// within the controller's limits and every status word consistent with the fail-safe's table.
pub fn controller_step(data: &[u8]) {
    let mut controller = student_controller();
    step_input::decode(data, |t| {
        let out = controller.step(Instant::from_micros(t.now_us), t.frame.as_ref(), &t.command);
        tqw_tests::assert_output_within_limits(&out);
        check_status(&controller, &out.status);
    });
}
