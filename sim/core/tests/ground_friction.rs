//! `SimWorld::set_ground_friction`, the fault table's slippery floor, changes the physics: the robot
//! standing in its walking posture on a 0.1 rad slope (gravity tilted) holds its place on the default
//! ground (friction 0.8 at the feet: 0.03 m in 2 s) and slides down it at friction 0.05, below
//! tan 0.1 (1.2 m).

use controller::layout::LocomotionMode;
use rapier3d::math::Vector;
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::spawn::standing_world;
use sim_core::terrain::Terrain;
use sim_core::world::PhysicsConfig;

/// How far the base moves in 2 s on the slope, m, with the ground's friction set to `friction`
/// (`None`: left as built).
fn slide_m(friction: Option<f32>, slope_rad: f32) -> f32 {
    let m = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let walking = LocomotionMode::Walking;
    let mut w = standing_world(
        &m,
        Terrain::flat(),
        walking,
        [0.0; 3],
        PhysicsConfig::default(),
    );
    for _ in 0..50 {
        w.step_tick();
    }
    if let Some(f) = friction {
        w.set_ground_friction(f);
    }
    w.tilt_gravity(Vector::Y, slope_rad);
    let start = w.base_pose().translation;
    for _ in 0..100 {
        w.step_tick();
    }
    let end = w.base_pose().translation;
    (end.x - start.x).hypot(end.y - start.y)
}

#[test]
fn a_slippery_ground_lets_the_robot_slide_down_a_slope_it_otherwise_holds() {
    let held = slide_m(None, 0.1);
    let slid = slide_m(Some(0.05), 0.1);
    assert!(held < 0.05, "held {held} m");
    assert!(slid > 0.5, "slid {slid} m");
}
