//! The recorder itself, on the `rerun` crate (`super`'s documentation).

use std::path::{Path, PathBuf};

use controller::layout::{HEIGHT_SCAN_NX, NUM_LEGS, height_scan_point_m};
use experts::walking::WalkingTick;
use rerun::{RecordingStream, TimeColumn};
use sim_core::SimError;
use sim_core::closed_loop::{ClosedLoop, TraceRow};
use sim_core::robot::RobotModel;
use sim_core::scene::{
    Placement, Primitive, ShapeKind, body_placements, robot_shapes, terrain_shapes,
};
use sim_core::world::SimWorld;

use super::series::Series;
use crate::scenario::TickObserver;

/// The timeline every entity is logged on: simulated time, s.
pub const TIMELINE: &str = "sim_time";

/// The height scan is logged every this many ticks (10 Hz at the 50 Hz tick).
pub const SCAN_EVERY_TICKS: usize = 5;

/// How far the terrain is drawn beyond its tiles, m.
const TERRAIN_MARGIN_M: f32 = 6.0;

/// The contact force drawn as a 1 m arrow, N.
const FORCE_PER_M_N: f32 = 1000.0;

/// Records one scenario run to an `.rrd` file.
pub struct Recorder {
    path: PathBuf,
    stream: RecordingStream,
    links: Vec<String>,
    /// The times of the world's states: the start, then the end of every tick, s.
    world_times_s: Vec<f64>,
    /// The times of the trace's rows (each tick's start, when its sensors were read), s.
    times_s: Vec<f64>,
    /// Per world state, per body.
    poses: Vec<Vec<Placement>>,
    feet_m: Vec<[[f32; 3]; NUM_LEGS]>,
    foot_force_n: Vec<[f32; NUM_LEGS]>,
    wheels_m: Vec<[[f32; 3]; NUM_LEGS]>,
    wheel_force_n: Vec<[f32; NUM_LEGS]>,
    footholds_m: Vec<Vec<[f32; 3]>>,
    scan_times_s: Vec<f64>,
    scan_m: Vec<Vec<[f32; 3]>>,
    passenger_m: Vec<[f32; 3]>,
    series: Series,
    events: Vec<(f64, String)>,
    last_event_key: Option<String>,
    /// The first failure to log, reported by [`Self::close`].
    error: Option<SimError>,
}

impl Recorder {
    /// A recorder that writes to `path` when the run finishes.
    pub fn create(path: &Path, model: &RobotModel) -> Result<Self, SimError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| SimError::Config(format!("{}: {e}", dir.display())))?;
        }
        let stream = rerun::RecordingStreamBuilder::new("tqw")
            .save(path)
            .map_err(|e| SimError::Config(format!("{}: {e}", path.display())))?;
        let recorder = Self {
            path: path.to_path_buf(),
            stream,
            links: model.bodies.iter().map(|b| b.name.clone()).collect(),
            world_times_s: Vec::new(),
            times_s: Vec::new(),
            poses: Vec::new(),
            feet_m: Vec::new(),
            foot_force_n: Vec::new(),
            wheels_m: Vec::new(),
            wheel_force_n: Vec::new(),
            footholds_m: Vec::new(),
            scan_times_s: Vec::new(),
            scan_m: Vec::new(),
            passenger_m: Vec::new(),
            series: Series::default(),
            events: Vec::new(),
            last_event_key: None,
            error: None,
        };
        recorder.log_robot(model)?;
        Ok(recorder)
    }

    /// The robot's links, each a static set of primitives under `world/robot/<link>`; the links'
    /// poses come per tick.
    fn log_robot(&self, model: &RobotModel) -> Result<(), SimError> {
        self.stream
            .log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(record_error)?;
        for (k, shape) in robot_shapes(model).iter().enumerate() {
            let link = &self.links[shape.body];
            let path = format!("world/robot/{link}/shape{k}");
            let [x, y, z] = shape.local.translation_m;
            let [qx, qy, qz, qw] = shape.local.rotation_xyzw;
            self.stream
                .log_static(
                    path.as_str(),
                    &rerun::Transform3D::from_translation_rotation(
                        [x, y, z],
                        rerun::Quaternion::from_xyzw([qx, qy, qz, qw]),
                    ),
                )
                .map_err(record_error)?;
            let colour = colour_of(shape.kind);
            let result = match shape.primitive {
                Primitive::Box { half_extents_m } => self.stream.log_static(
                    path.as_str(),
                    &rerun::Boxes3D::from_half_sizes([half_extents_m])
                        .with_colors([colour])
                        .with_fill_mode(rerun::FillMode::Solid),
                ),
                Primitive::Ball { radius_m } => self.stream.log_static(
                    path.as_str(),
                    &rerun::Ellipsoids3D::from_radii([radius_m])
                        .with_colors([colour])
                        .with_fill_mode(rerun::FillMode::Solid),
                ),
                Primitive::Cylinder {
                    radius_m,
                    half_length_m,
                } => self.stream.log_static(
                    path.as_str(),
                    &rerun::Cylinders3D::from_lengths_and_radii([2.0 * half_length_m], [radius_m])
                        .with_colors([colour])
                        .with_fill_mode(rerun::FillMode::Solid),
                ),
            };
            result.map_err(record_error)?;
        }
        Ok(())
    }

    /// The terrain: its columns as boxes, its height fields as a mesh, over the tiles and
    /// [`TERRAIN_MARGIN_M`] around them (the course's 20 m surround is cut there).
    fn log_terrain(&self, world: &SimWorld) -> Result<(), SimError> {
        let (lo, hi) = world.terrain.tiles_bounds();
        let m = TERRAIN_MARGIN_M;
        let bounds = [lo[0] - m, lo[1] - m, hi[0] + m, hi[1] + m];
        let shapes = terrain_shapes(world, Some(bounds));
        let ground = rerun::Color::from_rgb(150, 150, 140);
        self.stream
            .log_static(
                "world/terrain/columns",
                &rerun::Boxes3D::from_centers_and_half_sizes(
                    shapes.boxes.iter().map(|b| b.center_m),
                    shapes.boxes.iter().map(|b| b.half_extents_m),
                )
                .with_colors([ground])
                .with_fill_mode(rerun::FillMode::Solid),
            )
            .map_err(record_error)?;
        if !shapes.fields.triangles.is_empty() {
            let normals = shapes.fields.vertex_normals();
            self.stream
                .log_static(
                    "world/terrain/fields",
                    &rerun::Mesh3D::new(shapes.fields.vertices_m.iter().copied())
                        .with_triangle_indices(
                            shapes
                                .fields
                                .triangles
                                .iter()
                                .map(|t| rerun::TriangleIndices::from(*t)),
                        )
                        .with_vertex_normals(normals)
                        .with_albedo_factor(rerun::Rgba32::from_rgb(150, 150, 140)),
                )
                .map_err(record_error)?;
        }
        Ok(())
    }

    /// Writes the buffered run as columns and closes the file.
    fn write(&mut self, summary_json: &str) -> Result<(), SimError> {
        let time = |times: &[f64]| TimeColumn::new_duration_secs(TIMELINE, times.iter().copied());
        let send = |path: &str,
                    times: &[f64],
                    columns: Result<
            Box<dyn Iterator<Item = rerun::SerializedComponentColumn>>,
            rerun::SerializationError,
        >| {
            let columns = columns.map_err(record_error)?;
            self.stream
                .send_columns(path, [time(times)], columns)
                .map_err(record_error)
        };
        for (b, link) in self.links.iter().enumerate() {
            let translations: Vec<[f32; 3]> =
                self.poses.iter().map(|p| p[b].translation_m).collect();
            let rotations: Vec<rerun::Quaternion> = self
                .poses
                .iter()
                .map(|p| rerun::Quaternion::from_xyzw(p[b].rotation_xyzw))
                .collect();
            send(
                &format!("world/robot/{link}"),
                &self.world_times_s,
                rerun::Transform3D::update_fields()
                    .with_many_translation(translations)
                    .with_many_quaternion(rotations)
                    .columns_of_unit_batches()
                    .map(boxed),
            )?;
        }
        self.log_styles()?;
        let unit = |n: usize| std::iter::repeat_n(1usize, n);
        send(
            "world/passenger_com",
            &self.times_s,
            rerun::Points3D::new(self.passenger_m.iter().copied())
                .columns(unit(self.times_s.len()))
                .map(boxed),
        )?;
        let legs = |n: usize| std::iter::repeat_n(NUM_LEGS, n);
        let arrows = |points: &[[[f32; 3]; NUM_LEGS]], forces: &[[f32; NUM_LEGS]]| {
            let vectors: Vec<[f32; 3]> = forces
                .iter()
                .flat_map(|f| f.map(|n| [0.0, 0.0, n / FORCE_PER_M_N]))
                .collect();
            rerun::Arrows3D::from_vectors(vectors)
                .with_origins(points.iter().flatten().copied())
                .columns(legs(points.len()))
                .map(boxed)
        };
        send(
            "world/contacts/feet",
            &self.world_times_s,
            arrows(&self.feet_m, &self.foot_force_n),
        )?;
        send(
            "world/contacts/wheels",
            &self.world_times_s,
            arrows(&self.wheels_m, &self.wheel_force_n),
        )?;
        send(
            "world/feet",
            &self.world_times_s,
            rerun::Points3D::new(self.feet_m.iter().flatten().copied())
                .columns(legs(self.feet_m.len()))
                .map(boxed),
        )?;
        if self.footholds_m.iter().any(|f| !f.is_empty()) {
            send(
                "world/expert/footholds",
                &self.times_s,
                rerun::Points3D::new(self.footholds_m.iter().flatten().copied())
                    .columns(lengths(&self.footholds_m))
                    .map(boxed),
            )?;
        }
        send(
            "world/height_scan",
            &self.scan_times_s,
            rerun::Points3D::new(self.scan_m.iter().flatten().copied())
                .columns(lengths(&self.scan_m))
                .map(boxed),
        )?;
        for (name, values) in self.series.iter() {
            send(
                &format!("signals/{name}"),
                &self.times_s,
                rerun::Scalars::new(values.iter().copied())
                    .columns_of_unit_batches()
                    .map(boxed),
            )?;
        }
        for (t_s, text) in &self.events {
            self.stream.set_duration_secs(TIMELINE, *t_s);
            self.stream
                .log("events", &rerun::TextLog::new(text.as_str()))
                .map_err(record_error)?;
        }
        self.stream
            .log_static("summary", &rerun::TextDocument::new(summary_json))
            .map_err(record_error)?;
        self.stream.flush_blocking().map_err(record_error)
    }

    /// The sizes and colours of the per-tick points and arrows, once for the whole run (the
    /// columns carry positions only).
    fn log_styles(&self) -> Result<(), SimError> {
        let points = [
            ("world/passenger_com", 0.04, [230, 120, 40]),
            ("world/feet", 0.025, [40, 90, 220]),
            ("world/expert/footholds", 0.03, [40, 200, 80]),
            ("world/height_scan", 0.01, [240, 200, 40]),
        ];
        for (path, radius_m, [r, g, b]) in points {
            self.stream
                .log_static(
                    path,
                    &rerun::Points3D::update_fields()
                        .with_radii([radius_m])
                        .with_colors([rerun::Color::from_rgb(r, g, b)]),
                )
                .map_err(record_error)?;
        }
        for path in ["world/contacts/feet", "world/contacts/wheels"] {
            self.stream
                .log_static(
                    path,
                    &rerun::Arrows3D::update_fields()
                        .with_colors([rerun::Color::from_rgb(220, 40, 40)]),
                )
                .map_err(record_error)?;
        }
        Ok(())
    }

    /// The world's state now: the bodies' poses, the feet, the wheels and their contact forces.
    fn push_world(&mut self, world: &SimWorld) {
        self.world_times_s.push(world.time_s());
        self.poses.push(body_placements(world));
        let at = |h: rapier3d::prelude::ColliderHandle| {
            let t = world.physics.colliders[h].position().translation;
            [t.x, t.y, t.z]
        };
        self.feet_m.push(world.robot.feet.map(at));
        self.wheels_m.push(world.robot.wheels.map(at));
        self.foot_force_n.push(world.contacts().feet_n);
        self.wheel_force_n.push(world.contacts().wheels_n);
    }

    fn note_events(&mut self, row: &TraceRow) {
        let s = &row.status;
        let key = format!(
            "fail-safe {:?}{}; state {:?}, mode {:?}",
            s.action,
            s.reason.map_or(String::new(), |c| format!(" ({c:?})")),
            s.state,
            s.mode,
        );
        if self.last_event_key.as_ref() != Some(&key) {
            self.events.push((row.t_s, key.clone()));
            self.last_event_key = Some(key);
        }
    }
}

/// The length of each tick's batch.
fn lengths<T>(batches: &[Vec<T>]) -> Vec<usize> {
    batches.iter().map(Vec::len).collect()
}

fn boxed<I>(columns: I) -> Box<dyn Iterator<Item = rerun::SerializedComponentColumn>>
where
    I: Iterator<Item = rerun::SerializedComponentColumn> + 'static,
{
    Box::new(columns)
}

fn record_error(e: impl std::fmt::Display) -> SimError {
    SimError::Config(format!("recording: {e}"))
}

fn colour_of(kind: ShapeKind) -> rerun::Color {
    match kind {
        ShapeKind::Structure => rerun::Color::from_rgb(170, 175, 185),
        ShapeKind::Foot => rerun::Color::from_rgb(60, 60, 70),
        ShapeKind::Wheel => rerun::Color::from_rgb(40, 40, 45),
        ShapeKind::Passenger => rerun::Color::from_rgb(230, 150, 90),
    }
}

/// Where the scan's points met the ground when the tick's sensors were read, world frame, m (the
/// scan reads the ground's height under points on the base's heading:
/// `sim_core::sensors::height_scan`).
fn scan_points(row: &TraceRow, scan_m: &[[f32; HEIGHT_SCAN_NX]]) -> Vec<[f32; 3]> {
    let [bx, by, bz] = row.base_m;
    let (s, c) = row.rpy_rad[2].sin_cos();
    scan_m
        .as_flattened()
        .iter()
        .enumerate()
        .map(|(k, h)| {
            let [x, y] = height_scan_point_m(k);
            [bx + c * x - s * y, by + s * x + c * y, bz - h]
        })
        .collect()
}

impl TickObserver for Recorder {
    fn start(&mut self, world: &SimWorld, what: &str) {
        self.events.push((world.time_s(), what.to_string()));
        self.push_world(world);
        if let Err(e) = self.log_terrain(world) {
            self.error.get_or_insert(e);
        }
    }

    fn tick(&mut self, cl: &ClosedLoop<'_>, row: &TraceRow, expert: Option<&WalkingTick>) {
        self.push_world(&cl.world);
        self.times_s.push(row.t_s);
        self.footholds_m.push(
            expert
                .map(|e| e.footholds.iter().flatten().copied().collect())
                .unwrap_or_default(),
        );
        if (self.times_s.len() - 1).is_multiple_of(SCAN_EVERY_TICKS)
            && let Some(frame) = &cl.last_frame
        {
            self.scan_times_s.push(row.t_s);
            self.scan_m.push(scan_points(row, &frame.height_scan_m));
        }
        self.passenger_m.push(row.passenger_m);
        self.series.push(row);
        self.note_events(row);
    }

    fn finish(&mut self, summary_json: &str) {
        if let Err(e) = self.write(summary_json) {
            self.error.get_or_insert(e);
        }
    }
}

impl Recorder {
    /// Closes the recording: the file as written, or the first thing that failed.
    pub fn close(mut self) -> Result<PathBuf, SimError> {
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(self.path.clone()),
        }
    }
}
