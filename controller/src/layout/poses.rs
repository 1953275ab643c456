//! Locomotion modes, their joint sets, postures, offsets and action scales.

use super::joints::{JointKind, LEGS, Leg, NUM_JOINTS, NUM_LEGS, joint_index};

/// The locomotion mode a policy acts in.
///
/// The discriminant is the reference's mode number (REFERENCE 2.5: 0 = wheeled, 1 = walking), and the
/// student's one-hot is `[1, 0]` for wheeled and `[0, 1]` for walking, as in the paper (section 4.5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum LocomotionMode {
    /// Rolling on the knee wheels, calves folded.
    Wheeled = 0,
    /// Walking on the feet.
    Walking = 1,
}

impl LocomotionMode {
    /// The mode one-hot appended to the student observation: wheeled `[1, 0]`, walking `[0, 1]`.
    pub const fn one_hot(self) -> [f32; 2] {
        match self {
            LocomotionMode::Wheeled => [1.0, 0.0],
            LocomotionMode::Walking => [0.0, 1.0],
        }
    }
}

/// Walking teacher's action scale: target = 0.1 a + offset (REFERENCE 3.1).
pub const WALKING_ACTION_SCALE: f32 = 0.1;
/// Wheeled teacher's joint action scale: target = 0.05 a + offset (REFERENCE 3.1).
pub const WHEELED_ACTION_SCALE: f32 = 0.05;
/// Wheeled teacher's steering (upper2) action scale, rad per unit.
///
/// Deviation: the reference steers with the same `0.05 a` and never clips its actions (REFERENCE 3),
/// so it can turn a wheel by 90 degrees with `a = 31`. We clip raw actions to +-10 ([`super::ACTION_CLIP`],
/// the reference's own distillation filter), which at 0.05 caps steering at 0.5 rad and makes the
/// lateral commands (`vy` up to 1 m/s, REFERENCE 5.3) unreachable (`docs/design.md`, "Action
/// scales"). At 0.2 rad per unit the clip allows 2 rad, beyond the 1.575 rad soft limit, so the
/// wheels can crab.
pub const WHEELED_STEERING_SCALE: f32 = 0.2;
/// Student's position action scale: its outputs are absolute targets in rad (REFERENCE 3.1, every
/// run/collect/eval script sets `scale = 1.0`).
pub const STUDENT_POSITION_SCALE: f32 = 1.0;
/// Wheel velocity target per unit of raw action, rad/s, for the wheeled teacher and the student alike.
///
/// Deviation: the reference uses `100 a` (REFERENCE 3.1) on a wheel with kd 0.3, where the action is in
/// effect a torque request of 30 a N m. Our wheel is a stiff velocity servo (kd 40 when this scale was
/// chosen, kd 100 since; see `joints.rs`), so `100 a` made an exploration noise of std 1 a full-torque
/// wheel step every tick (the first wheeled run, `train/logs/wheeled-seed1`, never lowered its std). At 10 rad/s per unit and the 0.1 m wheel radius,
/// one unit of action is 1 m/s of rolling speed.
pub const WHEEL_SPEED_SCALE_RAD_S: f32 = 10.0;
/// Calf angle held in wheeled mode so the knee wheels carry the robot, rad (REFERENCE 3.1).
pub const WHEELED_CALF_RAD: f32 = -2.0;

const fn block(kind: JointKind) -> [usize; NUM_LEGS] {
    [
        joint_index(kind, Leg::FL),
        joint_index(kind, Leg::FR),
        joint_index(kind, Leg::RL),
        joint_index(kind, Leg::RR),
    ]
}

#[expect(
    clippy::indexing_slicing,
    reason = "a const fn evaluated into a const: an index out of range fails the build, not a tick"
)]
const fn concat<const A: usize, const N: usize>(parts: [[usize; NUM_LEGS]; A]) -> [usize; N] {
    let mut out = [0; N];
    let mut p = 0;
    while p < A {
        let mut l = 0;
        while l < NUM_LEGS {
            out[p * NUM_LEGS + l] = parts[p][l];
            l += 1;
        }
        p += 1;
    }
    out
}

/// The walking teacher's 12 controlled joints, in its action order: hips, upper1 (thighs), lowers
/// (calves) (paper section 4.3, REFERENCE 3.1).
pub const WALKING_JOINTS: [usize; 12] = concat([
    block(JointKind::Hip),
    block(JointKind::Upper1),
    block(JointKind::Lower),
]);

/// The wheeled teacher's 12 position-controlled joints: hips, upper1, upper2 (steering).
pub const WHEELED_POSITION_JOINTS: [usize; 12] = concat([
    block(JointKind::Hip),
    block(JointKind::Upper1),
    block(JointKind::Upper2),
]);

/// Every joint table's entries index the 20 joints: the controller indexes its joint arrays with
/// them unchecked (`clippy::indexing_slicing` is denied everywhere else).
const _: () = {
    #[expect(
        clippy::indexing_slicing,
        reason = "const evaluation: out of range fails the build"
    )]
    const fn all_below(table: &[usize], n: usize) -> bool {
        let mut i = 0;
        while i < table.len() {
            if table[i] >= n {
                return false;
            }
            i += 1;
        }
        true
    }
    assert!(all_below(&WALKING_JOINTS, NUM_JOINTS));
    assert!(all_below(&WHEELED_POSITION_JOINTS, NUM_JOINTS));
    assert!(all_below(&WHEELED_ACTION_JOINTS, NUM_JOINTS));
};

/// The wheeled teacher's 16 controlled joints, in its action order: hips, upper1, upper2, wheels
/// (paper section 4.3, REFERENCE 3.1).
pub const WHEELED_ACTION_JOINTS: [usize; 16] = concat([
    block(JointKind::Hip),
    block(JointKind::Upper1),
    block(JointKind::Upper2),
    block(JointKind::Wheel),
]);

/// The student's joint-position observation joints: the 16 non-wheel joints (a wheel angle carries no
/// information; docs/design.md, "Layout contract").
pub const STUDENT_JOINT_POS_JOINTS: [usize; 16] = concat([
    block(JointKind::Hip),
    block(JointKind::Upper1),
    block(JointKind::Upper2),
    block(JointKind::Lower),
]);

struct PoseSpec {
    hip_left_rad: f32,
    upper1_front_rad: f32,
    upper1_rear_rad: f32,
    lower_rad: f32,
}

#[expect(
    clippy::indexing_slicing,
    reason = "a const fn evaluated into a const: an index out of range fails the build, not a tick"
)]
const fn pose(spec: PoseSpec) -> [f32; NUM_JOINTS] {
    let mut out = [0.0; NUM_JOINTS];
    let mut l = 0;
    while l < NUM_LEGS {
        let leg = LEGS[l];
        out[joint_index(JointKind::Hip, leg)] = if leg.is_left() {
            spec.hip_left_rad
        } else {
            -spec.hip_left_rad
        };
        out[joint_index(JointKind::Upper1, leg)] = if leg.is_front() {
            spec.upper1_front_rad
        } else {
            spec.upper1_rear_rad
        };
        out[joint_index(JointKind::Lower, leg)] = spec.lower_rad;
        l += 1;
    }
    out
}

/// Walking posture and the walking teacher's action offsets, rad: hips abducted 0.1 (left +), thighs
/// 0.8 front / 1.0 rear, calves -1.5, steering 0 (REFERENCE 1.7, `WALKING_OFFSET`, except the hips:
/// the reference's 0 puts the feet 0.38 m apart under a centre of mass 0.8 m up, which tips at a 0.16
/// side slope; at 0.1 it stands to 0.24, `sim/core/tests/tipping.rs`). 0.1 is the wheeled posture's and the
/// crossover pose's hip angle, so a transformation moves no hip and slides no foot sideways.
pub const WALKING_POSE_RAD: [f32; NUM_JOINTS] = pose(PoseSpec {
    hip_left_rad: 0.1,
    upper1_front_rad: 0.8,
    upper1_rear_rad: 1.0,
    lower_rad: -1.5,
});

/// Wheeled posture and the wheeled teacher's offsets, rad: hips +-0.1 (left +), thighs 0, steering 0,
/// calves folded at -2.0 (REFERENCE 1.7, `WHEEL_OFFSET`, and 3.1).
pub const WHEELED_POSE_RAD: [f32; NUM_JOINTS] = pose(PoseSpec {
    hip_left_rad: 0.1,
    upper1_front_rad: 0.0,
    upper1_rear_rad: 0.0,
    lower_rad: WHEELED_CALF_RAD,
});

/// The student's default pose, to which its joint-position observation is relative: the reference's
/// "intermediate" pose, hips +-0.15, thighs 0.785, calves -2.0 (REFERENCE 1.6, two-modes column).
pub const INTERMEDIATE_POSE_RAD: [f32; NUM_JOINTS] = pose(PoseSpec {
    hip_left_rad: 0.15,
    upper1_front_rad: 0.785,
    upper1_rear_rad: 0.785,
    lower_rad: -2.0,
});

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_sets_pin_reference_order() {
        assert_eq!(WALKING_JOINTS, [0, 1, 2, 3, 4, 5, 6, 7, 12, 13, 14, 15]);
        assert_eq!(
            WHEELED_POSITION_JOINTS,
            [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]
        );
        assert_eq!(
            WHEELED_ACTION_JOINTS,
            [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 16, 17, 18, 19]
        );
        assert_eq!(
            STUDENT_JOINT_POS_JOINTS,
            [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]
        );
    }

    #[test]
    fn poses_match_reference_tables() {
        assert_eq!(
            &WALKING_POSE_RAD[..8],
            &[0.1, -0.1, 0.1, -0.1, 0.8, 0.8, 1.0, 1.0]
        );
        assert_eq!(&WHEELED_POSE_RAD[..4], &[0.1, -0.1, 0.1, -0.1]);
        assert_eq!(&WHEELED_POSE_RAD[12..16], &[-2.0; 4]);
        assert_eq!(&INTERMEDIATE_POSE_RAD[4..8], &[0.785; 4]);
        for p in [WALKING_POSE_RAD, WHEELED_POSE_RAD, INTERMEDIATE_POSE_RAD] {
            assert_eq!(&p[8..12], &[0.0; 4], "steering straight");
            assert_eq!(&p[16..20], &[0.0; 4], "wheels carry no position");
        }
    }

    #[test]
    fn mode_one_hot_matches_paper() {
        assert_eq!(LocomotionMode::Wheeled.one_hot(), [1.0, 0.0]);
        assert_eq!(LocomotionMode::Walking.one_hot(), [0.0, 1.0]);
    }
}
