//! What the height scan says about the ground for rolling: steps between the scan's columns, the
//! roughness about a fitted plane, its slope, and how far ahead the ground stays rollable
//! (`docs/design.md`, "Mode selection"). Closed forms on the fixed grid: no solver, no allocation.

use crate::layout::{
    HEIGHT_SCAN_NX, HEIGHT_SCAN_NY, HEIGHT_SCAN_ORIGIN_M, HEIGHT_SCAN_RESOLUTION_M,
};

/// A height scan as the sensor frame carries it: `base height - ground height` per ray, m,
/// `[iy][ix]` (`SensorFrame::height_scan_m`).
pub type Scan = [[f32; HEIGHT_SCAN_NX]; HEIGHT_SCAN_NY];

/// The largest step between neighbouring scan columns that the knee wheels roll over, m: a
/// third of their 0.1 m radius (a 2 cm door threshold is in the ride-comfort protocol's rolling
/// rides).
pub const MAX_ROLL_STEP_M: f32 = 0.03;

/// The largest roughness (RMS about the fitted plane) that the wheels roll over, m: half the
/// largest step, so that ground rough everywhere by less than a step is rolled.
pub const MAX_ROLL_ROUGHNESS_M: f32 = 0.015;

/// The steepest plane that the robot rolls on, rad: the wheeled training's steepest pyramid
/// slopes rise 0.4 per metre (0.38 rad); a margin below them.
pub const MAX_ROLL_SLOPE_RAD: f32 = 0.3;

/// The ground over a band of the scan's columns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundFeatures {
    /// The largest change of the mean ground height (over the scan's width) between neighbouring
    /// columns, 0.1 m apart, m: a riser, a box's edge, a kerb.
    pub step_m: f32,
    /// RMS of the rays' ground heights about the plane fitted to the band, m, less the sensor's
    /// own noise (its variance subtracted): rough ground, boxes.
    pub roughness_m: f32,
    /// Steepest slope of that plane, rad.
    pub slope_rad: f32,
}

impl GroundFeatures {
    /// Whether the knee wheels roll on this ground: every feature under its limit.
    pub fn rollable(&self) -> bool {
        self.step_m < MAX_ROLL_STEP_M
            && self.roughness_m < MAX_ROLL_ROUGHNESS_M
            && self.slope_rad < MAX_ROLL_SLOPE_RAD
    }
}

/// Body-frame x of scan column `ix`, m.
fn column_x_m(ix: usize) -> f32 {
    HEIGHT_SCAN_ORIGIN_M[0] + HEIGHT_SCAN_RESOLUTION_M * ix as f32
}

/// Body-frame y of scan row `iy`, m.
fn row_y_m(iy: usize) -> f32 {
    HEIGHT_SCAN_ORIGIN_M[1] + HEIGHT_SCAN_RESOLUTION_M * iy as f32
}

/// The per-column sums of one scan from which the features of any band of its columns follow in
/// a few operations per column: the rays' ground heights `g` (up positive) relative to the ray under
/// the base, summed down each column, squared, and weighted by the row's offset from the rows' mean.
///
/// On the full grid a band's plane fit separates: `dx` and `dy` are orthogonal, so each slope is a
/// ratio of sums, and the residual sum of squares is `S_gg - bx S_xg - by S_yg`. One pass over the
/// 187 rays, then `O(columns)` per band: [`rollable_ahead_m`] judges six bands a tick.
#[derive(Clone, Copy, Debug)]
pub struct ColumnSums {
    /// `sum_y g` per column.
    sum_g: [f32; HEIGHT_SCAN_NX],
    /// `sum_y g^2` per column.
    sum_gg: [f32; HEIGHT_SCAN_NX],
    /// `sum_y (y - mean y) g` per column.
    sum_yg: [f32; HEIGHT_SCAN_NX],
}

/// `sum_y (y - mean y)^2` down one column, m^2 (0.11 on the reference grid).
fn column_syy_m2() -> f32 {
    let mean_y = (0..HEIGHT_SCAN_NY).map(row_y_m).sum::<f32>() / HEIGHT_SCAN_NY as f32;
    (0..HEIGHT_SCAN_NY)
        .map(|iy| {
            let dy = row_y_m(iy) - mean_y;
            dy * dy
        })
        .sum()
}

impl ColumnSums {
    /// The sums of `scan` (non-finite rays make their columns' sums non-finite).
    pub fn of(scan: &Scan) -> Self {
        let reference = scan
            .get(HEIGHT_SCAN_NY / 2)
            .and_then(|row| row.get(HEIGHT_SCAN_NX / 2))
            .copied()
            .unwrap_or(0.0);
        let mean_y = (0..HEIGHT_SCAN_NY).map(row_y_m).sum::<f32>() / HEIGHT_SCAN_NY as f32;
        let mut sums = Self {
            sum_g: [0.0; HEIGHT_SCAN_NX],
            sum_gg: [0.0; HEIGHT_SCAN_NX],
            sum_yg: [0.0; HEIGHT_SCAN_NX],
        };
        for (iy, row) in scan.iter().enumerate() {
            let dy = row_y_m(iy) - mean_y;
            for (((h, g), gg), yg) in row
                .iter()
                .zip(&mut sums.sum_g)
                .zip(&mut sums.sum_gg)
                .zip(&mut sums.sum_yg)
            {
                let height = reference - h;
                *g += height;
                *gg += height * height;
                *yg += dy * height;
            }
        }
        sums
    }

    /// The features over the columns from `from_x_m` to `to_x_m` (body frame along the heading,
    /// inclusive, to the grid's 0.1 m), for rays that each carry uniform noise of half-width
    /// `noise_m`. Fewer than two columns, or a column that is not finite, give features that are
    /// not rollable (infinite).
    pub fn band(&self, from_x_m: f32, to_x_m: f32, noise_m: f32) -> GroundFeatures {
        const UNKNOWN: GroundFeatures = GroundFeatures {
            step_m: f32::INFINITY,
            roughness_m: f32::INFINITY,
            slope_rad: f32::INFINITY,
        };
        let half_cell = 0.5 * HEIGHT_SCAN_RESOLUTION_M;
        let rows = HEIGHT_SCAN_NY as f32;
        let (mut k, mut sum_x, mut sum_xx) = (0.0f32, 0.0f32, 0.0f32);
        let (mut sum_g, mut sum_gg, mut sum_xg, mut syg) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
        let mut step_m = 0.0f32;
        let mut last_mean: Option<f32> = None;
        for (ix, ((&g, &gg), &yg)) in self
            .sum_g
            .iter()
            .zip(&self.sum_gg)
            .zip(&self.sum_yg)
            .enumerate()
        {
            let x = column_x_m(ix);
            if x <= from_x_m - half_cell || x >= to_x_m + half_cell {
                continue;
            }
            let mean = g / rows;
            if let Some(prev) = last_mean {
                step_m = step_m.max((mean - prev).abs());
            }
            last_mean = Some(mean);
            k += 1.0;
            sum_x += x;
            sum_xx += x * x;
            sum_g += g;
            sum_gg += gg;
            sum_xg += x * g;
            syg += yg;
        }
        if k < 2.0 || !(step_m.is_finite() && sum_gg.is_finite() && syg.is_finite()) {
            return UNKNOWN;
        }
        let n = k * rows;
        let (mean_x, mean_g) = (sum_x / k, sum_g / n);
        let sxx = rows * (sum_xx - k * mean_x * mean_x);
        let sxg = sum_xg - mean_x * sum_g;
        let syy = k * column_syy_m2();
        let (bx, by) = (sxg / sxx, syg / syy);
        let sgg = sum_gg - n * mean_g * mean_g;
        let residual_m2 = (sgg - bx * sxg - by * syg).max(0.0);
        let noise_variance = noise_m * noise_m / 3.0;
        let roughness_m = libm::sqrtf((residual_m2 / n - noise_variance).max(0.0));
        let slope_rad = libm::atanf(libm::sqrtf(bx * bx + by * by));
        if !(roughness_m.is_finite() && slope_rad.is_finite()) {
            return UNKNOWN;
        }
        GroundFeatures {
            step_m,
            roughness_m,
            slope_rad,
        }
    }
}

/// The ground's features over the scan's columns from `from_x_m` to `to_x_m` (body frame along
/// the heading, inclusive, to the grid's 0.1 m), for a sensor whose rays each carry uniform noise
/// of half-width `noise_m` ([`ColumnSums::band`]).
pub fn ground_features(scan: &Scan, from_x_m: f32, to_x_m: f32, noise_m: f32) -> GroundFeatures {
    ColumnSums::of(scan).band(from_x_m, to_x_m, noise_m)
}

/// How far ahead of the base the ground is rollable, m: the farthest column `x` (from
/// [`FIRST_AHEAD_X_M`] to the scan's far edge) such that the band from [`ROLL_BAND_FROM_X_M`] to
/// `x` is [`GroundFeatures::rollable`]; 0 where even the first is not. The scan's far edge (0.8 m)
/// means "as far as it sees".
pub fn rollable_ahead_m(scan: &Scan, noise_m: f32) -> f32 {
    let sums = ColumnSums::of(scan);
    let mut clear_m = 0.0;
    for ix in 0..HEIGHT_SCAN_NX {
        let x = column_x_m(ix);
        if x < FIRST_AHEAD_X_M - 1e-3 {
            continue;
        }
        if sums.band(ROLL_BAND_FROM_X_M, x, noise_m).rollable() {
            clear_m = x;
        } else {
            break;
        }
    }
    clear_m
}

/// Where the band that [`rollable_ahead_m`] judges starts, body x, m: under the rear wheels
/// (0.32 m behind the base), so a step the robot is already over counts.
pub const ROLL_BAND_FROM_X_M: f32 = -0.4;

/// The nearest far end of that band, body x, m (the front wheels' line).
pub const FIRST_AHEAD_X_M: f32 = 0.3;

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A scan over ground of height `ground(x, y)` (body frame, m), the base 0.55 m over the
    /// ground at the origin.
    pub(crate) fn scan_of(ground: impl Fn(f32, f32) -> f32) -> Scan {
        let mut s = [[0.0; HEIGHT_SCAN_NX]; HEIGHT_SCAN_NY];
        for (iy, row) in s.iter_mut().enumerate() {
            for (ix, h) in row.iter_mut().enumerate() {
                *h = 0.55 - ground(column_x_m(ix), row_y_m(iy));
            }
        }
        s
    }

    #[test]
    fn flat_ground_is_rollable_to_the_scan_s_edge() {
        let flat = scan_of(|_, _| 0.0);
        let f = ground_features(&flat, -0.8, 0.8, 0.0);
        assert!(
            f.step_m < 1e-6 && f.roughness_m < 1e-6 && f.slope_rad < 1e-6,
            "{f:?}"
        );
        assert!(f.rollable());
        assert!((rollable_ahead_m(&flat, 0.0) - 0.8).abs() < 1e-6);
    }

    #[test]
    fn a_riser_ahead_ends_the_rollable_ground_before_it() {
        // A 0.15 m step up at x = 0.55 m.
        let stairs = scan_of(|x, _| if x > 0.55 { 0.15 } else { 0.0 });
        let f = ground_features(&stairs, -0.8, 0.8, 0.0);
        assert!((f.step_m - 0.15).abs() < 1e-5, "{f:?}");
        assert!(!f.rollable());
        let clear = rollable_ahead_m(&stairs, 0.0);
        assert!((clear - 0.5).abs() < 1e-5, "{clear}");
        // A 2 cm threshold is rolled.
        let threshold = scan_of(|x, _| if x > 0.55 { 0.02 } else { 0.0 });
        assert!((rollable_ahead_m(&threshold, 0.0) - 0.8).abs() < 1e-6);
    }

    #[test]
    fn a_ramp_is_rolled_and_a_steep_one_is_not() {
        // A 1:12 ramp (0.083 rad) and a 0.4 slope across the heading.
        let ramp = scan_of(|x, _| x / 12.0);
        assert!(ground_features(&ramp, -0.8, 0.8, 0.0).rollable());
        let side = scan_of(|_, y| 0.25 * y);
        let f = ground_features(&side, -0.8, 0.8, 0.0);
        assert!(
            f.rollable() && (f.slope_rad - 0.25f32.atan()).abs() < 1e-4,
            "{f:?}"
        );
        let steep = scan_of(|x, _| 0.4 * x);
        let f = ground_features(&steep, -0.8, 0.8, 0.0);
        assert!(
            !f.rollable() && (f.slope_rad - 0.4f32.atan()).abs() < 1e-4,
            "{f:?}"
        );
    }

    #[test]
    fn rough_ground_and_boxes_are_not_rolled() {
        // Bumps of +-3 cm every 0.1 m in a checkerboard: no column step (their means cancel), but
        // rough.
        let rough = scan_of(|x, y| {
            let (i, j) = ((x * 10.0).round() as i32, (y * 10.0).round() as i32);
            if (i + j) % 2 == 0 { 0.03 } else { -0.03 }
        });
        let f = ground_features(&rough, -0.8, 0.8, 0.0);
        assert!(f.step_m < MAX_ROLL_STEP_M && f.roughness_m > 0.025, "{f:?}");
        assert!(!f.rollable());
        // The same, read through the sensor's +-0.1 m noise: the noise's variance is taken off,
        // so the reading of a flat floor with that noise would be rollable.
        let f_noisy = ground_features(&rough, -0.8, 0.8, 0.05);
        assert!(f_noisy.roughness_m < f.roughness_m);
        // Boxes: 0.45 m cells at 0 and 0.06 m.
        let boxes = scan_of(|x, y| {
            let (i, j) = ((x / 0.45).floor() as i32, (y / 0.45).floor() as i32);
            if (i + j) % 2 == 0 { 0.06 } else { 0.0 }
        });
        assert!(!ground_features(&boxes, -0.8, 0.8, 0.0).rollable());
    }

    #[test]
    fn a_gap_or_a_broken_scan_is_not_rollable() {
        let gap = scan_of(|x, _| if (0.3..0.5).contains(&x) { -1.0 } else { 0.0 });
        assert!(!ground_features(&gap, -0.8, 0.8, 0.0).rollable());
        assert!(rollable_ahead_m(&gap, 0.0) < 0.3);
        let mut broken = scan_of(|_, _| 0.0);
        broken[5][5] = f32::NAN;
        assert!(!ground_features(&broken, -0.8, 0.8, 0.0).rollable());
        assert_eq!(rollable_ahead_m(&broken, 0.0), 0.0);
        // A band of one column says nothing.
        assert!(!ground_features(&scan_of(|_, _| 0.0), 0.3, 0.3, 0.0).rollable());
    }
    /// The features by the plane fit done ray by ray, in three passes (the definition).
    fn brute_force_features(
        scan: &Scan,
        from_x_m: f32,
        to_x_m: f32,
        noise_m: f32,
    ) -> GroundFeatures {
        const UNKNOWN: GroundFeatures = GroundFeatures {
            step_m: f32::INFINITY,
            roughness_m: f32::INFINITY,
            slope_rad: f32::INFINITY,
        };
        let half_cell = 0.5 * HEIGHT_SCAN_RESOLUTION_M;
        let in_band = |ix: usize| {
            let x = column_x_m(ix);
            x > from_x_m - half_cell && x < to_x_m + half_cell
        };
        // Column means of the ground height (up positive, relative to the base).
        let mut columns = [0.0f32; HEIGHT_SCAN_NX];
        for row in scan {
            for (c, h) in columns.iter_mut().zip(row) {
                *c -= h / HEIGHT_SCAN_NY as f32;
            }
        }
        let mut step_m = 0.0f32;
        let mut n_columns = 0usize;
        let mut last: Option<f32> = None;
        for (ix, &g) in columns.iter().enumerate() {
            if !in_band(ix) {
                continue;
            }
            n_columns += 1;
            if let Some(prev) = last {
                step_m = step_m.max((g - prev).abs());
            }
            last = Some(g);
        }
        if n_columns < 2 || !step_m.is_finite() {
            return UNKNOWN;
        }
        // The plane g = mean + bx dx + by dy over the band's rays; on a full grid dx and dy are
        // orthogonal, so each slope is a ratio of sums.
        let (mut n, mut sum_x, mut sum_y, mut sum_g) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
        for (iy, row) in scan.iter().enumerate() {
            for (ix, &h) in row.iter().enumerate() {
                if in_band(ix) {
                    n += 1.0;
                    sum_x += column_x_m(ix);
                    sum_y += row_y_m(iy);
                    sum_g -= h;
                }
            }
        }
        let (mean_x, mean_y, mean_g) = (sum_x / n, sum_y / n, sum_g / n);
        let (mut sxx, mut syy, mut sxg, mut syg) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
        for (iy, row) in scan.iter().enumerate() {
            for (ix, &h) in row.iter().enumerate() {
                if in_band(ix) {
                    let (dx, dy, dg) = (column_x_m(ix) - mean_x, row_y_m(iy) - mean_y, -h - mean_g);
                    sxx += dx * dx;
                    syy += dy * dy;
                    sxg += dx * dg;
                    syg += dy * dg;
                }
            }
        }
        let (bx, by) = (sxg / sxx, syg / syy);
        let mut sum_r2 = 0.0f32;
        for (iy, row) in scan.iter().enumerate() {
            for (ix, &h) in row.iter().enumerate() {
                if in_band(ix) {
                    let fit = mean_g + bx * (column_x_m(ix) - mean_x) + by * (row_y_m(iy) - mean_y);
                    let r = -h - fit;
                    sum_r2 += r * r;
                }
            }
        }
        let noise_variance = noise_m * noise_m / 3.0;
        let roughness_m = libm::sqrtf((sum_r2 / n - noise_variance).max(0.0));
        let slope_rad = libm::atanf(libm::sqrtf(bx * bx + by * by));
        if !(roughness_m.is_finite() && slope_rad.is_finite()) {
            return UNKNOWN;
        }
        GroundFeatures {
            step_m,
            roughness_m,
            slope_rad,
        }
    }

    #[test]
    fn the_column_sums_give_the_ray_by_ray_fit() {
        use proptest::prelude::*;
        use proptest::test_runner::{Config, TestRunner};
        let mut runner = TestRunner::new(Config {
            cases: 256,
            ..Config::default()
        });
        let scan = proptest::array::uniform11(proptest::array::uniform17(0.2f32..0.9));
        let band = (0usize..HEIGHT_SCAN_NX, 0usize..HEIGHT_SCAN_NX);
        runner
            .run(&(scan, band, 0.0f32..0.1), |(scan, (a, b), noise)| {
                let (from, to) = (column_x_m(a.min(b)), column_x_m(a.max(b)));
                let fast = ground_features(&scan, from, to, noise);
                let slow = brute_force_features(&scan, from, to, noise);
                if a == b {
                    prop_assert!(fast.step_m.is_infinite() && slow.step_m.is_infinite());
                    return Ok(());
                }
                prop_assert!(
                    (fast.step_m - slow.step_m).abs() < 1e-5,
                    "{fast:?} {slow:?}"
                );
                prop_assert!(
                    (fast.slope_rad - slow.slope_rad).abs() < 1e-4,
                    "{fast:?} {slow:?}"
                );
                prop_assert!(
                    (fast.roughness_m - slow.roughness_m).abs() < 2e-4,
                    "{fast:?} {slow:?}"
                );
                Ok(())
            })
            .unwrap();
    }
}
