//! Forward kinematics of the foot and wheel centres in the base frame, from joint angles.
//!
//! Each leg is the chain base -> hip (about x) -> upper1 (about y) -> { wheel centre at the knee;
//! lower (about y) -> foot }. The steering joint (upper2, about z) and the wheel spin turn about axes
//! through the wheel centre, so they do not move it. The numbers are the joint origins of
//! `fixtures/quadruped_wheelchair.urdf` (written by `scripts/make_urdf.py` from the B2 origins of
//! REFERENCE A and the wheel geometry of REFERENCE 1.3); `sim/core/tests/stance_kinematics.rs` checks them
//! against that file through `sim`'s URDF model.
//!
//! Projecting along gravity makes the contact *points* unnecessary: a wheel touches the ground one
//! radius below its centre along gravity, a spherical foot one radius below its centre, and both
//! project onto the same point as their centres.

use crate::frame::SensorFrame;
use crate::layout::{JointKind, LEGS, Leg, NUM_JOINTS, joint_index};

use super::SupportSet;
use super::polygon::MAX_CONTACTS;

/// Hip joint origin of the front-left leg in the base frame, m; the other legs mirror it in x and y.
const HIP_ORIGIN_M: [f32; 3] = [0.3285, 0.072, 0.0];
/// Upper1 (thigh) joint origin in the hip frame, m (y mirrored on the right).
const UPPER1_ORIGIN_M: [f32; 3] = [0.0, 0.119_73, 0.0];
/// Wheel centre (upper2 joint origin) in the thigh frame, m: x mirrored at the rear, y on the right.
const WHEEL_CENTRE_M: [f32; 3] = [-0.0085, 0.0743, -0.35];
/// Lower (calf) joint origin in the thigh frame, m.
const LOWER_ORIGIN_M: [f32; 3] = [0.0, 0.0, -0.35];
/// Foot centre in the calf frame, m.
const FOOT_CENTRE_M: [f32; 3] = [0.0, 0.0, -0.35];

/// Radius of the knee wheel, m (the URDF's wheel cylinder, REFERENCE 1.3).
pub const WHEEL_RADIUS_M: f32 = 0.1;
/// Radius of the foot sphere, m (the URDF's foot collision sphere, the B2's).
pub const FOOT_RADIUS_M: f32 = 0.032;

/// Centre of mass of base (30 kg at the origin), chair (7 kg at (-0.02, 0, 0.32)) and nominal
/// passenger (50 kg at (0.02, 0, 0.5)) in the base frame, m: the URDF's inertial origins, weighted by
/// mass. The legs (20 kg, symmetric) are left out as the stance check's specification says.
pub const NOMINAL_COM_M: [f32; 3] = [
    (7.0 * -0.02 + 50.0 * 0.02) / 87.0,
    0.0,
    (7.0 * 0.32 + 50.0 * 0.5) / 87.0,
];

/// A foot or wheel counts as touching above this normal force, N: about 8 % of one corner's share of
/// the 107 kg robot's weight, above the contact sensors' noise floor and the swing leg's drag.
pub const CONTACT_FORCE_THRESHOLD_N: f32 = 20.0;

fn mirror(leg: Leg, v: [f32; 3], mirror_x: bool) -> [f32; 3] {
    let sx = if mirror_x && !leg.is_front() {
        -1.0
    } else {
        1.0
    };
    let sy = if leg.is_left() { 1.0 } else { -1.0 };
    [sx * v[0], sy * v[1], v[2]]
}

/// `v` rotated by `angle_rad` about x.
fn rot_x(angle_rad: f32, v: [f32; 3]) -> [f32; 3] {
    let (s, c) = (libm::sinf(angle_rad), libm::cosf(angle_rad));
    [v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]]
}

/// `v` rotated by `angle_rad` about y.
fn rot_y(angle_rad: f32, v: [f32; 3]) -> [f32; 3] {
    let (s, c) = (libm::sinf(angle_rad), libm::cosf(angle_rad));
    [c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]]
}

fn add(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// A point given in `leg`'s thigh frame, in the base frame.
#[expect(
    clippy::indexing_slicing,
    reason = "joint_index(kind, leg) < 4 * NUM_LEGS = NUM_POSITION_JOINTS"
)]
fn thigh_to_base(leg: Leg, q_rad: &[f32; NUM_JOINTS], p_thigh: [f32; 3]) -> [f32; 3] {
    let hip = q_rad[joint_index(JointKind::Hip, leg)];
    let upper1 = q_rad[joint_index(JointKind::Upper1, leg)];
    let in_hip = add(mirror(leg, UPPER1_ORIGIN_M, false), rot_y(upper1, p_thigh));
    add(mirror(leg, HIP_ORIGIN_M, true), rot_x(hip, in_hip))
}

/// Centre of `leg`'s knee wheel in the base frame, m, at joint angles `q_rad`.
pub fn wheel_centre_m(leg: Leg, q_rad: &[f32; NUM_JOINTS]) -> [f32; 3] {
    thigh_to_base(leg, q_rad, mirror(leg, WHEEL_CENTRE_M, true))
}

/// Centre of `leg`'s foot in the base frame, m, at joint angles `q_rad`.
#[expect(
    clippy::indexing_slicing,
    reason = "joint_index(kind, leg) < 4 * NUM_LEGS = NUM_POSITION_JOINTS"
)]
pub fn foot_centre_m(leg: Leg, q_rad: &[f32; NUM_JOINTS]) -> [f32; 3] {
    let lower = q_rad[joint_index(JointKind::Lower, leg)];
    thigh_to_base(leg, q_rad, add(LOWER_ORIGIN_M, rot_y(lower, FOOT_CENTRE_M)))
}

/// Writes the base-frame centres of the touching contacts of `set` into `out`; returns how many.
/// A contact touches when its normal force exceeds [`CONTACT_FORCE_THRESHOLD_N`].
pub fn support_points(
    frame: &SensorFrame,
    set: SupportSet,
    out: &mut [[f32; 3]; MAX_CONTACTS],
) -> usize {
    let q = &frame.joint_position_rad;
    let (feet, wheels) = match set {
        SupportSet::Feet => (true, false),
        SupportSet::Wheels => (false, true),
        SupportSet::Any => (true, true),
    };
    let mut n = 0;
    let mut push = |p: [f32; 3]| {
        // Four legs, two contacts each: `out` has room for all of them.
        if let Some(slot) = out.get_mut(n) {
            *slot = p;
            n += 1;
        }
    };
    for ((&leg, &foot_n), &wheel_n) in LEGS
        .iter()
        .zip(&frame.foot_contact_force_n)
        .zip(&frame.wheel_contact_force_n)
    {
        if feet && foot_n > CONTACT_FORCE_THRESHOLD_N {
            push(foot_centre_m(leg, q));
        }
        if wheels && wheel_n > CONTACT_FORCE_THRESHOLD_N {
            push(wheel_centre_m(leg, q));
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::{WALKING_POSE_RAD, WHEELED_POSE_RAD};

    #[test]
    fn wheeled_pose_has_the_reference_wheel_base_and_track() {
        // REFERENCE 1.3: wheel base 0.64 m, track 0.60 m (the hips at +-0.1 rad spread the wheels).
        let fl = wheel_centre_m(Leg::FL, &WHEELED_POSE_RAD);
        let rr = wheel_centre_m(Leg::RR, &WHEELED_POSE_RAD);
        assert!((fl[0] - rr[0] - 0.64).abs() < 1e-4, "{fl:?} {rr:?}");
        assert!((fl[1] - rr[1] - 0.60).abs() < 2e-3, "{fl:?} {rr:?}");
    }

    #[test]
    fn walking_feet_stand_below_the_hips() {
        for leg in LEGS {
            let f = foot_centre_m(leg, &WALKING_POSE_RAD);
            let hip = mirror(leg, HIP_ORIGIN_M, true);
            assert!((f[0] - hip[0]).abs() < 0.15, "{leg:?} {f:?}");
            assert!(f[2] < -0.45, "{leg:?} {f:?}");
        }
    }
}
