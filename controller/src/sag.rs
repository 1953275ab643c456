//! The legs' sag under the robot's weight, cancelled in position targets: a PD-held joint carrying
//! a static torque `tau` settles `tau / kp` away from its target, and with the calves near level (the
//! crossover poses) the nominal load bends the knees by about 0.17 rad and lowers the body by 5 cm.
//! While the controller drives the joints (a transformation), its targets are offset by the sag the
//! nominal weight causes, so the body follows the planned poses and the wheels land where and when
//! the plan puts them (`docs/design.md`, "Transformation").

use crate::frame::STANDARD_GRAVITY_M_S2;
use crate::layout::{JOINTS, JointKind, LEGS, Leg, NUM_JOINTS, NUM_LEGS, joint_index};
use crate::stance::{foot_centre_m, wheel_centre_m};

/// The robot's mass with its nominal passenger, kg: base 30, chair 7, passenger 50 and four legs of
/// 5 kg (the URDF's inertials).
pub const NOMINAL_MASS_KG: f32 = 107.0;

/// Half the step of the central difference of a contact's height over a joint angle, rad.
const DIFFERENCE_HALF_STEP_RAD: f32 = 1.0e-3;

/// The joints of a leg that carry its load: hip, thigh, calf.
const LOAD_JOINTS: [JointKind; 2] = [JointKind::Upper1, JointKind::Lower];

/// Position-target offsets, rad, that cancel the sag of the joints at `q_rad` when the nominal
/// weight rests in equal shares on the four legs, `feet_share` (0 to 1) of each on its foot and the
/// rest on its knee wheel, pushing straight up in the body frame. Wheel entries are zero.
///
/// Equal shares, not the lever rule's: the standing crossover pose puts the feet ahead of the
/// centre of mass, and offsets split by the lever rule (80 % on the rear legs) levelled the body's
/// pitch but let it roll by 0.13 rad on the way to wheeled (`docs/design.md`, "Transformation").
pub fn sag_offsets_rad(q_rad: &[f32; NUM_JOINTS], feet_share: f32) -> [f32; NUM_JOINTS] {
    let share = feet_share.clamp(0.0, 1.0);
    let weight_n = NOMINAL_MASS_KG * STANDARD_GRAVITY_M_S2;
    let leg_share = 1.0 / NUM_LEGS as f32;
    let mut offsets = [0.0; NUM_JOINTS];
    for leg in LEGS {
        for kind in LOAD_JOINTS {
            let j = joint_index(kind, leg);
            let lift = |point: fn(Leg, &[f32; NUM_JOINTS]) -> [f32; 3]| {
                let mut ahead = *q_rad;
                let mut behind = *q_rad;
                if let (Some(a), Some(b)) = (ahead.get_mut(j), behind.get_mut(j)) {
                    *a += DIFFERENCE_HALF_STEP_RAD;
                    *b -= DIFFERENCE_HALF_STEP_RAD;
                }
                (point(leg, &ahead)[2] - point(leg, &behind)[2]) / (2.0 * DIFFERENCE_HALF_STEP_RAD)
            };
            // The generalised force of the ground's push on the joint, N m (virtual work).
            let torque_nm = weight_n
                * leg_share
                * (share * lift(foot_centre_m) + (1.0 - share) * lift(wheel_centre_m));
            let kp = JOINTS.get(j).map_or(0.0, |s| s.kp_nm_rad);
            if let Some(o) = offsets.get_mut(j)
                && kp > 0.0
            {
                *o = -torque_nm / kp;
            }
        }
    }
    offsets
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::{WALKING_POSE_RAD, WHEELED_POSE_RAD};

    #[test]
    fn a_calf_reaching_forward_is_lifted_against_the_load() {
        // The walking posture's calf points 0.7 rad forward of vertical: the foot's push bends it
        // further (more negative), so the target is offset the other way.
        let o = sag_offsets_rad(&WALKING_POSE_RAD, 1.0);
        for leg in LEGS {
            let calf = o[joint_index(JointKind::Lower, leg)];
            assert!(calf > 0.05 && calf < 0.2, "{leg:?}: {calf}");
        }
    }

    #[test]
    fn wheels_straight_below_the_hips_need_no_thigh_or_calf_offset() {
        // The wheeled posture's thighs are vertical: the wheels' push passes through the hips'
        // pitch axes, and the calves carry nothing.
        let o = sag_offsets_rad(&WHEELED_POSE_RAD, 0.0);
        for leg in LEGS {
            for kind in [JointKind::Upper1, JointKind::Lower] {
                assert!(
                    o[joint_index(kind, leg)].abs() < 5e-3,
                    "{leg:?} {kind:?}: {o:?}"
                );
            }
        }
        assert_eq!(&o[16..], &[0.0; 4]);
    }
}
