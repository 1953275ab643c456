//! The link between the HIL host and the controller firmware: typed messages, their framing, and the
//! link clock that both sides use to turn a gap in the stream into missing-frame ticks.
//!
//! A frame on the wire is `COBS(postcard(message) ++ CRC-32(postcard(message)) as little-endian) ++ 0x00`.
//! The receiver splits the byte stream at zeros ([`Deframer`]), then checks length, COBS, CRC and
//! postcard in that order; every failure is a [`LinkError`] that is counted and never acted on. The
//! sequence number inside a [`ToFirmware::Tick`] must grow ([`SeqCheck`]): duplicates and reordered
//! frames are rejected too.
#![cfg_attr(not(test), no_std)]
#![deny(unsafe_code)]
#![deny(missing_docs)]
// Panic-freedom, as in `controller` (ARCHITECTURE 5, "Panic-freedom").
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented,
        clippy::indexing_slicing
    )
)]

use controller::frame::{ActuatorFrame, Command, SensorFrame};
use controller::time::{CONTROL_PERIOD, Duration, Instant};

/// Largest encoded payload (postcard message plus CRC) either side accepts, bytes: a `Tick` with a
/// full sensor frame is about 1,050.
pub const MAX_PAYLOAD: usize = 1280;
/// Largest frame on the wire, bytes (COBS adds one byte per 254 and the delimiter).
pub const MAX_FRAME: usize = cobs::max_encoding_length(MAX_PAYLOAD) + 1;

/// The height scan's noise the firmware's controller is configured for, m (uniform, +-): the
/// reference's sensor noise (`docs/design.md`, "Mode selection": the mode selector filters the scan
/// ray by ray with a gain chosen from it). The host's reference controller is configured the same, so
/// the lockstep comparison stays bit for bit; the noise the host puts on the scan it sends is its own
/// option (`--scan-noise-m`).
pub const SCAN_NOISE_M: f32 = 0.1;

/// CRC-32 (IEEE), as the policy file uses.
const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// From the host to the firmware.
#[allow(clippy::large_enum_variant)] // reason: no_std without a heap; one message lives per tick
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ToFirmware {
    /// One control tick: run `Controller::step(now, frame, command)`.
    Tick {
        /// Link sequence number, growing by at least one per tick.
        seq: u32,
        /// The tick's time on the host's (the simulation's) clock, microseconds.
        now_us: u64,
        /// The sensor frame, `None` when the sensors delivered nothing.
        frame: Option<SensorFrame>,
        /// The operator's command.
        command: Command,
    },
    /// Ask for the [`FromFirmware::Report`].
    Report,
    /// Bench only: a firmware built with the `self-test` feature executes an undefined instruction
    /// (a HardFault) to exercise its fault path; any other build rejects it as malformed.
    SelfTestFault,
}

/// From the firmware to the host.
#[allow(clippy::large_enum_variant)] // reason: no_std without a heap; one message lives per tick
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum FromFirmware {
    /// Sent once at boot, after the embedded policy passed its checks.
    Hello {
        /// The embedded policy file's stored CRC-32 ([`controller::policy::PolicyFile::checksum`]).
        policy_crc: u32,
        /// Its parameter count.
        params: u32,
    },
    /// The embedded policy failed its checks; the firmware holds its outputs safe and does nothing
    /// else.
    PolicyRejected {
        /// `controller::policy::PolicyError` as a number, in declaration order from 1.
        error: u8,
    },
    /// The answer to a [`ToFirmware::Tick`].
    Tick {
        /// The request's sequence number.
        seq: u32,
        /// Missing-frame ticks the firmware ran first because the link clock jumped (see
        /// [`LinkClock`]).
        gap_ticks: u32,
        /// The controller's output.
        out: ActuatorFrame,
        /// Instructions the `step` call took (SysTick under `-icount shift=0`), 0 if unmeasured.
        instructions: u32,
    },
    /// A received frame was rejected (not acted on).
    Rejected {
        /// Why.
        error: LinkError,
        /// Totals so far.
        counts: LinkCounts,
    },
    /// No valid frame within the firmware's own watchdog deadline: it stepped its controller
    /// without a frame, past the hold delay, and sends the resulting safe-stop output.
    Watchdog {
        /// The controller's output.
        out: ActuatorFrame,
    },
    /// The answer to [`ToFirmware::Report`].
    Report {
        /// Link error totals.
        counts: LinkCounts,
        /// Ticks served.
        ticks: u32,
        /// Peak stack use since boot, bytes (stack painting).
        stack_peak_bytes: u32,
    },
    /// A panic or HardFault: the firmware sent its safe output and halted.
    Fault {
        /// The safe output (no stiffness, damping only, wheels braked).
        out: ActuatorFrame,
    },
}

/// Why a frame was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum LinkError {
    /// Longer than [`MAX_FRAME`] before its delimiter.
    Oversized,
    /// Too short to hold a CRC, or its COBS encoding is broken (a truncated frame).
    Truncated,
    /// The CRC does not match (a corrupted frame).
    BadCrc,
    /// The CRC matched but the payload is not a message.
    Malformed,
    /// The sequence number did not grow (a duplicate or a reordered frame).
    OutOfOrder,
}

/// Link error totals, one per [`LinkError`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct LinkCounts {
    /// [`LinkError::Oversized`].
    pub oversized: u32,
    /// [`LinkError::Truncated`].
    pub truncated: u32,
    /// [`LinkError::BadCrc`].
    pub bad_crc: u32,
    /// [`LinkError::Malformed`].
    pub malformed: u32,
    /// [`LinkError::OutOfOrder`].
    pub out_of_order: u32,
    /// Firmware watchdog expiries.
    pub watchdog: u32,
}

impl LinkCounts {
    /// Counts one `error`.
    pub fn count(&mut self, error: LinkError) {
        let c = match error {
            LinkError::Oversized => &mut self.oversized,
            LinkError::Truncated => &mut self.truncated,
            LinkError::BadCrc => &mut self.bad_crc,
            LinkError::Malformed => &mut self.malformed,
            LinkError::OutOfOrder => &mut self.out_of_order,
        };
        *c = c.saturating_add(1);
    }
}

/// Encodes `message` into `out` as one frame (delimiter included); returns its length.
pub fn encode<T: serde::Serialize>(
    message: &T,
    out: &mut [u8; MAX_FRAME],
) -> Result<usize, LinkError> {
    let mut payload = [0u8; MAX_PAYLOAD];
    let (body, _crc_room) = payload.split_at_mut(MAX_PAYLOAD - 4);
    let used = postcard::to_slice(message, body)
        .map_err(|_| LinkError::Oversized)?
        .len();
    let crc = CRC.checksum(body.get(..used).unwrap_or_default());
    let framed = payload.get_mut(..used + 4).ok_or(LinkError::Oversized)?;
    if let Some((_, crc_out)) = framed.split_last_chunk_mut::<4>() {
        *crc_out = crc.to_le_bytes();
    }
    let (room, _delimiter) = out.split_at_mut(MAX_FRAME - 1);
    let n = cobs::try_encode(framed, room).map_err(|_| LinkError::Oversized)?;
    *out.get_mut(n).ok_or(LinkError::Oversized)? = 0;
    Ok(n + 1)
}

/// Decodes one frame's bytes (without the delimiter) in place. Never panics.
pub fn decode<'de, T: serde::Deserialize<'de>>(frame: &'de mut [u8]) -> Result<T, LinkError> {
    if frame.len() > MAX_FRAME {
        return Err(LinkError::Oversized);
    }
    let n = cobs::decode_in_place(frame).map_err(|_| LinkError::Truncated)?;
    if n < 4 {
        return Err(LinkError::Truncated);
    }
    let Some((payload, crc)) = frame.get(..n).and_then(|f| f.split_last_chunk::<4>()) else {
        return Err(LinkError::Truncated);
    };
    let want = u32::from_le_bytes(*crc);
    if CRC.checksum(payload) != want {
        return Err(LinkError::BadCrc);
    }
    postcard::from_bytes(payload).map_err(|_| LinkError::Malformed)
}

/// Splits a byte stream into frames at the zero delimiters, in a fixed buffer.
#[derive(Clone, Debug)]
pub struct Deframer {
    buf: [u8; MAX_FRAME],
    len: usize,
    overflowed: bool,
}

impl Default for Deframer {
    fn default() -> Self {
        Self::new()
    }
}

impl Deframer {
    /// An empty deframer.
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_FRAME],
            len: 0,
            overflowed: false,
        }
    }

    /// Feeds one byte. At a delimiter returns the frame's bytes (without it), or
    /// `Err(Oversized)` if the frame outgrew the buffer; otherwise `Ok(None)`.
    pub fn push(&mut self, byte: u8) -> Result<Option<&mut [u8]>, LinkError> {
        if byte == 0 {
            let (len, overflowed) = (self.len, self.overflowed);
            self.len = 0;
            self.overflowed = false;
            return if overflowed {
                Err(LinkError::Oversized)
            } else if len == 0 {
                Ok(None)
            } else {
                Ok(self.buf.get_mut(..len))
            };
        }
        if let Some(slot) = self.buf.get_mut(self.len) {
            *slot = byte;
            self.len += 1;
        } else {
            self.overflowed = true;
        }
        Ok(None)
    }
}

/// Accepts sequence numbers that grow (wrapping, RFC 1982 serial arithmetic as the sensor frames).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SeqCheck {
    last: Option<u32>,
}

impl SeqCheck {
    /// `Ok` and remembers `seq` if it is newer than the last accepted one.
    pub fn accept(&mut self, seq: u32) -> Result<(), LinkError> {
        match self.last {
            Some(last) if (seq.wrapping_sub(last) as i32) <= 0 => Err(LinkError::OutOfOrder),
            _ => {
                self.last = Some(seq);
                Ok(())
            }
        }
    }
}

/// The link clock: when the host's tick time jumps by more than [`LINK_DEADLINE`] since the last
/// accepted tick, the link has lost frames. Both the firmware and the host's reference controller
/// then run one missing-frame tick one control period before the real one, so the controller's own
/// fail-safe sees the whole gap without a frame (Hold for a short gap, SafeStop once the gap exceeds
/// the hold delay), and both sides stay bit-identical. A link that goes silent altogether is the
/// firmware watchdog's job.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkClock {
    last: Option<Instant>,
}

/// Longest gap between accepted ticks before the link counts as lost: five control periods.
pub const LINK_DEADLINE: Duration = Duration::from_micros(5 * CONTROL_PERIOD.total_micros());

impl LinkClock {
    /// For an accepted tick at `now`: the time of the missing-frame tick to run first, if any.
    pub fn observe(&mut self, now: Instant) -> Option<Instant> {
        let gap = self.last.and_then(|last| {
            now.checked_since(last)
                .filter(|d| d.total_micros() > LINK_DEADLINE.total_micros())
                .map(|_| Instant::from_micros(now.total_micros() - CONTROL_PERIOD.total_micros()))
        });
        self.last = Some(now);
        gap
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller::layout::{LocomotionMode, WHEELED_POSE_RAD};

    fn tick(seq: u32) -> ToFirmware {
        ToFirmware::Tick {
            seq,
            now_us: 20_000 * u64::from(seq),
            frame: Some(SensorFrame::resting(
                seq,
                Instant::from_micros(20_000 * u64::from(seq)),
                WHEELED_POSE_RAD,
            )),
            command: Command::idle(LocomotionMode::Wheeled),
        }
    }

    fn frames_of(bytes: &[u8]) -> Vec<Result<ToFirmware, LinkError>> {
        let mut d = Deframer::new();
        let mut out = Vec::new();
        for &b in bytes {
            match d.push(b) {
                Ok(Some(f)) => out.push(decode::<ToFirmware>(f)),
                Ok(None) => {}
                Err(e) => out.push(Err(e)),
            }
        }
        out
    }

    #[test]
    fn round_trip_and_size() {
        let mut buf = [0u8; MAX_FRAME];
        let n = encode(&tick(3), &mut buf).unwrap();
        assert!(n < MAX_FRAME, "{n}");
        assert_eq!(frames_of(&buf[..n]), vec![Ok(tick(3))]);
    }

    #[test]
    fn every_single_bit_flip_is_rejected() {
        let mut buf = [0u8; MAX_FRAME];
        let n = encode(&tick(7), &mut buf).unwrap();
        for bit in 0..(n - 1) * 8 {
            let mut bad = buf[..n].to_vec();
            bad[bit / 8] ^= 1 << (bit % 8);
            for f in frames_of(&bad) {
                assert!(f.is_err(), "bit {bit} accepted");
            }
        }
    }

    #[test]
    fn truncation_and_oversize_are_rejected() {
        let mut buf = [0u8; MAX_FRAME];
        let n = encode(&tick(1), &mut buf).unwrap();
        for cut in [1, 3, n / 2, n - 2] {
            let mut bad = buf[..cut].to_vec();
            bad.push(0);
            assert!(frames_of(&bad).iter().all(Result::is_err), "cut {cut}");
        }
        let long = vec![1u8; MAX_FRAME + 10];
        let mut stream = long.clone();
        stream.push(0);
        assert_eq!(frames_of(&stream), vec![Err(LinkError::Oversized)]);
    }

    #[test]
    fn sequence_numbers_must_grow() {
        let mut s = SeqCheck::default();
        assert!(s.accept(5).is_ok());
        assert_eq!(s.accept(5), Err(LinkError::OutOfOrder));
        assert_eq!(s.accept(4), Err(LinkError::OutOfOrder));
        assert!(s.accept(9).is_ok());
        assert!(
            s.accept(u32::MAX).is_err(),
            "far in the past by serial arithmetic"
        );
    }

    #[test]
    fn the_link_clock_turns_a_gap_into_one_missing_tick() {
        let mut c = LinkClock::default();
        assert_eq!(c.observe(Instant::from_millis(100)), None);
        assert_eq!(
            c.observe(Instant::from_millis(200)),
            None,
            "exactly the deadline is fine"
        );
        assert_eq!(
            c.observe(Instant::from_millis(700)),
            Some(Instant::from_millis(680))
        );
    }
}
