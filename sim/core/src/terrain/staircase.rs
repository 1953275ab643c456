//! A straight staircase as buildings have them (`docs/design.md`, "Staircase"): a flat approach, a
//! flight of equal risers up, a landing, the same flight down, and a flat exit, all along the tile's
//! local x and across its whole width, with real vertical faces.
//!
//! ```text
//!            landing
//!           ________            flight: `risers` risers of `riser_m`, `risers - 1` treads of
//!        __|        |__         `tread_m` between the approach and the landing
//!     __|              |__
//! ___|                    |___  approach / exit: flat ground at 0
//!       -x  <- centre ->  +x
//! ```
//!
//! A negative riser turns it upside down: the landing is a sunken floor with a flight up out of it on
//! each side (the robot that starts on it climbs).

/// Half the landing's length along x, m: a 1.5 m landing holds the whole robot (about 1.0 m from the
/// hind feet to the front feet) with room to stop.
pub const LANDING_HALF_M: f32 = 0.75;

/// Risers per flight: eight, so that the flights fit the 8 m tile with at least 1 m of flat approach
/// at the widest tread (`0.75 + 7 x 0.32 = 2.99 m` from the centre).
pub const RISERS_PER_FLIGHT: usize = 8;

/// The building-grade riser range, m: the training's stairs end at 0.12 m and the course's at 0.15 m;
/// building stairs have 0.15-0.18 m and Isaac Lab's rough terrain trains to 0.23 m
/// (`docs/design.md`, "Staircase").
pub const RISER_RANGE_M: [f32; 2] = [0.10, 0.23];

/// The tread (going) range, m: building treads of 0.25-0.30 m, and Isaac Lab's 0.30 m, with a little
/// more at the shallow end.
pub const TREAD_RANGE_M: [f32; 2] = [0.25, 0.32];

/// One straight staircase, centred on its tile.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Staircase {
    /// Signed riser height, m: positive climbs from the approach to the landing, negative descends
    /// to a sunken landing.
    pub riser_m: f32,
    /// Tread depth (going), m.
    pub tread_m: f32,
    /// Risers per flight (a flight has one tread fewer; the landing is the last step's top).
    pub risers: usize,
}

impl Staircase {
    /// Distance from the tile centre to the landing's edge (the top nosing of each flight), m.
    pub const fn landing_edge_m(&self) -> f32 {
        LANDING_HALF_M
    }

    /// Distance from the tile centre to the foot of each flight (its lowest riser), m.
    pub fn flight_foot_m(&self) -> f32 {
        LANDING_HALF_M + self.treads() as f32 * self.tread_m
    }

    /// Treads per flight (between the lowest riser and the landing).
    pub fn treads(&self) -> usize {
        self.risers.saturating_sub(1)
    }

    /// Height of the landing over the approach, m (negative for a sunken landing).
    pub fn rise_m(&self) -> f32 {
        self.risers as f32 * self.riser_m
    }

    /// Ground height at tile-local `x`, m (the staircase is uniform along y).
    pub fn height_m(&self, x: f32) -> f32 {
        let r = x.abs();
        if r < LANDING_HALF_M {
            return self.rise_m();
        }
        if r >= self.flight_foot_m() {
            return 0.0;
        }
        // Tread k = 0 is the one just below the landing, at `risers - 1` risers.
        let k = (((r - LANDING_HALF_M) / self.tread_m) as usize).min(self.treads() - 1);
        (self.risers - 1 - k) as f32 * self.riser_m
    }

    /// The x intervals of constant height, `(from, to, top)` with `from < to`, covering
    /// `[-half_m, half_m]`: the approach, each tread, the landing, each tread, the exit.
    pub fn strips(&self, half_m: f32) -> Vec<(f32, f32, f32)> {
        let foot = self.flight_foot_m().min(half_m);
        let mut out = vec![(-half_m, -foot, 0.0)];
        for k in (0..self.treads()).rev() {
            let outer = LANDING_HALF_M + (k + 1) as f32 * self.tread_m;
            let inner = LANDING_HALF_M + k as f32 * self.tread_m;
            out.push((-outer, -inner, (self.risers - 1 - k) as f32 * self.riser_m));
        }
        out.push((-LANDING_HALF_M, LANDING_HALF_M, self.rise_m()));
        for k in 0..self.treads() {
            let inner = LANDING_HALF_M + k as f32 * self.tread_m;
            let outer = LANDING_HALF_M + (k + 1) as f32 * self.tread_m;
            out.push((inner, outer, (self.risers - 1 - k) as f32 * self.riser_m));
        }
        out.push((foot, half_m, 0.0));
        out
    }

    /// The x of every nosing (a riser's top edge) on the +x flight, from the landing outward, m: the
    /// landing's edge first, then each tread's outer edge.
    pub fn nosings_m(&self) -> Vec<f32> {
        (0..self.risers)
            .map(|k| LANDING_HALF_M + k as f32 * self.tread_m)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_tile_the_x_axis_and_agree_with_the_height() {
        let s = Staircase {
            riser_m: 0.18,
            tread_m: 0.28,
            risers: RISERS_PER_FLIGHT,
        };
        let strips = s.strips(4.0);
        assert_eq!(strips.len(), 2 * s.treads() + 3);
        assert_eq!(strips[0].0, -4.0);
        assert_eq!(strips.last().unwrap().1, 4.0);
        for w in strips.windows(2) {
            assert!((w[0].1 - w[1].0).abs() < 1e-6, "gap between strips");
        }
        for &(a, b, top) in &strips {
            let mid = 0.5 * (a + b);
            assert!((s.height_m(mid) - top).abs() < 1e-6, "at {mid}");
        }
        assert!((s.height_m(0.0) - 8.0 * 0.18).abs() < 1e-5);
        // Every riser is the same height: 8 risers from the approach to the landing.
        let mut rises = Vec::new();
        for w in strips.windows(2) {
            rises.push(w[1].2 - w[0].2);
        }
        for r in &rises[..RISERS_PER_FLIGHT] {
            assert!((r - 0.18).abs() < 1e-5, "{rises:?}");
        }
    }

    #[test]
    fn the_widest_tread_leaves_a_metre_of_approach_on_the_tile() {
        let s = Staircase {
            riser_m: 0.23,
            tread_m: TREAD_RANGE_M[1],
            risers: RISERS_PER_FLIGHT,
        };
        assert!(4.0 - s.flight_foot_m() >= 1.0 - 1e-6);
        assert_eq!(s.nosings_m().len(), RISERS_PER_FLIGHT);
    }

    #[test]
    fn a_negative_riser_sinks_the_landing() {
        let s = Staircase {
            riser_m: -0.15,
            tread_m: 0.3,
            risers: 4,
        };
        assert!((s.height_m(0.0) + 0.6).abs() < 1e-6);
        assert!((s.height_m(0.8) + 0.45).abs() < 1e-6);
        assert_eq!(s.height_m(3.0), 0.0);
    }
}
