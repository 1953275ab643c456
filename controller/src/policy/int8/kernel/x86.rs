//! The x86-64 kernels: SSE2 (the baseline, always there) and AVX2 (chosen at run time).
//!
//! Both sign-extend a group's 16 weights of a chunk to int16 and multiply them with the chunk's 4
//! activations broadcast to the 4 rows (`PMADDWD`: pairs of products summed into int32), so each
//! row's sum collects in two int32 lanes, added at the end of the group.
#![allow(unsafe_code)]

use core::arch::x86_64::{
    __cpuid, __cpuid_count, __m128i, __m256i, _mm_add_epi32, _mm_loadl_epi64, _mm_loadu_si128,
    _mm_madd_epi16, _mm_setzero_si128, _mm_srai_epi16, _mm_storeu_si128, _mm_unpackhi_epi8,
    _mm_unpacklo_epi8, _mm_unpacklo_epi64, _mm256_add_epi32, _mm256_broadcastq_epi64,
    _mm256_cvtepi8_epi16, _mm256_madd_epi16, _mm256_setzero_si256, _mm256_storeu_si256, _xgetbv,
};
use core::sync::atomic::{AtomicU8, Ordering};

use super::{CHUNK_INPUTS, GROUP_ROWS};

/// A chunk's four activations (8 bytes) as the low 64 bits of a vector.
///
/// # Safety
/// `x` must hold at least [`CHUNK_INPUTS`] values.
#[inline(always)]
unsafe fn load_chunk(x: &[i16]) -> __m128i {
    // SAFETY: the caller's contract: 8 readable bytes; the load has no alignment requirement.
    unsafe { _mm_loadl_epi64(x.as_ptr().cast::<__m128i>()) }
}

/// Adds the lane pairs `(2r, 2r + 1)` of `lanes` into `acc[r]`.
#[inline(always)]
fn add_pairs(lanes: &[i32], acc: &mut [i32]) {
    for (a, pair) in acc.iter_mut().zip(lanes.chunks_exact(2)) {
        if let [l0, l1] = pair {
            *a = a.wrapping_add(l0.wrapping_add(*l1));
        }
    }
}

/// See [`super::Int8Kernel::dot`]; the shapes are checked there.
pub(super) fn dot_sse2(weights: &[u8], q: &[i16], acc: &mut [i32]) {
    // SAFETY: SSE2 is part of x86-64's baseline: every x86-64 processor has it.
    unsafe { dot_sse2_unchecked(weights, q, acc) }
}

/// The SSE2 kernel: one chunk (16 bytes of weights, 4 activations) a step.
///
/// # Safety
/// The processor must have SSE2 (every x86-64 processor does).
#[target_feature(enable = "sse2")]
unsafe fn dot_sse2_unchecked(weights: &[u8], q: &[i16], acc: &mut [i32]) {
    let group_bytes = GROUP_ROWS * q.len();
    for (group, acc) in weights
        .chunks_exact(group_bytes)
        .zip(acc.chunks_exact_mut(GROUP_ROWS))
    {
        let mut rows01 = _mm_setzero_si128();
        let mut rows23 = _mm_setzero_si128();
        for (block, x) in group
            .chunks_exact(GROUP_ROWS * CHUNK_INPUTS)
            .zip(q.chunks_exact(CHUNK_INPUTS))
        {
            // SAFETY: `block` is 16 bytes (`chunks_exact`); the load has no alignment requirement.
            let w = unsafe { _mm_loadu_si128(block.as_ptr().cast::<__m128i>()) };
            // Each byte twice in a 16-bit lane, then shifted down: the byte sign-extended.
            let w01 = _mm_srai_epi16::<8>(_mm_unpacklo_epi8(w, w));
            let w23 = _mm_srai_epi16::<8>(_mm_unpackhi_epi8(w, w));
            // SAFETY: `x` is a chunk of 4 (`chunks_exact`).
            let x = unsafe { load_chunk(x) };
            let x = _mm_unpacklo_epi64(x, x);
            rows01 = _mm_add_epi32(rows01, _mm_madd_epi16(w01, x));
            rows23 = _mm_add_epi32(rows23, _mm_madd_epi16(w23, x));
        }
        let mut lanes = [0i32; 8];
        let (low, high) = lanes.split_at_mut(4);
        // SAFETY: each half of `lanes` is 16 bytes; the store has no alignment requirement.
        unsafe {
            _mm_storeu_si128(low.as_mut_ptr().cast::<__m128i>(), rows01);
            _mm_storeu_si128(high.as_mut_ptr().cast::<__m128i>(), rows23);
        }
        add_pairs(&lanes, acc);
    }
}

/// See [`super::Int8Kernel::dot`]; the shapes are checked there. Falls back to SSE2 on a
/// processor without AVX2.
pub(super) fn dot_avx2(weights: &[u8], q: &[i16], acc: &mut [i32]) {
    if avx2_available() {
        // SAFETY: the processor and the operating system have AVX2 (`avx2_available`).
        unsafe { dot_avx2_unchecked(weights, q, acc) }
    } else {
        dot_sse2(weights, q, acc);
    }
}

/// The AVX2 kernel: two chunks (32 bytes of weights, 8 activations) a step.
///
/// # Safety
/// The processor must have AVX2 enabled by the operating system.
#[target_feature(enable = "avx2")]
unsafe fn dot_avx2_unchecked(weights: &[u8], q: &[i16], acc: &mut [i32]) {
    let group_bytes = GROUP_ROWS * q.len();
    for (group, acc) in weights
        .chunks_exact(group_bytes)
        .zip(acc.chunks_exact_mut(GROUP_ROWS))
    {
        let mut sums = _mm256_setzero_si256();
        for (blocks, x) in group
            .chunks_exact(2 * GROUP_ROWS * CHUNK_INPUTS)
            .zip(q.chunks_exact(2 * CHUNK_INPUTS))
        {
            let (first, second) = blocks.split_at(GROUP_ROWS * CHUNK_INPUTS);
            let (x0, x1) = x.split_at(CHUNK_INPUTS);
            // SAFETY: `first` and `second` are 16 bytes each (`chunks_exact`, split in half); the
            // loads have no alignment requirement.
            let (w0, w1) = unsafe {
                (
                    _mm_loadu_si128(first.as_ptr().cast::<__m128i>()),
                    _mm_loadu_si128(second.as_ptr().cast::<__m128i>()),
                )
            };
            let w0 = _mm256_cvtepi8_epi16(w0);
            let w1 = _mm256_cvtepi8_epi16(w1);
            // SAFETY: `x0` and `x1` are 4 values each (a chunk of 8, split in half).
            let (x0, x1) = unsafe { (load_chunk(x0), load_chunk(x1)) };
            let x0 = _mm256_broadcastq_epi64(x0);
            let x1 = _mm256_broadcastq_epi64(x1);
            sums = _mm256_add_epi32(sums, _mm256_madd_epi16(w0, x0));
            sums = _mm256_add_epi32(sums, _mm256_madd_epi16(w1, x1));
        }
        let mut lanes = [0i32; 8];
        // SAFETY: `lanes` is 32 bytes; the store has no alignment requirement.
        unsafe { _mm256_storeu_si256(lanes.as_mut_ptr().cast::<__m256i>(), sums) };
        add_pairs(&lanes, acc);
    }
}

/// AVX2 detection's cached answer: 0 not asked yet, 1 no, 2 yes.
static AVX2: AtomicU8 = AtomicU8::new(0);

/// Whether the processor has AVX2 and the operating system saves its registers (`CPUID` leaf 7,
/// and leaf 1's `OSXSAVE` with `XCR0`'s SSE and AVX state bits), asked once.
pub(super) fn avx2_available() -> bool {
    match AVX2.load(Ordering::Relaxed) {
        1 => false,
        2 => true,
        _ => {
            let yes = detect_avx2();
            AVX2.store(if yes { 2 } else { 1 }, Ordering::Relaxed);
            yes
        }
    }
}

#[allow(unused_unsafe, reason = "CPUID is an unsafe function before Rust 1.94")]
fn detect_avx2() -> bool {
    // SAFETY: every x86-64 processor has CPUID.
    let (max_leaf, leaf1) = unsafe { (__cpuid(0).eax, __cpuid(1)) };
    let osxsave = leaf1.ecx & (1 << 27) != 0;
    let avx = leaf1.ecx & (1 << 28) != 0;
    if max_leaf < 7 || !osxsave || !avx {
        return false;
    }
    // SAFETY: OSXSAVE is set, so XGETBV is enabled.
    let xcr0 = unsafe { xcr0() };
    // SAFETY: leaf 7 exists (max_leaf >= 7).
    let leaf7 = unsafe { __cpuid_count(7, 0) };
    xcr0 & 0b110 == 0b110 && leaf7.ebx & (1 << 5) != 0
}

/// # Safety
/// The processor must have XSAVE enabled by the operating system (`OSXSAVE`).
#[target_feature(enable = "xsave")]
unsafe fn xcr0() -> u64 {
    // SAFETY: the caller's contract.
    unsafe { _xgetbv(0) }
}
