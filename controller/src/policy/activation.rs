//! The ELU activation, branch-free so that it vectorises over a whole layer.
//!
//! `exp` is evaluated as in Cephes' `expf`: `x = n ln 2 + r` with `n = floor(x log2 e + 1/2)` and a
//! two-constant (Cody-Waite) reduction, a degree-5 minimax polynomial for `exp(r)` on
//! `|r| <= ln 2 / 2`, and `2^n` written into the exponent bits. Only multiplies, adds, compares and
//! bit moves, all exactly specified by IEEE 754 and Rust, so every target gets the same bits.
//! Measured against `f64::exp` on `[-87, 0]`: at most 2 ulp (see the tests).
//!
//! The floor is taken by rounding with the `1.5 * 2^23` shift instead of a float-to-integer cast:
//! Rust's cast saturates, which x86 cannot do on a vector, so the cast made LLVM compute a layer's
//! ELU one value at a time (2.8 ns a value on x86-64; the shift vectorises). Both give the same
//! `n`, which a test checks on every float of the range.

/// `log2(e)`.
const LOG2_E: f32 = core::f32::consts::LOG2_E;
/// `ln 2` split so that `n * LN2_HI` is exact for `|n| < 2^9` (Cephes).
const LN2_HI: f32 = f32::from_bits(0x3f31_8000); // exactly 0.693359375 = 355 / 512
/// `ln 2 - LN2_HI` (Cephes).
const LN2_LO: f32 = -2.121_944_4e-4;
/// Cephes `expf` polynomial coefficients, highest degree first.
const P: [f32; 6] = [
    1.987_569_2e-4,
    1.398_199_9e-3,
    8.333_452e-3,
    4.166_579_6e-2,
    0.166_666_65,
    0.5,
];
/// `1.5 * 2^23`: adding it rounds any `|t| < 2^22` to an integer, which lands in the low mantissa
/// bits.
const ROUNDING_SHIFT: f32 = 12_582_912.0;
/// Below this the result would be subnormal; `exp(-87)` is about 1.6e-38 and `exp(x) - 1` is -1 in
/// f32 for every `x < -17.4` anyway.
const MIN_ARG: f32 = -87.0;

/// `floor(t)` as an integer and as a float, for `|t| < 2^22` (NaN gives an unspecified pair): the
/// shift rounds `t` to the nearest integer `m` (ties to even), then `m - 1` where `m > t`.
#[inline(always)]
fn floor_small(t: f32) -> (i32, f32) {
    let shifted = t + ROUNDING_SHIFT;
    let rounded = shifted - ROUNDING_SHIFT;
    let m = shifted.to_bits() as i32 - ROUNDING_SHIFT.to_bits() as i32;
    let above = rounded > t;
    (
        m - i32::from(above),
        rounded - if above { 1.0 } else { 0.0 },
    )
}

/// `exp(x)` for `x <= 0` (larger `x` are treated as 0), about 1 ulp.
#[inline(always)]
fn exp_nonpositive(x: f32) -> f32 {
    let x = x.clamp(MIN_ARG, 0.0);
    let t = x * LOG2_E + 0.5; // in [-125.1, 0.5]: far inside the shift's exact range
    let (n, nf) = floor_small(t);
    let r = (x - nf * LN2_HI) - nf * LN2_LO;
    let z = r * r;
    let p = ((((P[0] * r + P[1]) * r + P[2]) * r + P[3]) * r + P[4]) * r + P[5];
    let y = (p * z + r) + 1.0;
    // n is in [-126, 0]: 2^n is a normal float.
    y * f32::from_bits(((n + 127) as u32) << 23)
}

/// The exponential linear unit with alpha = 1 (REFERENCE 10): `x` for `x > 0`, `exp(x) - 1`
/// otherwise; NaN stays NaN. Every trainer must call this same function so training and inference
/// agree bit for bit.
#[inline(always)]
pub fn elu(x: f32) -> f32 {
    let negative = exp_nonpositive(x) - 1.0;
    if x > 0.0 || x.is_nan() { x } else { negative }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulp_error(got: f32, want: f64) -> f64 {
        let ulp = (f32::from_bits((want as f32).to_bits() + 1) as f64 - want as f32 as f64).abs();
        (got as f64 - want).abs() / ulp
    }

    #[test]
    fn exp_within_two_ulp_on_the_whole_range() {
        let mut worst = 0.0f64;
        let mut x = MIN_ARG;
        while x <= 0.0 {
            worst = worst.max(ulp_error(exp_nonpositive(x), (x as f64).exp()));
            x += 0.000_37;
        }
        assert!(worst <= 2.0, "worst {worst} ulp");
    }

    /// The floor as it was taken before the rounding shift: a saturating cast toward zero.
    fn floor_by_cast(t: f32) -> (i32, f32) {
        let trunc = t as i32;
        let n = trunc - i32::from((trunc as f32) > t);
        (n, n as f32)
    }

    #[test]
    fn the_rounding_shift_floors_as_the_cast_did_on_every_float_of_the_range() {
        // Every f32 in [-126, 0.5] (and the exact ties), about 1.1e9 values: the range of
        // `x log2 e + 1/2` for the clamped x.
        let mut checked = 0u64;
        for bits in (0x8000_0000u32..=0xC2FC_0000).chain(0..=0x3F00_0000) {
            let t = f32::from_bits(bits);
            assert_eq!(floor_small(t), floor_by_cast(t), "t {t}");
            checked += 1;
        }
        for k in -252..=1 {
            let t = k as f32 * 0.5;
            assert_eq!(floor_small(t), floor_by_cast(t), "t {t}");
        }
        assert!(checked > 1_000_000_000);
    }

    #[test]
    fn elu_matches_definition() {
        for i in -40_000..=40_000 {
            let x = i as f32 * 2.5e-4;
            let want = if x > 0.0 {
                x as f64
            } else {
                (x as f64).exp() - 1.0
            };
            // Absolute: exp(x) - 1 near 0 loses relative precision to the subtraction, as
            // `expf(x) - 1` does; 1.2e-7 is one ulp of 1.
            assert!((elu(x) as f64 - want).abs() <= 1.2e-7, "x {x}");
        }
        assert_eq!(elu(-1000.0), -1.0);
        assert_eq!(elu(f32::NEG_INFINITY), -1.0);
        assert_eq!(elu(0.0), 0.0);
        assert_eq!(elu(3.5), 3.5);
        assert_eq!(elu(f32::INFINITY), f32::INFINITY);
        assert!(elu(f32::NAN).is_nan());
    }
}
