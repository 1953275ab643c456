//! The scripted four-wheel-steering driver proves the wheel physics: straight at 1.0 m/s, turning on
//! the spot, climbing the steepest pyramid slope (0.4) at 0.5 m/s, and crabbing down its side without
//! rolling over.

use controller::layout::LocomotionMode;
use experts::wheeled::AnalyticDriver;
use rapier3d::math::{Pose, Vector};
use sim_core::closed_loop::rpy;
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::spawn::standing_world;
use sim_core::terrain::{ROUGH_SET, SubTerrain, Terrain, Tile};
use sim_core::world::{PhysicsConfig, SimWorld};

fn world(terrain: Terrain, x: f32, y: f32, yaw: f32) -> (RobotModel, SimWorld) {
    let m = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let mut w = standing_world(
        &m,
        terrain,
        LocomotionMode::Wheeled,
        [x, y, yaw],
        PhysicsConfig::default(),
    );
    for _ in 0..25 {
        w.step_tick(); // settle
    }
    (m, w)
}

fn yaw_of(p: &Pose) -> f32 {
    let f = p.rotation * Vector::X;
    f.y.atan2(f.x)
}

#[test]
fn drives_straight_at_one_metre_per_second() {
    let (m, mut w) = world(Terrain::flat(), 0.0, 0.0, 0.0);
    let driver = AnalyticDriver::new(&m);
    w.set_command(driver.frame(1.0, 0.0, 0.0));
    for _ in 0..100 {
        w.step_tick(); // 2 s to get up to speed
    }
    let p0 = w.base_pose().translation;
    for _ in 0..150 {
        w.step_tick();
    }
    let p1 = w.base_pose().translation;
    let speed = (p1.x - p0.x) / 3.0;
    println!("straight: {speed:.3} m/s, lateral {:.3} m", p1.y - p0.y);
    assert!((speed - 1.0).abs() < 0.1, "{speed}");
    assert!((p1.y - p0.y).abs() < 0.1);
}

#[test]
fn turns_on_the_spot() {
    let (m, mut w) = world(Terrain::flat(), 0.0, 0.0, 0.0);
    let driver = AnalyticDriver::new(&m);
    w.set_command(driver.frame(0.0, 0.0, 0.5));
    for _ in 0..50 {
        w.step_tick();
    }
    let (y0, p0) = (yaw_of(&w.base_pose()), w.base_pose().translation);
    let mut turned = 0.0;
    let mut prev = y0;
    for _ in 0..100 {
        w.step_tick();
        let y = yaw_of(&w.base_pose());
        let mut d = y - prev;
        if d > core::f32::consts::PI {
            d -= 2.0 * core::f32::consts::PI;
        } else if d < -core::f32::consts::PI {
            d += 2.0 * core::f32::consts::PI;
        }
        turned += d;
        prev = y;
    }
    let p1 = w.base_pose().translation;
    let rate = turned / 2.0;
    let moved = ((p1.x - p0.x).powi(2) + (p1.y - p0.y).powi(2)).sqrt();
    println!("spot turn: {rate:.3} rad/s, centre moved {moved:.3} m");
    assert!((rate - 0.5).abs() < 0.05, "{rate}");
    assert!(moved < 0.1, "{moved}");
}

/// The pyramid at difficulty 1: slope 0.4 (21.8 degrees) from the tile border at 3.75 m up to the 2 m
/// platform at the centre.
fn steepest_pyramid() -> Terrain {
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
    Terrain::single(Tile::generate(
        SubTerrain::PyramidSlope,
        1.0,
        [0.0, 0.0],
        &ROUGH_SET,
        &mut rng,
    ))
}

#[test]
fn climbs_the_steepest_pyramid_slope_at_half_a_metre_per_second() {
    let (m, mut w) = world(steepest_pyramid(), -4.6, 0.0, 0.0);
    let driver = AnalyticDriver::new(&m);
    let mut on_slope = Vec::new();
    for _ in 0..600 {
        let [roll, pitch, _] = rpy(w.base_pose().rotation);
        w.set_command(driver.frame_on_slope(0.5, 0.0, 0.0, -pitch, roll));
        w.step_tick();
        let p = w.base_pose().translation;
        if (-3.2..-1.6).contains(&p.x) {
            on_slope.push((w.time_s(), p.x, p.z));
        }
        if p.x > -0.9 {
            break;
        }
    }
    let p = w.base_pose().translation;
    assert!(p.x > -1.0, "did not reach the platform: x {}", p.x);
    let (t0, x0, z0) = on_slope[0];
    let (t1, x1, z1) = *on_slope.last().unwrap();
    let speed = ((x1 - x0).powi(2) + (z1 - z0).powi(2)).sqrt() / (t1 - t0) as f32;
    println!(
        "slope 0.4: {speed:.3} m/s along the slope, rose {:.2} m",
        z1 - z0
    );
    // Measured 0.476 m/s. It was 0.431 at every physics setting and wheel gain tried until the wheel
    // got its motor's reflected rotor inertia (scripts/make_urdf.py): the bare disc was too light for
    // rapier's motor constraint to push the robot through the tyre within the solver iterations. The
    // remaining 5 % is the servo's proportional error and slip of the unloaded front wheels.
    assert!(
        (speed - 0.5).abs() < 0.05,
        "{speed}: within 10 % of the command"
    );
    assert!((z1 - z0) / (x1 - x0) > 0.35, "it climbed the slope");
}

/// Crabs sideways at `vy_m_s` off the top platform of the steepest pyramid (slope 0.4) and down its
/// side, with the slope posture's hip abduction (`abduct`) or without; the largest roll seen, rad.
fn crab_down_the_steepest_side(vy_m_s: f32, abduct: bool) -> f32 {
    let (m, mut w) = world(steepest_pyramid(), 0.0, 0.0, 0.0);
    let driver = AnalyticDriver::new(&m);
    let mut worst = 0.0f32;
    for _ in 0..250 {
        let [roll, pitch, _] = rpy(w.base_pose().rotation);
        worst = worst.max(roll.abs());
        let roll_seen = if abduct { roll } else { 0.0 };
        w.set_command(driver.frame_on_slope(0.0, vy_m_s, 0.0, -pitch, roll_seen));
        w.step_tick();
        if w.base_pose().translation.y.abs() > 3.6 {
            break; // at the tile's border, off the slope
        }
    }
    worst
}

#[test]
fn widening_the_stance_keeps_it_upright_crabbing_down_the_steepest_slope() {
    // Measured: 0.43 rad with the abduction (the slope is 0.38 rad); without it the robot rolls
    // over (2.0 rad) within a metre of the platform's edge, as the analytic driver's falls in
    // `train eval --analytic-wheeled` did before it had the abduction.
    let with = crab_down_the_steepest_side(0.9, true);
    let without = crab_down_the_steepest_side(0.9, false);
    println!(
        "largest roll crabbing down the 0.4 side: {with:.3} rad with abduction, {without:.3} without"
    );
    assert!(with < 0.6, "rolled {with} rad with the abduction");
    assert!(without > 1.0, "the control case rolled only {without} rad");
}
