//! Ride comfort as ISO 2631-1:1997 judges whole-body vibration of a seated person
//! (`docs/design.md`, "Ride comfort"): the frequency weightings `W_k` (vertical) and `W_d`
//! (horizontal), the weighted acceleration as a time signal, its r.m.s., peak, crest factor, running
//! r.m.s. (MTVV) and fourth-power dose (VDV), the vector sum over the three axes and the standard's
//! comfort reactions.

use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;

/// Integration time of the running r.m.s. whose maximum is the MTVV, s (ISO 2631-1 6.3.1: 1 s).
pub const RUNNING_RMS_WINDOW_S: f64 = 1.0;
/// Crest factor up to which the r.m.s. alone describes a ride (ISO 2631-1 6.2.1: 9).
pub const CREST_FACTOR_LIMIT: f64 = 9.0;
/// MTVV over the r.m.s. above which the running r.m.s. must be reported too (ISO 2631-1 6.3.3: 1.5).
pub const MTVV_RATIO_LIMIT: f64 = 1.5;
/// VDV over `a_w T^(1/4)` above which the VDV must be reported too (ISO 2631-1 6.3.3: 1.75).
pub const VDV_RATIO_LIMIT: f64 = 1.75;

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
                crate::sway::spectrum::one_sided_factor(k, n) * c.norm_sqr() * g * g
            })
            .sum();
        (sum / (n as f64 * n as f64)).sqrt()
    }
}

impl Weighting {
    /// The weighted acceleration of `x` (m/s^2, sampled at `fs_hz`) as a time signal, m/s^2: the
    /// record's mean removed, zero-padded to twice its length (so the weighting's impulse response,
    /// seconds long at the 0.4 Hz high pass, does not wrap around), multiplied bin by bin by the
    /// weighting's complex gain and transformed back. It is what the analog filter gives from rest,
    /// start-up transient included; unlike a bilinear IIR filter it has no warping near the Nyquist
    /// frequency.
    pub fn weighted_signal(&self, x: &[f64], fs_hz: f64) -> Vec<f64> {
        let n = x.len();
        if n < 2 {
            return vec![0.0; n];
        }
        let mean = x.iter().sum::<f64>() / n as f64;
        let mut padded: Vec<f64> = x.iter().map(|v| v - mean).collect();
        padded.resize(2 * n, 0.0);
        let mut y = filtered(padded, fs_hz, |f| self.response(f));
        y.truncate(n);
        y
    }
}

/// `x` (sampled at `fs_hz`) through the frequency response `response(f_hz)`, applied to every bin of
/// its Fourier transform and transformed back: a circular filter, so the caller pads `x` as its
/// filter needs (with zeros, by reflection). The DC and Nyquist bins keep no imaginary part, as a
/// real signal's transform has none there.
pub fn filtered(mut x: Vec<f64>, fs_hz: f64, response: impl Fn(f64) -> Complex64) -> Vec<f64> {
    let m = x.len();
    if m < 2 {
        return x;
    }
    let mut planner = RealFftPlanner::<f64>::new();
    let forward = planner.plan_fft_forward(m);
    let inverse = planner.plan_fft_inverse(m);
    let mut spectrum = forward.make_output_vec();
    forward
        .process(&mut x, &mut spectrum)
        .expect("buffers made by this plan");
    let last = spectrum.len() - 1;
    for (k, c) in spectrum.iter_mut().enumerate() {
        *c *= response(k as f64 * fs_hz / m as f64);
        if k == 0 || (k == last && m.is_multiple_of(2)) {
            c.im = 0.0;
        }
    }
    let mut out = inverse.make_output_vec();
    inverse
        .process(&mut spectrum, &mut out)
        .expect("buffers made by this plan");
    out.iter_mut().for_each(|v| *v /= m as f64);
    out
}

/// One axis's weighted acceleration summarised as ISO 2631-1 clause 6 asks.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct AxisExposure {
    /// Weighted r.m.s. acceleration `a_w`, m/s^2.
    pub rms_m_s2: f64,
    /// Largest absolute weighted acceleration, m/s^2.
    pub peak_m_s2: f64,
    /// Peak over r.m.s. (0 for a still record).
    pub crest_factor: f64,
    /// Maximum transient vibration value: the largest running r.m.s. over
    /// [`RUNNING_RMS_WINDOW_S`], m/s^2 (the whole record's r.m.s. if it is shorter).
    pub mtvv_m_s2: f64,
    /// Vibration dose value `(integral a_w^4 dt)^(1/4)`, m/s^1.75.
    pub vdv_m_s1_75: f64,
    /// Record length, s.
    pub duration_s: f64,
}

impl AxisExposure {
    /// The figures of the weighted signal `a_w` (m/s^2) sampled at `fs_hz`.
    pub fn of(a_w: &[f64], fs_hz: f64) -> Self {
        let n = a_w.len();
        if n == 0 {
            return Self::default();
        }
        let dt = 1.0 / fs_hz;
        let rms = (a_w.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        let peak = a_w.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        Self {
            rms_m_s2: rms,
            peak_m_s2: peak,
            crest_factor: if rms > 0.0 { peak / rms } else { 0.0 },
            mtvv_m_s2: running_rms_max(a_w, (RUNNING_RMS_WINDOW_S * fs_hz).round() as usize),
            vdv_m_s1_75: (a_w.iter().map(|v| v.powi(4)).sum::<f64>() * dt).powf(0.25),
            duration_s: n as f64 * dt,
        }
    }

    /// Whether the r.m.s. alone understates this ride (ISO 2631-1 6.3.3): a crest factor over
    /// [`CREST_FACTOR_LIMIT`], an MTVV over [`MTVV_RATIO_LIMIT`] times the r.m.s., or a VDV over
    /// [`VDV_RATIO_LIMIT`] times `a_w T^(1/4)`. Then the MTVV and the VDV are the figures to read.
    pub fn needs_additional_methods(&self) -> bool {
        let rms = self.rms_m_s2;
        rms > 0.0
            && (self.crest_factor > CREST_FACTOR_LIMIT
                || self.mtvv_m_s2 > MTVV_RATIO_LIMIT * rms
                || self.vdv_m_s1_75 > VDV_RATIO_LIMIT * rms * self.duration_s.powf(0.25))
    }
}

/// The largest r.m.s. over `window` consecutive samples of `x` (the whole record's if it is shorter;
/// 0 for an empty one). The sums are kept exactly as a running sum of squares re-summed each window
/// would give them up to rounding: a window's sum is the last one's plus the new square minus the
/// oldest.
fn running_rms_max(x: &[f64], window: usize) -> f64 {
    let window = window.clamp(1, x.len().max(1));
    if x.is_empty() {
        return 0.0;
    }
    let mut sum: f64 = x.iter().take(window).map(|v| v * v).sum();
    let mut best = sum;
    for i in window..x.len() {
        sum += x[i] * x[i] - x[i - window] * x[i - window];
        best = best.max(sum);
    }
    (best.max(0.0) / window as f64).sqrt()
}

/// The three axes' exposures combined on the seat surface with the comfort factors `k = 1`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SeatExposure {
    /// Per axis x, y, z (`W_d`, `W_d`, `W_k`).
    pub axes: [AxisExposure; 3],
    /// Point vibration total value `sqrt(sum a_w^2)`, m/s^2 ([`vector_sum`]).
    pub total_m_s2: f64,
    /// The VDVs combined, `(sum VDV^4)^(1/4)`, m/s^1.75.
    pub total_vdv_m_s1_75: f64,
}

impl SeatExposure {
    /// The exposure of a seat accelerometer's specific force per axis (body x, y, z, m/s^2) sampled
    /// at `fs_hz`: `W_d` on x and y, `W_k` on z.
    pub fn of(specific_force_m_s2: &[Vec<f64>; 3], fs_hz: f64) -> Self {
        let axes: [AxisExposure; 3] = std::array::from_fn(|k| {
            let w = if k == 2 { W_K } else { W_D };
            AxisExposure::of(&w.weighted_signal(&specific_force_m_s2[k], fs_hz), fs_hz)
        });
        Self {
            total_m_s2: vector_sum(axes.map(|a| a.rms_m_s2)),
            total_vdv_m_s1_75: axes
                .iter()
                .map(|a| a.vdv_m_s1_75.powi(4))
                .sum::<f64>()
                .powf(0.25),
            axes,
        }
    }

    /// ISO 2631-1 Annex C's reaction to the vibration total.
    pub fn comfort(&self) -> &'static str {
        comfort_label(self.total_m_s2)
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

    /// ISO 8041-1 Annex B's exact factors at the one-third-octave frequencies `10^(n/10)` Hz, for
    /// `n = -3, 0, 3, ..., 15` (0.5 to 31.5 Hz nominal), four significant figures: `(n, W_k, W_d)`.
    const EXACT_TABLE: [(i32, f64, f64); 7] = [
        (-3, 0.4188, 0.8540),
        (0, 0.4825, 1.011),
        (3, 0.5308, 0.8913),
        (6, 0.9648, 0.5143),
        (9, 1.037, 0.2550),
        (12, 0.7743, 0.1266),
        (15, 0.4031, 0.06299),
    ];

    #[test]
    fn the_weightings_match_the_exact_factors_to_four_figures() {
        for (n, wk, wd) in EXACT_TABLE {
            let f = 10f64.powf(f64::from(n) / 10.0);
            for (w, expected) in [(W_K, wk), (W_D, wd)] {
                let half_unit = 0.5 * 10f64.powf(expected.log10().floor() - 3.0);
                let g = w.gain(f);
                assert!(
                    (g - expected).abs() <= half_unit,
                    "{} at {f} Hz: {g} against {expected}",
                    w.name
                );
            }
        }
    }

    fn sine(amplitude: f64, f_hz: f64, fs_hz: f64, samples: usize) -> Vec<f64> {
        (0..samples)
            .map(|i| amplitude * (2.0 * std::f64::consts::PI * f_hz * i as f64 / fs_hz).sin())
            .collect()
    }

    #[test]
    fn the_weighted_signal_of_a_sinusoid_settles_at_its_frequencys_factor() {
        // 20 s of 5 Hz at 200 Hz; after the first 5 s the 0.4 Hz high pass has settled.
        let (fs, f, a) = (200.0, 5.0, 1.2);
        let x = sine(a, f, fs, 4000);
        for w in [W_K, W_D] {
            let y = w.weighted_signal(&x, fs);
            let tail = &y[1000..];
            let rms = (tail.iter().map(|v| v * v).sum::<f64>() / tail.len() as f64).sqrt();
            let expected = a / 2f64.sqrt() * w.gain(f);
            assert!(
                (rms - expected).abs() < 2e-3 * expected,
                "{}: {rms} against {expected}",
                w.name
            );
        }
    }

    #[test]
    fn vdv_mtvv_and_crest_factor_have_their_closed_forms() {
        // A sinusoid over whole periods: VDV = A (3 T / 8)^(1/4), MTVV = r.m.s. = A / sqrt 2, crest
        // factor sqrt 2.
        let (fs, a) = (200.0, 2.0);
        // 5 Hz at 200 Hz: 40 samples a period, so the crest is sampled.
        let x = sine(a, 5.0, fs, 2000);
        let e = AxisExposure::of(&x, fs);
        let t: f64 = 10.0;
        assert!((e.vdv_m_s1_75 - a * (3.0 * t / 8.0).powf(0.25)).abs() < 1e-9);
        assert!((e.rms_m_s2 - a / 2f64.sqrt()).abs() < 1e-9);
        assert!((e.mtvv_m_s2 - a / 2f64.sqrt()).abs() < 1e-9);
        assert!((e.crest_factor - 2f64.sqrt()).abs() < 1e-6);
        assert!(!e.needs_additional_methods());
        // One second of it inside 20 s of stillness: the MTVV is the burst's r.m.s., the r.m.s. of
        // the record is sqrt(1 / 21) of it, and the ratio asks for the additional methods.
        let mut burst = vec![0.0; 2000];
        burst.extend(sine(a, 5.0, fs, 200));
        burst.extend(vec![0.0; 2000]);
        let e = AxisExposure::of(&burst, fs);
        assert!(
            (e.mtvv_m_s2 - a / 2f64.sqrt()).abs() < 1e-9,
            "{}",
            e.mtvv_m_s2
        );
        assert!((e.rms_m_s2 - a / 2f64.sqrt() / 21f64.sqrt()).abs() < 1e-9);
        assert!(e.needs_additional_methods());
    }

    #[test]
    fn the_seat_exposure_combines_the_axes() {
        let fs = 200.0;
        let x = sine(1.0, 1.0, fs, 4000);
        let z = sine(1.0, 6.3, fs, 4000);
        let e = SeatExposure::of(&[x, vec![0.0; 4000], z], fs);
        assert_eq!(e.axes[1].rms_m_s2, 0.0);
        let expected = (e.axes[0].rms_m_s2.powi(2) + e.axes[2].rms_m_s2.powi(2)).sqrt();
        assert!((e.total_m_s2 - expected).abs() < 1e-12);
        let vdv = (e.axes[0].vdv_m_s1_75.powi(4) + e.axes[2].vdv_m_s1_75.powi(4)).powf(0.25);
        assert!((e.total_vdv_m_s1_75 - vdv).abs() < 1e-12);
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
