//! Spectra of sampled signals as the reference's sway notebook computes them with NumPy and SciPy
//! (`docs/design.md`, "Sway analysis"): the second derivative by central differences
//! (`numpy.gradient`), Welch's power spectral density with `scipy.signal.welch`'s defaults, and the
//! linear interpolation onto a common grid (`numpy.interp`).

use std::sync::Arc;

use realfft::{RealFftPlanner, RealToComplex};

/// The derivative of `x` sampled every `dt_s` as `numpy.gradient` computes it: central differences
/// inside, one-sided first differences at both ends. Fewer than two samples give zeros.
pub fn gradient(x: &[f64], dt_s: f64) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return vec![0.0; n];
    }
    (0..n)
        .map(|i| match i {
            0 => (x[1] - x[0]) / dt_s,
            i if i == n - 1 => (x[n - 1] - x[n - 2]) / dt_s,
            i => (x[i + 1] - x[i - 1]) / (2.0 * dt_s),
        })
        .collect()
}

/// A one-sided power spectral density on evenly spaced frequencies from 0 Hz.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    /// Spacing of the frequency bins, Hz.
    pub df_hz: f64,
    /// Density per bin, (unit of the signal)^2 / Hz; bin `k` is at `k df_hz`.
    pub density: Vec<f64>,
}

impl Spectrum {
    /// Frequency of bin `k`, Hz.
    pub fn frequency_hz(&self, k: usize) -> f64 {
        k as f64 * self.df_hz
    }

    /// Highest frequency, Hz.
    pub fn max_frequency_hz(&self) -> f64 {
        self.frequency_hz(self.density.len().saturating_sub(1))
    }

    /// The frequency of the largest bin, Hz (the first of equal ones; 0 for an empty spectrum).
    pub fn peak_hz(&self) -> f64 {
        let mut best = 0;
        for (k, &p) in self.density.iter().enumerate() {
            if p > self.density[best] {
                best = k;
            }
        }
        self.frequency_hz(best)
    }

    /// The power between `lo_hz` and `hi_hz` (rectangle rule over the bins whose frequency lies
    /// in the band), (unit)^2.
    pub fn band_power(&self, lo_hz: f64, hi_hz: f64) -> f64 {
        self.density
            .iter()
            .enumerate()
            .filter(|(k, _)| (lo_hz..=hi_hz).contains(&self.frequency_hz(*k)))
            .map(|(_, p)| p * self.df_hz)
            .sum()
    }

    /// The density at `f_hz` interpolated linearly between bins, 0 outside them (`numpy.interp`
    /// with `left = right = 0`).
    pub fn density_at(&self, f_hz: f64) -> f64 {
        let n = self.density.len();
        if n == 0 || f_hz < 0.0 || f_hz > self.max_frequency_hz() {
            return 0.0;
        }
        let pos = f_hz / self.df_hz;
        let k = (pos.floor() as usize).min(n - 1);
        if k + 1 >= n {
            return self.density[n - 1];
        }
        let w = pos - k as f64;
        self.density[k] * (1.0 - w) + self.density[k + 1] * w
    }

    /// This spectrum interpolated onto `points` bins from 0 to `max_hz` inclusive
    /// (`numpy.linspace(0, max_hz, points)`).
    pub fn resampled(&self, max_hz: f64, points: usize) -> Spectrum {
        let df_hz = if points > 1 {
            max_hz / (points - 1) as f64
        } else {
            0.0
        };
        Spectrum {
            df_hz,
            density: (0..points)
                .map(|k| self.density_at(k as f64 * df_hz))
                .collect(),
        }
    }
}

/// Welch's method with `scipy.signal.welch`'s defaults: periodic Hann window of `min(segment, N)`
/// samples, half-overlapping segments, each segment's mean removed, the segments' periodograms
/// averaged, one-sided density scaling (every bin but 0 Hz and, for an even segment, the Nyquist
/// bin doubled). Fewer than two samples give an empty spectrum.
pub struct Welch {
    segment: usize,
    fft: Arc<dyn RealToComplex<f64>>,
    window: Vec<f64>,
}

impl Welch {
    /// A Welch estimator with segments of `segment` samples (the reference: 500, 10 s at 50 Hz).
    pub fn new(segment: usize) -> Self {
        let segment = segment.max(2);
        let mut planner = RealFftPlanner::<f64>::new();
        Self {
            segment,
            fft: planner.plan_fft_forward(segment),
            window: hann(segment),
        }
    }

    /// The density of `x` sampled at `fs_hz`.
    pub fn psd(&self, x: &[f64], fs_hz: f64) -> Spectrum {
        if x.len() < 2 {
            return Spectrum {
                df_hz: fs_hz,
                density: Vec::new(),
            };
        }
        if x.len() < self.segment {
            return Welch::new(x.len()).psd(x, fs_hz);
        }
        let n = self.segment;
        let step = n - n / 2;
        let scale = 1.0 / (fs_hz * self.window.iter().map(|w| w * w).sum::<f64>());
        let mut input = self.fft.make_input_vec();
        let mut output = self.fft.make_output_vec();
        let mut sum = vec![0.0; n / 2 + 1];
        let mut segments = 0usize;
        let mut start = 0;
        while start + n <= x.len() {
            let seg = &x[start..start + n];
            let mean = seg.iter().sum::<f64>() / n as f64;
            for ((out, v), w) in input.iter_mut().zip(seg).zip(&self.window) {
                *out = (v - mean) * w;
            }
            self.fft
                .process(&mut input, &mut output)
                .expect("buffers made by this plan");
            for (s, c) in sum.iter_mut().zip(&output) {
                *s += c.norm_sqr();
            }
            segments += 1;
            start += step;
        }
        let density = sum
            .iter()
            .enumerate()
            .map(|(k, s)| one_sided_factor(k, n) * scale * s / segments as f64)
            .collect();
        Spectrum {
            df_hz: fs_hz / n as f64,
            density,
        }
    }
}

/// The factor that folds bin `k` of a real `n`-point transform's `n / 2 + 1` bins into a one-sided
/// spectrum: 2 for every bin whose mirror image holds the same power, 1 for 0 Hz and, for an even
/// `n`, the Nyquist bin.
pub fn one_sided_factor(k: usize, n: usize) -> f64 {
    if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
        1.0
    } else {
        2.0
    }
}

/// The periodic Hann window of `n` samples (`scipy.signal.get_window("hann", n)`).
fn hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos())
        .collect()
}

/// The bin-wise mean of `spectra`, which must share one grid (an empty list gives an empty one).
pub fn mean_spectrum(spectra: &[Spectrum]) -> Spectrum {
    let Some(first) = spectra.first() else {
        return Spectrum {
            df_hz: 0.0,
            density: Vec::new(),
        };
    };
    let mut density = vec![0.0; first.density.len()];
    for s in spectra {
        for (d, p) in density.iter_mut().zip(&s.density) {
            *d += p / spectra.len() as f64;
        }
    }
    Spectrum {
        df_hz: first.df_hz,
        density,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_second_derivative_of_a_parabola_is_its_constant() {
        let dt = 0.02;
        let x: Vec<f64> = (0..200)
            .map(|i| {
                let t = i as f64 * dt;
                1.5 * t * t - 0.3 * t + 2.0
            })
            .collect();
        let a = gradient(&gradient(&x, dt), dt);
        // Central differences are exact on a parabola two samples in from each end.
        for v in &a[2..198] {
            assert!((v - 3.0).abs() < 1e-9, "{v}");
        }
    }

    #[test]
    fn a_sinusoid_in_noise_peaks_at_its_bin_and_keeps_its_power() {
        use rand::{RngExt, SeedableRng};
        let fs = 50.0;
        let (amplitude, f0) = (0.7, 2.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // 20 s at 50 Hz, noise 1 % of the amplitude (its power 1e-4 of the sinusoid's).
        let x: Vec<f64> = (0..1000)
            .map(|i| {
                let t = i as f64 / fs;
                amplitude * (2.0 * std::f64::consts::PI * f0 * t).sin()
                    + 0.01 * amplitude * rng.random_range(-1.0..1.0f64) * 3f64.sqrt()
            })
            .collect();
        let s = Welch::new(500).psd(&x, fs);
        assert_eq!(s.df_hz, 0.1);
        assert_eq!(s.density.len(), 251);
        assert!((s.peak_hz() - f0).abs() < 1e-9, "{}", s.peak_hz());
        let power = s.band_power(0.0, fs / 2.0);
        let expected = amplitude * amplitude / 2.0;
        assert!(
            (power - expected).abs() < 0.01 * expected,
            "{power} against {expected}"
        );
    }

    #[test]
    fn welch_matches_scipy() {
        // `scipy.signal.welch(x, fs=50, nperseg=500)` (SciPy 1.x) of this signal: three segments,
        // a trend the per-segment mean does not remove.
        let x: Vec<f64> = (0..1000)
            .map(|i| {
                let i = i as f64;
                (0.37 * i).sin() + 0.5 * (1.3 * i).cos() + 0.01 * i
            })
            .collect();
        let s = Welch::new(500).psd(&x, 50.0);
        let scipy = [
            (0, 0.0007590236266265352),
            (1, 4.749812253560607),
            (2, 0.234537952015185),
            (5, 0.0005861036304005482),
            (29, 2.57751526079503),
            (30, 2.217696971247798),
            (31, 0.06681174445492291),
            (103, 0.6390032266330616),
            (104, 0.5602761432587527),
        ];
        for (k, expected) in scipy {
            let got = s.density[k];
            assert!(
                (got - expected).abs() <= 1e-9 * expected.max(1e-3),
                "bin {k}: {got} against {expected}"
            );
        }
    }

    #[test]
    fn a_short_record_is_one_segment() {
        let x: Vec<f64> = (0..100).map(|i| (i as f64 * 0.7).sin()).collect();
        let s = Welch::new(500).psd(&x, 50.0);
        assert_eq!(s.df_hz, 0.5);
        assert_eq!(s.density.len(), 51);
        assert!(Welch::new(500).psd(&[1.0], 50.0).density.is_empty());
    }

    #[test]
    fn the_periodic_hann_window_matches_scipys() {
        let w = hann(4);
        let expected = [0.0, 0.5, 1.0, 0.5];
        for (a, b) in w.iter().zip(expected) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn resampling_interpolates_and_is_zero_outside() {
        let s = Spectrum {
            df_hz: 1.0,
            density: vec![0.0, 2.0, 4.0],
        };
        assert_eq!(s.density_at(0.5), 1.0);
        assert_eq!(s.density_at(2.0), 4.0);
        assert_eq!(s.density_at(2.5), 0.0);
        let r = s.resampled(4.0, 5);
        assert_eq!(r.density, vec![0.0, 2.0, 4.0, 0.0, 0.0]);
    }
}
