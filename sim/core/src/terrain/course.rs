//! The long-distance course (REFERENCE 5.6): eight 8 m tiles along +y, wheeled and walking areas
//! alternating, the goal at y = 36 m.

use controller::layout::LocomotionMode;
use rand::Rng;

use super::tile::{COURSE_SET, SubTerrain, TILE_SIZE_M, Tile};
use super::world::Terrain;

/// One area of the course: a y interval and the mode recommended there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CourseArea {
    /// Start of the area along y, m.
    pub y_start_m: f32,
    /// Recommended mode.
    pub mode: LocomotionMode,
}

/// The course's mode areas (REFERENCE 5.6, switch thresholds [-24, -14, -8, 2, 8, 18, 24, 34]): the
/// robot starts wheeled at y = -28.
pub const COURSE_AREAS: [CourseArea; 9] = [
    CourseArea {
        y_start_m: f32::NEG_INFINITY,
        mode: LocomotionMode::Wheeled,
    },
    CourseArea {
        y_start_m: -24.0,
        mode: LocomotionMode::Walking,
    },
    CourseArea {
        y_start_m: -14.0,
        mode: LocomotionMode::Wheeled,
    },
    CourseArea {
        y_start_m: -8.0,
        mode: LocomotionMode::Walking,
    },
    CourseArea {
        y_start_m: 2.0,
        mode: LocomotionMode::Wheeled,
    },
    CourseArea {
        y_start_m: 8.0,
        mode: LocomotionMode::Walking,
    },
    CourseArea {
        y_start_m: 18.0,
        mode: LocomotionMode::Wheeled,
    },
    CourseArea {
        y_start_m: 24.0,
        mode: LocomotionMode::Walking,
    },
    CourseArea {
        y_start_m: 34.0,
        mode: LocomotionMode::Wheeled,
    },
];

/// Start of the course, m (REFERENCE 5.6: column 0 centre, y = -28, facing +y).
pub const COURSE_START_Y_M: f32 = -28.0;
/// Goal line, m (REFERENCE 5.6).
pub const COURSE_GOAL_Y_M: f32 = 36.0;

/// Column kinds along +y (REFERENCE 5.6; the reference's slope columns are flattened to flat).
const COLUMNS: [SubTerrain; 8] = [
    SubTerrain::Flat,
    SubTerrain::RandomRough,
    SubTerrain::Flat,
    SubTerrain::Boxes,
    SubTerrain::Flat,
    SubTerrain::InvertedPyramidStairs,
    SubTerrain::Flat,
    SubTerrain::PyramidStairs,
];

/// The sub-terrain of the course column that holds `y` (tiles of 8 m centred at `-28 + 8 c`), or
/// `None` off the course's ends.
pub fn course_column_at(y_m: f32) -> Option<SubTerrain> {
    let c = ((y_m - (COURSE_START_Y_M - 0.5 * TILE_SIZE_M)) / TILE_SIZE_M).floor();
    (c >= 0.0 && (c as usize) < COLUMNS.len()).then(|| COLUMNS[c as usize])
}

/// The course at difficulty row `row` (0..=9; difficulty `(row + U(0, 1)) / 10` as Isaac Lab): one row
/// of tiles centred at `x = -36 + 8 row`, columns at `y = -28 + 8 c`. Returns the terrain, the row's
/// centre `x` (m) and its difficulty (0-1).
pub fn course_terrain(row: u32, rng: &mut impl Rng) -> (Terrain, f32, f32) {
    let row = row.min(9);
    let x = -36.0 + TILE_SIZE_M * row as f32;
    let difficulty = (row as f32 + rand::RngExt::random_range(rng, 0.0..1.0f32)) / 10.0;
    let tiles = COLUMNS
        .iter()
        .enumerate()
        .map(|(c, &kind)| {
            Tile::generate(
                kind,
                difficulty,
                [x, COURSE_START_Y_M + TILE_SIZE_M * c as f32],
                &COURSE_SET,
                rng,
            )
        })
        .collect();
    (Terrain { tiles }, x, difficulty)
}
