//! Rolling backwards in wheeled mode: the controller's, not the policy's (`docs/design.md`,
//! "Reversing").
//!
//! The policies were trained on forward commands only (0 to 1 m/s, REFERENCE 5.3), and
//! the shipped student asked for -0.2 m/s rolls back and forth at up to 0.4 m/s, or runs away
//! backwards at 0.8 m/s after a stop. So while the ramped forward command is negative the
//! controller holds the legs at their last targets, the steering straight, and turns every wheel at
//! the rate that rolls the body back at the ramped speed: the wheeled posture is a static stance on
//! four wheels, and at a walking pace a held stance rolls as a cart does. Lateral and turning
//! commands are dropped while reversing. The policy takes over again once the ramp is back at zero
//! or forward.

use crate::layout::{JOINTS, JointKind, NUM_JOINTS, NUM_POSITION_JOINTS, WHEELED_POSE_RAD};
use crate::rolling::wheel_rates_rad_s;

/// The targets of one reversing tick, from the targets `last_rad` sent last tick and the ramped
/// forward speed `vx_m_s` (negative backwards), m/s: the position joints held, the steering
/// straight (the wheeled posture's), every wheel rolling the body at `vx_m_s` over level ground.
pub fn reverse_targets(last_rad: &[f32; NUM_JOINTS], vx_m_s: f32) -> [f32; NUM_JOINTS] {
    let mut targets = *last_rad;
    for ((t, j), pose) in targets.iter_mut().zip(&JOINTS).zip(&WHEELED_POSE_RAD) {
        if j.kind == JointKind::Upper2 {
            *t = *pose;
        }
    }
    let rates = wheel_rates_rad_s(&targets, &[0.0; NUM_JOINTS], vx_m_s);
    for (t, r) in targets.iter_mut().skip(NUM_POSITION_JOINTS).zip(rates) {
        *t = r;
    }
    targets
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::{LEGS, joint_index};
    use crate::stance::WHEEL_RADIUS_M;

    #[test]
    fn the_legs_hold_the_steering_straightens_and_the_wheels_roll_back() {
        let mut last = WHEELED_POSE_RAD;
        let steer = joint_index(JointKind::Upper2, LEGS[0]);
        let thigh = joint_index(JointKind::Upper1, LEGS[1]);
        last[steer] = 0.3;
        last[thigh] = 0.05;
        let t = reverse_targets(&last, -0.2);
        assert_eq!(t[steer], WHEELED_POSE_RAD[steer]);
        assert_eq!(t[thigh], 0.05);
        for w in &t[NUM_POSITION_JOINTS..] {
            assert!((w - (-0.2 / WHEEL_RADIUS_M)).abs() < 1e-4, "{w}");
        }
    }
}
