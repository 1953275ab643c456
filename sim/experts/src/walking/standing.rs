//! Standing balance: the walking stance held by ground-reaction forces, not by the joints' PD alone.
//!
//! Each tick the expert reads the true state (base pose and velocity, joint angles, the robot's
//! centre of mass from every body's mass), asks for a body wrench (the weight, plus PD on the base
//! height over the feet, on roll and pitch, and damping of the planar and yaw motion), distributes
//! it over the four feet ([`super::forces::distribute`]) and folds each leg's share into its
//! position targets: `q_target = q_posture + tau / kp` with `tau = -J^T f`. The field's stacks send
//! `J^T f` as a feed-forward torque; a controller that sends only PD targets folds it in, and
//! `sim/core/tests/actuation.rs` measured the drive's stiffness at rest to be exactly kp at every
//! physics setting. Without it the 107 kg robot sags 3.8 cm on kp 500 and its calves give 0.13 rad.

use controller::layout::{
    JOINTS, LEGS, LocomotionMode, NUM_JOINTS, WALKING_ACTION_SCALE, WALKING_JOINTS,
    WALKING_POSE_RAD,
};
use rapier3d::math::{Rotation, Vector};

use super::forces::{Wrench, distribute};
use super::kinematics::{foot_jacobian, foot_m, joint_torques_nm, leg_joints};
use sim_core::closed_loop::rpy;
use sim_core::world::{GRAVITY_M_S2, SimWorld};

/// Gains of [`StandingBalance`]; the defaults are for the 107 kg robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceGains {
    /// Base height stiffness, N/m (8,000: about 1.4 Hz with 107 kg).
    pub height_n_m: f32,
    /// Base height damping, N s/m (1,500: about 0.8 of critical).
    pub height_damping_n_s_m: f32,
    /// Roll and pitch stiffness, N m/rad (1,500).
    pub attitude_nm_rad: f32,
    /// Roll and pitch damping, N m s/rad (150).
    pub attitude_damping_nm_s_rad: f32,
    /// Damping of the planar velocity, N s/m (400).
    pub planar_damping_n_s_m: f32,
    /// Damping of the yaw rate, N m s/rad (60).
    pub yaw_damping_nm_s_rad: f32,
    /// Friction coefficient the forces stay within (0.6, below the simulated 0.8).
    pub friction: f32,
    /// Least normal force per foot, N (15: keeps every foot loaded).
    pub min_normal_n: f32,
    /// Largest load offset folded into a target, rad (0.4).
    pub max_offset_rad: f32,
}

impl Default for BalanceGains {
    fn default() -> Self {
        Self {
            height_n_m: 8_000.0,
            height_damping_n_s_m: 1_500.0,
            attitude_nm_rad: 1_500.0,
            attitude_damping_nm_s_rad: 150.0,
            planar_damping_n_s_m: 400.0,
            yaw_damping_nm_s_rad: 60.0,
            friction: 0.6,
            min_normal_n: 15.0,
            max_offset_rad: 0.4,
        }
    }
}

/// Holds the walking posture on four feet with the load compensated.
#[derive(Clone, Debug, Default)]
pub struct StandingBalance {
    /// Gains.
    pub gains: BalanceGains,
}

/// What the balance computed in a tick, for tests and traces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceTick {
    /// Joint targets (rad; wheels rad/s).
    pub targets: [f32; NUM_JOINTS],
    /// Ground-reaction force per foot, world frame, N.
    pub foot_forces_n: [[f32; 3]; 4],
    /// The wrench asked for.
    pub wrench: Wrench,
}

/// The robot's mass, kg, and centre of mass, world frame, from every body (the passenger and the
/// chair included: the expert is privileged).
pub(super) fn mass_and_com(world: &SimWorld) -> (f32, Vector) {
    let (mut mass, mut moment) = (0.0f32, Vector::ZERO);
    for h in &world.robot.bodies {
        let b = &world.physics.bodies[*h];
        mass += b.mass();
        moment += b.center_of_mass() * b.mass();
    }
    (mass, moment / mass.max(1e-3))
}

/// Every foot centre in the world frame, m, at joint angles `q`.
pub(super) fn feet_in_world(world: &SimWorld, q: &[f32; NUM_JOINTS]) -> [Vector; 4] {
    let pose = world.base_pose();
    core::array::from_fn(|l| pose.transform_point(Vector::from(foot_m(LEGS[l], q))))
}

/// The walking posture's base height over the mean foot centre height, m (the kinematic height,
/// without sag).
pub(super) fn posture_height_over_feet_m() -> f32 {
    -LEGS
        .iter()
        .map(|&leg| foot_m(leg, &WALKING_POSE_RAD)[2])
        .sum::<f32>()
        / 4.0
}

/// Adds to `leg`'s targets the offsets that make its drives hold the ground reaction `force_n`
/// (world frame) at rest: `tau = -J^T f` (f in the base frame), each torque within its effort
/// limit, over the joint's kp, each offset within `max_offset_rad`.
pub(super) fn fold_load(
    world: &SimWorld,
    q: &[f32; NUM_JOINTS],
    leg: controller::layout::Leg,
    force_n: [f32; 3],
    max_offset_rad: f32,
    targets: &mut [f32; NUM_JOINTS],
) {
    let f_base = world.base_pose().rotation.inverse() * Vector::from(force_n);
    let tau = joint_torques_nm(&foot_jacobian(leg, q), (-f_base).to_array());
    for (k, &j) in leg_joints(leg).iter().enumerate() {
        let limit = JOINTS[j].effort_limit_nm;
        let offset = tau[k].clamp(-limit, limit) / JOINTS[j].kp_nm_rad;
        targets[j] += offset.clamp(-max_offset_rad, max_offset_rad);
    }
}

/// The roll and pitch torque (world frame, N m) that turns the base towards `pitch_target_rad`
/// nose-down and level in roll: a spring on the tilt and a damper on the angular velocity
/// `w_rad_s` (world). Roll and pitch (Z-Y-X) are angles about the heading's own x and y axes, so
/// the spring's torque is turned by the yaw into the world frame.
pub(crate) fn attitude_torque_nm(
    g: &BalanceGains,
    [roll, pitch, yaw]: [f32; 3],
    pitch_target_rad: f32,
    w_rad_s: Vector,
) -> [f32; 2] {
    let tilt = Rotation::from_rotation_z(yaw) * Vector::new(roll, pitch - pitch_target_rad, 0.0);
    [
        -g.attitude_nm_rad * tilt.x - g.attitude_damping_nm_s_rad * w_rad_s.x,
        -g.attitude_nm_rad * tilt.y - g.attitude_damping_nm_s_rad * w_rad_s.y,
    ]
}

impl StandingBalance {
    /// The joint targets for this tick: the walking posture's, steering 0 and wheels braked, with
    /// each leg's share of the balance wrench folded into its hip, thigh and calf.
    pub fn tick(&self, world: &SimWorld) -> BalanceTick {
        let g = &self.gains;
        let pose = world.base_pose();
        let (q, _) = world.joint_state();
        let v = world.base_velocity();
        let w = world.base_angular_velocity();
        let rpy_rad = rpy(pose.rotation);
        let [tilt_x, tilt_y] = attitude_torque_nm(g, rpy_rad, 0.0, w);

        let (mass, com) = mass_and_com(world);

        // Base height over the mean foot height, against the posture's own.
        let feet_world = feet_in_world(world, &q);
        let nominal_m = posture_height_over_feet_m();
        let measured_m = pose.translation.z - feet_world.iter().map(|p| p.z).sum::<f32>() / 4.0;
        let wrench = Wrench {
            force_n: [
                -g.planar_damping_n_s_m * v.x,
                -g.planar_damping_n_s_m * v.y,
                mass * GRAVITY_M_S2 + g.height_n_m * (nominal_m - measured_m)
                    - g.height_damping_n_s_m * v.z,
            ],
            torque_nm: [tilt_x, tilt_y, -g.yaw_damping_nm_s_rad * w.z],
        };
        let points: Vec<[f32; 3]> = feet_world.iter().map(|p| (*p - com).to_array()).collect();
        let forces = distribute(&wrench, &points, g.friction, g.min_normal_n);

        let mut targets = WALKING_POSE_RAD;
        for (l, &leg) in LEGS.iter().enumerate() {
            fold_load(world, &q, leg, forces[l], g.max_offset_rad, &mut targets);
        }
        BalanceTick {
            targets,
            foot_forces_n: core::array::from_fn(|l| forces[l]),
            wrench,
        }
    }

    /// [`Self::tick`]'s targets as the walking teacher's raw action (hips, thighs, calves:
    /// `(target - offset) / 0.1`); the controller clips it to +-10.
    pub fn action(&self, world: &SimWorld) -> [f32; 12] {
        let t = self.tick(world).targets;
        core::array::from_fn(|i| {
            let j = WALKING_JOINTS[i];
            (t[j] - WALKING_POSE_RAD[j]) / WALKING_ACTION_SCALE
        })
    }

    /// The mode this expert drives in.
    pub const MODE: LocomotionMode = LocomotionMode::Walking;
}
