//! Flash and RAM use of the firmware image, from its ELF32 section headers.

/// Bytes of an image by where they live.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ImageSize {
    /// Code, read-only data and vector table (allocated below the RAM origin), plus the initial
    /// values of .data, bytes.
    pub flash: u64,
    /// .data, bytes (in RAM at run time).
    pub data: u64,
    /// .bss and .uninit, bytes.
    pub bss: u64,
}

/// RAM origin of both machines' memory maps (`hil/firmware/memory-*.x`): below it is flash.
const RAM_ORIGIN: u64 = 0x2000_0000;

fn u16_at(b: &[u8], at: usize) -> Option<u64> {
    b.get(at..at + 2)
        .map(|s| u64::from(u16::from_le_bytes([s[0], s[1]])))
}

fn u32_at(b: &[u8], at: usize) -> Option<u64> {
    b.get(at..at + 4)
        .map(|s| u64::from(u32::from_le_bytes([s[0], s[1], s[2], s[3]])))
}

/// Reads the sizes; `None` if `elf` is not a little-endian ELF32 file.
pub fn image_size(elf: &[u8]) -> Option<ImageSize> {
    if elf.get(..6)? != b"\x7fELF\x01\x01" {
        return None;
    }
    let shoff = u32_at(elf, 0x20)? as usize;
    let shentsize = u16_at(elf, 0x2e)? as usize;
    let shnum = u16_at(elf, 0x30)? as usize;
    let mut size = ImageSize::default();
    for i in 0..shnum {
        let h = shoff + i * shentsize;
        let (kind, flags, addr, len) = (
            u32_at(elf, h + 4)?,
            u32_at(elf, h + 8)?,
            u32_at(elf, h + 12)?,
            u32_at(elf, h + 20)?,
        );
        const ALLOC: u64 = 0x2;
        const NOBITS: u64 = 8;
        if flags & ALLOC == 0 || len == 0 {
            continue;
        }
        match (addr >= RAM_ORIGIN, kind == NOBITS) {
            (false, _) => size.flash += len,
            (true, true) => size.bss += len,
            (true, false) => {
                size.data += len;
                size.flash += len;
            }
        }
    }
    Some(size)
}
