//! SysTick as a free-running 24-bit down-counter on the core clock: the instruction meter of a step
//! and the firmware watchdog's clock. Under `qemu -icount shift=0` it counts one tick per 40
//! instructions (25 MHz against 1 ns per instruction; ARCHITECTURE 9), the same on every run.

use core::ptr::{read_volatile, write_volatile};

const CSR: *mut u32 = 0xE000_E010 as *mut u32;
const RVR: *mut u32 = 0xE000_E014 as *mut u32;
const CVR: *mut u32 = 0xE000_E018 as *mut u32;

/// Instructions per SysTick count under `-icount shift=0` (25 MHz SysTick, 1 ns per instruction).
pub const INSTRUCTIONS_PER_COUNT: u32 = 40;
/// 2^22 - 1 counts: one period is 168 M instructions (0.168 s of virtual time), far above a step
/// (about 1 M) and short enough to make the watchdog's clock.
const RELOAD: u32 = 0x003F_FFFF;
const COUNTFLAG: u32 = 1 << 16;

/// Starts the counter: reload [`RELOAD`], core clock, no interrupt.
pub fn init() {
    // SAFETY: the architectural SysTick registers; this firmware is their only user.
    unsafe {
        write_volatile(RVR, RELOAD);
        write_volatile(CVR, 0);
        write_volatile(CSR, 0b101);
    }
}

/// The current count (counts down).
pub fn now() -> u32 {
    // SAFETY: as in `init`.
    unsafe { read_volatile(CVR) & RELOAD }
}

/// Counts elapsed from `start` to `end` (one wrap at most).
pub fn elapsed(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & RELOAD
}

/// Whether the counter wrapped since the last call (reading clears the flag).
pub fn wrapped() -> bool {
    // SAFETY: as in `init`.
    unsafe { read_volatile(CSR) & COUNTFLAG != 0 }
}
