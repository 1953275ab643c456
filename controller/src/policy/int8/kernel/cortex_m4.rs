//! The Cortex-M4 kernel: the DSP extension's `SXTB16` and `SMLAD` in inline assembly (their
//! intrinsics are not stable Rust).
//!
//! Per group of 4 rows, per two chunks (8 inputs): one `LDRD` of 4 activations, two `LDRD`s of
//! the 4 rows' weights, and per row two `SXTB16` (a word's bytes 0 and 2, then 1 and 3, sign-extended
//! into two halfwords) and two `SMLAD` (two 16 x 16 products added to the row's sum): 19
//! instructions for 16 products, the loop's compare and branch once per 32. The activations are
//! stored `[q0, q2, q1, q3]` per chunk to pair with what `SXTB16` extracts.
#![allow(unsafe_code)]

use core::arch::asm;

use super::GROUP_ROWS;

/// See [`super::Int8Kernel::dot`]; the shapes are checked there. `LDRD` needs word-aligned
/// addresses: unaligned weights or activations (never the case for a policy file's, which are
/// 4-aligned, with the layer's activation buffer 8-aligned) take the portable kernel.
pub(super) fn dot(weights: &[u8], q: &[i16], acc: &mut [i32]) {
    let aligned = weights.as_ptr() as usize % 4 == 0 && q.as_ptr() as usize % 4 == 0;
    if !aligned {
        super::portable::dot(weights, q, acc, true);
        return;
    }
    let group_bytes = GROUP_ROWS * q.len();
    for (group, acc) in weights
        .chunks_exact(group_bytes)
        .zip(acc.chunks_exact_mut(GROUP_ROWS))
    {
        let [mut a0, mut a1, mut a2, mut a3] = [0i32; GROUP_ROWS];
        let x_end = q.as_ptr_range().end;
        // SAFETY: the loop reads `q` from its start to `x_end`, 16 bytes a step (`q.len()` is a
        // non-zero multiple of 8, so it ends exactly there), and `group` from its start, 32
        // bytes a step (`4 q.len()` bytes in all, `group`'s length). Both are word-aligned
        // (checked above; a group is a multiple of 32 bytes). It writes no memory and no stack.
        unsafe {
            asm!(
                "2:",
                // Chunk 1: activations (q0, q2), (q1, q3); rows 0 and 1, then 2 and 3.
                "ldrd {xa}, {xb}, [{xp}], #8",
                "ldrd {w0}, {w1}, [{wp}], #8",
                "sxtb16 {t}, {w0}",
                "sxtb16 {w0}, {w0}, ror #8",
                "smlad {a0}, {t}, {xa}, {a0}",
                "smlad {a0}, {w0}, {xb}, {a0}",
                "sxtb16 {t}, {w1}",
                "sxtb16 {w1}, {w1}, ror #8",
                "smlad {a1}, {t}, {xa}, {a1}",
                "smlad {a1}, {w1}, {xb}, {a1}",
                "ldrd {w0}, {w1}, [{wp}], #8",
                "sxtb16 {t}, {w0}",
                "sxtb16 {w0}, {w0}, ror #8",
                "smlad {a2}, {t}, {xa}, {a2}",
                "smlad {a2}, {w0}, {xb}, {a2}",
                "sxtb16 {t}, {w1}",
                "sxtb16 {w1}, {w1}, ror #8",
                "smlad {a3}, {t}, {xa}, {a3}",
                "smlad {a3}, {w1}, {xb}, {a3}",
                // Chunk 2.
                "ldrd {xa}, {xb}, [{xp}], #8",
                "ldrd {w0}, {w1}, [{wp}], #8",
                "sxtb16 {t}, {w0}",
                "sxtb16 {w0}, {w0}, ror #8",
                "smlad {a0}, {t}, {xa}, {a0}",
                "smlad {a0}, {w0}, {xb}, {a0}",
                "sxtb16 {t}, {w1}",
                "sxtb16 {w1}, {w1}, ror #8",
                "smlad {a1}, {t}, {xa}, {a1}",
                "smlad {a1}, {w1}, {xb}, {a1}",
                "ldrd {w0}, {w1}, [{wp}], #8",
                "sxtb16 {t}, {w0}",
                "sxtb16 {w0}, {w0}, ror #8",
                "smlad {a2}, {t}, {xa}, {a2}",
                "smlad {a2}, {w0}, {xb}, {a2}",
                "sxtb16 {t}, {w1}",
                "sxtb16 {w1}, {w1}, ror #8",
                "smlad {a3}, {t}, {xa}, {a3}",
                "smlad {a3}, {w1}, {xb}, {a3}",
                "cmp {xp}, {x_end}",
                "bne 2b",
                a0 = inout(reg) a0,
                a1 = inout(reg) a1,
                a2 = inout(reg) a2,
                a3 = inout(reg) a3,
                xp = inout(reg) q.as_ptr() => _,
                wp = inout(reg) group.as_ptr() => _,
                x_end = in(reg) x_end,
                xa = out(reg) _,
                xb = out(reg) _,
                w0 = out(reg) _,
                w1 = out(reg) _,
                t = out(reg) _,
                options(nostack, readonly),
            );
        }
        for (slot, a) in acc.iter_mut().zip([a0, a1, a2, a3]) {
            *slot = a;
        }
    }
}
