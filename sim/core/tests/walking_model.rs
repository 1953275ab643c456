//! The walking-only robot (`PhysicsConfig::locked_wheel_joints`): steering and wheel joints fixed,
//! 18 degrees of freedom instead of 26, and in walking the same robot as the full one, which holds
//! those joints at 0 and brakes the wheels. (The policy-level check, the walking teacher's
//! evaluation on both, is in the README's training-throughput section.)

use controller::layout::{JOINTS, JointKind, LEGS, LocomotionMode, joint_index};
use sim_core::robot::{RobotModel, default_urdf_path, locked_in_walking_model};
use sim_core::spawn::{actuator_frame, posture, standing_world};
use sim_core::terrain::Terrain;
use sim_core::world::{PhysicsConfig, SimWorld};

fn locked() -> PhysicsConfig {
    PhysicsConfig {
        locked_wheel_joints: true,
        ..PhysicsConfig::default()
    }
}

fn world(physics: PhysicsConfig) -> SimWorld {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    standing_world(
        &model,
        Terrain::flat(),
        LocomotionMode::Walking,
        [0.0; 3],
        physics,
    )
}

fn dofs(w: &SimWorld) -> usize {
    w.physics
        .multibody_joints
        .get(w.robot.joints[0])
        .unwrap()
        .0
        .ndofs()
}

#[test]
fn the_walking_only_robot_has_eighteen_degrees_of_freedom() {
    assert_eq!(dofs(&world(PhysicsConfig::default())), 26);
    assert_eq!(dofs(&world(locked())), 18);
}

#[test]
fn it_stands_in_the_walking_posture_as_the_full_robot_does() {
    let (mut full, mut reduced) = (world(PhysicsConfig::default()), world(locked()));
    for _ in 0..500 {
        full.step_tick();
        reduced.step_tick();
    }
    let (pf, pr) = (
        full.base_pose().translation,
        reduced.base_pose().translation,
    );
    let (qf, _) = full.joint_state();
    let (qr, _) = reduced.joint_state();
    println!(
        "after 10 s: base {:?} against {:?}; calf {:.4} against {:.4} rad",
        pf,
        pr,
        qf[joint_index(JointKind::Lower, LEGS[0])],
        qr[joint_index(JointKind::Lower, LEGS[0])]
    );
    assert!((pf - pr).length() < 0.003, "{pf:?} against {pr:?}");
    for (i, j) in JOINTS.iter().enumerate() {
        match j.kind {
            // The full robot's held steering stays within a hair of the locked one's 0.
            JointKind::Upper2 => assert!(qf[i].abs() < 0.01 && qr[i] == 0.0, "{}", j.name),
            JointKind::Wheel => assert_eq!(qr[i], 0.0, "{}", j.name),
            _ => assert!(
                (qf[i] - qr[i]).abs() < 0.01,
                "{}: {} {}",
                j.name,
                qf[i],
                qr[i]
            ),
        }
    }
}

#[test]
fn locked_joints_read_zero_and_take_no_command() {
    let mut w = world(locked());
    let mut q = posture(LocomotionMode::Walking);
    for (i, j) in JOINTS.iter().enumerate() {
        if locked_in_walking_model(j.kind) {
            q[i] = 0.5; // a steering angle, a wheel speed: both ignored
        }
    }
    w.set_command(actuator_frame(&q, LocomotionMode::Walking));
    for _ in 0..50 {
        w.step_tick();
    }
    let (q_now, qd) = w.joint_state();
    for (i, j) in JOINTS.iter().enumerate() {
        if locked_in_walking_model(j.kind) {
            assert_eq!((q_now[i], qd[i]), (0.0, 0.0), "{}", j.name);
        }
    }
    assert!(w.is_finite());
}
