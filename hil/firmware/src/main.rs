//! The tqw controller as Cortex-M4F firmware: boots on QEMU's mps2-an386, checks the policy embedded
//! in flash (f32 or int8, by its magic), then serves control ticks over UART0 (COBS + CRC frames of
//! `hil_proto` messages), one `Controller::step` per tick, with the instructions each step took.
//!
//! Safety net: a frame that fails any check is counted and answered with `Rejected`, never acted on;
//! a jump of the host's tick clock runs a missing-frame tick first (`hil_proto::LinkClock`); a link
//! that stays silent for [`WATCHDOG_WRAPS`] SysTick periods makes the firmware step its controller
//! without a frame past the hold delay (safe stop) and send the result; a panic or HardFault sends
//! the torque-off output and halts.
#![no_std]
#![no_main]

mod stack;
mod systick;
#[cfg_attr(feature = "stm32f405", path = "usart_stm32.rs")]
mod uart;

use controller::Controller;
use controller::frame::{ActuatorFrame, Command};
use controller::layout::{JOINTS, LocomotionMode, NUM_POSITION_JOINTS, NUM_WHEELS};
use controller::policy::int8::Int8PolicyFile;
use controller::policy::{Policy, PolicyFile};
use controller::status::Status;
use controller::time::{Duration, Instant};
use cortex_m_rt::{ExceptionFrame, entry, exception};
use hil_proto::{
    Deframer, FromFirmware, LinkClock, LinkCounts, LinkError, MAX_FRAME, SeqCheck, ToFirmware,
};

/// The policy file, 4-byte aligned so its parameters can be read in place as f32.
#[repr(C, align(4))]
struct Aligned<T: ?Sized>(T);

static POLICY: &Aligned<[u8]> = &Aligned(*include_bytes!(concat!(
    env!("OUT_DIR"),
    "/policy.postcard"
)));

/// SysTick periods (0.168 s of virtual time each) without a valid frame before the watchdog acts:
/// 0.34 s, far above a lockstep host's pause between ticks (a few milliseconds of virtual time).
const WATCHDOG_WRAPS: u32 = 2;
/// How far the watchdog's missing-frame tick lies after the last accepted tick: past the hold
/// delay, so the controller's fail-safe goes straight to its latched safe stop.
const WATCHDOG_STEP: Duration = Duration::from_millis(1000);

fn send(message: &FromFirmware) {
    let mut buf = [0u8; MAX_FRAME];
    if let Ok(n) = hil_proto::encode(message, &mut buf) {
        uart::write(&buf[..n]);
    }
}

fn policy_error_code(e: controller::policy::PolicyError) -> u8 {
    use controller::policy::PolicyError::*;
    match e {
        Truncated => 1,
        BadMagic => 2,
        UnsupportedVersion(_) => 3,
        MalformedHeader => 4,
        TrailingBytes => 5,
        BadChecksum => 6,
        LayoutMismatch => 7,
        ShapeMismatch => 8,
        ContractMismatch => 9,
        NonFiniteParams => 10,
        InvalidNormaliser => 11,
        BufferTooSmall => 12,
        ParamsMismatch => 13,
        InvalidQuantisation => 14,
    }
}

#[entry]
fn main() -> ! {
    stack::paint();
    uart::init();
    systick::init();
    let bytes = &POLICY.0;
    // An int8 file is read in place (its weights as bytes); an f32 file's parameters are viewed
    // as f32 in flash. `params` counts parameters: f32 values, or an int8 file's bytes.
    let policy = if Int8PolicyFile::is_int8(bytes) {
        Int8PolicyFile::parse(bytes).and_then(|file| {
            let params = file.params_bytes().len();
            Ok((Policy::from_int8(&file)?, params, file.checksum()))
        })
    } else {
        PolicyFile::parse(bytes).and_then(|file| {
            let params = bytemuck::try_cast_slice::<u8, f32>(file.params_le_bytes())
                .map_err(|_| controller::policy::PolicyError::Truncated)?;
            Ok((Policy::new(&file, params)?, params.len(), file.checksum()))
        })
    };
    let controller = match policy {
        Ok((p, params, checksum)) => {
            send(&FromFirmware::Hello {
                policy_crc: checksum,
                params: params as u32,
            });
            Controller::new(p).with_scan_noise_m(hil_proto::SCAN_NOISE_M)
        }
        Err(e) => {
            send(&FromFirmware::PolicyRejected {
                error: policy_error_code(e),
            });
            Controller::without_policy(LocomotionMode::Wheeled)
        }
    };
    serve(controller)
}

fn serve(mut controller: Controller<'static>) -> ! {
    let mut deframer = Deframer::new();
    let mut seq = SeqCheck::default();
    let mut clock = LinkClock::default();
    let mut counts = LinkCounts::default();
    let mut ticks: u32 = 0;
    let mut last_now = Instant::ZERO;
    let mut last_command = Command::idle(LocomotionMode::Wheeled);
    let mut silent_wraps: u32 = 0;
    systick::wrapped();
    loop {
        let Some(byte) = uart::try_read() else {
            if systick::wrapped() {
                silent_wraps += 1;
                if silent_wraps >= WATCHDOG_WRAPS {
                    silent_wraps = 0;
                    counts.watchdog = counts.watchdog.saturating_add(1);
                    last_now = last_now + WATCHDOG_STEP;
                    let out = controller.step(last_now, None, &last_command);
                    send(&FromFirmware::Watchdog { out });
                }
            }
            continue;
        };
        let reject = |counts: &mut LinkCounts, error: LinkError| {
            counts.count(error);
            send(&FromFirmware::Rejected {
                error,
                counts: *counts,
            });
        };
        let frame = match deframer.push(byte) {
            Ok(Some(f)) => f,
            Ok(None) => continue,
            Err(e) => {
                reject(&mut counts, e);
                continue;
            }
        };
        match hil_proto::decode::<ToFirmware>(frame) {
            Err(e) => reject(&mut counts, e),
            Ok(ToFirmware::SelfTestFault) => self_test_fault(&mut counts),
            Ok(ToFirmware::Report) => send(&FromFirmware::Report {
                counts,
                ticks,
                stack_peak_bytes: stack::peak_bytes(),
            }),
            Ok(ToFirmware::Tick {
                seq: s,
                now_us,
                frame,
                command,
            }) => {
                if let Err(e) = seq.accept(s) {
                    reject(&mut counts, e);
                    continue;
                }
                silent_wraps = 0;
                let now = Instant::from_micros(now_us);
                let mut gap_ticks = 0;
                if let Some(t) = clock.observe(now) {
                    controller.step(t, None, &last_command);
                    gap_ticks = 1;
                }
                let start = systick::now();
                let out = controller.step(now, frame.as_ref(), &command);
                let end = systick::now();
                last_now = now;
                last_command = command;
                ticks = ticks.wrapping_add(1);
                send(&FromFirmware::Tick {
                    seq: s,
                    gap_ticks,
                    out,
                    instructions: systick::instructions(systick::elapsed(start, end)),
                });
            }
        }
    }
}

/// The `self-test` build's deliberate HardFault (an undefined instruction; UsageFault is not enabled,
/// so it escalates to HardFault).
#[cfg(feature = "self-test")]
fn self_test_fault(_: &mut LinkCounts) {
    // SAFETY: `udf` traps into the HardFault handler, which never returns.
    unsafe { core::arch::asm!("udf #0") };
}

/// Without the `self-test` feature the request is refused like any malformed frame.
#[cfg(not(feature = "self-test"))]
fn self_test_fault(counts: &mut LinkCounts) {
    counts.count(LinkError::Malformed);
    send(&FromFirmware::Rejected {
        error: LinkError::Malformed,
        counts: *counts,
    });
}

/// The torque-off output: no stiffness, leg damping, wheels braked to zero speed.
fn safe_output() -> ActuatorFrame {
    let mut kd = [controller::DAMP_KD_NM_S_RAD; controller::layout::NUM_JOINTS];
    for (k, j) in kd.iter_mut().zip(&JOINTS).skip(NUM_POSITION_JOINTS) {
        *k = j.kd_nm_s_rad;
    }
    ActuatorFrame {
        seq: 0,
        position_target_rad: [0.0; NUM_POSITION_JOINTS],
        wheel_velocity_target_rad_s: [0.0; NUM_WHEELS],
        kp_nm_rad: [0.0; controller::layout::NUM_JOINTS],
        kd_nm_s_rad: kd,
        status: Status {
            state: controller::mode::ModeState::SafeStop,
            action: controller::failsafe::Action::Damp,
            ..Status::running(LocomotionMode::Wheeled)
        },
    }
}

/// The one fault path of panics and HardFaults: report the safe output, then halt.
fn fault() -> ! {
    uart::init();
    send(&FromFirmware::Fault { out: safe_output() });
    loop {
        core::hint::spin_loop();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    fault()
}

#[exception]
unsafe fn HardFault(_frame: &ExceptionFrame) -> ! {
    fault()
}
