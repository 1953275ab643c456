//! Prints a transformation's trace (wheeled -> walking -> wheeled) with the posture student:
//! `cargo run --release -p sim --example transform -- SEED`.

use controller::frame::Command;
use controller::layout::LocomotionMode;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::PolicyData;
use sim_core::posture_policy::posture_student_bytes;
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::sensors::SensorNoise;
use sim_core::spawn::flat_closed_loop;

fn main() {
    let seed: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let model = RobotModel::from_urdf_file(&default_urdf_path()).expect("URDF");
    let policy = PolicyData::from_bytes(posture_student_bytes()).expect("posture student");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let masses = PassengerConfig::REFERENCE.draw_masses(&mut rng);
    let mut cl = flat_closed_loop(
        &model,
        &policy,
        LocomotionMode::Wheeled,
        masses,
        SensorNoise::NONE,
        seed,
    );
    println!("passenger {:.1} kg", masses.passenger_kg);
    println!("   t_s state action reason margin_m  base_z  pitch   vx    feet_n          wheels_n");
    // The sequence of `sim/core/tests/safety.rs`: 2 s still, request walking until it is done, 2 s still,
    // request wheeled until it is done.
    let print = |r: &sim_core::closed_loop::TraceRow, c: &sim_core::world::ContactForces| {
        println!(
            "{:6.2} {:12} {:8} {:16} {:8.3} {:7.3} {:6.3} {:5.2} {:?} {:?}",
            r.t_s,
            format!("{:?}", r.status.state),
            format!("{:?}", r.status.action),
            r.status.reason.map_or(String::new(), |c| format!("{c:?}")),
            r.status.stance_margin_m,
            r.base_m[2],
            r.rpy_rad[1],
            r.body_vel[0],
            c.feet_n.map(|f| f.round()),
            c.wheels_n.map(|f| f.round())
        );
    };
    for (from, to) in [
        (LocomotionMode::Wheeled, LocomotionMode::Walking),
        (LocomotionMode::Walking, LocomotionMode::Wheeled),
    ] {
        for k in 0..100 {
            let r = cl.tick(&Command::idle(from));
            if k % 10 == 0 {
                print(&r, cl.world.contacts());
            }
        }
        for _ in 0..300 {
            let r = cl.tick(&Command::idle(to));
            print(&r, cl.world.contacts());
            if r.status.action >= controller::failsafe::Action::Hold {
                return;
            }
            if r.status.mode == to && r.status.state != controller::mode::ModeState::Transforming {
                break;
            }
        }
    }
}
