//! The int8 dot-product kernels: `acc_o = sum_i w_oi q_i` over the groups of
//! [`super`]'s weight layout, on int8 weights and int16 activations.
//!
//! Every kernel gives the same bits: the sums are of integers, in wrapping int32 arithmetic,
//! which is exact in any order (and no sum can wrap: [`super::MAX_LAYER_INPUTS`]). Which one runs
//! changes only the time.

mod portable;

#[cfg(all(target_arch = "arm", target_feature = "dsp"))]
mod cortex_m4;
#[cfg(target_arch = "x86_64")]
mod x86;

use super::{CHUNK_INPUTS, GROUP_ROWS};

/// An int8 kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Int8Kernel {
    /// Plain Rust, any target: the reference the others are tested against.
    Portable,
    /// x86-64's baseline SSE2 (`PMADDWD` on four rows at a time).
    #[cfg(target_arch = "x86_64")]
    Sse2,
    /// AVX2 (`VPMADDWD` on 16 products), chosen at run time where the processor has it.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// The Cortex-M4's DSP extension (`SXTB16`, `SMLAD`: 16 products in 19 instructions),
    /// in inline assembly.
    #[cfg(all(target_arch = "arm", target_feature = "dsp"))]
    CortexM4Dsp,
}

impl Int8Kernel {
    /// The fastest kernel this machine runs.
    pub fn best() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if x86::avx2_available() {
                Self::Avx2
            } else {
                Self::Sse2
            }
        }
        #[cfg(all(target_arch = "arm", target_feature = "dsp"))]
        {
            Self::CortexM4Dsp
        }
        #[cfg(not(any(
            target_arch = "x86_64",
            all(target_arch = "arm", target_feature = "dsp")
        )))]
        {
            Self::Portable
        }
    }

    /// Every kernel this machine runs, the portable one first.
    pub fn available() -> impl Iterator<Item = Self> {
        let all = [
            Some(Self::Portable),
            #[cfg(target_arch = "x86_64")]
            Some(Self::Sse2),
            #[cfg(target_arch = "x86_64")]
            x86::avx2_available().then_some(Self::Avx2),
            #[cfg(all(target_arch = "arm", target_feature = "dsp"))]
            Some(Self::CortexM4Dsp),
        ];
        all.into_iter().flatten()
    }

    /// Whether the kernel takes each chunk of 4 activations as `[q0, q2, q1, q3]`: `SXTB16`
    /// extends a word's bytes 0 and 2 (then 1 and 3) into one register, so the Cortex-M4 pairs them
    /// with activations stored in that order.
    pub fn reorders_input(self) -> bool {
        match self {
            #[cfg(all(target_arch = "arm", target_feature = "dsp"))]
            Self::CortexM4Dsp => true,
            _ => false,
        }
    }

    /// `acc_o = sum_i w_oi q_i` for every output `o`, `weights` in the groups of [`super`]'s
    /// layout (`acc.len() * q.len()` bytes), `q` in this kernel's order
    /// ([`Self::reorders_input`]). Returns `false`, with `acc` zeroed, unless `q.len()` is a
    /// non-zero multiple of 8, `acc.len()` of 4 and the lengths agree.
    pub fn dot(self, weights: &[u8], q: &[i16], acc: &mut [i32]) -> bool {
        acc.fill(0);
        let shaped = !q.is_empty()
            && q.len().is_multiple_of(2 * CHUNK_INPUTS)
            && acc.len().is_multiple_of(GROUP_ROWS)
            && acc.len().checked_mul(q.len()) == Some(weights.len());
        if !shaped {
            return false;
        }
        match self {
            Self::Portable => portable::dot(weights, q, acc, false),
            #[cfg(target_arch = "x86_64")]
            Self::Sse2 => x86::dot_sse2(weights, q, acc),
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 => x86::dot_avx2(weights, q, acc),
            #[cfg(all(target_arch = "arm", target_feature = "dsp"))]
            Self::CortexM4Dsp => cortex_m4::dot(weights, q, acc),
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, RngExt, SeedableRng};

    /// A random layer's weights (in -127..=127, the layout's groups) and activations.
    fn random_layer(rng: &mut impl Rng, n_in: usize, n_out: usize) -> (Vec<u8>, Vec<i16>) {
        let w = (0..n_in * n_out)
            .map(|_| rng.random_range(-127i8..=127) as u8)
            .collect();
        let q = (0..n_in)
            .map(|_| rng.random_range(-32767..=32767))
            .collect();
        (w, q)
    }

    /// The sum written out from the layout's definition, in i64.
    fn reference(weights: &[u8], q: &[i16], n_out: usize) -> Vec<i64> {
        let n_in = q.len();
        (0..n_out)
            .map(|o| {
                let (g, r) = (o / GROUP_ROWS, o % GROUP_ROWS);
                (0..n_in)
                    .map(|i| {
                        let (c, k) = (i / CHUNK_INPUTS, i % CHUNK_INPUTS);
                        let at = g * GROUP_ROWS * n_in
                            + c * GROUP_ROWS * CHUNK_INPUTS
                            + r * CHUNK_INPUTS
                            + k;
                        weights[at] as i8 as i64 * q[i] as i64
                    })
                    .sum()
            })
            .collect()
    }

    fn in_kernel_order(kernel: Int8Kernel, q: &[i16]) -> Vec<i16> {
        if !kernel.reorders_input() {
            return q.to_vec();
        }
        q.chunks(4).flat_map(|c| [c[0], c[2], c[1], c[3]]).collect()
    }

    #[test]
    fn every_kernel_computes_the_layouts_sums() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(36);
        for (n_in, n_out) in [
            (8, 4),
            (16, 8),
            (264, 512),
            (512, 256),
            (248, 12),
            (128, 20),
        ] {
            let (w, q) = random_layer(&mut rng, n_in, n_out);
            let want = reference(&w, &q, n_out);
            for kernel in Int8Kernel::available() {
                let mut acc = vec![0; n_out];
                assert!(kernel.dot(&w, &in_kernel_order(kernel, &q), &mut acc));
                let got: Vec<i64> = acc.iter().map(|&a| a as i64).collect();
                assert_eq!(got, want, "{kernel:?}, {n_in} x {n_out}");
            }
        }
    }

    #[test]
    fn the_extreme_values_do_not_wrap() {
        // Every product at its largest magnitude, of either sign, over the widest layer.
        for (w, q) in [
            (127i8, 32767i16),
            (-127, 32767),
            (127, -32767),
            (-127, -32767),
        ] {
            let weights = vec![w as u8; 512 * 4];
            let x = vec![q; 512];
            for kernel in Int8Kernel::available() {
                let mut acc = [0; 4];
                assert!(kernel.dot(&weights, &x, &mut acc));
                assert_eq!(acc, [512 * w as i32 * q as i32; 4], "{kernel:?}");
            }
        }
    }

    #[test]
    fn misshapen_inputs_are_refused_with_zeros() {
        for kernel in Int8Kernel::available() {
            let mut acc = [9; 4];
            assert!(!kernel.dot(&[1; 28], &[1; 7], &mut acc), "{kernel:?}");
            assert_eq!(acc, [0; 4]);
            assert!(!kernel.dot(&[1; 31], &[1; 8], &mut acc));
            let mut three = [9; 3];
            assert!(!kernel.dot(&[1; 24], &[1; 8], &mut three));
        }
    }
}
