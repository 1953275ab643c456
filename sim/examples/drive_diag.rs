//! Scratch: a walking robot whose drive `joint` dies at tick 100; prints attitude, that leg's
//! joints and contacts. `cargo run --release -p sim --example drive_diag -- [joint] [seed]`
use controller::frame::Command;
use controller::layout::LocomotionMode;
use sim_core::policy_io::PolicyData;
use sim_core::robot::{JointFault, MassRandomisation, RobotModel, default_urdf_path};
use sim_core::sensors::SensorNoise;
use sim_core::spawn::flat_closed_loop;

fn main() {
    let joint: usize = std::env::args().nth(1).map_or(12, |a| a.parse().unwrap());
    let seed: u64 = std::env::args().nth(2).map_or(1, |a| a.parse().unwrap());
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy =
        PolicyData::load(&sim_core::policy_io::fixture_policy("student.postcard")).unwrap();
    let mut cl = flat_closed_loop(
        &model,
        &policy,
        LocomotionMode::Walking,
        MassRandomisation::default(),
        SensorNoise::NONE,
        seed,
    );
    let walk = Command {
        vx_m_s: 0.5,
        ..Command::idle(LocomotionMode::Walking)
    };
    let leg = joint % 4;
    for k in 0..260 {
        if k == 100 + seed as usize % 17 {
            cl.world.joint_faults[joint] = JointFault::NoTorque;
        }
        let row = cl.tick(&walk);
        if k >= 95 && k % 3 == 0 {
            let c = cl.world.contacts();
            let s = cl.last_output.unwrap().status;
            println!(
                "{k} z {:.2} rpy {:+.2} {:+.2} | q hip {:+.2} th {:+.2} calf {:+.2} | feet {:4.0} {:4.0} {:4.0} {:4.0} wheels {:4.0} {:4.0} {:4.0} {:4.0} body {:3.0} | {:?} {:?} fall {:?}",
                row.base_m[2],
                row.rpy_rad[0],
                row.rpy_rad[1],
                row.q[leg],
                row.q[4 + leg],
                row.q[12 + leg],
                c.feet_n[0],
                c.feet_n[1],
                c.feet_n[2],
                c.feet_n[3],
                c.wheels_n[0],
                c.wheels_n[1],
                c.wheels_n[2],
                c.wheels_n[3],
                c.body_max_n,
                s.action,
                s.reason,
                cl.fall_cause()
            );
        }
    }
}
