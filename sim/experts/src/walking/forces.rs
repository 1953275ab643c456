//! Ground-reaction forces for a body wrench: the least-norm forces at the stance contacts that sum to
//! the wrench (unitree_guide's balance controller without its QP; the friction cone and a least
//! normal force are then enforced by clipping). Closed form: with `A = [I ... I; [p_1]x ... [p_n]x]`
//! (6 x 3n), `f = A^T (A A^T)^-1 w`.

use nalgebra::{DMatrix, DVector};

/// A wrench about the centre of mass, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wrench {
    /// Force, N.
    pub force_n: [f32; 3],
    /// Torque about the centre of mass, N m.
    pub torque_nm: [f32; 3],
}

/// The forces (world frame, N, pushing on the robot) at the contacts `points_m` (world frame,
/// relative to the centre of mass) that sum to `wrench` with the least sum of squares; then each
/// normal (z) force is raised to at least `min_normal_n` and each tangential force cut back into the
/// friction cone of coefficient `mu`. Empty when there is no contact.
pub fn distribute(
    wrench: &Wrench,
    points_m: &[[f32; 3]],
    mu: f32,
    min_normal_n: f32,
) -> Vec<[f32; 3]> {
    let n = points_m.len();
    if n == 0 {
        return Vec::new();
    }
    let mut a = DMatrix::<f32>::zeros(6, 3 * n);
    for (i, p) in points_m.iter().enumerate() {
        for k in 0..3 {
            a[(k, 3 * i + k)] = 1.0;
        }
        // [p]x f = p x f.
        let cross = [[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]];
        for (r, row) in cross.iter().enumerate() {
            for (k, v) in row.iter().enumerate() {
                a[(3 + r, 3 * i + k)] = *v;
            }
        }
    }
    let w = DVector::from_column_slice(&[
        wrench.force_n[0],
        wrench.force_n[1],
        wrench.force_n[2],
        wrench.torque_nm[0],
        wrench.torque_nm[1],
        wrench.torque_nm[2],
    ]);
    // A small ridge keeps one or two contacts (a rank-deficient A A^T) solvable: they then carry
    // the part of the wrench they can.
    let gram = &a * a.transpose() + DMatrix::<f32>::identity(6, 6) * 1e-6;
    let y = gram.lu().solve(&w).unwrap_or_else(|| DVector::zeros(6));
    let f = a.transpose() * y;
    (0..n)
        .map(|i| {
            let (fx, fy) = (f[3 * i], f[3 * i + 1]);
            let fz = f[3 * i + 2].max(min_normal_n);
            let tangential = (fx * fx + fy * fy).sqrt();
            let cut = if tangential > mu * fz {
                mu * fz / tangential
            } else {
                1.0
            };
            [fx * cut, fy * cut, fz]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sum(forces: &[[f32; 3]], points: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
        let mut f = [0.0; 3];
        let mut t = [0.0; 3];
        for (q, p) in forces.iter().zip(points) {
            for k in 0..3 {
                f[k] += q[k];
            }
            t[0] += p[1] * q[2] - p[2] * q[1];
            t[1] += p[2] * q[0] - p[0] * q[2];
            t[2] += p[0] * q[1] - p[1] * q[0];
        }
        (f, t)
    }

    #[test]
    fn four_feet_carry_the_weight_and_a_torque_exactly() {
        let points = [
            [0.33, 0.25, -0.55],
            [0.33, -0.25, -0.55],
            [-0.33, 0.25, -0.55],
            [-0.33, -0.25, -0.55],
        ];
        let wrench = Wrench {
            force_n: [20.0, -10.0, 1050.0],
            torque_nm: [15.0, -30.0, 5.0],
        };
        let f = distribute(&wrench, &points, 0.8, 0.0);
        let (force, torque) = sum(&f, &points);
        for k in 0..3 {
            assert!(
                (force[k] - wrench.force_n[k]).abs() < 0.05,
                "force {k}: {force:?}"
            );
            assert!(
                (torque[k] - wrench.torque_nm[k]).abs() < 0.05,
                "torque {k}: {torque:?}"
            );
        }
        // Weight only, centre of mass over the middle: a quarter each.
        let level = Wrench {
            force_n: [0.0, 0.0, 1000.0],
            torque_nm: [0.0; 3],
        };
        for q in distribute(&level, &points, 0.8, 0.0) {
            assert!((q[2] - 250.0).abs() < 0.05 && q[0].abs() < 0.05 && q[1].abs() < 0.05);
        }
    }

    #[test]
    fn the_cone_and_the_least_normal_force_hold() {
        let points = [[0.3, 0.2, -0.5], [-0.3, -0.2, -0.5]];
        let wrench = Wrench {
            force_n: [600.0, 0.0, 400.0],
            torque_nm: [0.0; 3],
        };
        for q in distribute(&wrench, &points, 0.5, 30.0) {
            assert!(q[2] >= 30.0);
            assert!((q[0] * q[0] + q[1] * q[1]).sqrt() <= 0.5 * q[2] + 1e-3);
        }
        assert!(distribute(&wrench, &[], 0.5, 30.0).is_empty());
    }
}
