//! The velocity command's ramp: the command a policy acts on moves towards the operator's with its
//! acceleration and its jerk limited, so a start, a stop request or a step in the command becomes an
//! S-shaped change of speed the passenger and the gait can follow (`docs/design.md`, "Command
//! ramp"). Powered wheelchairs limit their acceleration for the rider in the same way; PX4 shapes its
//! velocity setpoints with a jerk limit for the same reason.
//!
//! Three sets of limits: [`RIDE_LIMITS`] for the operator's commands while rolling (and the mode
//! manager's hold before a transformation from wheeled), gentle for the rider; [`WALKING_LIMITS`]
//! while walking and [`STOP_LIMITS`] while the fail-safe stops the robot, as firm as before the
//! rider's limits existed.
//!
//! Only [`crate::Controller`] ramps; a trainer's environments feed the command straight to the
//! [`crate::Pipeline`], so the policies learn the raw command's steps and act here on gentler ones.

use crate::time::CONTROL_PERIOD;

/// How fast the ramped command may change, per axis (forward and lateral velocity, yaw rate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RampLimits {
    /// Largest rate of change of the forward and lateral velocity, m/s^2.
    pub linear_accel_m_s2: f32,
    /// Largest rate of change of that rate, m/s^3 (`INFINITY`: no jerk limit).
    pub linear_jerk_m_s3: f32,
    /// Largest rate of change of the yaw rate, rad/s^2.
    pub yaw_accel_rad_s2: f32,
    /// Largest rate of change of that rate, rad/s^3 (`INFINITY`: no jerk limit).
    pub yaw_jerk_rad_s3: f32,
}

/// The rolling rider's limits: 0.5 m/s^2 and 1 m/s^3, so a start to 1 m/s or a stop from it takes 2.4 s
/// and 1.2 m. A passenger's discomfort follows the acceleration more than the jerk; ISO 2631-1's
/// weighting passes a one-second pulse of 1 m/s^2 almost whole (`docs/design.md`, "Command ramp").
/// The yaw rate keeps the stop's limits: it closes the operator's heading loop, and a slower yaw
/// ramp let the course's robot drift on its stairs.
pub const RIDE_LIMITS: RampLimits = RampLimits {
    linear_accel_m_s2: 0.5,
    linear_jerk_m_s3: 1.0,
    yaw_accel_rad_s2: 2.0,
    yaw_jerk_rad_s3: f32::INFINITY,
};

/// The walking policy's limits, the same as the stop's: a gentler ramp while walking gave the
/// course fewer goals on its stairs (`docs/design.md`, "Command ramp"), and the trot's own
/// touch-downs, not the command, decide a walking ride's comfort.
pub const WALKING_LIMITS: RampLimits = STOP_LIMITS;

/// The fail-safe stop's limits: 1 m/s^2 without a jerk limit, a stop from 1 m/s in a second and
/// half a metre.
pub const STOP_LIMITS: RampLimits = RampLimits {
    linear_accel_m_s2: 1.0,
    linear_jerk_m_s3: f32::INFINITY,
    yaw_accel_rad_s2: 2.0,
    yaw_jerk_rad_s3: f32::INFINITY,
};

/// The command being ramped: where it has got to, and how fast it is changing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CommandRamp {
    velocity: [f32; 3],
    rate: [f32; 3],
}

/// One axis one tick of `dt_s` towards `target` from `value` changing at `rate`, within
/// `max_rate` and `max_jerk`: the new value and rate. The rate aims at the largest one from which
/// the jerk limit still brings it to zero at the target (`sqrt(2 J |error|)`); a value that
/// reaches or crosses the target stops there.
fn axis_step(
    value: f32,
    rate: f32,
    target: f32,
    max_rate: f32,
    max_jerk: f32,
    dt_s: f32,
) -> (f32, f32) {
    let error = target - value;
    if error == 0.0 {
        return (target, 0.0);
    }
    let braking = if max_jerk.is_finite() {
        libm::sqrtf(2.0 * max_jerk * error.abs())
    } else {
        f32::INFINITY
    };
    let wanted = braking.min(max_rate).copysign(error);
    let jerk_step = max_jerk * dt_s;
    // `max` / `min`, not `clamp`: `clamp` asserts its bounds, a panic path the linker proof finds.
    let new_rate = wanted.max(rate - jerk_step).min(rate + jerk_step);
    let new_value = value + new_rate * dt_s;
    if (target - new_value) * error <= 0.0 {
        (target, 0.0)
    } else {
        (new_value, new_rate)
    }
}

impl CommandRamp {
    /// A ramp at rest.
    pub const fn new() -> Self {
        Self {
            velocity: [0.0; 3],
            rate: [0.0; 3],
        }
    }

    /// One control tick towards `target` (`vx m/s, vy m/s, yaw rate rad/s`, finite) within
    /// `limits`: the command to act on now.
    pub fn step(&mut self, target: [f32; 3], limits: &RampLimits) -> [f32; 3] {
        let dt_s = CONTROL_PERIOD.as_secs_f32();
        let axes = [
            (limits.linear_accel_m_s2, limits.linear_jerk_m_s3),
            (limits.linear_accel_m_s2, limits.linear_jerk_m_s3),
            (limits.yaw_accel_rad_s2, limits.yaw_jerk_rad_s3),
        ];
        for (((v, r), t), (max_rate, max_jerk)) in self
            .velocity
            .iter_mut()
            .zip(&mut self.rate)
            .zip(target)
            .zip(axes)
        {
            (*v, *r) = axis_step(*v, *r, t, max_rate, max_jerk, dt_s);
        }
        self.velocity
    }

    /// The command reached so far.
    pub fn velocity(&self) -> [f32; 3] {
        self.velocity
    }

    /// Back to rest (the robot stands: after a transformation, a stop or a reset).
    pub fn reset(&mut self) {
        *self = Self::new();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ticks_to(ramp: &mut CommandRamp, target: [f32; 3], limits: &RampLimits) -> usize {
        let mut ticks = 0;
        while ramp.step(target, limits) != target {
            ticks += 1;
            assert!(ticks < 1000);
        }
        ticks
    }

    #[test]
    fn a_fail_safe_stop_from_one_metre_a_second_takes_fifty_ticks() {
        let mut ramp = CommandRamp {
            velocity: [1.0, 0.0, 0.5],
            rate: [0.0; 3],
        };
        let ticks = ticks_to(&mut ramp, [0.0; 3], &STOP_LIMITS);
        assert!((49..=50).contains(&ticks), "{ticks}");
    }

    #[test]
    fn a_riders_start_to_one_metre_a_second_takes_two_and_a_half_seconds() {
        let mut ramp = CommandRamp::new();
        let ticks = ticks_to(&mut ramp, [1.0, 0.0, 0.0], &RIDE_LIMITS);
        assert!((118..=126).contains(&ticks), "{ticks}");
    }

    #[test]
    fn the_riders_ramp_keeps_its_acceleration_and_jerk_limits_and_never_overshoots() {
        let dt = CONTROL_PERIOD.as_secs_f32();
        let mut ramp = CommandRamp::new();
        let mut last = ramp.velocity();
        let mut last_rate = [0.0f32; 3];
        for k in 0..600 {
            let target = if k < 300 { [1.0, -0.3, 0.8] } else { [0.0; 3] };
            let v = ramp.step(target, &RIDE_LIMITS);
            for axis in 0..3 {
                let rate = (v[axis] - last[axis]) / dt;
                let (a, j) = if axis == 2 {
                    (2.0, f32::INFINITY)
                } else {
                    (0.5, 1.0)
                };
                assert!(rate.abs() <= a + 1e-4, "tick {k} axis {axis}: {rate}");
                // The last step onto the target may drop the rate to zero at once.
                if v[axis] != target[axis] {
                    let jerk = (rate - last_rate[axis]) / dt;
                    assert!(jerk.abs() <= j + 1e-2, "tick {k} axis {axis}: {jerk}");
                }
                let (lo, hi) = if k < 300 {
                    (0.0f32.min(target[axis]), 0.0f32.max(target[axis]))
                } else {
                    (
                        [1.0f32, -0.3, 0.8][axis].min(0.0),
                        [1.0f32, -0.3, 0.8][axis].max(0.0),
                    )
                };
                assert!(
                    (lo..=hi).contains(&v[axis]),
                    "tick {k} axis {axis}: {}",
                    v[axis]
                );
                last_rate[axis] = rate;
            }
            last = v;
        }
        assert_eq!(last, [0.0; 3]);
    }
}
