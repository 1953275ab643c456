//! The walking leg's kinematics for planning: the controller's own forward kinematics of the foot
//! (`controller::stance::foot_centre_m`, the URDF's joint origins), its Jacobian by central
//! differences, and inverse kinematics by damped Newton steps on it. One source of geometry: the
//! controller's, which `sim/core/tests/stance_kinematics.rs` checks against the URDF.

use controller::layout::{JointKind, Leg, NUM_JOINTS, joint_index};
use controller::stance::foot_centre_m;

/// The leg's three walking joints: hip (about x), thigh (upper1, about y), calf (lower, about y).
pub fn leg_joints(leg: Leg) -> [usize; 3] {
    [
        joint_index(JointKind::Hip, leg),
        joint_index(JointKind::Upper1, leg),
        joint_index(JointKind::Lower, leg),
    ]
}

/// Foot centre of `leg` in the base frame, m.
pub fn foot_m(leg: Leg, q_rad: &[f32; NUM_JOINTS]) -> [f32; 3] {
    foot_centre_m(leg, q_rad)
}

/// `d foot / d (hip, thigh, calf)` in the base frame: column `k` is the foot's velocity per rad/s
/// of the leg's joint `k`, m/rad.
pub fn foot_jacobian(leg: Leg, q_rad: &[f32; NUM_JOINTS]) -> [[f32; 3]; 3] {
    const H: f32 = 1e-3;
    let mut columns = [[0.0; 3]; 3];
    for (k, &j) in leg_joints(leg).iter().enumerate() {
        let (mut plus, mut minus) = (*q_rad, *q_rad);
        plus[j] += H;
        minus[j] -= H;
        let (a, b) = (foot_m(leg, &plus), foot_m(leg, &minus));
        columns[k] = core::array::from_fn(|r| (a[r] - b[r]) / (2.0 * H));
    }
    // Row-major 3 x 3: J[r][k].
    core::array::from_fn(|r| core::array::from_fn(|k| columns[k][r]))
}

/// `J^T f`: the joint torques (hip, thigh, calf) that hold a force `f` (base frame, N) at the foot.
pub fn joint_torques_nm(jacobian: &[[f32; 3]; 3], force_n: [f32; 3]) -> [f32; 3] {
    core::array::from_fn(|k| (0..3).map(|r| jacobian[r][k] * force_n[r]).sum())
}

/// Solves `a x = b` for a 3 x 3 `a` by Cramer's rule; `None` if `a` is (nearly) singular.
fn solve3(a: &[[f32; 3]; 3], b: [f32; 3]) -> Option<[f32; 3]> {
    let det = |m: &[[f32; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if d.abs() < 1e-9 {
        return None;
    }
    Some(core::array::from_fn(|k| {
        let mut m = *a;
        (0..3).for_each(|r| m[r][k] = b[r]);
        det(&m) / d
    }))
}

/// The joint angles that put `leg`'s foot at `target_m` (base frame), starting from `q_rad` (the
/// other legs' joints are left as they are): Newton steps on the Jacobian, each at most 0.3 rad per
/// joint, until the foot is within 0.1 mm. Returns the angles and the remaining distance, m.
pub fn solve_foot(
    leg: Leg,
    target_m: [f32; 3],
    q_rad: &[f32; NUM_JOINTS],
) -> ([f32; NUM_JOINTS], f32) {
    let mut q = *q_rad;
    let joints = leg_joints(leg);
    let error = |q: &[f32; NUM_JOINTS]| {
        let p = foot_m(leg, q);
        [target_m[0] - p[0], target_m[1] - p[1], target_m[2] - p[2]]
    };
    for _ in 0..20 {
        let e = error(&q);
        if e.iter().map(|x| x * x).sum::<f32>().sqrt() < 1e-4 {
            break;
        }
        let Some(dq) = solve3(&foot_jacobian(leg, &q), e) else {
            break;
        };
        for (k, &j) in joints.iter().enumerate() {
            q[j] += dq[k].clamp(-0.3, 0.3);
        }
    }
    let e = error(&q);
    (q, e.iter().map(|x| x * x).sum::<f32>().sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller::layout::{LEGS, WALKING_POSE_RAD};

    #[test]
    fn inverse_kinematics_returns_the_angles_forward_kinematics_came_from() {
        for leg in LEGS {
            let mut q = WALKING_POSE_RAD;
            let j = leg_joints(leg);
            q[j[0]] += 0.12;
            q[j[1]] -= 0.2;
            q[j[2]] += 0.25;
            let target = foot_m(leg, &q);
            let (solved, residual) = solve_foot(leg, target, &WALKING_POSE_RAD);
            assert!(residual < 1e-4, "{leg:?}: {residual}");
            for &k in &j {
                assert!((solved[k] - q[k]).abs() < 2e-3, "{leg:?} joint {k}");
            }
        }
    }

    #[test]
    fn the_jacobian_maps_a_small_joint_move_to_the_foot_move() {
        let leg = LEGS[2];
        let q = WALKING_POSE_RAD;
        let jac = foot_jacobian(leg, &q);
        let dq = [0.004, -0.003, 0.005];
        let mut moved = q;
        for (k, &j) in leg_joints(leg).iter().enumerate() {
            moved[j] += dq[k];
        }
        let (a, b) = (foot_m(leg, &q), foot_m(leg, &moved));
        for r in 0..3 {
            let predicted: f32 = (0..3).map(|k| jac[r][k] * dq[k]).sum();
            assert!((b[r] - a[r] - predicted).abs() < 5e-5, "row {r}");
        }
    }
}
