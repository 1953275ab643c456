//! The ground under the robot as its height scan sees it: the pitch of the plane fitted to the scan
//! along the heading (least squares over every ray, in closed form on the fixed grid: no solver).
//! The tilt checks measure the body's pitch against it (`docs/design.md`, "Tilt on stairs"), so that
//! a base pitched with a flight of stairs is not a base tipping over.

use crate::frame::SensorFrame;
use crate::layout::{HEIGHT_SCAN_LEN, height_scan_point_m};

/// The steepest ground pitch the estimate reports, rad (0.7: a flight of 0.23 m risers on 0.28 m
/// treads rises at 0.69 rad, the steepest stairs the robot is trained on). A steeper fit is a wall,
/// a pit or a broken scan, not ground to walk with.
pub const MAX_GROUND_PITCH_RAD: f32 = 0.7;

/// Mean x of the scan's rays, m (a const of the grid: 0 for its symmetric span).
const MEAN_X_M: f32 = {
    let mut sum = 0.0;
    let mut k = 0;
    while k < HEIGHT_SCAN_LEN {
        sum += height_scan_point_m(k)[0];
        k += 1;
    }
    sum / HEIGHT_SCAN_LEN as f32
};

/// Sum of the squared x offsets of the scan's rays from their mean, m^2 (a const of the grid).
const SUM_DX2_M2: f32 = {
    let mut sum = 0.0;
    let mut k = 0;
    while k < HEIGHT_SCAN_LEN {
        let dx = height_scan_point_m(k)[0] - MEAN_X_M;
        sum += dx * dx;
        k += 1;
    }
    sum
};

/// The pitch of the ground under the scan along the heading, rad: positive where the ground rises
/// ahead (a body parallel to it is pitched nose up by this much), within
/// `+-`[`MAX_GROUND_PITCH_RAD`]. The scan's readings are `base height - ground height`, so the
/// ground rises where they fall. A frame whose scan is not finite gives 0 (validation rejects it
/// before any check runs).
pub fn ground_pitch_rad(frame: &SensorFrame) -> f32 {
    let rays = frame.height_scan_m.as_flattened();
    let n = rays.len() as f32;
    let mean_h = rays.iter().sum::<f32>() / n;
    let covariance: f32 = rays
        .iter()
        .enumerate()
        .map(|(k, &h)| (height_scan_point_m(k)[0] - MEAN_X_M) * (h - mean_h))
        .sum();
    let rise_per_m = -covariance / SUM_DX2_M2;
    let pitch = libm::atanf(rise_per_m);
    if pitch.is_finite() {
        pitch.clamp(-MAX_GROUND_PITCH_RAD, MAX_GROUND_PITCH_RAD)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::WALKING_POSE_RAD;
    use crate::time::Instant;

    /// A resting frame over ground rising along the heading at `slope` (rise per run), the base
    /// 0.55 m over the ground under it.
    fn over_slope(slope: f32) -> SensorFrame {
        let mut f = SensorFrame::resting(0, Instant::ZERO, WALKING_POSE_RAD);
        for (k, h) in f.height_scan_m.as_flattened_mut().iter_mut().enumerate() {
            *h = 0.55 - slope * height_scan_point_m(k)[0];
        }
        f
    }

    #[test]
    fn the_fitted_pitch_is_the_slope_s_angle_within_its_bound() {
        let flat = SensorFrame::resting(0, Instant::ZERO, WALKING_POSE_RAD);
        assert_eq!(ground_pitch_rad(&flat), 0.0);
        for slope in [0.3f32, -0.4, 0.8] {
            let got = ground_pitch_rad(&over_slope(slope));
            assert!((got - slope.atan()).abs() < 1e-4, "{slope}: {got}");
        }
        assert_eq!(ground_pitch_rad(&over_slope(5.0)), MAX_GROUND_PITCH_RAD);
        assert_eq!(ground_pitch_rad(&over_slope(-5.0)), -MAX_GROUND_PITCH_RAD);
    }

    #[test]
    fn steps_across_the_scan_fit_the_flight_s_mean_slope() {
        // 0.18 m risers every 0.28 m: the flight rises at 0.18 / 0.28 (0.57 rad).
        let mut f = SensorFrame::resting(0, Instant::ZERO, WALKING_POSE_RAD);
        for (k, h) in f.height_scan_m.as_flattened_mut().iter_mut().enumerate() {
            let x = height_scan_point_m(k)[0];
            *h = 0.55 - 0.18 * libm::floorf((x + 0.8) / 0.28);
        }
        let got = ground_pitch_rad(&f);
        assert!((got - (0.18f32 / 0.28).atan()).abs() < 0.08, "{got}");
    }

    #[test]
    fn a_scan_that_is_not_finite_gives_level_ground() {
        let mut f = SensorFrame::resting(0, Instant::ZERO, WALKING_POSE_RAD);
        f.height_scan_m[3][4] = f32::NAN;
        assert_eq!(ground_pitch_rad(&f), 0.0);
    }
}
