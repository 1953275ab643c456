//! Velocity commands during training (REFERENCE 5.3): uniform ranges, heading mode, resampled every
//! 10 s, 2 % standing environments.

use rand::{Rng, RngExt};

/// Command sampling ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandConfig {
    /// Forward velocity range, m/s (two-modes envs: 0..1).
    pub vx_m_s: [f32; 2],
    /// Lateral velocity range, m/s (-1..1).
    pub vy_m_s: [f32; 2],
    /// Yaw-rate clip in heading mode, rad/s (1.0).
    pub yaw_rate_rad_s: f32,
    /// Heading controller gain (0.5, Isaac Lab's `heading_control_stiffness`).
    pub heading_gain: f32,
    /// Resampling period, s (10).
    pub resample_s: f64,
    /// Probability that a sample is "stand still" (0.02).
    pub standing_probability: f32,
}

impl CommandConfig {
    /// The two-modes environments' commands (REFERENCE 5.3).
    pub const REFERENCE: CommandConfig = CommandConfig {
        vx_m_s: [0.0, 1.0],
        vy_m_s: [-1.0, 1.0],
        yaw_rate_rad_s: 1.0,
        heading_gain: 0.5,
        resample_s: 10.0,
        standing_probability: 0.02,
    };
}

/// Which headings a tile's commands may ask for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HeadingRange {
    /// Any heading, with the configured lateral range (REFERENCE 5.3).
    Any,
    /// Along a straight flight (the tile's x axis, either way), within `spread_rad`, with the lateral
    /// command within `+-vy_max_m_s`: a person drives a wheelchair straight up or down a flight
    /// (`docs/design.md`, "Staircase").
    AlongX {
        /// Largest heading away from +x or -x, rad.
        spread_rad: f32,
        /// Largest lateral command, m/s.
        vy_max_m_s: f32,
    },
}

impl HeadingRange {
    /// The staircase tiles' range: within 0.2 rad of the flight, at most 0.1 m/s sideways.
    pub const STAIRCASE: HeadingRange = HeadingRange::AlongX {
        spread_rad: 0.2,
        vy_max_m_s: 0.1,
    };

    /// Maps a heading drawn uniformly in `[-pi, pi)` onto this range, still uniformly: for
    /// [`Self::AlongX`], the sign picks +x or -x and the magnitude the offset within the spread.
    pub fn heading_rad(self, uniform_rad: f32) -> f32 {
        use core::f32::consts::PI;
        match self {
            Self::Any => uniform_rad,
            Self::AlongX { spread_rad, .. } => {
                let axis = if uniform_rad < 0.0 { PI } else { 0.0 };
                axis + spread_rad * (2.0 * uniform_rad.abs() / PI - 1.0)
            }
        }
    }

    /// Scales a lateral command drawn from `range_m_s` into this range.
    fn vy_m_s(self, vy_m_s: f32, range_m_s: [f32; 2]) -> f32 {
        match self {
            Self::Any => vy_m_s,
            Self::AlongX { vy_max_m_s, .. } => {
                let half = 0.5 * (range_m_s[1] - range_m_s[0]).abs();
                if half > 0.0 {
                    vy_max_m_s * (vy_m_s - 0.5 * (range_m_s[0] + range_m_s[1])) / half
                } else {
                    vy_m_s.clamp(-vy_max_m_s, vy_max_m_s)
                }
            }
        }
    }
}

/// One environment's current command.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CommandState {
    /// (vx m/s, vy m/s) in the body frame.
    pub lin_m_s: [f32; 2],
    /// Target heading, rad (world).
    pub heading_rad: f32,
    /// Standing still.
    pub standing: bool,
    next_resample_s: f64,
}

fn wrap(a: f32) -> f32 {
    (a + core::f32::consts::PI).rem_euclid(2.0 * core::f32::consts::PI) - core::f32::consts::PI
}

impl CommandState {
    /// A fresh sample at time `t_s`, its heading and lateral command within `headings` (the draws are
    /// the same for every range, so a range changes no other environment's random sequence).
    pub fn sample(
        cfg: &CommandConfig,
        t_s: f64,
        headings: HeadingRange,
        rng: &mut impl Rng,
    ) -> Self {
        let range = |r: [f32; 2], rng: &mut dyn FnMut(f32, f32) -> f32| {
            if r[0] < r[1] { rng(r[0], r[1]) } else { r[0] }
        };
        let mut u = |lo: f32, hi: f32| rng.random_range(lo..hi);
        let vx = range(cfg.vx_m_s, &mut u);
        let vy = headings.vy_m_s(range(cfg.vy_m_s, &mut u), cfg.vy_m_s);
        let heading = headings.heading_rad(u(-core::f32::consts::PI, core::f32::consts::PI));
        let standing = u(0.0, 1.0) < cfg.standing_probability;
        Self {
            lin_m_s: if standing { [0.0; 2] } else { [vx, vy] },
            heading_rad: heading,
            standing,
            next_resample_s: t_s + cfg.resample_s,
        }
    }

    /// Resamples (within `headings`) if due; returns (vx, vy, yaw rate) for a robot at `yaw_rad`.
    pub fn update(
        &mut self,
        cfg: &CommandConfig,
        headings: HeadingRange,
        t_s: f64,
        yaw_rad: f32,
        rng: &mut impl Rng,
    ) -> [f32; 3] {
        if t_s >= self.next_resample_s {
            *self = Self::sample(cfg, t_s, headings, rng);
        }
        let wz = if self.standing {
            0.0
        } else {
            (cfg.heading_gain * wrap(self.heading_rad - yaw_rad))
                .clamp(-cfg.yaw_rate_rad_s, cfg.yaw_rate_rad_s)
        };
        [self.lin_m_s[0], self.lin_m_s[1], wz]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f32::consts::PI;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn a_staircase_asks_for_headings_along_its_flight_both_ways_and_little_sideways() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut up, mut down) = (0, 0);
        let cfg = CommandConfig::REFERENCE;
        for _ in 0..1000 {
            let c = CommandState::sample(&cfg, 0.0, HeadingRange::STAIRCASE, &mut rng);
            if wrap(c.heading_rad).abs() <= 0.2 + 1e-5 {
                up += 1;
            } else {
                let off = wrap(c.heading_rad - PI).abs();
                assert!(off <= 0.2 + 1e-5, "heading {} rad", c.heading_rad);
                down += 1;
            }
            assert!(c.lin_m_s[1].abs() <= 0.1 + 1e-6, "vy {}", c.lin_m_s[1]);
            assert!((0.0..=1.0).contains(&c.lin_m_s[0]));
        }
        assert!(up > 400 && down > 400, "{up} toward +x, {down} toward -x");
    }

    #[test]
    fn a_range_changes_no_other_draw() {
        let cfg = CommandConfig::REFERENCE;
        let mut any = ChaCha8Rng::seed_from_u64(11);
        let mut stairs = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..100 {
            let a = CommandState::sample(&cfg, 0.0, HeadingRange::Any, &mut any);
            let s = CommandState::sample(&cfg, 0.0, HeadingRange::STAIRCASE, &mut stairs);
            assert_eq!(a.lin_m_s[0].to_bits(), s.lin_m_s[0].to_bits());
            assert_eq!(a.standing, s.standing);
            assert_eq!(
                HeadingRange::STAIRCASE.heading_rad(a.heading_rad),
                s.heading_rad
            );
        }
        assert_eq!(any.random::<u64>(), stairs.random::<u64>());
    }
}
