//! The input format of [`crate::targets::controller_step`]: a byte string read as records, each a
//! tag byte and a payload, that drive a controller tick by tick. The format is small enough for a
//! fuzzer's mutations to mean something (one byte turns a tick into a gap, a clock jump or a
//! reset) and full enough to carry a recorded trace ([`encode`]: the golden traces seed the corpus).
//!
//! A tag's low three bits are the record's kind; its high five bits are the time step before the
//! tick, in units of [`DT_UNIT_US`] (so 4 is one 20 ms control period):
//!
//! | kind | payload | the tick |
//! |---|---|---|
//! | 0 `FULL` | a postcard `SensorFrame`, then a postcard `Command` | that frame and command |
//! | 1 `NEXT` | none | the last frame with the sequence and time advanced, the last command |
//! | 2 `EDIT` | `u16` float index, `f32` value (little-endian) | as `NEXT`, with that float of the frame set |
//! | 3 `GAP` | none | no frame, the last command |
//! | 4 `COMMAND` | a postcard `Command` | none: the command for the ticks that follow |
//! | 5 `RESET` | none | as `NEXT`, with `reset` set for this tick |
//! | 6 `CLOCK` | `u64` microseconds | none: the controller's clock jumps there (also backwards) |
//! | 7 `STALE` | none | the last frame again, unchanged |
//!
//! A record cut short ends the input. At most [`MAX_TICKS`] ticks are read.

use controller::frame::{Command, SensorFrame};
use controller::layout::{LocomotionMode, WHEELED_POSE_RAD};
use controller::time::Instant;

/// The time step unit of a tag's high bits, µs.
pub const DT_UNIT_US: u64 = 5_000;
/// Ticks read from one input at most.
pub const MAX_TICKS: usize = 600;
/// The controller's clock at the start, µs.
pub const START_US: u64 = 1_000_000;

const FULL: u8 = 0;
const NEXT: u8 = 1;
const EDIT: u8 = 2;
const GAP: u8 = 3;
const COMMAND: u8 = 4;
const RESET: u8 = 5;
const CLOCK: u8 = 6;
const STALE: u8 = 7;

/// One tick's inputs to `Controller::step`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tick {
    /// The controller's clock, µs.
    pub now_us: u64,
    /// The frame, `None` for a gap.
    pub frame: Option<SensorFrame>,
    /// The command.
    pub command: Command,
}

/// The frame every input starts from: at rest in the wheeled posture.
pub fn initial_frame() -> SensorFrame {
    SensorFrame::resting(0, Instant::from_micros(START_US), WHEELED_POSE_RAD)
}

/// The frame's floats in a fixed order (IMU, base velocity, joints, contacts, height scan), for
/// `EDIT` records.
pub fn frame_floats_mut(f: &mut SensorFrame) -> impl Iterator<Item = &mut f32> {
    f.imu
        .angular_velocity_rad_s
        .iter_mut()
        .chain(&mut f.imu.linear_acceleration_m_s2)
        .chain(&mut f.imu.projected_gravity)
        .chain(&mut f.base_linear_velocity_m_s)
        .chain(&mut f.joint_position_rad)
        .chain(&mut f.joint_velocity_rad_s)
        .chain(&mut f.joint_torque_nm)
        .chain(&mut f.foot_contact_force_n)
        .chain(&mut f.wheel_contact_force_n)
        .chain(f.height_scan_m.iter_mut().flatten())
}

/// Reads `bytes` as records; calls `tick` with each tick's inputs, in order.
pub fn decode(bytes: &[u8], mut tick: impl FnMut(&Tick)) {
    let mut rest = bytes;
    let mut now_us = START_US;
    let mut frame = initial_frame();
    let mut command = Command::idle(LocomotionMode::Wheeled);
    let mut ticks = 0;
    while ticks < MAX_TICKS {
        let Some((&tag, after)) = rest.split_first() else {
            return;
        };
        rest = after;
        let dt_us = u64::from(tag >> 3) * DT_UNIT_US;
        let advance = |frame: &mut SensorFrame, now_us: &mut u64| {
            *now_us = now_us.saturating_add(dt_us);
            frame.seq = frame.seq.wrapping_add(1);
            frame.time = Instant::from_micros(frame.time.total_micros().saturating_add(dt_us));
        };
        let mut sent = Some(frame);
        let mut this_command = command;
        match tag & 0x07 {
            FULL => {
                let Ok((f, after)) = postcard::take_from_bytes::<SensorFrame>(rest) else {
                    return;
                };
                let Ok((c, after)) = postcard::take_from_bytes::<Command>(after) else {
                    return;
                };
                rest = after;
                now_us = now_us.saturating_add(dt_us);
                (frame, command) = (f, c);
                (sent, this_command) = (Some(f), c);
            }
            NEXT => {
                advance(&mut frame, &mut now_us);
                sent = Some(frame);
            }
            EDIT => {
                let Some((payload, after)) = rest.split_at_checked(6) else {
                    return;
                };
                rest = after;
                let index = usize::from(u16::from_le_bytes([payload[0], payload[1]]));
                let value = f32::from_le_bytes([payload[2], payload[3], payload[4], payload[5]]);
                let count = frame_floats_mut(&mut frame).count();
                if let Some(v) = frame_floats_mut(&mut frame).nth(index % count) {
                    *v = value;
                }
                advance(&mut frame, &mut now_us);
                sent = Some(frame);
            }
            GAP => {
                now_us = now_us.saturating_add(dt_us);
                sent = None;
            }
            COMMAND => {
                let Ok((c, after)) = postcard::take_from_bytes::<Command>(rest) else {
                    return;
                };
                rest = after;
                command = c;
                continue;
            }
            RESET => {
                advance(&mut frame, &mut now_us);
                sent = Some(frame);
                this_command.reset = true;
            }
            CLOCK => {
                let Some((payload, after)) = rest.split_at_checked(8) else {
                    return;
                };
                rest = after;
                now_us = u64::from_le_bytes(payload.try_into().unwrap_or([0; 8]));
                continue;
            }
            _ /* STALE */ => {
                now_us = now_us.saturating_add(dt_us);
            }
        }
        tick(&Tick {
            now_us,
            frame: sent,
            command: this_command,
        });
        ticks += 1;
    }
}

/// Encodes `ticks` (a recorded trace) as records that [`decode`] reads back tick for tick: a
/// `CLOCK` where a step does not fit a tag, `FULL` for a frame, `COMMAND` and `GAP` for a tick
/// without one.
pub fn encode(ticks: &[Tick]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut now_us = START_US;
    let mut command = Command::idle(LocomotionMode::Wheeled);
    for t in ticks {
        let step = t.now_us.checked_sub(now_us);
        let units = match step {
            Some(d) if d % DT_UNIT_US == 0 && d / DT_UNIT_US < 32 => (d / DT_UNIT_US) as u8,
            _ => {
                out.push(CLOCK);
                out.extend_from_slice(&t.now_us.to_le_bytes());
                0
            }
        };
        match t.frame {
            Some(f) => {
                out.push(FULL | (units << 3));
                out.extend(postcard::to_allocvec(&f).unwrap_or_default());
                out.extend(postcard::to_allocvec(&t.command).unwrap_or_default());
                command = t.command;
            }
            None => {
                if t.command != command {
                    out.push(COMMAND);
                    out.extend(postcard::to_allocvec(&t.command).unwrap_or_default());
                    command = t.command;
                }
                out.push(GAP | (units << 3));
            }
        }
        now_us = t.now_us;
    }
    out
}

/// Record builders for hand-written seeds.
pub mod record {
    use super::*;

    /// A `NEXT` record after `dt_units` of [`DT_UNIT_US`].
    pub fn next(dt_units: u8) -> Vec<u8> {
        vec![NEXT | (dt_units << 3)]
    }

    /// An `EDIT` record setting float `index` to `value`.
    pub fn edit(dt_units: u8, index: u16, value: f32) -> Vec<u8> {
        let mut v = vec![EDIT | (dt_units << 3)];
        v.extend_from_slice(&index.to_le_bytes());
        v.extend_from_slice(&value.to_le_bytes());
        v
    }

    /// A `GAP` record.
    pub fn gap(dt_units: u8) -> Vec<u8> {
        vec![GAP | (dt_units << 3)]
    }

    /// A `COMMAND` record.
    pub fn command(c: &Command) -> Vec<u8> {
        let mut v = vec![COMMAND];
        v.extend(postcard::to_allocvec(c).unwrap_or_default());
        v
    }

    /// A `RESET` record.
    pub fn reset(dt_units: u8) -> Vec<u8> {
        vec![RESET | (dt_units << 3)]
    }

    /// A `CLOCK` record.
    pub fn clock(now_us: u64) -> Vec<u8> {
        let mut v = vec![CLOCK];
        v.extend_from_slice(&now_us.to_le_bytes());
        v
    }

    /// A `STALE` record.
    pub fn stale(dt_units: u8) -> Vec<u8> {
        vec![STALE | (dt_units << 3)]
    }
}
