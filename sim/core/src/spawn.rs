//! Placing the robot on the ground in a posture, and the hold command for a posture.

use controller::frame::ActuatorFrame;
use controller::layout::{
    JOINTS, LocomotionMode, NUM_JOINTS, NUM_POSITION_JOINTS, WALKING_POSE_RAD, WHEELED_POSE_RAD,
};
use controller::status::Status;
use rapier3d::math::{Pose, Rotation, Vector};

use crate::world::SimWorld;

/// Clearance between the lowest foot or wheel and the ground at spawn, m.
pub const SPAWN_CLEARANCE_M: f32 = 0.005;

/// The posture of a mode (REFERENCE 1.7).
pub fn posture(mode: LocomotionMode) -> [f32; NUM_JOINTS] {
    match mode {
        LocomotionMode::Walking => WALKING_POSE_RAD,
        LocomotionMode::Wheeled => WHEELED_POSE_RAD,
    }
}

/// An actuator frame holding the position joints at `q[..16]` with zero wheel speed, layout gains.
pub fn hold_frame(q: &[f32; NUM_JOINTS], mode: LocomotionMode) -> ActuatorFrame {
    let mut targets = *q;
    targets[NUM_POSITION_JOINTS..].fill(0.0);
    actuator_frame(&targets, mode)
}

/// An actuator frame with `targets` in the controller's convention (rad for joints `0..16`, rad/s
/// for the wheels) and the layout's gains.
pub fn actuator_frame(targets: &[f32; NUM_JOINTS], mode: LocomotionMode) -> ActuatorFrame {
    let mut position_target_rad = [0.0; NUM_POSITION_JOINTS];
    position_target_rad.copy_from_slice(&targets[..NUM_POSITION_JOINTS]);
    let mut wheel_velocity_target_rad_s = [0.0; NUM_JOINTS - NUM_POSITION_JOINTS];
    wheel_velocity_target_rad_s.copy_from_slice(&targets[NUM_POSITION_JOINTS..]);
    ActuatorFrame {
        seq: 0,
        position_target_rad,
        wheel_velocity_target_rad_s,
        kp_nm_rad: JOINTS.map(|j| j.kp_nm_rad),
        kd_nm_s_rad: JOINTS.map(|j| j.kd_nm_s_rad),
        status: Status::running(mode),
    }
}

/// World position and radius of each foot and wheel ball, from the bodies' poses (collider poses
/// are only refreshed by a physics step).
pub fn contact_balls(world: &SimWorld) -> Vec<(Vector, f32)> {
    world
        .robot
        .feet
        .iter()
        .chain(&world.robot.wheels)
        .filter_map(|h| {
            let c = world.physics.colliders.get(*h)?;
            let body = world.physics.bodies.get(c.parent()?)?;
            let r = c.shape().as_ball().map_or(0.0, |b| b.radius);
            let pos = body.position() * c.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY);
            Some((pos.translation, r))
        })
        .collect()
}

/// Puts the robot at (x, y) with yaw `yaw_rad`, joints at `q`, its lowest foot or wheel
/// [`SPAWN_CLEARANCE_M`] above the terrain under it.
pub fn place_on_ground(world: &mut SimWorld, x: f32, y: f32, yaw_rad: f32, q: &[f32; NUM_JOINTS]) {
    let probe_z = 2.0;
    let pose = Pose::from_parts(
        Vector::new(x, y, probe_z),
        Rotation::from_rotation_z(yaw_rad),
    );
    world.reset_robot(pose, q);
    let lift = contact_balls(world)
        .iter()
        .map(|(p, r)| world.terrain.height_at(p.x, p.y) - (p.z - r))
        .fold(f32::NEG_INFINITY, f32::max);
    let pose = Pose::from_parts(
        Vector::new(x, y, probe_z + lift + SPAWN_CLEARANCE_M),
        Rotation::from_rotation_z(yaw_rad),
    );
    world.reset_robot(pose, q);
}

/// A world on `terrain` with the robot in `mode`'s posture on the ground at `(x, y, yaw)`, carrying
/// `masses`, before any command (the controller under test sends the first).
pub fn world_at(
    model: &crate::robot::RobotModel,
    terrain: crate::terrain::Terrain,
    mode: LocomotionMode,
    at: [f32; 3],
    masses: crate::robot::MassRandomisation,
    physics: crate::world::PhysicsConfig,
) -> SimWorld {
    let q = posture(mode);
    let mut w = SimWorld::new(model, terrain, Pose::IDENTITY, &q, masses, physics);
    place_on_ground(&mut w, at[0], at[1], at[2], &q);
    w
}

/// A world with the robot standing in `mode`'s posture at `(x, y, yaw)` on `terrain`, holding it
/// with the layout's gains (nominal masses).
pub fn standing_world(
    model: &crate::robot::RobotModel,
    terrain: crate::terrain::Terrain,
    mode: LocomotionMode,
    at: [f32; 3],
    physics: crate::world::PhysicsConfig,
) -> SimWorld {
    let masses = crate::robot::MassRandomisation::default();
    let mut w = world_at(model, terrain, mode, at, masses, physics);
    w.set_command(hold_frame(&posture(mode), mode));
    w
}

/// A world with the robot in `mode`'s posture on flat ground at the origin, with the given masses
/// and the default physics, before any command (the controller under test sends the first).
pub fn flat_world(
    model: &crate::robot::RobotModel,
    mode: LocomotionMode,
    masses: crate::robot::MassRandomisation,
) -> SimWorld {
    let terrain = crate::terrain::Terrain::flat();
    let physics = crate::world::PhysicsConfig::default();
    world_at(model, terrain, mode, [0.0; 3], masses, physics)
}

/// The controller running `policy` from `mode` (a student starts there; a teacher stays in its own)
/// in closed loop with [`flat_world`]: the given passenger masses, the reference's passenger
/// disturbance, `noise` on the sensors, every random stream seeded from `seed`.
pub fn flat_closed_loop<'p>(
    model: &crate::robot::RobotModel,
    policy: &'p crate::policy_io::PolicyData,
    mode: LocomotionMode,
    masses: crate::robot::MassRandomisation,
    noise: crate::sensors::SensorNoise,
    seed: u64,
) -> crate::closed_loop::ClosedLoop<'p> {
    crate::closed_loop::ClosedLoop::new(
        flat_world(model, mode, masses),
        controller::Controller::new(policy.policy()).with_initial_mode(mode),
        noise,
        crate::passenger::PassengerConfig::REFERENCE,
        seed,
    )
}
