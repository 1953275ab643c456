//! The CMSDK APB UART that QEMU's mps2-an386 models as UART0 (ARCHITECTURE 9): DATA at +0x0, STATE
//! at +0x4 (bit 0 TX full, bit 1 RX full), CTRL at +0x8 (bit 0 TX enable, bit 1 RX enable), BAUDDIV
//! at +0x10. Polled; QEMU ignores the baud rate.

use core::ptr::{read_volatile, write_volatile};

const BASE: usize = 0x4000_4000;
const DATA: *mut u32 = BASE as *mut u32;
const STATE: *mut u32 = (BASE + 0x4) as *mut u32;
const CTRL: *mut u32 = (BASE + 0x8) as *mut u32;
const BAUDDIV: *mut u32 = (BASE + 0x10) as *mut u32;

const TX_FULL: u32 = 1 << 0;
const RX_FULL: u32 = 1 << 1;

/// Enables transmitter and receiver.
pub fn init() {
    // SAFETY: fixed MMIO registers of the UART0 block on this machine; this firmware is their only user.
    unsafe {
        write_volatile(BAUDDIV, 16);
        write_volatile(CTRL, 0b11);
    }
}

/// Sends `bytes`, waiting while the transmit buffer is full.
pub fn write(bytes: &[u8]) {
    for &b in bytes {
        // SAFETY: as in `init`.
        unsafe {
            while read_volatile(STATE) & TX_FULL != 0 {}
            write_volatile(DATA, u32::from(b));
        }
    }
}

/// A received byte, if one is waiting.
pub fn try_read() -> Option<u8> {
    // SAFETY: as in `init`.
    unsafe {
        if read_volatile(STATE) & RX_FULL != 0 {
            Some((read_volatile(DATA) & 0xff) as u8)
        } else {
            None
        }
    }
}
