//! One 8 m x 8 m terrain tile of a given kind and difficulty (REFERENCE 5.5).

use rand::{Rng, RngExt};

use super::grid::HeightGrid;
use super::staircase::{RISER_RANGE_M, RISERS_PER_FLIGHT, Staircase, TREAD_RANGE_M};

/// Tile edge length, m (REFERENCE 5.5: 8 x 8 m tiles).
pub const TILE_SIZE_M: f32 = 8.0;
/// Height-field resolution, m (REFERENCE 5.5: horizontal scale 0.1 m).
pub const GRID_RESOLUTION_M: f32 = 0.1;
const HALF: f32 = TILE_SIZE_M / 2.0;

/// The reference's sub-terrains, plus flat ground.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum SubTerrain {
    /// Flat ground at height 0.
    Flat,
    /// Pyramid stairs: rings of steps rising towards a central platform (the robot starts on top).
    PyramidStairs,
    /// Inverted pyramid stairs: rings of steps going down into a pit.
    InvertedPyramidStairs,
    /// Random grid of boxes with heights `U(-h, h)`.
    Boxes,
    /// Random uniform height noise on a 0.1 m grid.
    RandomRough,
    /// Pyramid slope: rising towards a central platform.
    PyramidSlope,
    /// Inverted pyramid slope: falling towards a central pit.
    InvertedPyramidSlope,
    /// A straight building staircase along x: flat approach, a flight up, a landing, a flight down
    /// ([`super::Staircase`]); the robot starts on the landing and walks down.
    Staircase,
    /// The same staircase upside down: a sunken landing with a flight up out of it on each side;
    /// the robot starts on the landing and climbs.
    SunkenStaircase,
    /// A random road profile of ISO 8608 class A-D by difficulty ([`super::Road`]): the ride
    /// comfort protocol's rough roads, not part of any training set.
    Road,
}

impl SubTerrain {
    /// The six training sub-terrains in the reference's order (REFERENCE 5.5).
    pub const TRAINING: [SubTerrain; 6] = [
        SubTerrain::PyramidStairs,
        SubTerrain::InvertedPyramidStairs,
        SubTerrain::Boxes,
        SubTerrain::RandomRough,
        SubTerrain::PyramidSlope,
        SubTerrain::InvertedPyramidSlope,
    ];

    /// Every kind with its command-line name.
    pub const NAMED: [(SubTerrain, &'static str); 10] = [
        (SubTerrain::Flat, "flat"),
        (SubTerrain::PyramidStairs, "pyramid-stairs"),
        (SubTerrain::InvertedPyramidStairs, "inverted-pyramid-stairs"),
        (SubTerrain::Boxes, "boxes"),
        (SubTerrain::RandomRough, "random-rough"),
        (SubTerrain::PyramidSlope, "pyramid-slope"),
        (SubTerrain::InvertedPyramidSlope, "inverted-pyramid-slope"),
        (SubTerrain::Staircase, "staircase"),
        (SubTerrain::SunkenStaircase, "sunken-staircase"),
        (SubTerrain::Road, "road"),
    ];

    /// Its command-line name (`pyramid-stairs`).
    pub fn name(self) -> &'static str {
        named(&Self::NAMED, self)
    }
}

impl core::str::FromStr for SubTerrain {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        parse_named(&Self::NAMED, "terrain", s)
    }
}

impl core::fmt::Display for SubTerrain {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// The name of `value` in `table`.
fn named<T: PartialEq + Copy>(table: &[(T, &'static str)], value: T) -> &'static str {
    table
        .iter()
        .find(|(v, _)| *v == value)
        .map_or("?", |(_, n)| n)
}

/// The value named `name` in `table`, or an error listing the names.
fn parse_named<T: Copy>(table: &[(T, &'static str)], what: &str, name: &str) -> Result<T, String> {
    table
        .iter()
        .find(|(_, n)| n.eq_ignore_ascii_case(name))
        .map(|(v, _)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = table.iter().map(|(_, n)| *n).collect();
            format!("unknown {what} '{name}' (one of: {})", names.join(", "))
        })
}

/// Parameter ranges of one terrain configuration; a tile of difficulty `d` uses `lo + d (hi - lo)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerrainSet {
    /// Stair step height range, m.
    pub step_height_m: [f32; 2],
    /// Box height range, m (cell heights are `U(-h, h)`).
    pub box_height_m: [f32; 2],
    /// Random-rough noise range, m (independent of difficulty, as in Isaac Lab).
    pub rough_noise_m: [f32; 2],
    /// Slope range (rise over run).
    pub slope: [f32; 2],
    /// Staircase riser range, m ([`super::staircase::RISER_RANGE_M`] in every set: building stairs
    /// are not part of the reference's configurations).
    pub riser_m: [f32; 2],
}

/// `ROUGH_TERRAINS_CFG` with the repository's base overrides (REFERENCE 5.5): stairs and boxes
/// 0.01-0.12 m, noise 0.02-0.10 m, slopes 0-0.4.
pub const ROUGH_SET: TerrainSet = TerrainSet {
    step_height_m: [0.01, 0.12],
    box_height_m: [0.01, 0.12],
    rough_noise_m: [0.02, 0.10],
    slope: [0.0, 0.4],
    riser_m: RISER_RANGE_M,
};

/// `MODE_CHANGE_TERRAINS_CFG` as the course uses it (REFERENCE 5.5): stairs 0.01-0.15 m, boxes
/// 0.01-0.10 m, noise 0.00-0.04 m, slopes flattened.
pub const COURSE_SET: TerrainSet = TerrainSet {
    step_height_m: [0.01, 0.15],
    box_height_m: [0.01, 0.10],
    rough_noise_m: [0.0, 0.04],
    slope: [0.0, 0.0],
    riser_m: RISER_RANGE_M,
};

/// A named [`TerrainSet`], as a command line chooses one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum TerrainSetName {
    /// [`ROUGH_SET`]: the training's.
    Rough,
    /// [`COURSE_SET`]: the long course's.
    Course,
    /// Both at once ([`TerrainSet::covering`]): every range from the lower of the two ends to the
    /// higher, so one curriculum spans the training's slopes and noise and the course's taller
    /// stairs.
    Both,
}

impl TerrainSetName {
    /// Every set with its command-line name.
    pub const NAMED: [(TerrainSetName, &'static str); 3] = [
        (TerrainSetName::Rough, "rough"),
        (TerrainSetName::Course, "course"),
        (TerrainSetName::Both, "both"),
    ];

    /// Its command-line name (`rough`).
    pub fn name(self) -> &'static str {
        named(&Self::NAMED, self)
    }

    /// The parameter ranges it names.
    pub fn set(self) -> TerrainSet {
        match self {
            Self::Rough => ROUGH_SET,
            Self::Course => COURSE_SET,
            Self::Both => TerrainSet::covering(&ROUGH_SET, &COURSE_SET),
        }
    }
}

impl core::str::FromStr for TerrainSetName {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        parse_named(&Self::NAMED, "terrain set", s)
    }
}

impl core::fmt::Display for TerrainSetName {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

impl TerrainSet {
    /// The set whose every range covers both `a`'s and `b`'s: from the lower start to the higher end.
    pub fn covering(a: &TerrainSet, b: &TerrainSet) -> TerrainSet {
        let cover = |x: [f32; 2], y: [f32; 2]| [x[0].min(y[0]), x[1].max(y[1])];
        TerrainSet {
            step_height_m: cover(a.step_height_m, b.step_height_m),
            box_height_m: cover(a.box_height_m, b.box_height_m),
            rough_noise_m: cover(a.rough_noise_m, b.rough_noise_m),
            slope: cover(a.slope, b.slope),
            riser_m: cover(a.riser_m, b.riser_m),
        }
    }
}

// Geometry constants, all from REFERENCE 5.5 (Isaac Lab defaults unless noted).
const STAIR_STEP_WIDTH_M: f32 = 0.3;
const STAIR_PLATFORM_M: f32 = 3.0;
const STAIR_BORDER_M: f32 = 1.0;
const BOX_CELL_M: f32 = 0.45;
const BOX_PLATFORM_M: f32 = 2.0;
const ROUGH_NOISE_STEP_M: f32 = 0.02;
const HF_BORDER_M: f32 = 0.25;
const SLOPE_PLATFORM_M: f32 = 2.0;

/// A tile's generated shape.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum TileGeometry {
    /// Height 0 everywhere.
    Flat,
    /// Square rings of steps: `rings` rings of `step_width_m` inside a flat border, then a platform;
    /// ring `k` (0 outermost) is at `(k + 1) step_height_m`, the platform at `(rings + 1) step_height_m`
    /// (negative heights for the inverted kind). Isaac Lab's `pyramid_stairs_terrain`.
    Stairs {
        /// Signed step height, m.
        step_height_m: f32,
        /// Number of rings.
        rings: usize,
    },
    /// A grid of `cells x cells` boxes of `BOX_CELL_M`, heights row-major in y, centred on the tile.
    Boxes {
        /// Cells per side.
        cells: usize,
        /// Cell top heights, m.
        heights_m: Vec<f32>,
    },
    /// A height field (random rough, slopes), in tile-local coordinates.
    Grid(HeightGrid),
    /// A straight staircase along local x ([`Staircase`]).
    Staircase(Staircase),
    /// A road along local x ([`super::Road`]): a height field over the band `|y| <=`
    /// [`super::ROAD_BAND_HALF_M`], flat ground at 0 beside it.
    Road(HeightGrid),
}

/// A generated tile centred at `center_m`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tile {
    /// Kind.
    pub kind: SubTerrain,
    /// Difficulty in [0, 1].
    pub difficulty: f32,
    /// World (x, y) of the tile centre, m.
    pub center_m: [f32; 2],
    /// Shape.
    pub geometry: TileGeometry,
}

fn lerp(range: [f32; 2], d: f32) -> f32 {
    range[0] + d * (range[1] - range[0])
}

fn stair_rings() -> usize {
    // Isaac Lab: int((size - 2 border - platform) / (2 step width)) + 1 = 6 for the 8 m tile.
    ((TILE_SIZE_M - 2.0 * STAIR_BORDER_M - STAIR_PLATFORM_M) / (2.0 * STAIR_STEP_WIDTH_M)) as usize
        + 1
}

impl Tile {
    /// Generates a `kind` tile of difficulty `difficulty` (clamped to [0, 1]) from `set`; random
    /// kinds draw from `rng`.
    pub fn generate(
        kind: SubTerrain,
        difficulty: f32,
        center_m: [f32; 2],
        set: &TerrainSet,
        rng: &mut impl Rng,
    ) -> Self {
        let d = difficulty.clamp(0.0, 1.0);
        let grid = |f: &dyn Fn(f32, f32) -> f32| {
            let n = (TILE_SIZE_M / GRID_RESOLUTION_M).round() as usize + 1;
            HeightGrid::sample(n, n, GRID_RESOLUTION_M, [-HALF, -HALF], f)
        };
        let geometry = match kind {
            SubTerrain::Flat => TileGeometry::Flat,
            SubTerrain::Road => return super::road::road_tile(d, center_m, rng),
            SubTerrain::Staircase | SubTerrain::SunkenStaircase => {
                let sign = if kind == SubTerrain::Staircase {
                    1.0
                } else {
                    -1.0
                };
                TileGeometry::Staircase(Staircase {
                    riser_m: sign * lerp(set.riser_m, d),
                    tread_m: rng.random_range(TREAD_RANGE_M[0]..=TREAD_RANGE_M[1]),
                    risers: RISERS_PER_FLIGHT,
                })
            }
            SubTerrain::PyramidStairs | SubTerrain::InvertedPyramidStairs => {
                let h = lerp(set.step_height_m, d);
                let sign = if kind == SubTerrain::PyramidStairs {
                    1.0
                } else {
                    -1.0
                };
                TileGeometry::Stairs {
                    step_height_m: sign * h,
                    rings: stair_rings(),
                }
            }
            SubTerrain::Boxes => {
                let h = lerp(set.box_height_m, d);
                let cells = (TILE_SIZE_M / BOX_CELL_M) as usize;
                let mut heights_m = Vec::with_capacity(cells * cells);
                for iy in 0..cells {
                    for ix in 0..cells {
                        let c = |i: usize| (i as f32 + 0.5 - cells as f32 / 2.0) * BOX_CELL_M;
                        let on_platform = c(ix).abs() < BOX_PLATFORM_M / 2.0
                            && c(iy).abs() < BOX_PLATFORM_M / 2.0;
                        heights_m.push(if on_platform || h <= 0.0 {
                            0.0
                        } else {
                            rng.random_range(-h..=h)
                        });
                    }
                }
                TileGeometry::Boxes { cells, heights_m }
            }
            SubTerrain::RandomRough => {
                let [lo, hi] = set.rough_noise_m;
                let levels = ((hi - lo) / ROUGH_NOISE_STEP_M).round() as u32 + 1;
                let mut noise = |x: f32, y: f32| {
                    if x.abs() > HALF - HF_BORDER_M || y.abs() > HALF - HF_BORDER_M {
                        0.0
                    } else {
                        lo + ROUGH_NOISE_STEP_M * rng.random_range(0..levels) as f32
                    }
                };
                let n = (TILE_SIZE_M / GRID_RESOLUTION_M).round() as usize + 1;
                TileGeometry::Grid(HeightGrid::sample(
                    n,
                    n,
                    GRID_RESOLUTION_M,
                    [-HALF, -HALF],
                    &mut noise,
                ))
            }
            SubTerrain::PyramidSlope | SubTerrain::InvertedPyramidSlope => {
                let s = lerp(set.slope, d)
                    * if kind == SubTerrain::PyramidSlope {
                        1.0
                    } else {
                        -1.0
                    };
                let edge = HALF - HF_BORDER_M;
                TileGeometry::Grid(grid(&|x, y| {
                    let r = x.abs().max(y.abs());
                    if r >= edge {
                        0.0
                    } else {
                        s * (edge - r.max(SLOPE_PLATFORM_M / 2.0))
                    }
                }))
            }
        };
        Tile {
            kind,
            difficulty: d,
            center_m,
            geometry,
        }
    }

    /// Height at tile-local (x, y) in m (0 outside the tile).
    pub fn local_height_m(&self, x: f32, y: f32) -> f32 {
        if x.abs() > HALF || y.abs() > HALF {
            return 0.0;
        }
        match &self.geometry {
            TileGeometry::Flat => 0.0,
            TileGeometry::Stairs {
                step_height_m,
                rings,
            } => {
                let r = x.abs().max(y.abs());
                let outer = HALF - STAIR_BORDER_M;
                if r >= outer {
                    0.0
                } else {
                    let k = (((outer - r) / STAIR_STEP_WIDTH_M) as usize).min(*rings);
                    (k + 1) as f32 * step_height_m
                }
            }
            TileGeometry::Boxes { cells, heights_m } => {
                let half_grid = *cells as f32 * BOX_CELL_M / 2.0;
                if x.abs() >= half_grid || y.abs() >= half_grid {
                    return 0.0;
                }
                let ix = (((x + half_grid) / BOX_CELL_M) as usize).min(cells - 1);
                let iy = (((y + half_grid) / BOX_CELL_M) as usize).min(cells - 1);
                heights_m[iy * cells + ix]
            }
            TileGeometry::Grid(g) | TileGeometry::Road(g) => g.height_at(x, y).unwrap_or(0.0),
            TileGeometry::Staircase(s) => s.height_m(x),
        }
    }

    /// Axis-aligned columns `(min xy, max xy, top z)` in tile-local coordinates for the cuboid kinds.
    pub fn local_columns(&self) -> Vec<([f32; 2], [f32; 2], f32)> {
        let mut out = Vec::new();
        match &self.geometry {
            TileGeometry::Flat => out.push(([-HALF, -HALF], [HALF, HALF], 0.0)),
            TileGeometry::Stairs {
                step_height_m,
                rings,
            } => {
                // A square annulus between half-sizes `inner` and `outer` as four boxes.
                let mut ring = |inner: f32, outer: f32, top: f32| {
                    out.push(([-outer, inner], [outer, outer], top));
                    out.push(([-outer, -outer], [outer, -inner], top));
                    out.push(([inner, -inner], [outer, inner], top));
                    out.push(([-outer, -inner], [-inner, inner], top));
                };
                let outer = HALF - STAIR_BORDER_M;
                ring(outer, HALF, 0.0);
                for k in 0..*rings {
                    let r_out = outer - k as f32 * STAIR_STEP_WIDTH_M;
                    ring(
                        r_out - STAIR_STEP_WIDTH_M,
                        r_out,
                        (k + 1) as f32 * step_height_m,
                    );
                }
                let p = outer - *rings as f32 * STAIR_STEP_WIDTH_M;
                out.push(([-p, -p], [p, p], (*rings + 1) as f32 * step_height_m));
            }
            TileGeometry::Boxes { cells, heights_m } => {
                let half_grid = *cells as f32 * BOX_CELL_M / 2.0;
                let mut ring = |inner: f32, outer: f32| {
                    out.push(([-outer, inner], [outer, outer], 0.0));
                    out.push(([-outer, -outer], [outer, -inner], 0.0));
                    out.push(([inner, -inner], [outer, inner], 0.0));
                    out.push(([-outer, -inner], [-inner, inner], 0.0));
                };
                ring(half_grid, HALF);
                for iy in 0..*cells {
                    for ix in 0..*cells {
                        let x0 = -half_grid + ix as f32 * BOX_CELL_M;
                        let y0 = -half_grid + iy as f32 * BOX_CELL_M;
                        out.push((
                            [x0, y0],
                            [x0 + BOX_CELL_M, y0 + BOX_CELL_M],
                            heights_m[iy * cells + ix],
                        ));
                    }
                }
            }
            TileGeometry::Staircase(s) => {
                for (from, to, top) in s.strips(HALF) {
                    out.push(([from, -HALF], [to, HALF], top));
                }
            }
            TileGeometry::Road(_) => {
                let band = super::road::ROAD_BAND_HALF_M;
                out.push(([-HALF, -HALF], [HALF, -band], 0.0));
                out.push(([-HALF, band], [HALF, HALF], 0.0));
            }
            TileGeometry::Grid(_) => {}
        }
        out
    }
}
