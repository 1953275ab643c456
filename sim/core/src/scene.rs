//! The world as a viewer draws it: the robot's links as the URDF's collision primitives, each in
//! its body's frame and posed every tick, and the terrain as one triangle mesh in the world frame.
//!
//! Both the lab's recorder (`sim::record`, Rerun) and the environments' software renderer read the
//! world through this module, so the two show the same robot. The primitives are the URDF's, not
//! rapier's stand-ins: a wheel is drawn as its cylinder (rapier rolls it as a ball) and a
//! cylindrical link as a cylinder (rapier collides it as a capsule; `docs/design.md`, "Simulation
//! choices").

use rapier3d::math::{Pose, Vector};
use rapier3d::prelude::*;

use crate::robot::{ColliderModel, RobotModel, ShapeModel, TERRAIN_GROUP};
use crate::world::SimWorld;

/// A rigid transform as a viewer takes it: translation (m) and unit quaternion `[x, y, z, w]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Translation, m.
    pub translation_m: [f32; 3],
    /// Rotation as a unit quaternion, `[x, y, z, w]`.
    pub rotation_xyzw: [f32; 4],
}

impl Placement {
    /// The placement of a rapier pose.
    pub fn of(pose: &Pose) -> Self {
        let t = pose.translation;
        let q = pose.rotation;
        Self {
            translation_m: [t.x, t.y, t.z],
            rotation_xyzw: [q.x, q.y, q.z, q.w],
        }
    }

    /// Applies the placement to a point.
    pub fn apply(&self, p: [f32; 3]) -> [f32; 3] {
        let pose = self.pose();
        let v = pose.transform_point(Vector::new(p[0], p[1], p[2]));
        [v.x, v.y, v.z]
    }

    fn pose(&self) -> Pose {
        let [x, y, z, w] = self.rotation_xyzw;
        Pose::from_parts(
            Vector::from(self.translation_m),
            Rotation::from_xyzw(x, y, z, w),
        )
    }
}

/// A collision primitive of a link, in the URDF's conventions (cylinders along their local z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    /// A box, by its half extents, m.
    Box {
        /// Half extents along x, y, z, m.
        half_extents_m: [f32; 3],
    },
    /// A ball, m.
    Ball {
        /// Radius, m.
        radius_m: f32,
    },
    /// A cylinder along its local z axis, m.
    Cylinder {
        /// Radius, m.
        radius_m: f32,
        /// Half length, m.
        half_length_m: f32,
    },
}

/// What a shape of the robot is, for colouring and for naming it in a recording.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShapeKind {
    /// The base box, the chair and the leg links.
    Structure,
    /// A foot.
    Foot,
    /// A knee wheel.
    Wheel,
    /// The passenger (rigid with the base).
    Passenger,
}

/// One primitive of one link, placed in the link's (body's) frame.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkShape {
    /// Index of the body in [`RobotModel::bodies`] (and `SimWorld::robot.bodies`).
    pub body: usize,
    /// The URDF link's name.
    pub link: String,
    /// What the shape is.
    pub kind: ShapeKind,
    /// The primitive's placement in its body's frame.
    pub local: Placement,
    /// The primitive.
    pub primitive: Primitive,
}

/// Every collision primitive of the robot, body by body, the passenger's on the base (body 0).
pub fn robot_shapes(model: &RobotModel) -> Vec<LinkShape> {
    let shape = |body: usize, c: &ColliderModel, passenger: bool| LinkShape {
        body,
        link: c.link.clone(),
        kind: if passenger {
            ShapeKind::Passenger
        } else {
            kind_of(&c.link)
        },
        local: Placement::of(&c.pose),
        primitive: match c.shape {
            ShapeModel::Cuboid { half_extents: h } => Primitive::Box {
                half_extents_m: [h.x, h.y, h.z],
            },
            ShapeModel::Ball { radius } => Primitive::Ball { radius_m: radius },
            ShapeModel::Cylinder {
                radius,
                half_length,
            } => Primitive::Cylinder {
                radius_m: radius,
                half_length_m: half_length,
            },
        },
    };
    let mut out: Vec<LinkShape> = model
        .bodies
        .iter()
        .enumerate()
        .flat_map(|(i, b)| b.colliders.iter().map(move |c| (i, c)))
        .map(|(i, c)| shape(i, c, false))
        .collect();
    out.extend(model.passenger_colliders.iter().map(|c| shape(0, c, true)));
    out
}

fn kind_of(link: &str) -> ShapeKind {
    if link.ends_with("_foot") {
        ShapeKind::Foot
    } else if link.ends_with("_wheel_link") {
        ShapeKind::Wheel
    } else if link == "passenger" {
        ShapeKind::Passenger
    } else {
        ShapeKind::Structure
    }
}

/// The world placement of every robot body this tick, in [`RobotModel::bodies`] order.
pub fn body_placements(world: &SimWorld) -> Vec<Placement> {
    world
        .robot
        .bodies
        .iter()
        .map(|h| Placement::of(world.physics.bodies[*h].position()))
        .collect()
}

/// A triangle mesh in the world frame, m; triangles wind counter-clockwise seen from outside.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions, m.
    pub vertices_m: Vec<[f32; 3]>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// Per-vertex normals: the area-weighted mean of the normals of the triangles around each
    /// vertex (up where a vertex has none).
    pub fn vertex_normals(&self) -> Vec<[f32; 3]> {
        let mut sum = vec![Vector::ZERO; self.vertices_m.len()];
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| Vector::from(self.vertices_m[i as usize]));
            let n = (b - a).cross(c - a);
            for i in t {
                sum[*i as usize] += n;
            }
        }
        sum.into_iter()
            .map(|n| {
                let n = n.try_normalize().unwrap_or(Vector::Z);
                [n.x, n.y, n.z]
            })
            .collect()
    }

    fn append(&mut self, vertices: impl IntoIterator<Item = Vector>, triangles: &[[u32; 3]]) {
        let base = self.vertices_m.len() as u32;
        self.vertices_m
            .extend(vertices.into_iter().map(|v| [v.x, v.y, v.z]));
        self.triangles
            .extend(triangles.iter().map(|t| t.map(|i| i + base)));
    }
}

/// A terrain column as a box, world frame, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerrainBox {
    /// Centre, m.
    pub center_m: [f32; 3],
    /// Half extents, m.
    pub half_extents_m: [f32; 3],
}

/// The terrain's colliders as a viewer draws them: its columns (steps, boxes, flat ground) as boxes
/// and its height fields (rough ground, slopes, roads) as one mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TerrainShapes {
    /// Columns, each from below the ground to its top.
    pub boxes: Vec<TerrainBox>,
    /// Every height field's triangles, world frame.
    pub fields: TriangleMesh,
}

impl TerrainShapes {
    /// Boxes and fields as one mesh.
    pub fn to_mesh(&self) -> TriangleMesh {
        let mut mesh = self.fields.clone();
        for b in &self.boxes {
            let (vertices, triangles) = Cuboid::new(Vector::from(b.half_extents_m)).to_trimesh();
            let centre = Vector::from(b.center_m);
            mesh.append(vertices.into_iter().map(|v| v + centre), &triangles);
        }
        mesh
    }
}

/// The terrain's colliders. Columns wholly outside `bounds_m` (`[min_x, min_y, max_x, max_y]`)
/// are left out and the others cut to it, so the course's 20 m surround does not fill a view.
pub fn terrain_shapes(world: &SimWorld, bounds_m: Option<[f32; 4]>) -> TerrainShapes {
    let mut out = TerrainShapes::default();
    for (_, collider) in world.physics.colliders.iter() {
        if collider.collision_groups().memberships != TERRAIN_GROUP {
            continue;
        }
        let pose = collider.position();
        let shape = collider.shape();
        if let Some(cuboid) = shape.as_cuboid() {
            let mut lo = pose.translation - cuboid.half_extents;
            let mut hi = pose.translation + cuboid.half_extents;
            if let Some([x0, y0, x1, y1]) = bounds_m {
                lo.x = lo.x.max(x0);
                lo.y = lo.y.max(y0);
                hi.x = hi.x.min(x1);
                hi.y = hi.y.min(y1);
                if lo.x >= hi.x || lo.y >= hi.y {
                    continue;
                }
            }
            let (c, h) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
            out.boxes.push(TerrainBox {
                center_m: [c.x, c.y, c.z],
                half_extents_m: [h.x, h.y, h.z],
            });
        } else if let Some(field) = shape.as_heightfield() {
            let (vertices, triangles) = field.to_trimesh();
            out.fields.append(
                vertices.into_iter().map(|v| pose.transform_point(v)),
                &triangles,
            );
        }
    }
    out
}

/// The mesh of one primitive in its own frame (boxes exact, round shapes with `segments` sides).
pub fn primitive_mesh(primitive: &Primitive, segments: u32) -> TriangleMesh {
    let mut mesh = TriangleMesh::default();
    let (vertices, triangles) = match *primitive {
        Primitive::Box { half_extents_m } => Cuboid::new(Vector::from(half_extents_m)).to_trimesh(),
        Primitive::Ball { radius_m } => Ball::new(radius_m).to_trimesh(segments, segments / 2),
        // parry's cylinder runs along y; the URDF's along z.
        Primitive::Cylinder {
            radius_m,
            half_length_m,
        } => {
            let (v, t) = Cylinder::new(half_length_m, radius_m).to_trimesh(segments);
            let y_to_z = Rotation::from_rotation_x(core::f32::consts::FRAC_PI_2);
            (v.into_iter().map(|p| y_to_z * p).collect(), t)
        }
    };
    mesh.append(vertices, &triangles);
    mesh
}
