//! See Cargo.toml: this crate only has to build.
#![no_std]

use controller::frame::{Command, SensorFrame};
use controller::layout::{INTERMEDIATE_POSE_RAD, LocomotionMode};
use controller::policy::{Policy, PolicyFile};
use controller::time::Instant;

/// Runs one tick of the policy in `bytes` over `params`; returns the first target, or NaN if the file
/// is rejected. Exported so the whole step is linked and checked, not dead-code-eliminated.
#[unsafe(no_mangle)]
pub extern "C" fn tqw_nostd_check(bytes: *const u8, len: usize, params: *const f32, n: usize) -> f32 {
    if bytes.is_null() || params.is_null() {
        return f32::NAN;
    }
    // SAFETY: the caller passes valid, initialised buffers of the given lengths (this function is
    // never called; it exists to be linked).
    let (bytes, params) = unsafe { (core::slice::from_raw_parts(bytes, len), core::slice::from_raw_parts(params, n)) };
    let Ok(file) = PolicyFile::parse(bytes) else { return f32::NAN };
    let Ok(policy) = Policy::new(&file, params) else { return f32::NAN };
    let mut c = controller::Controller::new(policy);
    let frame = SensorFrame::resting(0, Instant::ZERO, INTERMEDIATE_POSE_RAD);
    c.step(Instant::ZERO, Some(&frame), &Command::idle(LocomotionMode::Wheeled))
        .position_target_rad[0]
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {}
}
