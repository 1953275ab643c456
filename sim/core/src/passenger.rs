//! Passenger randomisation and disturbances (REFERENCE 6).

use rand::{Rng, RngExt};
use rapier3d::math::{Rotation, Vector};

use crate::robot::MassRandomisation;
use crate::world::Disturbance;

/// Ranges of the passenger model (REFERENCE 6, paper section 5.2).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PassengerConfig {
    /// Passenger mass range, kg (REFERENCE A: 50 + U(-20, +10), i.e. 30-60).
    pub mass_kg: [f32; 2],
    /// Mass added to the base, kg (REFERENCE 6: U(-1, +3)).
    pub base_added_kg: [f32; 2],
    /// Per-axis force half-range on the passenger, N (REFERENCE 6: U(+-10)).
    pub force_n: f32,
    /// Per-axis torque half-range, N m (REFERENCE 6: U(+-10)).
    pub torque_nm: f32,
    /// Interval between redraws, s (REFERENCE 6: U(1.0, 1.5)).
    pub interval_s: [f32; 2],
}

impl PassengerConfig {
    /// The reference's randomisation.
    pub const REFERENCE: PassengerConfig = PassengerConfig {
        mass_kg: [30.0, 60.0],
        base_added_kg: [-1.0, 3.0],
        force_n: 10.0,
        torque_nm: 10.0,
        interval_s: [1.0, 1.5],
    };
    /// The nominal passenger (50 kg), no base mass change, no disturbance.
    pub const NOMINAL: PassengerConfig = PassengerConfig {
        mass_kg: [50.0, 50.0],
        base_added_kg: [0.0, 0.0],
        force_n: 0.0,
        torque_nm: 0.0,
        interval_s: [1.0, 1.5],
    };

    /// Draws the episode's masses.
    pub fn draw_masses(&self, rng: &mut impl Rng) -> MassRandomisation {
        let pick = |r: [f32; 2], rng: &mut dyn FnMut(f32, f32) -> f32| {
            if r[0] < r[1] { rng(r[0], r[1]) } else { r[0] }
        };
        let mut draw = |lo: f32, hi: f32| rng.random_range(lo..hi);
        MassRandomisation {
            passenger_kg: pick(self.mass_kg, &mut draw),
            base_added_kg: pick(self.base_added_kg, &mut draw),
        }
    }
}

/// The passenger's force and torque, body frame, held and redrawn every `interval_s`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PassengerDisturbance {
    config: PassengerConfig,
    next_redraw_s: f64,
    force_body_n: Vector,
    torque_body_nm: Vector,
}

impl PassengerDisturbance {
    /// No disturbance until the first redraw at `t = 0`.
    pub fn new(config: PassengerConfig) -> Self {
        Self {
            config,
            next_redraw_s: 0.0,
            force_body_n: Vector::ZERO,
            torque_body_nm: Vector::ZERO,
        }
    }

    /// Redraws if due at `time_s`; returns the disturbance in the world frame for a base with
    /// `rotation` (Isaac Lab applies it in the body frame, REFERENCE 6).
    pub fn update(&mut self, time_s: f64, rotation: Rotation, rng: &mut impl Rng) -> Disturbance {
        if time_s >= self.next_redraw_s {
            let c = self.config;
            let mut axis = |h: f32| {
                if h > 0.0 {
                    rng.random_range(-h..=h)
                } else {
                    0.0
                }
            };
            self.force_body_n = Vector::new(axis(c.force_n), axis(c.force_n), axis(c.force_n));
            self.torque_body_nm =
                Vector::new(axis(c.torque_nm), axis(c.torque_nm), axis(c.torque_nm));
            let [lo, hi] = c.interval_s;
            self.next_redraw_s = time_s
                + f64::from(if lo < hi {
                    rng.random_range(lo..hi)
                } else {
                    lo
                });
        }
        Disturbance {
            force_n: rotation * self.force_body_n,
            torque_nm: rotation * self.torque_body_nm,
        }
    }
}
