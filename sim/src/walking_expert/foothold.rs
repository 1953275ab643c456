//! Footholds off edges: a planned foothold that lands on a step's or a box's edge moves to the nearest
//! flat spot around it, as the foothold searches of free_gait and quad-sdk do over a height map (here the
//! terrain's exact height, which the expert may read).

use crate::terrain::Terrain;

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

/// The largest height difference between `(x, y)` and the terrain within [`RELIEF_RADIUS_M`] of it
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

/// The foothold for a planned `(x, y)`: itself unless it is on an edge; then the nearest spot within
/// [`SEARCH_RADIUS_M`] that is flat, or, with none (ground rough everywhere, such as random rough's
/// noise, where a move would only jump between bumps), itself. Candidates lie on a fixed grid visited
/// in a fixed order, and ties go to the first, so the result is deterministic.
pub fn off_edges(terrain: &Terrain, x: f32, y: f32) -> (f32, f32) {
    off_edges_by(terrain, x, y, RELIEF_RADIUS_M, SEARCH_RADIUS_M)
}

/// [`off_edges`] with every edge at least `margin_m` from the foothold (the radius whose relief
/// counts), searching up to `search_m` away.
pub fn off_edges_by(terrain: &Terrain, x: f32, y: f32, margin_m: f32, search_m: f32) -> (f32, f32) {
    let relief_m = |x: f32, y: f32| relief_within_m(terrain, x, y, margin_m);
    if relief_m(x, y) <= EDGE_RELIEF_M {
        return (x, y);
    }
    let n = (search_m / SEARCH_STEP_M).round() as i32;
    // (distance^2, x, y) of the nearest flat candidate.
    let mut best_flat: Option<(f32, f32, f32)> = None;
    for i in -n..=n {
        for j in -n..=n {
            let (dx, dy) = (i as f32 * SEARCH_STEP_M, j as f32 * SEARCH_STEP_M);
            let d2 = dx * dx + dy * dy;
            if d2 > search_m * search_m + 1e-6 {
                continue;
            }
            let (cx, cy) = (x + dx, y + dy);
            if relief_m(cx, cy) <= FLAT_RELIEF_M && best_flat.is_none_or(|(b, _, _)| d2 < b) {
                best_flat = Some((d2, cx, cy));
            }
        }
    }
    best_flat.map_or((x, y), |(_, bx, by)| (bx, by))
}
