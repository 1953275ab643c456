//! See Cargo.toml: this binary only has to link. Everything the firmware calls in the controller
//! and in its link protocol (`hil_proto`) runs here on opaque data, so that no panic the optimiser cannot rule out is dead code.
#![no_std]
#![no_main]

use core::hint::black_box;

use controller::Controller;
use controller::frame::{ActuatorFrame, Command, MAX_SENSOR_WIRE_LEN, SensorFrame};
use controller::layout::LocomotionMode;
use controller::policy::{Policy, PolicyFile};
use controller::time::Instant;
use cortex_m_rt::entry;
use hil_proto::{Deframer, FromFirmware, MAX_FRAME};

/// A policy file, 4-byte aligned so its parameters can be read in place as f32 (as the firmware
/// reads its own from flash). Its contents do not matter: the optimiser never sees them.
#[repr(C, align(4))]
struct Aligned<T: ?Sized>(T);

static POLICY: &Aligned<[u8]> = &Aligned(*include_bytes!(
    "../../../fixtures/policy/untrained_student.postcard"
));

#[entry]
fn main() -> ! {
    let bytes: &[u8] = black_box(&POLICY.0);
    let Ok(file) = PolicyFile::parse(bytes) else {
        idle()
    };
    let Ok(params) = bytemuck::try_cast_slice::<u8, f32>(file.params_le_bytes()) else {
        idle()
    };
    let Ok(policy) = Policy::new(&file, params) else {
        idle()
    };
    let mut controller = Controller::new(policy);
    let mut deframer = Deframer::new();
    let mut sensor_wire = [0u8; MAX_SENSOR_WIRE_LEN];
    let mut command_wire = [0u8; 64];
    let mut actuator_wire = [0u8; 512];
    let mut link_frame = [0u8; MAX_FRAME];
    loop {
        // `--features deliberate-panic`: a panic path the optimiser cannot remove, to show the
        // check fails when there is one (scripts/panic_check.sh --deliberate-panic).
        #[cfg(feature = "deliberate-panic")]
        {
            let missing: Option<u8> = black_box(None);
            black_box(missing.unwrap());
        }
        // The controller's own wire forms.
        let frame = SensorFrame::from_wire(black_box(&mut sensor_wire)).ok();
        let command = Command::from_wire(black_box(&mut command_wire))
            .unwrap_or(Command::idle(LocomotionMode::Wheeled));
        let now = Instant::from_micros(black_box(0));
        let out: ActuatorFrame = controller.step(now, frame.as_ref(), &command);
        let _ = black_box(out.to_wire(black_box(&mut actuator_wire)));
        // The firmware's link: a byte into the deframer, a tick answered. (Not `hil_proto::decode`:
        // cobs 0.3's `decode_in_place` keeps two bounds checks that LLVM cannot prove in range.)
        if let Ok(Some(bytes)) = deframer.push(black_box(0)) {
            black_box(bytes);
        }
        let answer = FromFirmware::Tick {
            seq: black_box(0),
            gap_ticks: 0,
            out,
            instructions: 0,
        };
        let _ = black_box(hil_proto::encode(&answer, &mut link_frame));
    }
}

fn idle() -> ! {
    loop {
        black_box(());
    }
}

#[cfg(not(feature = "locate"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    unsafe extern "C" {
        /// Defined nowhere: a reference to it that survives optimisation fails the link.
        fn a_panic_path_is_reachable_from_the_controller() -> !;
    }
    // SAFETY: never executed; the symbol does not exist, so a binary that could call it does not
    // link.
    unsafe { a_panic_path_is_reachable_from_the_controller() }
}

/// `--features locate`: a panic handler that links, so that the panic calls left in the binary can
/// be found in its disassembly (scripts/panic_check.sh --locate).
#[cfg(feature = "locate")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    idle()
}
