//! USART1 of the STM32F405 (QEMU's `netduinoplus2` models it as its first serial port): SR at +0x0
//! (bit 5 RXNE, a byte received; bit 7 TXE, the transmit register empty), DR at +0x4, BRR at +0x8,
//! CR1 at +0xC (bit 13 UE, bit 3 TE, bit 2 RE). Polled; QEMU ignores the baud rate (BRR is set for
//! 115,200 baud from the 84 MHz APB2 clock all the same). A real board also needs the USART's and
//! its pins' clocks enabled in RCC and the pins' alternate function set; QEMU needs neither.

use core::ptr::{read_volatile, write_volatile};

const BASE: usize = 0x4001_1000;
const SR: *mut u32 = BASE as *mut u32;
const DR: *mut u32 = (BASE + 0x4) as *mut u32;
const BRR: *mut u32 = (BASE + 0x8) as *mut u32;
const CR1: *mut u32 = (BASE + 0xC) as *mut u32;

const RXNE: u32 = 1 << 5;
const TXE: u32 = 1 << 7;
const UE: u32 = 1 << 13;
const TE: u32 = 1 << 3;
const RE: u32 = 1 << 2;

/// Enables the USART, its transmitter and its receiver.
pub fn init() {
    // SAFETY: fixed MMIO registers of USART1 on this part; this firmware is their only user.
    unsafe {
        // 84 MHz / 115,200 baud = 729.2: mantissa 45, fraction 9/16.
        write_volatile(BRR, (45 << 4) | 9);
        write_volatile(CR1, UE | TE | RE);
    }
}

/// Sends `bytes`, waiting while the transmit register is full.
pub fn write(bytes: &[u8]) {
    for &b in bytes {
        // SAFETY: as in `init`.
        unsafe {
            while read_volatile(SR) & TXE == 0 {}
            write_volatile(DR, u32::from(b));
        }
    }
}

/// A received byte, if one is waiting.
pub fn try_read() -> Option<u8> {
    // SAFETY: as in `init`.
    unsafe {
        if read_volatile(SR) & RXNE != 0 {
            Some((read_volatile(DR) & 0xff) as u8)
        } else {
            None
        }
    }
}
