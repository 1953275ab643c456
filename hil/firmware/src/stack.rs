//! Stack painting: fill the unused stack with a pattern at boot; the lowest word that no longer holds
//! it marks the deepest the stack has been.

const PAINT: u32 = 0xC0DE_5AFE;
/// The painted window below the stack top, bytes: four times the 64 KiB RAM budget.
const WINDOW: usize = 256 * 1024;

unsafe extern "C" {
    /// Top of the stack (cortex-m-rt's linker script).
    static _stack_start: u32;
    /// End of .bss and .uninit (cortex-m-rt's linker script).
    static __sheap: u32;
}

fn bounds() -> (usize, usize) {
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let heap = core::ptr::addr_of!(__sheap) as usize;
    (heap.max(top.saturating_sub(WINDOW)), top)
}

/// Paints the window from its bottom up to 256 bytes below the current stack pointer.
#[inline(never)]
pub fn paint() {
    let marker = 0u32;
    let sp = core::ptr::addr_of!(marker) as usize;
    let (bottom, _) = bounds();
    let mut p = bottom;
    while p + 4 <= sp.saturating_sub(256) {
        // SAFETY: [bottom, sp - 256) is RAM between the end of .bss and the live stack, used by nothing.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// Peak stack use since `paint`, bytes.
pub fn peak_bytes() -> u32 {
    let (bottom, top) = bounds();
    let mut p = bottom;
    // SAFETY: reads of RAM inside the painted window.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    (top - p) as u32
}
