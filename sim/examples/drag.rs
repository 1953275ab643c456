//! Flat ground with a constant rearward force (default 390 N, the 0.4 slope's gravity component)
//! applied at the centre of mass, driven by the baseline at 0.5 m/s: separates the wheel drive from the
//! slope contact. `cargo run --release -p sim --example drag -- 200` (add any second argument for 200 Hz
//! physics). Measured: 200 and 250 N give 0.485 and 0.480 m/s, wheels at the commanded speed less the
//! expected servo error (no slip); from 300 N the robot tips over backwards (the base pitches back on
//! its compliant thighs under the couple), so this test cannot reach the slope's 390 N. The drive and the
//! tyre contact deliver what the statics predict up to 250 N.
use controller::layout::LocomotionMode;
use experts::wheeled::AnalyticDriver;
use rapier3d::math::Vector;
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::spawn::standing_world;
use sim_core::terrain::Terrain;
use sim_core::world::{Disturbance, PhysicsConfig};
fn main() {
    let m = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let force: f32 = std::env::args()
        .nth(1)
        .map(|a| a.parse().unwrap())
        .unwrap_or(390.0);
    let physics = if std::env::args().nth(2).is_some() {
        PhysicsConfig::REFERENCE_200HZ
    } else {
        PhysicsConfig::default()
    };
    let mut w = standing_world(
        &m,
        Terrain::flat(),
        LocomotionMode::Wheeled,
        [0.0; 3],
        physics,
    );
    for _ in 0..25 {
        w.step_tick();
    }
    let d = AnalyticDriver::new(&m);
    w.set_command(d.frame(0.5, 0.0, 0.0));
    // Applied at the passenger, 0.35 m above the centre of mass; the torque moves it down to the COM.
    w.disturbance = Disturbance {
        force_n: Vector::new(-force, 0.0, 0.0),
        torque_nm: Vector::new(0.0, 0.35 * force, 0.0),
    };
    for _ in 0..100 {
        w.step_tick();
    }
    let x0 = w.base_pose().translation.x;
    let mut wheel = 0.0;
    for _ in 0..150 {
        w.step_tick();
        let (_, qd) = w.joint_state();
        wheel += qd[16..20].iter().sum::<f32>() / 4.0;
    }
    let v = (w.base_pose().translation.x - x0) / 3.0;
    let up = (w.base_pose().rotation * Vector::Z).z;
    let loads = w.contacts().wheels_n.map(|f| f.round());
    println!("  base up.z {up:.3} (1 upright), wheel loads {loads:?} N");
    println!(
        "drag {force} N: speed {v:.3} m/s, mean wheel speed {:.3} rad/s (5 commanded), expected wheel error {:.3} rad/s",
        wheel / 150.0,
        force * 0.1 / 4.0 / 40.0
    );
}
