//! What a ride's seat record says (`docs/design.md`, "Ride comfort"): ISO 2631-1's exposure per
//! axis and in total, the peak jerk, and the seat's largest tilt.

use realfft::num_complex::Complex64;

use super::iso2631::SeatExposure;
use super::ride::{Ride, RideEnd};
use sim_core::seat::SeatSample;

/// The corner of the low pass applied to the seat's specific force before it is differentiated
/// into jerk, Hz: a second-order Butterworth magnitude, without phase. Jerk has no standard
/// weighting; 5 Hz keeps the body's motions (the gait, a stop, a transformation) and drops the
/// contact impacts of single physics steps, which differentiate into thousands of m/s^3.
pub const JERK_LOW_PASS_HZ: f64 = 5.0;

/// One ride's figures.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RideFigures {
    /// The condition's name.
    pub condition: &'static str,
    /// Its seed.
    pub seed: u64,
    /// How the ride ended.
    pub end: RideEnd,
    /// Length of the record, s.
    pub duration_s: f64,
    /// Mean speed over the record, m/s.
    pub mean_speed_m_s: f64,
    /// ISO 2631-1's exposure on the seat.
    pub exposure: SeatExposure,
    /// ISO 2631-1 Annex C's reaction to the vibration total.
    pub comfort: &'static str,
    /// Whether the r.m.s. alone understates an axis (ISO 2631-1 6.3.3: read the MTVV and the VDV).
    pub needs_additional_methods: bool,
    /// The largest norm of the seat's jerk after the [`JERK_LOW_PASS_HZ`] low pass, m/s^3.
    pub peak_jerk_m_s3: f64,
    /// The seat's largest roll and pitch from level over the record, rad.
    pub max_roll_pitch_rad: [f64; 2],
}

impl RideFigures {
    /// The figures of `ride`.
    pub fn of(ride: &Ride) -> Self {
        let fs = ride.sample_rate_hz;
        let axes: [Vec<f64>; 3] = std::array::from_fn(|k| {
            ride.samples
                .iter()
                .map(|s| f64::from(s.specific_force_m_s2[k]))
                .collect()
        });
        let exposure = SeatExposure::of(&axes, fs);
        let tilt = |k: usize| {
            ride.samples
                .iter()
                .map(|s: &SeatSample| f64::from(s.roll_pitch_rad[k].abs()))
                .fold(0.0, f64::max)
        };
        Self {
            condition: ride.condition.name,
            seed: ride.seed,
            end: ride.end,
            duration_s: ride.samples.len() as f64 / fs,
            mean_speed_m_s: ride.mean_speed_m_s,
            comfort: exposure.comfort(),
            needs_additional_methods: exposure.axes.iter().any(|a| a.needs_additional_methods()),
            exposure,
            peak_jerk_m_s3: peak_jerk(&axes, fs),
            max_roll_pitch_rad: [tilt(0), tilt(1)],
        }
    }
}

/// The largest norm of the derivative of the three axes after a zero-phase low pass at
/// [`JERK_LOW_PASS_HZ`], m/s^3 (central differences; 0 for fewer than three samples).
pub fn peak_jerk(axes: &[Vec<f64>; 3], fs_hz: f64) -> f64 {
    let smooth: Vec<Vec<f64>> = axes
        .iter()
        .map(|x| low_pass(x, fs_hz, JERK_LOW_PASS_HZ))
        .collect();
    let n = smooth[0].len();
    (1..n.saturating_sub(1))
        .map(|i| {
            smooth
                .iter()
                .map(|x| ((x[i + 1] - x[i - 1]) * fs_hz / 2.0).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
}

/// `x` through a second-order Butterworth magnitude `1 / sqrt(1 + (f / fc)^4)` applied bin by bin,
/// without phase, the record's mean kept and its ends padded by reflection so that no step appears
/// where it wraps around.
fn low_pass(x: &[f64], fs_hz: f64, corner_hz: f64) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return x.to_vec();
    }
    // x, then x reversed: a periodic extension without a jump at either end.
    let extended: Vec<f64> = x.iter().chain(x.iter().rev()).copied().collect();
    let mut y = super::iso2631::filtered(extended, fs_hz, |f| {
        Complex64::new(1.0 / (1.0 + (f / corner_hz).powi(4)).sqrt(), 0.0)
    });
    y.truncate(n);
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_jerk_of_a_slow_sinusoid_is_its_derivatives_amplitude() {
        // 1 Hz, 2 m/s^2 on x: jerk amplitude 2 pi 2 m/s^3, passed by the 5 Hz low pass at 0.9998.
        let fs = 200.0;
        let x: Vec<f64> = (0..2000)
            .map(|i| 2.0 * (std::f64::consts::TAU * i as f64 / fs).sin())
            .collect();
        let j = peak_jerk(&[x, vec![0.0; 2000], vec![9.81; 2000]], fs);
        let expected = std::f64::consts::TAU * 2.0;
        assert!((j - expected).abs() < 0.01 * expected, "{j} {expected}");
    }

    #[test]
    fn the_low_pass_keeps_a_constant_and_drops_a_fast_tone() {
        let fs = 200.0;
        let x: Vec<f64> = (0..1000)
            .map(|i| 9.81 + (std::f64::consts::TAU * 40.0 * i as f64 / fs).sin())
            .collect();
        let y = low_pass(&x, fs, JERK_LOW_PASS_HZ);
        for v in &y[100..900] {
            assert!((v - 9.81).abs() < 0.03, "{v}");
        }
    }
}
