//! Terrain: the reference's six sub-terrains with a difficulty in [0, 1], a flat plane, and the long
//! course (REFERENCE 5.5, 5.6). Each tile has one description from which both its colliders and its
//! analytic height are made, so the two cannot disagree.

mod course;
mod grid;
mod road;
mod staircase;
mod tile;
mod world;

pub use course::{
    COURSE_AREAS, COURSE_GOAL_Y_M, COURSE_START_Y_M, CourseArea, course_column_at, course_terrain,
};
pub use grid::HeightGrid;
pub use road::{
    ISO_BAND_CYCLES_M, PROFILE_BAND_CYCLES_M, PROFILE_WAVES, ROAD_BAND_HALF_M, ROAD_HALF_TRACK_M,
    ROAD_RESOLUTION_M, Road, RoadClass, RoadProfile, iso8608_rms_m,
};
pub use staircase::{LANDING_HALF_M, RISER_RANGE_M, RISERS_PER_FLIGHT, Staircase, TREAD_RANGE_M};
pub use tile::{
    COURSE_SET, ROUGH_SET, SubTerrain, TILE_SIZE_M, TerrainSet, TerrainSetName, Tile, TileGeometry,
};
pub use world::{Column, Terrain};
