//! Where a transformation's seat vibration comes from: the shipped student stands 2 s, is asked
//! for the other mode, and every 20 ms tick prints the controller's state, the base's height, roll
//! and pitch, the front-left leg's thigh, calf and wheel (target and measured), the front and rear
//! feet's and knee wheels' loads and the seat's specific force (the tick's mean and its largest
//! deviation from 1 g on x and z).
//!
//! `cargo run --release -p sim --example transform_seat -- [walking|wheeled] [seed]` (the mode it
//! starts in; `walking` by default).

use controller::Controller;
use controller::frame::Command;
use controller::layout::LocomotionMode;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim_core::closed_loop::{ClosedLoop, rpy};
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::{PolicyData, default_policy_path};
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::seat::SeatAccelerometer;
use sim_core::sensors::SensorNoise;
use sim_core::spawn::world_at;
use sim_core::terrain::Terrain;
use sim_core::world::PhysicsConfig;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let from = match args.next().as_deref() {
        Some("wheeled") => LocomotionMode::Wheeled,
        _ => LocomotionMode::Walking,
    };
    let seed: u64 = args.next().map_or(Ok(1), |s| s.parse())?;
    let to = match from {
        LocomotionMode::Walking => LocomotionMode::Wheeled,
        LocomotionMode::Wheeled => LocomotionMode::Walking,
    };
    let model = RobotModel::from_urdf_file(&default_urdf_path())?;
    let policy = PolicyData::load(&default_policy_path().0)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let passenger = PassengerConfig::NOMINAL;
    let masses = passenger.draw_masses(&mut rng);
    let mut world = world_at(
        &model,
        Terrain::flat(),
        from,
        [0.0; 3],
        masses,
        PhysicsConfig::default(),
    );
    world.seat = Some(SeatAccelerometer::new());
    let controller = Controller::new(policy.policy()).with_initial_mode(from);
    let mut cl = ClosedLoop::new(world, controller, SensorNoise::NONE, passenger, seed);
    println!(
        "t_s state z_m roll_rad pitch_rad vx_m_s fl_thigh_target fl_thigh fl_calf_target fl_calf fl_wheel_target_rad_s fl_wheel_rad_s front_feet_n rear_feet_n front_wheels_n rear_wheels_n sx_mean sz_mean |sx|max |sz-g|max"
    );
    for tick in 0..400 {
        let t_s = cl.world.time_s();
        let command = Command::idle(if t_s < 2.0 { from } else { to });
        let row = cl.tick(&command);
        let samples = cl
            .world
            .seat
            .as_mut()
            .map(SeatAccelerometer::take)
            .unwrap_or_default();
        if tick < 90 {
            continue;
        }
        let n = samples.len().max(1) as f32;
        let mean = |a: usize| {
            samples
                .iter()
                .map(|s| s.specific_force_m_s2[a])
                .sum::<f32>()
                / n
        };
        let dev = |a: usize, c: f32| {
            samples
                .iter()
                .map(|s| (s.specific_force_m_s2[a] - c).abs())
                .fold(0.0f32, f32::max)
        };
        let frame = cl.last_frame.as_ref().expect("a frame");
        let pose = cl.world.base_pose();
        println!(
            "{:.2} {:?} {:.3} {:.3} {:.3} {:.2} {:.2} {:.2} {:.2} {:.2} {:.1} {:.1} {:.0} {:.0} {:.0} {:.0} {:.2} {:.2} {:.2} {:.2}",
            t_s,
            row.status.state,
            pose.translation.z,
            rpy(pose.rotation)[0],
            rpy(pose.rotation)[1],
            row.body_vel[0],
            row.targets[4],
            row.q[4],
            row.targets[12],
            row.q[12],
            row.targets[16],
            frame.joint_velocity_rad_s[16],
            frame.foot_contact_force_n[0] + frame.foot_contact_force_n[1],
            frame.foot_contact_force_n[2] + frame.foot_contact_force_n[3],
            frame.wheel_contact_force_n[0] + frame.wheel_contact_force_n[1],
            frame.wheel_contact_force_n[2] + frame.wheel_contact_force_n[3],
            mean(0),
            mean(2),
            dev(0, 0.0),
            dev(2, 9.81),
        );
    }
    Ok(())
}
