//! The knee wheels' rates while the controller moves the legs (a transformation): each wheel hangs
//! from its thigh, so a leg motion both carries the wheel's centre over the ground and turns the
//! wheel with the thigh. The rate given here is the wheel joint's rate at which each wheel rolls with
//! that motion, neither skidding nor pushing the body along (`docs/design.md`, "Transformation").
//!
//! What stays in place on the ground is the [`Anchor`]: while only the wheels carry the robot the
//! body is held where it is and the wheels roll under it; while the feet carry it, the feet stay
//! planted and the body moves over them, and the wheels (on the ground or about to land) roll at the
//! speed the body's motion gives them.

use crate::layout::{
    JointKind, LEGS, Leg, NUM_JOINTS, NUM_LEGS, NUM_POSITION_JOINTS, NUM_WHEELS, joint_index,
};
use crate::stance::{WHEEL_RADIUS_M, foot_centre_m, wheel_centre_m};

/// Half the time step of the central difference that turns joint rates into the wheel centres'
/// and feet's velocities, s: the legs move a few millimetres in it.
const DIFFERENCE_HALF_STEP_S: f32 = 0.01;

/// What keeps its place on the ground while the legs move.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The body stays where it is; the wheels roll under it.
    Body,
    /// The feet stay where they are; the body moves over them.
    Feet,
}

/// The velocities of `point` of every leg in the body frame, m/s, for the position joints moving at
/// `rate_rad_s` from `q_rad`, by a central difference.
fn point_velocities_m_s(
    point: fn(Leg, &[f32; NUM_JOINTS]) -> [f32; 3],
    q_rad: &[f32; NUM_JOINTS],
    rate_rad_s: &[f32; NUM_JOINTS],
) -> [[f32; 3]; NUM_LEGS] {
    let mut ahead = *q_rad;
    let mut behind = *q_rad;
    for ((a, b), r) in ahead
        .iter_mut()
        .zip(&mut behind)
        .zip(rate_rad_s)
        .take(NUM_POSITION_JOINTS)
    {
        *a += r * DIFFERENCE_HALF_STEP_S;
        *b -= r * DIFFERENCE_HALF_STEP_S;
    }
    LEGS.map(|leg| {
        let (a, b) = (point(leg, &ahead), point(leg, &behind));
        core::array::from_fn(|k| {
            (a.get(k).copied().unwrap_or(0.0) - b.get(k).copied().unwrap_or(0.0))
                / (2.0 * DIFFERENCE_HALF_STEP_S)
        })
    })
}

/// The body's forward speed over level ground, m/s, while the position joints move at `rate_rad_s`
/// from `q_rad` with `anchor` held in place: zero for [`Anchor::Body`], minus the feet's mean
/// forward speed in the body frame for [`Anchor::Feet`].
pub fn body_speed_m_s(
    q_rad: &[f32; NUM_JOINTS],
    rate_rad_s: &[f32; NUM_JOINTS],
    anchor: Anchor,
) -> f32 {
    match anchor {
        Anchor::Body => 0.0,
        Anchor::Feet => {
            let feet = point_velocities_m_s(foot_centre_m, q_rad, rate_rad_s);
            -feet.iter().map(|v| v[0]).sum::<f32>() / NUM_LEGS as f32
        }
    }
}

/// The wheel joints' rates, rad/s (legs in [`LEGS`] order), that roll every wheel without slip on
/// level ground while the body moves forward at `body_m_s` and the position joints move at
/// `rate_rad_s` from `q_rad` (wheel entries of both ignored).
///
/// A wheel's rotation about its axle is its thigh's angle plus its joint's angle (the steering is
/// straight in every pose the controller moves through, and the hips' roll of 0.1 rad tilts the
/// axle by under 0.5 %, left out); rolling at the forward speed `v` of its centre over the ground
/// takes `v / WHEEL_RADIUS_M` of it.
pub fn wheel_rates_rad_s(
    q_rad: &[f32; NUM_JOINTS],
    rate_rad_s: &[f32; NUM_JOINTS],
    body_m_s: f32,
) -> [f32; NUM_WHEELS] {
    let centres = point_velocities_m_s(wheel_centre_m, q_rad, rate_rad_s);
    let mut rates = [0.0; NUM_WHEELS];
    for ((out, &leg), centre) in rates.iter_mut().zip(&LEGS).zip(centres) {
        let thigh_rad_s = rate_rad_s
            .get(joint_index(JointKind::Upper1, leg))
            .copied()
            .unwrap_or(0.0);
        *out = (body_m_s + centre[0]) / WHEEL_RADIUS_M - thigh_rad_s;
    }
    rates
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::{WALKING_POSE_RAD, WHEELED_POSE_RAD};

    fn towards(from: &[f32; NUM_JOINTS], to: &[f32; NUM_JOINTS], speed: f32) -> [f32; NUM_JOINTS] {
        let mut r = [0.0; NUM_JOINTS];
        for ((r, a), b) in r.iter_mut().zip(from).zip(to) {
            *r = speed * (b - a);
        }
        r
    }

    #[test]
    fn legs_at_rest_turn_no_wheel() {
        let rest = [0.0; NUM_JOINTS];
        for anchor in [Anchor::Body, Anchor::Feet] {
            assert_eq!(body_speed_m_s(&WHEELED_POSE_RAD, &rest, anchor), 0.0);
        }
        assert_eq!(wheel_rates_rad_s(&WHEELED_POSE_RAD, &rest, 0.0), [0.0; 4]);
    }

    #[test]
    fn a_thigh_turning_alone_under_a_held_body_rolls_its_wheel_back_by_its_knee_speed() {
        // Thigh +1 rad/s at the wheeled posture (straight down): the knee, 0.35 m below the hip,
        // moves back at 0.35 m/s; the wheel turns with the thigh by 1 rad/s, so the joint adds the
        // difference to -3.5 rad/s.
        let mut rate = [0.0; NUM_JOINTS];
        let thigh = joint_index(JointKind::Upper1, LEGS[0]);
        rate[thigh] = 1.0;
        let w = wheel_rates_rad_s(&WHEELED_POSE_RAD, &rate, 0.0);
        assert!(
            (w[0] - (-0.35 / WHEEL_RADIUS_M - 1.0)).abs() < 0.02,
            "{w:?}"
        );
        assert_eq!(&w[1..], &[0.0; 3]);
    }

    #[test]
    fn planted_feet_carry_the_body_back_as_the_legs_swing_forward() {
        // From the walking posture towards the crossover-like wheeled posture the feet move forward
        // in the body frame (the thighs swing forward): over planted feet the body moves back.
        let rate = towards(&WALKING_POSE_RAD, &WHEELED_POSE_RAD, 1.0);
        let body = body_speed_m_s(&WALKING_POSE_RAD, &rate, Anchor::Feet);
        assert!(body < -0.1, "{body}");
        assert_eq!(body_speed_m_s(&WALKING_POSE_RAD, &rate, Anchor::Body), 0.0);
        // The body's speed adds to every wheel's centre alike.
        let held = wheel_rates_rad_s(&WALKING_POSE_RAD, &rate, 0.0);
        let carried = wheel_rates_rad_s(&WALKING_POSE_RAD, &rate, body);
        for (h, c) in held.iter().zip(carried) {
            assert!(((c - h) * WHEEL_RADIUS_M - body).abs() < 1e-4);
        }
    }
}
