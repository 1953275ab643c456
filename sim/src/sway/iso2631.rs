//! Ride comfort as ISO 2631-1:1997 judges whole-body vibration of a seated person
//! (`docs/design.md`, "Sway analysis"): the frequency weightings `W_k` (vertical) and `W_d`
//! (horizontal), the weighted r.m.s. acceleration, the vector sum over the three axes and the
//! standard's comfort reactions.

use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;

/// A frequency weighting of ISO 2631-1 Annex A: the product of a band limit (second-order
/// Butterworth high pass at `f1` and low pass at `f2`), an acceleration-velocity transition and,
/// for `W_k`, an upward step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weighting {
    /// Name as the standard writes it.
    pub name: &'static str,
    /// High-pass corner, Hz.
    pub f1_hz: f64,
    /// Low-pass corner, Hz.
    pub f2_hz: f64,
    /// Acceleration-velocity transition: numerator corner, Hz.
    pub f3_hz: f64,
    /// Acceleration-velocity transition: denominator corner, Hz.
    pub f4_hz: f64,
    /// Acceleration-velocity transition: denominator quality factor.
    pub q4: f64,
    /// Upward step `(f5, Q5, f6, Q6)`, Hz and quality factors; `None` for none.
    pub step: Option<(f64, f64, f64, f64)>,
}

/// `W_k`: vertical (z) acceleration of a seated person, health, comfort and perception (ISO 2631-1
/// Table A.2).
pub const W_K: Weighting = Weighting {
    name: "W_k",
    f1_hz: 0.4,
    f2_hz: 100.0,
    f3_hz: 12.5,
    f4_hz: 12.5,
    q4: 0.63,
    step: Some((2.37, 0.91, 3.35, 0.91)),
};

/// `W_d`: horizontal (x, y) acceleration of a seated person (ISO 2631-1 Table A.2).
pub const W_D: Weighting = Weighting {
    name: "W_d",
    f1_hz: 0.4,
    f2_hz: 100.0,
    f3_hz: 2.0,
    f4_hz: 2.0,
    q4: 0.63,
    step: None,
};

/// Quality factor of the band-limiting Butterworth filters, `1 / sqrt 2`.
const BAND_LIMIT_Q: f64 = std::f64::consts::FRAC_1_SQRT_2;

impl Weighting {
    /// The weighting's complex gain at `f_hz` (the transfer function at `p = 2 pi i f`).
    pub fn response(&self, f_hz: f64) -> Complex64 {
        let w = |f: f64| 2.0 * std::f64::consts::PI * f;
        let p = Complex64::new(0.0, w(f_hz));
        let (w1, w2, w3, w4) = (w(self.f1_hz), w(self.f2_hz), w(self.f3_hz), w(self.f4_hz));
        let high_pass = p * p / (p * p + p * w1 / BAND_LIMIT_Q + w1 * w1);
        let low_pass = w2 * w2 / (p * p + p * w2 / BAND_LIMIT_Q + w2 * w2);
        let transition = (1.0 + p / w3) / (1.0 + p / (self.q4 * w4) + (p / w4) * (p / w4));
        let step = match self.step {
            Some((f5, q5, f6, q6)) => {
                let (w5, w6) = (w(f5), w(f6));
                (1.0 + p / (q5 * w5) + (p / w5) * (p / w5))
                    / (1.0 + p / (q6 * w6) + (p / w6) * (p / w6))
                    * (w5 * w5 / (w6 * w6))
            }
            None => Complex64::new(1.0, 0.0),
        };
        high_pass * low_pass * transition * step
    }

    /// The weighting factor `|W(f)|` the standard tabulates.
    pub fn gain(&self, f_hz: f64) -> f64 {
        self.response(f_hz).norm()
    }

    /// The weighted r.m.s. of `x` (m/s^2) sampled at `fs_hz`: the signal's mean removed, its
    /// discrete Fourier transform weighted bin by bin, and Parseval's sum. What a weighting filter
    /// in the time domain gives over a stationary record, without its start-up transient. Only
    /// frequencies below `fs_hz / 2` count.
    pub fn weighted_rms(&self, x: &[f64], fs_hz: f64) -> f64 {
        let n = x.len();
        if n < 2 {
            return 0.0;
        }
        let mean = x.iter().sum::<f64>() / n as f64;
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        let mut input: Vec<f64> = x.iter().map(|v| v - mean).collect();
        let mut spectrum = fft.make_output_vec();
        fft.process(&mut input, &mut spectrum)
            .expect("buffers made by this plan");
        let sum: f64 = spectrum
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let g = self.gain(k as f64 * fs_hz / n as f64);
                super::spectrum::one_sided_factor(k, n) * c.norm_sqr() * g * g
            })
            .sum();
        (sum / (n as f64 * n as f64)).sqrt()
    }
}

/// The point vibration total value on the seat, `sqrt(sum (k a_w)^2)`, m/s^2, with the axis factors
/// for comfort on a seat surface (ISO 2631-1 8.2.3: `k = 1` on x, y and z).
pub fn vector_sum(weighted_rms_xyz: [f64; 3]) -> f64 {
    const AXIS_FACTORS: [f64; 3] = [1.0, 1.0, 1.0];
    weighted_rms_xyz
        .iter()
        .zip(AXIS_FACTORS)
        .map(|(a, k)| (k * a) * (k * a))
        .sum::<f64>()
        .sqrt()
}

/// ISO 2631-1 Annex C's likely reactions to an overall vibration total value (public transport).
/// The standard's bands overlap; a value gets the highest band whose lower limit it reaches.
pub fn comfort_label(total_m_s2: f64) -> &'static str {
    const BANDS: [(f64, &str); 6] = [
        (2.0, "extremely uncomfortable"),
        (1.25, "very uncomfortable"),
        (0.8, "uncomfortable"),
        (0.5, "fairly uncomfortable"),
        (0.315, "a little uncomfortable"),
        (0.0, "not uncomfortable"),
    ];
    BANDS
        .iter()
        .find(|(lower, _)| total_m_s2 >= *lower)
        .map_or("not uncomfortable", |(_, label)| label)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ISO 2631-1 Table 3's weighting factors (x 1000) at one-third-octave centre frequencies.
    const W_K_TABLE: [(f64, f64); 10] = [
        (0.5, 418.0),
        (1.0, 482.0),
        (2.0, 531.0),
        (3.15, 804.0),
        (4.0, 967.0),
        (6.3, 1054.0),
        (8.0, 1036.0),
        (12.5, 902.0),
        (16.0, 768.0),
        (31.5, 405.0),
    ];
    const W_D_TABLE: [(f64, f64); 8] = [
        (0.5, 853.0),
        (1.0, 1011.0),
        (1.6, 968.0),
        (2.0, 890.0),
        (4.0, 512.0),
        (8.0, 253.0),
        (12.5, 161.0),
        (20.0, 100.0),
    ];

    #[test]
    fn the_weightings_match_the_standards_table() {
        for (table, w) in [(&W_K_TABLE[..], W_K), (&W_D_TABLE[..], W_D)] {
            for &(f, factor) in table {
                let g = 1000.0 * w.gain(f);
                assert!(
                    (g - factor).abs() <= 0.01 * factor,
                    "{} at {f} Hz: {g} against {factor}",
                    w.name
                );
            }
        }
    }

    #[test]
    fn a_sinusoid_is_weighted_by_its_frequencys_factor() {
        let fs = 50.0;
        let amplitude = 0.8;
        // 4 Hz on a whole number of periods: its r.m.s. is A / sqrt 2, weighted by |W_k(4)|.
        let x: Vec<f64> = (0..1000)
            .map(|i| amplitude * (2.0 * std::f64::consts::PI * 4.0 * i as f64 / fs).sin())
            .collect();
        let expected = amplitude / 2f64.sqrt() * W_K.gain(4.0);
        let got = W_K.weighted_rms(&x, fs);
        assert!((got - expected).abs() < 1e-9 * expected, "{got} {expected}");
    }

    #[test]
    fn labels_follow_the_standards_bands() {
        assert_eq!(comfort_label(0.1), "not uncomfortable");
        assert_eq!(comfort_label(0.4), "a little uncomfortable");
        assert_eq!(comfort_label(0.9), "uncomfortable");
        assert_eq!(comfort_label(3.0), "extremely uncomfortable");
        assert!((vector_sum([0.3, 0.4, 0.0]) - 0.5).abs() < 1e-12);
    }
}
