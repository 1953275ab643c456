//! The ELU activation, branch-free so that it vectorises over a whole layer.
//!
//! `exp` is evaluated as in Cephes' `expf`: `x = n ln 2 + r` with `n = floor(x log2 e + 1/2)` and a
//! two-constant (Cody-Waite) reduction, a degree-5 minimax polynomial for `exp(r)` on
//! `|r| <= ln 2 / 2`, and `2^n` written into the exponent bits. Only multiplies, adds, compares and
//! integer conversions, all exactly specified by IEEE 754 and Rust, so every target gets the same
//! bits. Measured against `f64::exp` on `[-87, 0]`: at most 2 ulp (see the tests).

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
/// Below this the result would be subnormal; `exp(-87)` is about 1.6e-38 and `exp(x) - 1` is -1 in
/// f32 for every `x < -17.4` anyway.
const MIN_ARG: f32 = -87.0;

/// `exp(x)` for `x <= 0` (larger `x` are treated as 0), about 1 ulp.
#[inline(always)]
fn exp_nonpositive(x: f32) -> f32 {
    let x = x.clamp(MIN_ARG, 0.0);
    let t = x * LOG2_E + 0.5;
    let trunc = t as i32; // saturating conversion, toward zero
    let n = trunc - i32::from((trunc as f32) > t); // floor(t)
    let nf = n as f32;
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
