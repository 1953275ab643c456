//! SysTick as a free-running 24-bit down-counter on the core clock: the instruction meter of a step
//! and the firmware watchdog's clock. Under `qemu -icount shift=0` (1 ns of virtual time per
//! instruction) it counts the core clock: mps2-an386's 25 MHz, one count per 40 instructions; the
//! STM32F405's 168 MHz (netduinoplus2), 21 counts per 125 instructions. The same on every run
//! (ARCHITECTURE 9).

use core::ptr::{read_volatile, write_volatile};

const CSR: *mut u32 = 0xE000_E010 as *mut u32;
const RVR: *mut u32 = 0xE000_E014 as *mut u32;
const CVR: *mut u32 = 0xE000_E018 as *mut u32;

/// Instructions per SysTick count under `-icount shift=0`, as `(numerator, denominator)`.
#[cfg(not(feature = "stm32f405"))]
const INSTRUCTIONS_PER_COUNT: (u64, u64) = (40, 1);
#[cfg(feature = "stm32f405")]
const INSTRUCTIONS_PER_COUNT: (u64, u64) = (125, 21);

/// 2^22 - 1 counts on mps2-an386: one period is 168 M instructions (0.168 s of virtual time), far
/// above a step (about 1 M) and short enough to make the watchdog's clock.
#[cfg(not(feature = "stm32f405"))]
const RELOAD: u32 = 0x003F_FFFF;
/// 2^24 - 1 counts at 168 MHz, the counter's longest: 0.1 s, 100 M instructions.
#[cfg(feature = "stm32f405")]
const RELOAD: u32 = 0x00FF_FFFF;

/// Instructions in `counts` of the counter (to the count's resolution).
pub fn instructions(counts: u32) -> u32 {
    let (num, den) = INSTRUCTIONS_PER_COUNT;
    u32::try_from(u64::from(counts) * num / den).unwrap_or(u32::MAX)
}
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
