//! The portable kernel: the layout's sums written out in plain Rust.

use super::{CHUNK_INPUTS, GROUP_ROWS};

/// See [`super::Int8Kernel::dot`]; the shapes are checked there. With `reordered`, each chunk of
/// `q` is in the Cortex-M4 kernel's order `[q0, q2, q1, q3]` (its fallback for unaligned data).
pub(super) fn dot(weights: &[u8], q: &[i16], acc: &mut [i32], reordered: bool) {
    let order = if reordered {
        [0, 2, 1, 3]
    } else {
        [0, 1, 2, 3]
    };
    let group_bytes = GROUP_ROWS * q.len();
    for (group, acc) in weights
        .chunks_exact(group_bytes)
        .zip(acc.chunks_exact_mut(GROUP_ROWS))
    {
        for (block, x) in group
            .chunks_exact(GROUP_ROWS * CHUNK_INPUTS)
            .zip(q.chunks_exact(CHUNK_INPUTS))
        {
            for (row, a) in block.chunks_exact(CHUNK_INPUTS).zip(acc.iter_mut()) {
                for (&w, &k) in row.iter().zip(&order) {
                    let x = x.get(k).copied().unwrap_or(0);
                    *a = a.wrapping_add(i32::from(w as i8) * i32::from(x));
                }
            }
        }
    }
}
