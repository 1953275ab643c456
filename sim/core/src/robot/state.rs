//! Reading joint state from, and writing motor commands and poses to, the robot's multibody.

use controller::frame::ActuatorFrame;
use controller::layout::{JOINTS, NUM_JOINTS, NUM_POSITION_JOINTS};
use rapier3d::math::Pose;
use rapier3d::prelude::*;

use super::build::RobotHandles;

/// Joint angle (rad) and rate (rad/s) of every layout joint.
pub fn joint_state(
    world: &PhysicsWorld,
    robot: &RobotHandles,
) -> ([f32; NUM_JOINTS], [f32; NUM_JOINTS]) {
    let mut q = [0.0; NUM_JOINTS];
    let mut qd = [0.0; NUM_JOINTS];
    for (i, h) in robot.joints.iter().enumerate() {
        if let Some((mb, link_id)) = world.multibody_joints.get(*h)
            && let Some(link) = mb.link(link_id)
            && link.joint().ndofs() == 1
        {
            // A revolute joint's one free axis is its local AngX: coordinate 3. A locked joint (the
            // walking-only robot) has none and reads 0.
            q[i] = link.joint().coords()[3];
            qd[i] = mb.joint_velocity(link)[0];
        }
    }
    (q, qd)
}

/// Sets every joint's motor from the actuator frame, with the DC-motor torque limits at the current
/// joint rates (`JointSpec::torque_limit_nm`). Call once per physics step. Returns the torque each
/// drive applies by its PD law, N m, which is what its current sensor reads: zero for a dead drive
/// and for a locked joint of the walking-only robot, the PD law's for a jammed one (its motor
/// pushes against the jam).
pub fn apply_motors(
    world: &mut PhysicsWorld,
    robot: &RobotHandles,
    cmd: &ActuatorFrame,
    faults: &[JointFault; NUM_JOINTS],
) -> [f32; NUM_JOINTS] {
    let (q, qd) = joint_state(world, robot);
    let targets = cmd.targets();
    let mut torque_nm = [0.0; NUM_JOINTS];
    for (i, h) in robot.joints.iter().enumerate() {
        let spec = &JOINTS[i];
        let Some((mb, link_id)) = world.multibody_joints.get_mut(*h) else {
            continue;
        };
        let Some(link) = mb.link_mut(link_id) else {
            continue;
        };
        if link.joint().ndofs() == 0 {
            continue; // a locked joint of the walking-only robot takes no command
        }
        let (kp, kd) = (cmd.kp_nm_rad[i], cmd.kd_nm_s_rad[i]);
        let push = spec.pd_torque_nm(targets[i], kp, kd, q[i], qd[i]);
        // rapier's motor force limit is symmetric: it is set from the direction the PD law pushes.
        let limit = spec.torque_limit_nm(qd[i], push >= 0.0);
        let torque = push.max(-limit).min(limit);
        let data = &mut link.joint.data;
        match faults[i] {
            JointFault::Healthy => {}
            // A dead drive gives no torque at all (zero gains alone leave rapier's motor stiff).
            JointFault::NoTorque => {
                data.set_motor_max_force(JointAxis::AngX, 0.0);
                continue;
            }
            JointFault::Stuck { at_rad } => {
                if i < NUM_POSITION_JOINTS {
                    data.set_motor_position(
                        JointAxis::AngX,
                        at_rad,
                        STUCK_KP_NM_RAD,
                        STUCK_KD_NM_S_RAD,
                    );
                } else {
                    data.set_motor_velocity(JointAxis::AngX, 0.0, STUCK_KD_NM_S_RAD);
                }
                data.set_motor_max_force(
                    JointAxis::AngX,
                    STUCK_EFFORT_FACTOR * spec.effort_limit_nm,
                );
                torque_nm[i] = torque;
                continue;
            }
        }
        if i < NUM_POSITION_JOINTS {
            data.set_motor_position(JointAxis::AngX, targets[i], kp, kd);
        } else {
            data.set_motor_velocity(JointAxis::AngX, targets[i], kd);
        }
        data.set_motor_max_force(JointAxis::AngX, limit);
        torque_nm[i] = torque;
    }
    torque_nm
}

/// A joint's drive failure, injected into the simulation (the controller is not told).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum JointFault {
    /// The drive follows its commands.
    #[default]
    Healthy,
    /// The drive gives no torque: the joint swings freely (a dead motor or a cut cable).
    NoTorque,
    /// The joint is jammed at `at_rad` (a seized gearbox or an engaged brake), a wheel at standstill,
    /// holding up to `STUCK_EFFORT_FACTOR` times its effort limit whatever it is commanded.
    Stuck {
        /// Where the joint is held, rad (ignored for a wheel).
        at_rad: f32,
    },
}

/// Stiffness of a jammed joint, N m/rad: ten times the stiffest drive's
/// (`controller::layout::JOINTS`).
pub const STUCK_KP_NM_RAD: f32 = 10_000.0;
/// Damping of a jammed joint, N m s/rad.
pub const STUCK_KD_NM_S_RAD: f32 = 100.0;
/// A jammed joint holds up to this many times its drive's effort limit.
pub const STUCK_EFFORT_FACTOR: f32 = 5.0;

/// Puts the robot at `base_pose` with joint angles `q`, every velocity zero (a direct state write:
/// the cheap episode reset).
pub fn set_robot_state(
    world: &mut PhysicsWorld,
    robot: &RobotHandles,
    base_pose: Pose,
    q: &[f32; NUM_JOINTS],
) {
    let (current, _) = joint_state(world, robot);
    if let Some(rb) = world.bodies.get_mut(robot.base) {
        rb.set_position(base_pose, true);
        rb.set_linvel(Vector::ZERO, true);
        rb.set_angvel(Vector::ZERO, true);
    }
    // Every layout joint is a one-DOF link of the multibody; its DOF index is the link's assembly id.
    let dofs: Vec<Option<usize>> = robot
        .joints
        .iter()
        .map(|h| {
            world
                .multibody_joints
                .get(*h)
                .and_then(|(mb, l)| mb.link(l))
                .filter(|l| l.joint().ndofs() == 1)
                .map(|l| l.assembly_id())
        })
        .collect();
    let Some((mb, _)) = world.multibody_joints.get_mut(robot.joints[0]) else {
        return;
    };
    let mut disp = vec![0.0; mb.ndofs()];
    for (i, dof) in dofs.iter().enumerate() {
        if let Some(d) = dof.filter(|&d| d < disp.len()) {
            disp[d] = q[i] - current[i];
        }
    }
    mb.apply_displacements(&disp);
    mb.generalized_velocity_mut().fill(0.0);
    mb.forward_kinematics(&world.bodies, true);
    mb.update_rigid_bodies(&mut world.bodies, false);
    for h in &robot.bodies {
        if let Some(rb) = world.bodies.get_mut(*h) {
            rb.set_linvel(Vector::ZERO, true);
            rb.set_angvel(Vector::ZERO, true);
            rb.reset_forces(true);
            rb.reset_torques(true);
        }
    }
}
