//! A small software rasteriser of [`crate::scene`]: the robot's primitives and the terrain, flat
//! shaded, z-buffered, seen from a camera that follows the base. It draws the environments'
//! `render()` frames (`render_mode="rgb_array"`) on any machine, with no GPU and no window.
//!
//! One light from above and behind the camera, a sky gradient, triangles clipped at the near plane;
//! no textures, shadows or anti-aliasing. Deterministic: the same world gives the same bytes.

use rapier3d::math::{Rotation, Vector};

use crate::robot::RobotModel;
use crate::scene::{
    LinkShape, ShapeKind, TriangleMesh, body_placements, primitive_mesh, robot_shapes,
    terrain_shapes,
};
use crate::world::SimWorld;

/// How far from the base the terrain is drawn, m.
const TERRAIN_RADIUS_M: f32 = 7.0;
/// Sides of a round primitive's mesh.
const ROUND_SEGMENTS: u32 = 16;
/// The near clipping plane, m.
const NEAR_M: f32 = 0.05;

/// Where the camera sits relative to the base, in the base's heading frame (x forward, z up), m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChaseCamera {
    /// The eye's offset from the base, heading frame, m.
    pub eye_offset_m: [f32; 3],
    /// The point looked at, offset from the base, heading frame, m.
    pub target_offset_m: [f32; 3],
    /// Vertical field of view, rad.
    pub vertical_fov_rad: f32,
}

impl Default for ChaseCamera {
    /// Behind, to the left and above the robot, looking at the middle of its body.
    fn default() -> Self {
        Self {
            eye_offset_m: [-2.4, 1.8, 1.4],
            target_offset_m: [0.2, 0.0, -0.1],
            vertical_fov_rad: 0.9,
        }
    }
}

/// The robot's meshes (built once) and the terrain's (built once per terrain).
pub struct SceneRenderer {
    shapes: Vec<LinkShape>,
    shape_meshes: Vec<TriangleMesh>,
    terrain: TriangleMesh,
    /// The camera.
    pub camera: ChaseCamera,
}

impl SceneRenderer {
    /// A renderer of `model` on `world`'s terrain.
    pub fn new(model: &RobotModel, world: &SimWorld) -> Self {
        let shapes = robot_shapes(model);
        let shape_meshes = shapes
            .iter()
            .map(|s| primitive_mesh(&s.primitive, ROUND_SEGMENTS))
            .collect();
        Self {
            shapes,
            shape_meshes,
            terrain: terrain_shapes(world, None).to_mesh(),
            camera: ChaseCamera::default(),
        }
    }

    /// One `width x height` RGB frame of `world` (row-major, 3 bytes a pixel, top row first).
    pub fn render(&self, world: &SimWorld, width: usize, height: usize) -> Vec<u8> {
        let base = world.base_pose();
        let yaw = crate::closed_loop::rpy(base.rotation)[2];
        let heading = Rotation::from_rotation_z(yaw);
        let eye = base.translation + heading * Vector::from(self.camera.eye_offset_m);
        let target = base.translation + heading * Vector::from(self.camera.target_offset_m);
        let view = View::looking(eye, target, self.camera.vertical_fov_rad, width, height);
        let mut frame = Frame::sky(width, height);
        let near = |p: Vector| {
            (p.x - base.translation.x).abs() < TERRAIN_RADIUS_M
                && (p.y - base.translation.y).abs() < TERRAIN_RADIUS_M
        };
        let ground = [150.0, 148.0, 135.0];
        for t in &self.terrain.triangles {
            let v = t.map(|i| Vector::from(self.terrain.vertices_m[i as usize]));
            if v.iter().any(|p| near(*p)) || spans(&v, base.translation) {
                frame.triangle(&view, v, ground, Surface::Checkered);
            }
        }
        let placements = body_placements(world);
        for (shape, mesh) in self.shapes.iter().zip(&self.shape_meshes) {
            let body = placements[shape.body];
            let colour = match shape.kind {
                ShapeKind::Structure => [175.0, 180.0, 190.0],
                ShapeKind::Foot => [70.0, 70.0, 80.0],
                ShapeKind::Wheel => [45.0, 45.0, 50.0],
                ShapeKind::Passenger => [230.0, 150.0, 90.0],
            };
            for t in &mesh.triangles {
                let v = t.map(|i| {
                    Vector::from(body.apply(shape.local.apply(mesh.vertices_m[i as usize])))
                });
                frame.triangle(&view, v, colour, Surface::Plain);
            }
        }
        frame.rgb
    }
}

/// Whether a large triangle (the course's surround, a flat tile) spans the base in the plane.
fn spans(v: &[Vector; 3], p: Vector) -> bool {
    let (lo_x, hi_x) = (
        v[0].x.min(v[1].x).min(v[2].x),
        v[0].x.max(v[1].x).max(v[2].x),
    );
    let (lo_y, hi_y) = (
        v[0].y.min(v[1].y).min(v[2].y),
        v[0].y.max(v[1].y).max(v[2].y),
    );
    lo_x - TERRAIN_RADIUS_M < p.x
        && p.x < hi_x + TERRAIN_RADIUS_M
        && lo_y - TERRAIN_RADIUS_M < p.y
        && p.y < hi_y + TERRAIN_RADIUS_M
}

/// A pinhole camera: world to camera frame (x right, y up, z forward), then to pixels.
struct View {
    eye: Vector,
    right: Vector,
    up: Vector,
    forward: Vector,
    focal_px: f32,
    centre_px: [f32; 2],
}

impl View {
    fn looking(eye: Vector, target: Vector, fov_rad: f32, width: usize, height: usize) -> Self {
        let forward = (target - eye).try_normalize().unwrap_or(Vector::X);
        let right = forward
            .cross(Vector::Z)
            .try_normalize()
            .unwrap_or(Vector::Y);
        let up = right.cross(forward);
        Self {
            eye,
            right,
            up,
            forward,
            focal_px: 0.5 * height as f32 / (0.5 * fov_rad).tan(),
            centre_px: [0.5 * width as f32, 0.5 * height as f32],
        }
    }

    /// The camera-frame coordinates of a world point.
    fn camera(&self, p: Vector) -> Vector {
        let d = p - self.eye;
        Vector::new(d.dot(self.right), d.dot(self.up), d.dot(self.forward))
    }

    /// The world point of camera-frame coordinates.
    fn world(&self, c: Vector) -> Vector {
        self.eye + self.right * c.x + self.up * c.y + self.forward * c.z
    }

    /// Pixel coordinates and depth of a camera-frame point in front of the near plane.
    fn project(&self, c: Vector) -> [f32; 3] {
        [
            self.centre_px[0] + self.focal_px * c.x / c.z,
            self.centre_px[1] - self.focal_px * c.y / c.z,
            c.z,
        ]
    }
}

/// The light's direction (towards the light), world frame.
fn light() -> Vector {
    Vector::new(-0.4, 0.3, 1.0).normalize()
}

/// How a triangle's colour varies over it.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Surface {
    /// One colour.
    Plain,
    /// Squares of [`CHECKER_M`] in the world's x and y, alternately lighter and darker, so that
    /// motion over flat ground shows.
    Checkered,
}

/// The ground's checker squares, m.
const CHECKER_M: f32 = 0.5;

/// An RGB frame and its depth buffer.
struct Frame {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
    depth: Vec<f32>,
}

impl Frame {
    fn sky(width: usize, height: usize) -> Self {
        let mut rgb = Vec::with_capacity(width * height * 3);
        for y in 0..height {
            let s = y as f32 / height.max(1) as f32;
            let c = [
                (150.0 + 80.0 * s) as u8,
                (185.0 + 55.0 * s) as u8,
                (230.0 + 20.0 * s) as u8,
            ];
            for _ in 0..width {
                rgb.extend_from_slice(&c);
            }
        }
        Self {
            width,
            height,
            rgb,
            depth: vec![f32::INFINITY; width * height],
        }
    }

    /// Draws one world triangle in `colour` (0-255 per channel), shaded by its normal.
    fn triangle(&mut self, view: &View, v: [Vector; 3], colour: [f32; 3], surface: Surface) {
        let n = (v[1] - v[0]).cross(v[2] - v[0]);
        let Some(n) = n.try_normalize() else {
            return;
        };
        // Two-sided: a face seen from behind is lit as its front.
        let towards_eye = (view.eye - v[0]).dot(n) >= 0.0;
        let n = if towards_eye { n } else { -n };
        let shade = 0.35 + 0.65 * n.dot(light()).max(0.0);
        let rgb = |light: f32| colour.map(|c| (c * shade * light).clamp(0.0, 255.0) as u8);
        let tones = match surface {
            Surface::Plain => [rgb(1.0); 2],
            Surface::Checkered => [rgb(1.04), rgb(0.9)],
        };
        let camera = v.map(|p| view.camera(p));
        let clipped = clip_near(&camera);
        for k in 1..clipped.len().saturating_sub(1) {
            let corners = [clipped[0], clipped[k], clipped[k + 1]];
            let world = corners.map(|c| view.world(c));
            let tri = corners.map(|c| view.project(c));
            self.fill(tri, world, tones);
        }
    }

    /// Fills a projected triangle (pixels x, y and depth), z-buffered; each pixel takes the tone
    /// of its world point's checker square (`world`: the corners' world points).
    fn fill(&mut self, p: [[f32; 3]; 3], world: [Vector; 3], tones: [[u8; 3]; 2]) {
        let area = edge(p[0], p[1], p[2]);
        if area.abs() < 1e-9 {
            return;
        }
        let (lo_x, hi_x) = pixel_span(p.map(|q| q[0]), self.width);
        let (lo_y, hi_y) = pixel_span(p.map(|q| q[1]), self.height);
        let inv_z = p.map(|q| 1.0 / q[2]);
        for y in lo_y..hi_y {
            for x in lo_x..hi_x {
                let s = [x as f32 + 0.5, y as f32 + 0.5, 0.0];
                let w = [
                    edge(p[1], p[2], s),
                    edge(p[2], p[0], s),
                    edge(p[0], p[1], s),
                ];
                let inside = w.iter().all(|w| *w * area.signum() >= 0.0);
                if !inside {
                    continue;
                }
                let b = w.map(|w| w / area);
                let inv = b[0] * inv_z[0] + b[1] * inv_z[1] + b[2] * inv_z[2];
                let z = 1.0 / inv;
                let k = y * self.width + x;
                if z < self.depth[k] {
                    self.depth[k] = z;
                    let tone = if tones[0] == tones[1] {
                        0
                    } else {
                        // Perspective-correct: the corners weighted by b_i / z_i, over 1 / z.
                        let q = (world[0] * (b[0] * inv_z[0])
                            + world[1] * (b[1] * inv_z[1])
                            + world[2] * (b[2] * inv_z[2]))
                            * z;
                        let square =
                            (q.x / CHECKER_M).floor() as i64 + (q.y / CHECKER_M).floor() as i64;
                        square.rem_euclid(2) as usize
                    };
                    self.rgb[3 * k..3 * k + 3].copy_from_slice(&tones[tone]);
                }
            }
        }
    }
}

/// The pixels `lo..hi` a triangle with these corner coordinates covers along one axis of `size`.
fn pixel_span(corners: [f32; 3], size: usize) -> (usize, usize) {
    let lo = corners.iter().copied().fold(f32::INFINITY, f32::min);
    let hi = corners.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    (
        lo.floor().max(0.0) as usize,
        hi.ceil().min(size as f32).max(0.0) as usize,
    )
}

/// Twice the signed area of the triangle (a, b, c) in pixels.
fn edge(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> f32 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// The part of a camera-frame triangle in front of the near plane, as a convex polygon of up to
/// four vertices (Sutherland-Hodgman against one plane).
fn clip_near(v: &[Vector; 3]) -> Vec<Vector> {
    let mut out = Vec::with_capacity(4);
    for i in 0..3 {
        let (a, b) = (v[i], v[(i + 1) % 3]);
        let (a_in, b_in) = (a.z >= NEAR_M, b.z >= NEAR_M);
        if a_in {
            out.push(a);
        }
        if a_in != b_in {
            let t = (NEAR_M - a.z) / (b.z - a.z);
            out.push(a + (b - a) * t);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spawn::world_at;
    use controller::layout::LocomotionMode;

    fn frame(width: usize, height: usize) -> Vec<u8> {
        let model =
            RobotModel::from_urdf_file(&crate::robot::default_urdf_path()).expect("the robot URDF");
        let world = world_at(
            &model,
            crate::terrain::Terrain::flat(),
            LocomotionMode::Walking,
            [0.0, 0.0, 0.0],
            Default::default(),
            Default::default(),
        );
        SceneRenderer::new(&model, &world).render(&world, width, height)
    }

    #[test]
    fn draws_the_robot_on_the_ground_under_the_sky() {
        let (w, h) = (160, 120);
        let rgb = frame(w, h);
        assert_eq!(rgb.len(), w * h * 3);
        let pixel = |x: usize, y: usize| &rgb[3 * (y * w + x)..3 * (y * w + x) + 3];
        // The top row is sky (blue above red), the bottom row ground (grey), the middle the robot.
        let top = pixel(w / 2, 0);
        assert!(top[2] > top[0] + 40, "sky {top:?}");
        let bottom = pixel(w / 2, h - 1);
        assert!(bottom[2] < bottom[0] + 10, "ground {bottom:?}");
        let robot = (0..w * h).filter(|k| {
            let p = &rgb[3 * k..3 * k + 3];
            p[0] > 200 && p[1] < 170
        });
        assert!(robot.count() > 20, "no passenger-coloured pixels");
    }

    #[test]
    fn the_same_world_gives_the_same_bytes() {
        assert_eq!(frame(96, 64), frame(96, 64));
    }
}
