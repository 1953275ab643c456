//! The velocity command's ramp: the command a policy acts on moves towards the operator's at most
//! [`LINEAR_ACCEL_LIMIT_M_S2`] and [`YAW_ACCEL_LIMIT_RAD_S2`] a second, so a stop request or a
//! step in the command becomes a deceleration the passenger and the gait can follow
//! (`docs/design.md`, "Command ramp"). Powered wheelchairs limit their acceleration and deceleration in
//! the same way; PX4 shapes its velocity setpoints for the same reason.
//!
//! Only [`crate::Controller`] ramps; a trainer's environments feed the command straight to the
//! [`crate::Pipeline`], so the policies learn the raw command's steps and act here on gentler ones.

use crate::time::CONTROL_PERIOD;

/// Largest change of the forward and lateral velocity command per second, m/s^2: a stop from
/// 1 m/s takes a second and about half a metre.
pub const LINEAR_ACCEL_LIMIT_M_S2: f32 = 1.0;

/// Largest change of the yaw-rate command per second, rad/s^2.
pub const YAW_ACCEL_LIMIT_RAD_S2: f32 = 2.0;

/// The command being ramped: where it has got to.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CommandRamp {
    velocity: [f32; 3],
}

impl CommandRamp {
    /// A ramp at rest.
    pub const fn new() -> Self {
        Self { velocity: [0.0; 3] }
    }

    /// One control tick towards `target` (`vx m/s, vy m/s, yaw rate rad/s`, finite): the command
    /// to act on now.
    pub fn step(&mut self, target: [f32; 3]) -> [f32; 3] {
        let dt_s = CONTROL_PERIOD.total_micros() as f32 / 1.0e6;
        let limits = [
            LINEAR_ACCEL_LIMIT_M_S2 * dt_s,
            LINEAR_ACCEL_LIMIT_M_S2 * dt_s,
            YAW_ACCEL_LIMIT_RAD_S2 * dt_s,
        ];
        for ((v, t), max_step) in self.velocity.iter_mut().zip(target).zip(limits) {
            if (t - *v).abs() <= max_step {
                *v = t;
            } else if t > *v {
                *v += max_step;
            } else {
                *v -= max_step;
            }
        }
        self.velocity
    }

    /// The command reached so far.
    pub fn velocity(&self) -> [f32; 3] {
        self.velocity
    }

    /// Back to rest (the robot stands: after a transformation, a stop or a reset).
    pub fn reset(&mut self) {
        self.velocity = [0.0; 3];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stop_from_one_metre_a_second_takes_fifty_ticks() {
        let mut ramp = CommandRamp {
            velocity: [1.0, 0.0, 0.5],
        };
        let mut ticks = 0;
        while ramp.step([0.0; 3]) != [0.0; 3] {
            ticks += 1;
            assert!(ticks < 100);
        }
        assert!((49..=50).contains(&ticks), "{ticks}");
    }

    #[test]
    fn each_tick_moves_at_most_the_limit_and_reaches_the_target() {
        let mut ramp = CommandRamp::new();
        let mut last = ramp.velocity();
        for _ in 0..200 {
            let v = ramp.step([0.7, -0.3, -1.0]);
            assert!((v[0] - last[0]).abs() <= 0.02 + 1e-6);
            assert!((v[2] - last[2]).abs() <= 0.04 + 1e-6);
            last = v;
        }
        assert_eq!(last, [0.7, -0.3, -1.0]);
    }
}
