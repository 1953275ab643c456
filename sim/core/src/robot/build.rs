//! Building the robot into a rapier3d multibody.

use controller::layout::{JOINTS, JointKind, LEGS, NUM_JOINTS, NUM_LEGS};
use rapier3d::math::{Pose, Vector};
use rapier3d::prelude::*;

use super::model::{ColliderModel, JointModel, RobotModel, ShapeModel};

/// What a robot collider is, for contact sensing and terminations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ColliderRole {
    /// The base box.
    Base,
    /// Seat or backrest.
    Chair,
    /// The passenger's torso.
    Passenger,
    /// A thigh (upper1 link) of leg `n`.
    Thigh(usize),
    /// The foot of leg `n`.
    Foot(usize),
    /// The knee wheel of leg `n`.
    Wheel(usize),
}

fn role_of(link: &str) -> Option<ColliderRole> {
    let leg = LEGS.iter().position(|l| link.starts_with(l.name()));
    Some(match (link, leg) {
        ("base", _) => ColliderRole::Base,
        ("chair", _) => ColliderRole::Chair,
        ("passenger", _) => ColliderRole::Passenger,
        (l, Some(n)) if l.ends_with("_upper1_link") => ColliderRole::Thigh(n),
        (l, Some(n)) if l.ends_with("_foot") => ColliderRole::Foot(n),
        (l, Some(n)) if l.ends_with("_wheel_link") => ColliderRole::Wheel(n),
        _ => return None,
    })
}

/// Collision group of the robot; it collides with the terrain only (no self-collision, as the
/// reference: REFERENCE 1.4).
pub const ROBOT_GROUP: Group = Group::GROUP_1;
/// Collision group of the terrain.
pub const TERRAIN_GROUP: Group = Group::GROUP_2;
/// Friction of every robot collider (REFERENCE 6: static 0.8, dynamic 0.6; rapier has one
/// coefficient, combined by multiplication with the terrain's 1.0).
pub const ROBOT_FRICTION: f32 = 0.8;

/// Handles of one robot in a world.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct RobotHandles {
    /// The base body (root of the multibody).
    pub base: RigidBodyHandle,
    /// Every body, in [`RobotModel::bodies`] order.
    pub bodies: Vec<RigidBodyHandle>,
    /// The multibody joint of each layout joint.
    pub joints: [MultibodyJointHandle; NUM_JOINTS],
    /// Each robot collider and its role.
    pub colliders: Vec<(ColliderHandle, ColliderRole)>,
    /// Foot colliders per leg.
    pub feet: [ColliderHandle; NUM_LEGS],
    /// Wheel colliders per leg.
    pub wheels: [ColliderHandle; NUM_LEGS],
}

fn collider_of(c: &ColliderModel, wheel_as_ball: bool) -> ColliderBuilder {
    let builder = match c.shape {
        ShapeModel::Cuboid { half_extents: h } => ColliderBuilder::cuboid(h.x, h.y, h.z),
        ShapeModel::Ball { radius } => ColliderBuilder::ball(radius),
        // Wheels are balls of the wheel radius: the wheel joint still only spins about its axis, so
        // the contact rolls like a wheel; a ball contact is cheaper and smoother than a cylinder's
        // rim edge (docs/design.md, "Simulation choices").
        ShapeModel::Cylinder { radius, .. } if wheel_as_ball => ColliderBuilder::ball(radius),
        // rapier's capsule/cylinder axis is y; the URDF's is z.
        ShapeModel::Cylinder {
            radius,
            half_length,
        } => ColliderBuilder::capsule_z(half_length, radius),
    };
    let pose = match c.shape {
        ShapeModel::Cylinder { .. } if wheel_as_ball => Pose::from_translation(c.pose.translation),
        _ => c.pose,
    };
    builder
        .position(pose)
        .density(0.0)
        .friction(ROBOT_FRICTION)
        .friction_combine_rule(CoefficientCombineRule::Multiply)
        .restitution(0.0)
        .collision_groups(InteractionGroups::new(
            ROBOT_GROUP,
            TERRAIN_GROUP,
            InteractionTestMode::And,
        ))
}

/// Reflected rotor inertia of each geared wheel hub motor about its spin axis, kg m^2 (about 1e-4
/// kg m^2 of rotor through a 20:1 reduction, squared), put on the wheel joint's degree of freedom as
/// armature (MuJoCo's term; rapier 0.34+ `Multibody::armature_mut`), not into the wheel link, whose
/// URDF inertia is the bare 0.7 kg disc's: folded into the link it broke the inertia triangle
/// inequality and swung with every leg. Without it the disc is 77 times lighter than the
/// quarter-robot it rolls, and rapier's multibody motor row (not warm-started) cannot deliver the
/// wheel torque through the tyre within the solver iterations (the scripted climb of the 0.4 slope
/// ran at 0.431 m/s for 0.5 commanded; `sim/experts/tests/wheeled.rs`).
pub const WHEEL_ROTOR_INERTIA_KGM2: f32 = 0.0465;

/// Mass changes for one episode (domain randomisation, REFERENCE 6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassRandomisation {
    /// Passenger mass, kg (nominal 50, range 30-60).
    pub passenger_kg: f32,
    /// Mass added to the base body, kg (range -1..3); inertia scales with the mass.
    pub base_added_kg: f32,
}

impl Default for MassRandomisation {
    fn default() -> Self {
        Self {
            passenger_kg: 50.0,
            base_added_kg: 0.0,
        }
    }
}

/// Whether `kind` is a joint that the walking-only robot locks (`PhysicsConfig::locked_wheel_joints`).
pub fn locked_in_walking_model(kind: JointKind) -> bool {
    matches!(kind, JointKind::Upper2 | JointKind::Wheel)
}

/// Inserts the robot with its base at `base_pose` and every joint at zero. The multibody's root is the
/// base; joints have no contacts; bodies never sleep. With `lock_wheel_joints` the steering and wheel
/// joints are fixed joints at zero (the walking-only robot).
pub fn build_robot(
    world: &mut PhysicsWorld,
    model: &RobotModel,
    base_pose: Pose,
    masses: MassRandomisation,
    lock_wheel_joints: bool,
) -> RobotHandles {
    let mut bodies = Vec::with_capacity(model.bodies.len());
    let mut poses: Vec<Pose> = Vec::with_capacity(model.bodies.len());
    let mut colliders = Vec::new();
    let mut feet = [ColliderHandle::invalid(); NUM_LEGS];
    let mut wheels = [ColliderHandle::invalid(); NUM_LEGS];
    let mut joints = [MultibodyJointHandle::invalid(); NUM_JOINTS];
    for body in &model.bodies {
        let mut mp = body.mass_properties;
        let pose = match (body.parent, &body.joint) {
            (Some(p), Some(j)) => poses[p] * Pose::from_translation(j.origin_m),
            _ => {
                let base_mass = mp.mass();
                mp.set_mass(base_mass + masses.base_added_kg, true);
                let mut passenger = model.passenger;
                passenger.set_mass(masses.passenger_kg, true);
                mp += passenger;
                base_pose
            }
        };
        let rb = RigidBodyBuilder::dynamic()
            .pose(pose)
            .additional_mass_properties(mp)
            .can_sleep(false)
            .linear_damping(0.0)
            .angular_damping(0.0);
        let handle = world.bodies.insert(rb);
        let mut cols: Vec<&ColliderModel> = body.colliders.iter().collect();
        if body.parent.is_none() {
            cols.extend(model.passenger_colliders.iter());
        }
        for c in cols {
            let Some(role) = role_of(&c.link) else {
                continue;
            };
            let wheel = matches!(role, ColliderRole::Wheel(_));
            let ch = world.colliders.insert_with_parent(
                collider_of(c, wheel),
                handle,
                &mut world.bodies,
            );
            match role {
                ColliderRole::Foot(n) => feet[n] = ch,
                ColliderRole::Wheel(n) => wheels[n] = ch,
                _ => {}
            }
            colliders.push((ch, role));
        }
        if let (Some(p), Some(j)) = (body.parent, &body.joint) {
            joints[j.layout_index] = insert_joint(world, bodies[p], handle, j, lock_wheel_joints);
        }
        bodies.push(handle);
        poses.push(pose);
    }
    add_wheel_armature(world, &joints);
    RobotHandles {
        base: bodies[0],
        bodies,
        joints,
        colliders,
        feet,
        wheels,
    }
}

/// Joins `child` to `parent` by `j`: a revolute joint with a force-based motor at the effort limit
/// and the joint's limits, or, with `lock_wheel_joints` and a steering or wheel joint, a fixed joint.
fn insert_joint(
    world: &mut PhysicsWorld,
    parent: RigidBodyHandle,
    child: RigidBodyHandle,
    j: &JointModel,
    lock_wheel_joints: bool,
) -> MultibodyJointHandle {
    let spec = &JOINTS[j.layout_index];
    if lock_wheel_joints && locked_in_walking_model(spec.kind) {
        let joint = FixedJointBuilder::new()
            .local_frame1(Pose::from_translation(j.origin_m))
            .contacts_enabled(false);
        return world
            .multibody_joints
            .insert(parent, child, joint, true)
            .expect("a tree of revolute and fixed joints is a valid multibody");
    }
    let mut joint = RevoluteJointBuilder::new(j.axis)
        .local_anchor1(j.origin_m)
        .local_anchor2(Vector::ZERO)
        .contacts_enabled(false)
        .motor_model(MotorModel::ForceBased)
        .motor_max_force(spec.effort_limit_nm);
    if let Some(limits) = j.limits_rad {
        joint = joint.limits(limits);
    }
    world
        .multibody_joints
        .insert(parent, child, joint, true)
        .expect("a tree of revolute joints is a valid multibody")
}

/// The wheels' rotor inertia as armature on their degrees of freedom (a locked wheel has none).
fn add_wheel_armature(world: &mut PhysicsWorld, joints: &[MultibodyJointHandle; NUM_JOINTS]) {
    for (i, spec) in JOINTS.iter().enumerate() {
        if spec.kind != JointKind::Wheel {
            continue;
        }
        if let Some((mb, link)) = world.multibody_joints.get_mut(joints[i])
            && let Some(dof) = mb
                .link(link)
                .filter(|l| l.joint().ndofs() == 1)
                .map(|l| l.assembly_id())
        {
            mb.armature_mut()[dof] = WHEEL_ROTOR_INERTIA_KGM2;
        }
    }
}
