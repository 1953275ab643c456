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
    /// A fresh sample at time `t_s`.
    pub fn sample(cfg: &CommandConfig, t_s: f64, rng: &mut impl Rng) -> Self {
        let range = |r: [f32; 2], rng: &mut dyn FnMut(f32, f32) -> f32| {
            if r[0] < r[1] { rng(r[0], r[1]) } else { r[0] }
        };
        let mut u = |lo: f32, hi: f32| rng.random_range(lo..hi);
        let lin = [range(cfg.vx_m_s, &mut u), range(cfg.vy_m_s, &mut u)];
        let heading = u(-core::f32::consts::PI, core::f32::consts::PI);
        let standing = u(0.0, 1.0) < cfg.standing_probability;
        Self {
            lin_m_s: if standing { [0.0; 2] } else { lin },
            heading_rad: heading,
            standing,
            next_resample_s: t_s + cfg.resample_s,
        }
    }

    /// Resamples if due; returns (vx, vy, yaw rate) for a robot at `yaw_rad`.
    pub fn update(
        &mut self,
        cfg: &CommandConfig,
        t_s: f64,
        yaw_rad: f32,
        rng: &mut impl Rng,
    ) -> [f32; 3] {
        if t_s >= self.next_resample_s {
            *self = Self::sample(cfg, t_s, rng);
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
