//! The seat accelerometer (`sim_core::seat`): where it sits and what it reads.

use controller::layout::LocomotionMode;
use rapier3d::math::Vector;
use sim_core::robot::{MassRandomisation, RobotModel, ShapeModel, default_urdf_path};
use sim_core::seat::{SEAT_POINT_BASE_M, SeatAccelerometer};
use sim_core::spawn::{flat_world, standing_world};
use sim_core::terrain::Terrain;
use sim_core::world::{GRAVITY_M_S2, PhysicsConfig};

fn model() -> RobotModel {
    RobotModel::from_urdf_file(&default_urdf_path()).expect("the fixture's URDF")
}

#[test]
fn the_seat_point_is_the_top_of_the_chairs_seat_under_the_passenger() {
    let m = model();
    let seat_top = m.bodies[0]
        .colliders
        .iter()
        .filter(|c| c.link == "chair")
        .filter_map(|c| match c.shape {
            // The seat is the chair's flat box; the backrest is the tall one.
            ShapeModel::Cuboid { half_extents } if half_extents.z < half_extents.x => {
                Some(c.pose.translation.z + half_extents.z)
            }
            _ => None,
        })
        .next()
        .expect("the chair's seat box");
    assert!((seat_top - SEAT_POINT_BASE_M[2]).abs() < 1e-6, "{seat_top}");
    let com = m.passenger.local_com;
    assert!((com.x - SEAT_POINT_BASE_M[0]).abs() < 0.05 && com.y == SEAT_POINT_BASE_M[1]);
    assert!(com.z > SEAT_POINT_BASE_M[2]);
}

#[test]
fn at_rest_the_seat_reads_gravity_upwards_once_per_physics_step() {
    let m = model();
    let config = PhysicsConfig::default();
    let walking = LocomotionMode::Walking;
    let mut w = standing_world(&m, Terrain::flat(), walking, [0.0; 3], config);
    for _ in 0..150 {
        w.step_tick(); // 3 s: the drop onto the ground is over
    }
    w.seat = Some(SeatAccelerometer::new());
    let ticks = 50;
    for _ in 0..ticks {
        w.step_tick();
    }
    let samples = w
        .seat
        .as_mut()
        .map(SeatAccelerometer::take)
        .unwrap_or_default();
    // The first physics step gives the first velocity, not yet a difference.
    assert_eq!(samples.len(), ticks * config.substeps as usize - 1);
    let n = samples.len() as f32;
    let mean = samples.iter().fold(Vector::ZERO, |s, x| {
        s + Vector::from_array(x.specific_force_m_s2)
    }) / n;
    // Gravity's reaction, tilted into the base frame by the posture's few milliradians of pitch.
    assert!((mean.length() - GRAVITY_M_S2).abs() < 0.05, "{mean:?}");
    assert!(mean.x.abs() < 0.1 && mean.y.abs() < 0.1, "{mean:?}");
    for s in &samples {
        assert!(s.roll_pitch_rad.iter().all(|a| a.abs() < 0.05), "{s:?}");
    }
}

#[test]
fn the_training_world_carries_no_seat_accelerometer() {
    let m = model();
    let w = flat_world(&m, LocomotionMode::Wheeled, MassRandomisation::default());
    assert!(w.seat.is_none());
}
