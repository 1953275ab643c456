//! A first-order low-pass of the height scan, ray by ray, for a scan read raw through noisy rays
//! (`docs/design.md`, "Mode selection").
//!
//! The selector's thresholds hold on a scan whose rays carry uniform noise of up to about +-0.03 m
//! (its variance taken off the roughness); the reference's height-scan noise is +-0.1 m, under
//! which 94 % of single frames of a flat floor read as ground the wheels cannot roll. A robot with a
//! filtered elevation map needs no more; one that hands the selector raw rays (the simulator with
//! noise on, `Controller::with_scan_noise_m`) gets this filter, whose gain brings the noise's
//! variance down to that of [`FILTERED_NOISE_M`]. It runs in the body frame without shifting the
//! rays with the robot's motion: on level ground a motion moves every ray alike, and an edge is
//! seen late by the filter's lag ([`lag_ticks`]), which the rolling speed allows for.

use super::ground::Scan;

/// The noise half-width the selector's thresholds hold at, m: the filter brings a noisier scan's
/// noise variance down to that of uniform noise of this half-width.
pub const FILTERED_NOISE_M: f32 = 0.03;

/// The filter's gain (the weight of each new frame) for rays with uniform noise of half-width
/// `noise_m`: 1 (no filtering) up to [`FILTERED_NOISE_M`]; above, the gain `a` whose steady
/// variance factor `a / (2 - a)` is `(FILTERED_NOISE_M / noise_m)^2` (0.165 at 0.1 m).
pub fn filter_gain(noise_m: f32) -> f32 {
    if noise_m.is_nan() || noise_m <= FILTERED_NOISE_M {
        return 1.0;
    }
    let f = (FILTERED_NOISE_M / noise_m) * (FILTERED_NOISE_M / noise_m);
    2.0 * f / (1.0 + f)
}

/// The half-width of uniform noise whose variance the filtered rays carry, m.
pub fn filtered_noise_m(noise_m: f32) -> f32 {
    let gain = filter_gain(noise_m);
    noise_m.max(0.0) * libm::sqrtf(gain / (2.0 - gain))
}

/// The filter's lag for a gain `gain`, ticks: `(1 - gain) / gain`, the delay of a ramp through it
/// (about 5 ticks at 0.1 m of noise).
pub fn lag_ticks(gain: f32) -> f32 {
    if gain > 0.0 { (1.0 - gain) / gain } else { 0.0 }
}

/// The filtered scan between ticks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanFilter {
    scan: Option<Scan>,
}

impl ScanFilter {
    /// An empty filter: its first frame passes through.
    pub const fn new() -> Self {
        Self { scan: None }
    }

    /// Filters `raw` with `gain` and returns the filtered scan. A gain of 1 passes `raw` through
    /// (and keeps nothing); a frame with a ray that is not finite passes through and empties the
    /// filter, so the features of that tick say "unknown" and the next frame starts it again.
    pub fn update<'a>(&'a mut self, raw: &'a Scan, gain: f32) -> &'a Scan {
        if gain >= 1.0 || !raw.as_flattened().iter().all(|h| h.is_finite()) {
            self.scan = None;
            return raw;
        }
        match &mut self.scan {
            Some(state) => {
                for (s, r) in state.as_flattened_mut().iter_mut().zip(raw.as_flattened()) {
                    *s += gain * (r - *s);
                }
                state
            }
            empty => empty.insert(*raw),
        }
    }
}

impl Default for ScanFilter {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::super::ground::rollable_ahead_m;
    use super::super::ground::tests::scan_of;
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The share of ticks, of `ticks`, on which a flat floor read through uniform noise of
    /// half-width `noise_m` is not rollable to the scan's edge, with the filter (after a second
    /// of priming) or without.
    fn false_stops(noise_m: f32, filtered: bool, ticks: usize) -> f32 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(37);
        let mut filter = ScanFilter::new();
        let gain = if filtered { filter_gain(noise_m) } else { 1.0 };
        let told_m = if filtered {
            filtered_noise_m(noise_m)
        } else {
            noise_m
        };
        let mut bad = 0;
        for tick in 0..ticks + 50 {
            let mut raw = scan_of(|_, _| 0.0);
            for h in raw.as_flattened_mut() {
                *h += rng.random_range(-noise_m..noise_m);
            }
            let scan = filter.update(&raw, gain);
            if tick >= 50 && rollable_ahead_m(scan, told_m) < 0.8 - 1e-3 {
                bad += 1;
            }
        }
        bad as f32 / ticks as f32
    }

    #[test]
    fn the_reference_s_noise_reads_a_flat_floor_as_flat_only_through_the_filter() {
        // Measured: unfiltered, +-0.1 m makes 94 % of frames unrollable, +-0.05 m 14 %; +-0.03 m
        // none (the threshold's scale). Filtered, none in 2000 ticks.
        assert!(false_stops(0.1, false, 2000) > 0.5);
        assert!(false_stops(0.05, false, 2000) > 0.05);
        assert_eq!(false_stops(FILTERED_NOISE_M, false, 2000), 0.0);
        assert_eq!(false_stops(0.1, true, 2000), 0.0);
        assert_eq!(false_stops(0.05, true, 2000), 0.0);
    }

    #[test]
    fn the_gain_brings_the_variance_down_to_the_threshold_s_noise() {
        assert_eq!(filter_gain(0.0), 1.0);
        assert_eq!(filter_gain(FILTERED_NOISE_M), 1.0);
        assert_eq!(filter_gain(f32::NAN), 1.0);
        let gain = filter_gain(0.1);
        assert!((gain - 0.165).abs() < 1e-3, "{gain}");
        assert!((filtered_noise_m(0.1) - FILTERED_NOISE_M).abs() < 1e-6);
        assert!((lag_ticks(gain) - 5.06).abs() < 0.01);
    }

    #[test]
    fn a_broken_frame_empties_the_filter_and_a_step_comes_through() {
        let flat = scan_of(|_, _| 0.0);
        let mut filter = ScanFilter::new();
        let gain = filter_gain(0.1);
        for _ in 0..10 {
            filter.update(&flat, gain);
        }
        let mut broken = flat;
        broken[3][4] = f32::NAN;
        assert!(filter.update(&broken, gain)[3][4].is_nan());
        // The next frame starts it again, exactly.
        let step = scan_of(|x, _| if x > 0.55 { 0.15 } else { 0.0 });
        assert_eq!(*filter.update(&step, gain), step);
        // A step that appears in a primed filter is seen within the lag's few ticks.
        let mut filter = ScanFilter::new();
        filter.update(&flat, gain);
        let seen = (1..40).find(|_| rollable_ahead_m(filter.update(&step, gain), 0.0) < 0.8);
        assert!(seen.is_some_and(|t| t <= 3), "{seen:?}");
    }
}
