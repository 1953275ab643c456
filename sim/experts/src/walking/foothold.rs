//! Footholds off edges: a planned foothold that lands on a step's or a box's edge moves to the nearest
//! flat spot around it, as the foothold searches of free_gait and quad-sdk do over a height map (here the
//! terrain's exact height, which the expert may read).

use sim_core::terrain::Terrain;

/// How far a foothold may move to find flat ground, m (a third of a 0.45 m box cell).
pub const SEARCH_RADIUS_M: f32 = 0.12;

/// Spacing of the candidate footholds around the planned one, m.
const SEARCH_STEP_M: f32 = 0.03;

/// A foothold whose terrain relief ([`relief_m`]) exceeds this is on an edge and moves, m (the
/// course's lowest boxes and steps are 0.01 m; random rough's noise reaches 0.04 m).
const EDGE_RELIEF_M: f32 = 0.03;

/// A candidate whose relief is at most this is flat enough to step on, m.
const FLAT_RELIEF_M: f32 = 0.015;

/// Radius around a foothold whose relief counts, m: the foot ball's (0.03-0.04 m) plus a margin for
/// where it lands.
const RELIEF_RADIUS_M: f32 = 0.06;

/// The largest height difference between `(x, y)` and the terrain within `RELIEF_RADIUS_M` of it
/// (eight points on that circle and four at half its radius), m.
pub fn relief_m(terrain: &Terrain, x: f32, y: f32) -> f32 {
    relief_within_m(terrain, x, y, RELIEF_RADIUS_M)
}

/// [`relief_m`] within `radius_m`.
fn relief_within_m(terrain: &Terrain, x: f32, y: f32, radius_m: f32) -> f32 {
    let h = terrain.height_at(x, y);
    let ring = |r: f32, k: usize, n: usize| {
        let a = core::f32::consts::TAU * k as f32 / n as f32;
        (x + r * a.cos(), y + r * a.sin())
    };
    (0..8)
        .map(|k| ring(radius_m, k, 8))
        .chain((0..4).map(|k| ring(0.5 * radius_m, k, 4)))
        .map(|(px, py)| (terrain.height_at(px, py) - h).abs())
        .fold(0.0, f32::max)
}

/// How a foothold on an edge looks for flat ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeSearch {
    /// Every edge at least this far from the foothold (the radius whose relief counts), m.
    pub margin_m: f32,
    /// How far the foothold may move, m.
    pub search_m: f32,
    /// The walking direction, a unit vector (zero: every direction alike): the part of a move back
    /// against it counts [`BACKWARD_COST`] times over, added in quadrature (a move straight back
    /// counts as 3.2 times its length), so that a foothold short of a riser moves up onto the next
    /// tread rather than back from it.
    pub toward: [f32; 2],
}

impl EdgeSearch {
    /// The trot's: edges beyond `RELIEF_RADIUS_M`, within [`SEARCH_RADIUS_M`], every direction
    /// alike.
    pub const TROT: EdgeSearch = EdgeSearch {
        margin_m: RELIEF_RADIUS_M,
        search_m: SEARCH_RADIUS_M,
        toward: [0.0, 0.0],
    };
}

/// The weight of a foothold's move back against the walking direction ([`EdgeSearch::toward`]).
pub const BACKWARD_COST: f32 = 3.0;

/// The foothold for a planned `(x, y)` with [`EdgeSearch::TROT`] ([`off_edges_with`]).
pub fn off_edges(terrain: &Terrain, x: f32, y: f32) -> (f32, f32) {
    off_edges_with(terrain, x, y, EdgeSearch::TROT)
}

/// The foothold for a planned `(x, y)`: itself unless it is on an edge; then the cheapest spot
/// within `search.search_m` that is flat (the squared distance, a move back against
/// `search.toward` weighted), or, with none (ground rough everywhere, such as random rough's noise,
/// where a move would only jump between bumps), itself. Candidates lie on a fixed grid visited in a
/// fixed order, and ties go to the first, so the result is deterministic.
pub fn off_edges_with(terrain: &Terrain, x: f32, y: f32, search: EdgeSearch) -> (f32, f32) {
    let EdgeSearch {
        margin_m,
        search_m,
        toward,
    } = search;
    let relief_m = |x: f32, y: f32| relief_within_m(terrain, x, y, margin_m);
    if relief_m(x, y) <= EDGE_RELIEF_M {
        return (x, y);
    }
    let n = (search_m / SEARCH_STEP_M).round() as i32;
    // (cost, x, y) of the cheapest flat candidate.
    let mut best_flat: Option<(f32, f32, f32)> = None;
    for i in -n..=n {
        for j in -n..=n {
            let (dx, dy) = (i as f32 * SEARCH_STEP_M, j as f32 * SEARCH_STEP_M);
            let d2 = dx * dx + dy * dy;
            if d2 > search_m * search_m + 1e-6 {
                continue;
            }
            let back = (dx * toward[0] + dy * toward[1]).min(0.0) * BACKWARD_COST;
            let cost = d2 + back * back;
            let (cx, cy) = (x + dx, y + dy);
            if relief_m(cx, cy) <= FLAT_RELIEF_M && best_flat.is_none_or(|(b, _, _)| cost < b) {
                best_flat = Some((cost, cx, cy));
            }
        }
    }
    best_flat.map_or((x, y), |(_, bx, by)| (bx, by))
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_core::terrain::{Staircase, SubTerrain, Tile, TileGeometry};

    /// A 0.18 m / 0.28 m staircase on its own tile; its first riser at `x = -2.71 m`.
    fn staircase() -> (Terrain, f32) {
        let stairs = Staircase {
            riser_m: 0.18,
            tread_m: 0.28,
            risers: 8,
        };
        let tile = Tile {
            kind: SubTerrain::Staircase,
            difficulty: 0.6,
            center_m: [0.0, 0.0],
            geometry: TileGeometry::Staircase(stairs),
        };
        (Terrain::single(tile), -stairs.flight_foot_m())
    }

    #[test]
    fn a_foothold_short_of_a_riser_moves_up_onto_the_tread_when_walking_toward_it() {
        let (terrain, riser_x) = staircase();
        // 0.01 m short of the first riser, on the ground in front of it: the nearest flat spot is
        // 0.05 m back, the nearest on the tread 0.08 m ahead.
        let (x, y) = (riser_x - 0.01, 0.0);
        let nearest = off_edges(&terrain, x, y);
        let toward = |d: [f32; 2]| EdgeSearch {
            toward: d,
            ..EdgeSearch::TROT
        };
        let forward = off_edges_with(&terrain, x, y, toward([1.0, 0.0]));
        assert!(
            nearest.0 < riser_x,
            "nearest flat spot: back from it, {nearest:?}"
        );
        assert!(
            forward.0 > riser_x,
            "walking up: onto the first tread, {forward:?}"
        );
        assert!(relief_m(&terrain, forward.0, forward.1) <= FLAT_RELIEF_M);
        assert!((terrain.height_at(forward.0, forward.1) - 0.18).abs() < 1e-4);
        // Walking away from the riser, the same foothold moves back, as the nearest one does.
        let backward = off_edges_with(&terrain, x, y, toward([-1.0, 0.0]));
        assert!(backward.0 < riser_x, "{backward:?}");
        // A foothold on flat ground stays where it is, whichever the direction.
        let flat = (riser_x - 0.5, 0.3);
        assert_eq!(
            off_edges_with(&terrain, flat.0, flat.1, toward([1.0, 0.0])),
            flat
        );
    }
}
