//! Random road profiles as ISO 8608 classifies them (`docs/design.md`, "Ride comfort"): the
//! displacement power spectral density `G_d(n) = G_d(n0) (n / n0)^-2` of a class, made into a profile
//! by a sum of cosines with random phases, two independent tracks side by side, sampled onto
//! height-field tiles along x.

use rand::{Rng, RngExt};

use super::grid::HeightGrid;
use super::tile::{SubTerrain, TILE_SIZE_M, Tile, TileGeometry};
use super::world::Terrain;

/// ISO 8608's reference spatial frequency `n0`, cycles/m.
pub const REFERENCE_SPATIAL_FREQUENCY_CYCLES_M: f64 = 0.1;

/// The spatial band the standard's classes are commonly quoted over, cycles/m (wavelengths of 91 m
/// to 0.35 m): the profiles' r.m.s. heights are checked on it.
pub const ISO_BAND_CYCLES_M: [f64; 2] = [0.011, 2.83];

/// The band a generated profile spans, cycles/m: the ISO band extended to 10 cycles/m (0.1 m
/// wavelengths), since at 0.5-1.5 m/s the seat's most felt vertical frequencies (4-8 Hz) come from
/// wavelengths of 0.06-0.4 m. The extension follows the same `n^-2` law: an assumption, as the
/// standard's fit stops at the ISO band.
pub const PROFILE_BAND_CYCLES_M: [f64; 2] = [0.011, 10.0];

/// Cosines per track: enough that the spectrum's log-spaced bins are 0.7 % wide.
pub const PROFILE_WAVES: usize = 1000;

/// Half the distance between a road's two tracks, m: a wheelchair's wheels run about 0.6 m apart.
/// Between the tracks the height is interpolated linearly, outside them it is the nearer track's.
pub const ROAD_HALF_TRACK_M: f32 = 0.3;

/// Vertex spacing of a road tile's height field, m. A wheel rolling over a height field's flat
/// triangles is kicked at every vertex where the slope changes: at 0.04 m and 1 m/s those kicks, at
/// 25 Hz, were most of the seat's weighted vertical acceleration (0.67 of 0.77 m/s^2 on class A).
/// At 0.01 m they come at 50-150 Hz for 0.5-1.5 m/s, where `W_k` is small, and are a quarter the size.
pub const ROAD_RESOLUTION_M: f32 = 0.01;

/// Half the width of a road tile's height field, m: the band the wheels run in (the lane-keeping
/// of the comfort rides holds the robot within a few centimetres of `y = 0`); flat ground at 0 lies
/// beside it, a few millimetres off the road's edge heights.
pub const ROAD_BAND_HALF_M: f32 = 1.0;

/// An ISO 8608 road class, A (smoothest) to D.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RoadClass {
    /// Class A: `G_d(n0)` of 16 x 10^-6 m^3 (the class's geometric mean).
    A,
    /// Class B: 64 x 10^-6 m^3.
    B,
    /// Class C: 256 x 10^-6 m^3.
    C,
    /// Class D: 1024 x 10^-6 m^3.
    D,
}

impl RoadClass {
    /// Every class with its command-line name.
    pub const NAMED: [(RoadClass, &'static str); 4] = [
        (RoadClass::A, "A"),
        (RoadClass::B, "B"),
        (RoadClass::C, "C"),
        (RoadClass::D, "D"),
    ];

    /// The class's geometric-mean displacement PSD at `n0`, `G_d(n0)`, m^3 (ISO 8608's table: 16 x
    /// 10^-6 m^3 for A, four times more per class).
    pub fn psd_at_reference_m3(self) -> f64 {
        let k = match self {
            Self::A => 0,
            Self::B => 1,
            Self::C => 2,
            Self::D => 3,
        };
        16e-6 * 4f64.powi(k)
    }

    /// The class a tile of difficulty `d` in [0, 1] gets: A below 0.25, then B, C and D.
    pub fn of_difficulty(d: f32) -> Self {
        match (d.clamp(0.0, 1.0) * 4.0) as u32 {
            0 => Self::A,
            1 => Self::B,
            2 => Self::C,
            _ => Self::D,
        }
    }

    /// Its name (`A`).
    pub fn name(self) -> &'static str {
        Self::NAMED
            .iter()
            .find(|(c, _)| *c == self)
            .map_or("?", |(_, n)| n)
    }
}

impl core::str::FromStr for RoadClass {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Self::NAMED
            .iter()
            .find(|(_, n)| n.eq_ignore_ascii_case(s))
            .map(|(c, _)| *c)
            .ok_or_else(|| format!("unknown road class '{s}' (one of: A, B, C, D)"))
    }
}

/// One cosine of a profile.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Wave {
    cycles_per_m: f64,
    amplitude_m: f64,
    phase_rad: f64,
}

/// One track's height along its length, `z(x) = sum a_i cos(2 pi n_i x + phi_i)`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoadProfile {
    waves: Vec<Wave>,
}

impl RoadProfile {
    /// A profile of `class` over `band_cycles_m` from `waves` log-spaced bins: in each, one cosine
    /// at a frequency drawn uniformly within the bin (so that the profile does not repeat), of
    /// amplitude `sqrt(2 G_d(n) dn)` (its mean square is the PSD's integral over the bin), with a
    /// uniform random phase.
    pub fn iso8608(
        class: RoadClass,
        band_cycles_m: [f64; 2],
        waves: usize,
        rng: &mut impl Rng,
    ) -> Self {
        let [lo, hi] = band_cycles_m;
        let ratio = (hi / lo).powf(1.0 / waves.max(1) as f64);
        let n0 = REFERENCE_SPATIAL_FREQUENCY_CYCLES_M;
        let g0 = class.psd_at_reference_m3();
        let waves = (0..waves)
            .map(|i| {
                let start = lo * ratio.powi(i as i32);
                let width = start * (ratio - 1.0);
                let n = start + width * rng.random::<f64>();
                let psd = g0 * (n / n0).powi(-2);
                Wave {
                    cycles_per_m: n,
                    amplitude_m: (2.0 * psd * width).sqrt(),
                    phase_rad: std::f64::consts::TAU * rng.random::<f64>(),
                }
            })
            .collect();
        Self { waves }
    }

    /// Height at `x_m`, m.
    pub fn height_m(&self, x_m: f64) -> f64 {
        self.waves
            .iter()
            .map(|w| {
                w.amplitude_m * (std::f64::consts::TAU * w.cycles_per_m * x_m + w.phase_rad).cos()
            })
            .sum()
    }

    /// The r.m.s. height of the cosines within `band_cycles_m`, m: `sqrt(sum a_i^2 / 2)`.
    pub fn rms_m(&self, band_cycles_m: [f64; 2]) -> f64 {
        let [lo, hi] = band_cycles_m;
        self.waves
            .iter()
            .filter(|w| (lo..=hi).contains(&w.cycles_per_m))
            .map(|w| w.amplitude_m * w.amplitude_m / 2.0)
            .sum::<f64>()
            .sqrt()
    }
}

/// The r.m.s. height a class's PSD integrates to over `band_cycles_m`, m:
/// `sqrt(G_d(n0) n0^2 (1/n1 - 1/n2))`.
pub fn iso8608_rms_m(class: RoadClass, band_cycles_m: [f64; 2]) -> f64 {
    let n0 = REFERENCE_SPATIAL_FREQUENCY_CYCLES_M;
    let [n1, n2] = band_cycles_m;
    (class.psd_at_reference_m3() * n0 * n0 * (1.0 / n1 - 1.0 / n2)).sqrt()
}

/// A road of two independent tracks at `y = +-ROAD_HALF_TRACK_M`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Road {
    /// The class both tracks were drawn from.
    pub class: RoadClass,
    /// The track at `+ROAD_HALF_TRACK_M` (left of a robot driving +x).
    pub left: RoadProfile,
    /// The track at `-ROAD_HALF_TRACK_M`.
    pub right: RoadProfile,
}

impl Road {
    /// A road of `class` drawn from `rng` over [`PROFILE_BAND_CYCLES_M`].
    pub fn iso8608(class: RoadClass, rng: &mut impl Rng) -> Self {
        let mut track = || RoadProfile::iso8608(class, PROFILE_BAND_CYCLES_M, PROFILE_WAVES, rng);
        let left = track();
        let right = track();
        Self { class, left, right }
    }

    /// Height at world `(x, y)`, m.
    pub fn height_m(&self, x: f32, y: f32) -> f32 {
        let t = track_weight(y);
        let x = f64::from(x);
        ((1.0 - f64::from(t)) * self.right.height_m(x) + f64::from(t) * self.left.height_m(x))
            as f32
    }

    /// The road as `tiles` road tiles along +x, the first centred at `(first_center_x_m, 0)`: each
    /// tile samples the same road, so the surface runs on across the tiles' edges.
    pub fn terrain(&self, first_center_x_m: f32, tiles: usize) -> Terrain {
        let tiles = (0..tiles)
            .map(|i| {
                let center_m = [first_center_x_m + i as f32 * TILE_SIZE_M, 0.0];
                self.tile(center_m)
            })
            .collect();
        Terrain { tiles }
    }

    /// One road tile centred at `center_m`, sampling the road at world coordinates over its band
    /// (each track once per column of vertices, the rows between them interpolated as
    /// [`Self::height_m`] does).
    pub fn tile(&self, center_m: [f32; 2]) -> Tile {
        let half = TILE_SIZE_M / 2.0;
        let nx = (TILE_SIZE_M / ROAD_RESOLUTION_M).round() as usize + 1;
        let ny = (2.0 * ROAD_BAND_HALF_M / ROAD_RESOLUTION_M).round() as usize + 1;
        let x_of = |i: usize| -half + i as f32 * ROAD_RESOLUTION_M;
        let y_of = |i: usize| -ROAD_BAND_HALF_M + i as f32 * ROAD_RESOLUTION_M;
        let tracks: Vec<(f64, f64)> = (0..nx)
            .map(|ix| {
                let x = f64::from(x_of(ix) + center_m[0]);
                (self.right.height_m(x), self.left.height_m(x))
            })
            .collect();
        let mut heights_m = Vec::with_capacity(nx * ny);
        for iy in 0..ny {
            let t = f64::from(track_weight(y_of(iy) + center_m[1]));
            heights_m.extend(
                tracks
                    .iter()
                    .map(|(right, left)| ((1.0 - t) * right + t * left) as f32),
            );
        }
        Tile {
            kind: SubTerrain::Road,
            difficulty: difficulty_of(self.class),
            center_m,
            geometry: TileGeometry::Road(HeightGrid {
                nx,
                ny,
                resolution_m: ROAD_RESOLUTION_M,
                origin_m: [-half, -ROAD_BAND_HALF_M],
                heights_m,
            }),
        }
    }
}

/// The left track's weight at world `y`: 0 at and beyond the right track, 1 at and beyond the left.
fn track_weight(y: f32) -> f32 {
    ((y / ROAD_HALF_TRACK_M).clamp(-1.0, 1.0) + 1.0) / 2.0
}

/// The middle of the difficulty range that [`RoadClass::of_difficulty`] maps to `class`.
fn difficulty_of(class: RoadClass) -> f32 {
    let k = RoadClass::NAMED
        .iter()
        .position(|(c, _)| *c == class)
        .unwrap_or(0);
    (k as f32 + 0.5) / 4.0
}

/// A road tile of difficulty `d` drawn from `rng` ([`SubTerrain::Road`] in a terrain set).
pub(super) fn road_tile(d: f32, center_m: [f32; 2], rng: &mut impl Rng) -> Tile {
    let mut tile = Road::iso8608(RoadClass::of_difficulty(d), rng).tile(center_m);
    tile.difficulty = d;
    tile
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn each_class_integrates_to_the_standards_rms_height() {
        // ISO 8608's classes over 0.011-2.83 cycles/m: 3.8, 7.6, 15.2, 30.5 mm.
        for (class, mm) in [
            (RoadClass::A, 3.8),
            (RoadClass::B, 7.6),
            (RoadClass::C, 15.2),
            (RoadClass::D, 30.5),
        ] {
            let oracle = iso8608_rms_m(class, ISO_BAND_CYCLES_M);
            assert!((oracle * 1e3 - mm).abs() < 0.06, "{class:?}: {oracle}");
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let p = RoadProfile::iso8608(class, PROFILE_BAND_CYCLES_M, PROFILE_WAVES, &mut rng);
            let rms = p.rms_m(ISO_BAND_CYCLES_M);
            assert!(
                (rms - oracle).abs() < 0.02 * oracle,
                "{class:?}: {rms} {oracle}"
            );
        }
    }

    #[test]
    fn a_sampled_profile_has_the_rms_height_of_its_cosines() {
        // Over 2 km (more than 20 of its longest wavelengths) the sampled heights' r.m.s. is the
        // cosines' within a few per cent.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let p = RoadProfile::iso8608(RoadClass::B, PROFILE_BAND_CYCLES_M, PROFILE_WAVES, &mut rng);
        let n = 50_000;
        let samples: Vec<f64> = (0..n).map(|i| p.height_m(i as f64 * 0.04)).collect();
        let rms = (samples.iter().map(|z| z * z).sum::<f64>() / n as f64).sqrt();
        let expected = p.rms_m(PROFILE_BAND_CYCLES_M);
        assert!((rms - expected).abs() < 0.1 * expected, "{rms} {expected}");
    }

    #[test]
    fn road_tiles_join_without_a_step() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let road = Road::iso8608(RoadClass::B, &mut rng);
        let t = road.terrain(0.0, 2);
        for y in [-0.5f32, 0.0, 0.2, 0.99] {
            let edge = TILE_SIZE_M / 2.0;
            let before = t.height_at(edge - 1e-3, y);
            let after = t.height_at(edge + 1e-3, y);
            assert!((before - after).abs() < 1e-3, "{before} {after}");
            assert!((t.height_at(1.3, y) - road.height_m(1.3, y)).abs() < 2e-3);
        }
    }

    #[test]
    fn difficulty_picks_the_class() {
        assert_eq!(RoadClass::of_difficulty(0.0), RoadClass::A);
        assert_eq!(RoadClass::of_difficulty(0.3), RoadClass::B);
        assert_eq!(RoadClass::of_difficulty(1.0), RoadClass::D);
        for (c, _) in RoadClass::NAMED {
            assert_eq!(RoadClass::of_difficulty(difficulty_of(c)), c);
        }
    }
}
