//! The robot read from URDF into bodies that rapier can simulate: fixed links merged into their
//! parents (chair and passenger into the base, feet into the calves), one body per moving joint.

use std::path::{Path, PathBuf};

use controller::layout::{JOINTS, JointKind, NUM_JOINTS};
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::prelude::MassProperties;

use crate::error::SimError;

/// `quadruped_wheelchair.urdf` in the fixtures folder ([`crate::fixtures::dir`]).
pub fn default_urdf_path() -> PathBuf {
    crate::fixtures::path("quadruped_wheelchair.urdf")
}

/// A collision shape in its body's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShapeModel {
    /// Box with half extents, m.
    Cuboid {
        /// Half extents along x, y, z, m.
        half_extents: Vector,
    },
    /// Sphere, m.
    Ball {
        /// Radius, m.
        radius: f32,
    },
    /// Cylinder along its local z axis (URDF convention), m.
    Cylinder {
        /// Radius, m.
        radius: f32,
        /// Half length, m.
        half_length: f32,
    },
}

/// A collider of a body, with the URDF link it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct ColliderModel {
    /// Shape.
    pub shape: ShapeModel,
    /// Pose in the body frame.
    pub pose: Pose,
    /// URDF link name.
    pub link: String,
}

/// A moving joint of the layout (revolute or continuous, axis in the child body frame).
#[derive(Clone, Debug, PartialEq)]
pub struct JointModel {
    /// Joint name (equals the layout's name).
    pub name: String,
    /// Index in [`controller::layout::JOINTS`].
    pub layout_index: usize,
    /// Position of the joint (and child body) frame in the parent body frame at zero angle, m.
    pub origin_m: Vector,
    /// Rotation axis, unit, in the joint frame.
    pub axis: Vector,
    /// Lower and upper position limits, rad (`None` for continuous joints).
    pub limits_rad: Option<[f32; 2]>,
    /// Effort limit, N m.
    pub effort_nm: f32,
    /// Velocity limit, rad/s.
    pub velocity_rad_s: f32,
}

/// One rigid body of the multibody.
#[derive(Clone, Debug)]
pub struct BodyModel {
    /// Name of the URDF link that defines the body frame.
    pub name: String,
    /// Mass properties in the body frame (merged links included, passenger excluded).
    pub mass_properties: MassProperties,
    /// Colliders in the body frame.
    pub colliders: Vec<ColliderModel>,
    /// Parent body (index into [`RobotModel::bodies`]); `None` for the base.
    pub parent: Option<usize>,
    /// The joint to the parent; `None` for the base.
    pub joint: Option<JointModel>,
}

/// The robot as rapier bodies: the base first, parents before children.
#[derive(Clone, Debug)]
pub struct RobotModel {
    /// Bodies, base first.
    pub bodies: Vec<BodyModel>,
    /// For each layout joint, the index of its child body.
    pub joint_body: [usize; NUM_JOINTS],
    /// The nominal passenger's mass properties in the base frame (added by the simulator with the
    /// episode's passenger mass).
    pub passenger: MassProperties,
    /// Passenger colliders in the base frame.
    pub passenger_colliders: Vec<ColliderModel>,
}

fn v3(v: &urdf_rs::Vec3) -> Vector {
    Vector::new(v.0[0] as f32, v.0[1] as f32, v.0[2] as f32)
}

fn pose_of(p: &urdf_rs::Pose) -> Pose {
    let [r, pi, y] = p.rpy.0.map(|a| a as f32);
    // URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z: R = Rz Ry Rx.
    let rot =
        Rotation::from_rotation_z(y) * Rotation::from_rotation_y(pi) * Rotation::from_rotation_x(r);
    Pose::from_parts(v3(&p.xyz), rot)
}

fn shape_of(g: &urdf_rs::Geometry, link: &str) -> Result<ShapeModel, SimError> {
    Ok(match g {
        urdf_rs::Geometry::Box { size } => ShapeModel::Cuboid {
            half_extents: v3(size) * 0.5,
        },
        urdf_rs::Geometry::Sphere { radius } => ShapeModel::Ball {
            radius: *radius as f32,
        },
        urdf_rs::Geometry::Cylinder { radius, length } => ShapeModel::Cylinder {
            radius: *radius as f32,
            half_length: *length as f32 * 0.5,
        },
        other => {
            return Err(SimError::RobotModel(format!(
                "link {link}: unsupported geometry {other:?}"
            )));
        }
    })
}

fn link_mass(link: &urdf_rs::Link) -> MassProperties {
    let i = &link.inertial.inertia;
    let inertia = rapier3d::math::Matrix::from_cols_array(&[
        i.ixx as f32,
        i.ixy as f32,
        i.ixz as f32, //
        i.ixy as f32,
        i.iyy as f32,
        i.iyz as f32, //
        i.ixz as f32,
        i.iyz as f32,
        i.izz as f32,
    ]);
    let frame = pose_of(&link.inertial.origin);
    // Inertia given in the inertial frame; express it at the COM in the link frame's axes.
    let rot = rapier3d::math::Matrix::from_quat(frame.rotation);
    let inertia = rot * inertia * rot.transpose();
    MassProperties::with_inertia_matrix(frame.translation, link.inertial.mass.value as f32, inertia)
}

fn colliders_of(link: &urdf_rs::Link, to_body: Pose) -> Result<Vec<ColliderModel>, SimError> {
    link.collision
        .iter()
        .map(|c| {
            Ok(ColliderModel {
                shape: shape_of(&c.geometry, &link.name)?,
                pose: to_body * pose_of(&c.origin),
                link: link.name.clone(),
            })
        })
        .collect()
}

impl RobotModel {
    /// Reads the URDF at `path`.
    pub fn from_urdf_file(path: &Path) -> Result<Self, SimError> {
        let robot = urdf_rs::read_file(path)
            .map_err(|e| SimError::Urdf(format!("{}: {e}", path.display())))?;
        Self::from_urdf(&robot)
    }

    /// Parses the URDF text `urdf` (a robot with no external meshes, as the fixture).
    pub fn from_urdf_str(urdf: &str) -> Result<Self, SimError> {
        let robot = urdf_rs::read_from_string(urdf).map_err(|e| SimError::Urdf(e.to_string()))?;
        Self::from_urdf(&robot)
    }

    /// Builds the model from a parsed URDF; checks it against the controller's layout: the 20
    /// layout joints exist with their kinds, and their limits equal the layout's within 1e-6.
    pub fn from_urdf(robot: &urdf_rs::Robot) -> Result<Self, SimError> {
        let link = |name: &str| {
            robot
                .links
                .iter()
                .find(|l| l.name == name)
                .ok_or_else(|| SimError::RobotModel(format!("no link {name}")))
        };
        let base = link("base")?;
        let mut bodies = vec![BodyModel {
            name: base.name.clone(),
            mass_properties: link_mass(base),
            colliders: colliders_of(base, Pose::IDENTITY)?,
            parent: None,
            joint: None,
        }];
        let mut passenger = MassProperties::default();
        let mut passenger_colliders = Vec::new();
        let mut joint_body = [usize::MAX; NUM_JOINTS];
        // Walk the tree breadth-first from the base; `frames` maps a link to (body, pose in body).
        let mut frames: Vec<(String, usize, Pose)> = vec![(base.name.clone(), 0, Pose::IDENTITY)];
        let mut next = 0;
        while next < frames.len() {
            let (parent_link, parent_body, parent_pose) = frames[next].clone();
            next += 1;
            for j in robot.joints.iter().filter(|j| j.parent.link == parent_link) {
                let child = link(&j.child.link)?;
                let origin = pose_of(&j.origin);
                match j.joint_type {
                    urdf_rs::JointType::Fixed => {
                        let to_body = parent_pose * origin;
                        let mp = link_mass(child).transform_by(&to_body);
                        let cols = colliders_of(child, to_body)?;
                        if child.name == "passenger" {
                            passenger += mp;
                            passenger_colliders.extend(cols);
                        } else {
                            bodies[parent_body].mass_properties += mp;
                            bodies[parent_body].colliders.extend(cols);
                        }
                        frames.push((child.name.clone(), parent_body, to_body));
                    }
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                        let (layout_index, limits_rad) = checked_joint(j, origin, parent_pose)?;
                        let body = bodies.len();
                        joint_body[layout_index] = body;
                        bodies.push(BodyModel {
                            name: child.name.clone(),
                            mass_properties: link_mass(child),
                            colliders: colliders_of(child, Pose::IDENTITY)?,
                            parent: Some(parent_body),
                            joint: Some(JointModel {
                                name: j.name.clone(),
                                layout_index,
                                origin_m: (parent_pose * origin).translation,
                                axis: v3(&j.axis.xyz).normalize(),
                                limits_rad,
                                effort_nm: j.limit.effort as f32,
                                velocity_rad_s: j.limit.velocity as f32,
                            }),
                        });
                        frames.push((child.name.clone(), body, Pose::IDENTITY));
                    }
                    ref other => {
                        return Err(SimError::RobotModel(format!(
                            "joint {}: unsupported type {other:?}",
                            j.name
                        )));
                    }
                }
            }
        }
        if let Some(i) = joint_body.iter().position(|&b| b == usize::MAX) {
            return Err(SimError::RobotModel(format!(
                "layout joint {} missing from the URDF",
                JOINTS[i].name
            )));
        }
        Ok(Self {
            bodies,
            joint_body,
            passenger,
            passenger_colliders,
        })
    }

    /// Total mass with the nominal passenger, kg.
    pub fn total_mass_kg(&self) -> f32 {
        self.bodies
            .iter()
            .map(|b| b.mass_properties.mass())
            .sum::<f32>()
            + self.passenger.mass()
    }
}

impl RobotModel {
    /// Pose of every body in the base frame for joint angles `q`, by forward kinematics over the
    /// model's joint origins and axes (independent of rapier's multibody).
    pub fn body_poses(&self, q: &[f32; NUM_JOINTS]) -> Vec<Pose> {
        let mut poses: Vec<Pose> = Vec::with_capacity(self.bodies.len());
        for body in &self.bodies {
            let pose = match (body.parent, &body.joint) {
                (Some(p), Some(j)) => {
                    poses[p]
                        * Pose::from_parts(
                            j.origin_m,
                            Rotation::from_axis_angle(j.axis, q[j.layout_index]),
                        )
                }
                _ => Pose::IDENTITY,
            };
            poses.push(pose);
        }
        poses
    }

    /// Centres (base frame) and radii of the foot and wheel balls for joint angles `q`: feet first,
    /// then wheels, legs in layout order.
    pub fn contact_balls(&self, q: &[f32; NUM_JOINTS]) -> Vec<(Vector, f32)> {
        let poses = self.body_poses(q);
        let mut feet = Vec::new();
        let mut wheels = Vec::new();
        for (body, pose) in self.bodies.iter().zip(&poses) {
            for c in &body.colliders {
                let r = match c.shape {
                    ShapeModel::Ball { radius } => radius,
                    ShapeModel::Cylinder { radius, .. } if c.link.ends_with("_wheel_link") => {
                        radius
                    }
                    _ => continue,
                };
                let p = (*pose * c.pose).translation;
                if c.link.ends_with("_foot") {
                    feet.push((p, r))
                } else {
                    wheels.push((p, r))
                }
            }
        }
        feet.extend(wheels);
        feet
    }

    /// Height of the base above flat ground when standing level on the lowest foot or wheel at
    /// joint angles `q`, m.
    pub fn standing_height_m(&self, q: &[f32; NUM_JOINTS]) -> f32 {
        self.contact_balls(q)
            .iter()
            .map(|(p, r)| r - p.z)
            .fold(f32::NEG_INFINITY, f32::max)
    }
}

/// The layout index and the position limits (`None` for a wheel) of the moving URDF joint `j`
/// (with its `origin` in a parent body frame at `parent_pose`), checked against the controller's
/// layout: a layout joint of the same kind, limits equal within 1e-6, no rotated frames.
fn checked_joint(
    j: &urdf_rs::Joint,
    origin: Pose,
    parent_pose: Pose,
) -> Result<(usize, Option<[f32; 2]>), SimError> {
    let bad = |why: &str| Err(SimError::RobotModel(format!("joint {}: {why}", j.name)));
    let Some(layout_index) = JOINTS.iter().position(|s| s.name == j.name) else {
        return Err(SimError::RobotModel(format!(
            "joint {} is not in the layout",
            j.name
        )));
    };
    if origin.rotation != Rotation::IDENTITY || parent_pose.rotation != Rotation::IDENTITY {
        return bad("rotated joint frames are not supported");
    }
    let spec = &JOINTS[layout_index];
    let continuous = matches!(j.joint_type, urdf_rs::JointType::Continuous);
    if continuous != (spec.kind == JointKind::Wheel) {
        return bad("kind differs from the layout");
    }
    let limits_rad = (!continuous).then_some([j.limit.lower as f32, j.limit.upper as f32]);
    let close = |a: f32, b: f32| (a - b).abs() <= 1e-6 * b.abs().max(1.0);
    let limits_ok =
        limits_rad.is_none_or(|[lo, hi]| close(lo, spec.lower_rad) && close(hi, spec.upper_rad));
    if !limits_ok
        || !close(j.limit.effort as f32, spec.effort_limit_nm)
        || !close(j.limit.velocity as f32, spec.velocity_limit_rad_s)
    {
        return bad("limits differ from the layout");
    }
    Ok((layout_index, limits_rad))
}
