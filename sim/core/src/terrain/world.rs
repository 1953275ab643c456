//! A terrain made of tiles in a flat surround, and its colliders in a rapier world.

use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::prelude::*;

use super::grid::HeightGrid;
use super::tile::{TILE_SIZE_M, Tile, TileGeometry};
use crate::robot::{ROBOT_GROUP, TERRAIN_GROUP};

/// Width of the flat surround beyond the tiles, m (REFERENCE 5.5: border 20 m).
pub const BORDER_M: f32 = 20.0;
/// Depth of the cuboid columns below their lowest top, m: thick enough that nothing tunnels.
const COLUMN_DEPTH_M: f32 = 1.0;
/// Terrain friction (REFERENCE 5.1: static and dynamic 1.0, combined by multiplication).
pub const TERRAIN_FRICTION: f32 = 1.0;

/// An axis-aligned cuboid column in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Column {
    /// Minimum (x, y), m.
    pub min_m: [f32; 2],
    /// Maximum (x, y), m.
    pub max_m: [f32; 2],
    /// Top height, m.
    pub top_m: f32,
}

/// Tiles in a flat surround at height 0.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Terrain {
    /// The tiles; they must not overlap.
    pub tiles: Vec<Tile>,
}

impl Terrain {
    /// Flat ground everywhere.
    pub fn flat() -> Self {
        Self { tiles: Vec::new() }
    }

    /// One tile at the origin.
    pub fn single(tile: Tile) -> Self {
        Self { tiles: vec![tile] }
    }

    /// Ground height at world (x, y), m.
    pub fn height_at(&self, x: f32, y: f32) -> f32 {
        let half = TILE_SIZE_M / 2.0;
        for t in &self.tiles {
            let (dx, dy) = (x - t.center_m[0], y - t.center_m[1]);
            if dx.abs() <= half && dy.abs() <= half {
                return t.local_height_m(dx, dy);
            }
        }
        0.0
    }

    /// The tile under world (x, y), if any.
    pub fn tile_at(&self, x: f32, y: f32) -> Option<&Tile> {
        let half = TILE_SIZE_M / 2.0;
        self.tiles
            .iter()
            .find(|t| (x - t.center_m[0]).abs() <= half && (y - t.center_m[1]).abs() <= half)
    }

    /// Bounding box of the tiles, `(min, max)`; the origin tile's box if there are none.
    pub fn tiles_bounds(&self) -> ([f32; 2], [f32; 2]) {
        let half = TILE_SIZE_M / 2.0;
        let mut lo = [-half, -half];
        let mut hi = [half, half];
        for (i, t) in self.tiles.iter().enumerate() {
            for a in 0..2 {
                if i == 0 {
                    lo[a] = t.center_m[a] - half;
                    hi[a] = t.center_m[a] + half;
                }
                lo[a] = lo[a].min(t.center_m[a] - half);
                hi[a] = hi[a].max(t.center_m[a] + half);
            }
        }
        (lo, hi)
    }

    /// All cuboid columns in world coordinates: the surround, flat cells of the tile grid not covered
    /// by a tile, and the cuboid tiles. Height-field tiles are not included. Flat cells and flat
    /// tiles that share a whole edge are one column.
    pub fn columns(&self) -> Vec<Column> {
        let (lo, hi) = self.tiles_bounds();
        let mut out = vec![
            Column {
                min_m: [lo[0] - BORDER_M, hi[1]],
                max_m: [hi[0] + BORDER_M, hi[1] + BORDER_M],
                top_m: 0.0,
            },
            Column {
                min_m: [lo[0] - BORDER_M, lo[1] - BORDER_M],
                max_m: [hi[0] + BORDER_M, lo[1]],
                top_m: 0.0,
            },
            Column {
                min_m: [lo[0] - BORDER_M, lo[1]],
                max_m: [lo[0], hi[1]],
                top_m: 0.0,
            },
            Column {
                min_m: [hi[0], lo[1]],
                max_m: [hi[0] + BORDER_M, hi[1]],
                top_m: 0.0,
            },
        ];
        // Whole flat cells (gaps and flat tiles), by index into `out`, for the merge below.
        let mut flat = vec![false; out.len()];
        // Fill the gaps of the bounding box that no tile covers (tiles sit on an 8 m grid from `lo`).
        let n = [
            ((hi[0] - lo[0]) / TILE_SIZE_M).round() as usize,
            ((hi[1] - lo[1]) / TILE_SIZE_M).round() as usize,
        ];
        for iy in 0..n[1] {
            for ix in 0..n[0] {
                let c = [
                    lo[0] + (ix as f32 + 0.5) * TILE_SIZE_M,
                    lo[1] + (iy as f32 + 0.5) * TILE_SIZE_M,
                ];
                if self.tile_at(c[0], c[1]).is_none() {
                    let h = TILE_SIZE_M / 2.0;
                    out.push(Column {
                        min_m: [c[0] - h, c[1] - h],
                        max_m: [c[0] + h, c[1] + h],
                        top_m: 0.0,
                    });
                    flat.push(true);
                }
            }
        }
        for t in &self.tiles {
            for (min, max, top) in t.local_columns() {
                let [cx, cy] = t.center_m;
                out.push(Column {
                    min_m: [min[0] + cx, min[1] + cy],
                    max_m: [max[0] + cx, max[1] + cy],
                    top_m: top,
                });
                flat.push(matches!(t.geometry, TileGeometry::Flat));
            }
        }
        merge_flat_runs(&mut out, &mut flat);
        out
    }

    /// Inserts the terrain as one fixed body; returns its handle.
    pub fn insert(&self, world: &mut PhysicsWorld) -> RigidBodyHandle {
        let body = world.bodies.insert(RigidBodyBuilder::fixed());
        let groups = InteractionGroups::new(TERRAIN_GROUP, ROBOT_GROUP, InteractionTestMode::And);
        let finish = |b: ColliderBuilder| {
            b.friction(TERRAIN_FRICTION)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .restitution(0.0)
                .collision_groups(groups)
        };
        for c in self.columns() {
            let hx = 0.5 * (c.max_m[0] - c.min_m[0]);
            let hy = 0.5 * (c.max_m[1] - c.min_m[1]);
            let bottom = c.top_m.min(0.0) - COLUMN_DEPTH_M;
            let hz = 0.5 * (c.top_m - bottom);
            let center = Vector::new(c.min_m[0] + hx, c.min_m[1] + hy, bottom + hz);
            let col = finish(ColliderBuilder::cuboid(hx, hy, hz).translation(center));
            world
                .colliders
                .insert_with_parent(col, body, &mut world.bodies);
        }
        for t in &self.tiles {
            if let TileGeometry::Grid(g) | TileGeometry::Road(g) = &t.geometry {
                let col = finish(heightfield_collider(g, t.center_m));
                world
                    .colliders
                    .insert_with_parent(col, body, &mut world.bodies);
            }
        }
        body
    }
}

/// Joins every two whole flat cells (`flat[i]`) of `columns` that share a whole edge into one
/// column, in the place of the first, until none do. Two cuboids side by side are not one floor to
/// rapier: a wheel rolling across their seam sinks a little into the first and meets the second's
/// vertical face, a jolt of a few m/s^2 at the seat every 8 m (`docs/design.md`, "Ride comfort").
/// Terrains with no two such cells side by side (the training's, the course's, [`Terrain::flat`])
/// keep their columns as they are, in the same order.
fn merge_flat_runs(columns: &mut Vec<Column>, flat: &mut Vec<bool>) {
    const EPS_M: f32 = 1e-4;
    let near = |a: f32, b: f32| (a - b).abs() < EPS_M;
    'restart: loop {
        for i in 0..columns.len() {
            for j in i + 1..columns.len() {
                if !(flat[i] && flat[j]) {
                    continue;
                }
                let (a, b) = (columns[i], columns[j]);
                let same_rows = near(a.min_m[1], b.min_m[1]) && near(a.max_m[1], b.max_m[1]);
                let same_cols = near(a.min_m[0], b.min_m[0]) && near(a.max_m[0], b.max_m[0]);
                let along_x =
                    same_rows && (near(a.max_m[0], b.min_m[0]) || near(b.max_m[0], a.min_m[0]));
                let along_y =
                    same_cols && (near(a.max_m[1], b.min_m[1]) || near(b.max_m[1], a.min_m[1]));
                if along_x || along_y {
                    columns[i] = Column {
                        min_m: [a.min_m[0].min(b.min_m[0]), a.min_m[1].min(b.min_m[1])],
                        max_m: [a.max_m[0].max(b.max_m[0]), a.max_m[1].max(b.max_m[1])],
                        top_m: a.top_m,
                    };
                    columns.remove(j);
                    flat.remove(j);
                    continue 'restart;
                }
            }
        }
        break;
    }
}

/// A parry height field for `grid` (tile-local coordinates) placed at `center_m`: parry's field is
/// y-up with rows along z, so it is rotated +90 degrees about x (local z becomes world -y) and rows are
/// filled from the grid's highest y down.
fn heightfield_collider(grid: &HeightGrid, center_m: [f32; 2]) -> ColliderBuilder {
    let (nrows, ncols) = (grid.ny, grid.nx);
    let mut data = vec![0.0; nrows * ncols];
    for i in 0..nrows {
        for j in 0..ncols {
            // Column-major: flat index i + j * nrows; parry row i is grid row ny - 1 - i.
            data[i + j * nrows] = grid.heights_m[(grid.ny - 1 - i) * grid.nx + j];
        }
    }
    let [ex, ey] = grid.extent_m();
    let center = [
        center_m[0] + grid.origin_m[0] + ex / 2.0,
        center_m[1] + grid.origin_m[1] + ey / 2.0,
    ];
    ColliderBuilder::heightfield(Array2::new(nrows, ncols, data), Vector::new(ex, 1.0, ey))
        .position(Pose::from_parts(
            Vector::new(center[0], center[1], 0.0),
            Rotation::from_rotation_x(core::f32::consts::FRAC_PI_2),
        ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::{COURSE_SET, ROUGH_SET, SubTerrain, course_terrain};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn flat_row(tiles: usize) -> Terrain {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        Terrain {
            tiles: (0..tiles)
                .map(|i| {
                    let c = [TILE_SIZE_M * i as f32, 0.0];
                    Tile::generate(SubTerrain::Flat, 0.0, c, &ROUGH_SET, &mut rng)
                })
                .collect(),
        }
    }

    #[test]
    fn flat_tiles_side_by_side_are_one_column() {
        let columns = flat_row(5).columns();
        // The four strips of the surround, and the five tiles as one floor.
        assert_eq!(columns.len(), 5);
        let floor = columns[4];
        assert_eq!(floor.min_m, [-4.0, -4.0]);
        assert_eq!(floor.max_m, [36.0, 4.0]);
    }

    #[test]
    fn terrains_without_neighbouring_flat_cells_keep_their_columns() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (course, _, _) = course_terrain(4, &mut rng);
        let pieces: usize = course.tiles.iter().map(|t| t.local_columns().len()).sum();
        assert_eq!(course.columns().len(), 4 + pieces);
        assert_eq!(Terrain::flat().columns().len(), 5);
        let one = Terrain::single(Tile::generate(
            SubTerrain::Boxes,
            0.5,
            [0.0, 0.0],
            &COURSE_SET,
            &mut rng,
        ));
        assert_eq!(one.columns().len(), 4 + one.tiles[0].local_columns().len());
    }
}
