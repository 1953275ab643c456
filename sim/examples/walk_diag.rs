//! Diagnosis (not a test): the walking expert up the staircase from its approach, one line per tick
//! (the gait and its tick, the base, and per foot whether it stands or swings, its x and height over
//! the ground's, its contact force, and a swinging foot's planned touch-down x and height).
//!
//! `cargo run --release -p sim --example walk_diag -- [riser m] [ticks] [walk]`: `walk` lets the
//! expert walk where a step is near (`GaitParams::stair_walk`), the trot otherwise.
use experts::walking::{GaitParams, WalkingExpert};
use sim::staircase::{StaircaseOptions, expert_step, world_on_approach};
use sim_core::robot::{MassRandomisation, RobotModel, default_urdf_path};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let riser_m: f32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0.18);
    let ticks: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(400);
    let stair_walk = args.get(3).is_some_and(|s| s == "walk");
    let model = RobotModel::from_urdf_file(&default_urdf_path()).expect("the robot's URDF");
    let options = StaircaseOptions {
        riser_m,
        ..Default::default()
    };
    let (mut w, _) = world_on_approach(&model, &options, MassRandomisation::default());
    let mut expert = WalkingExpert::default();
    expert.gait = GaitParams {
        stair_walk,
        ..GaitParams::default()
    };
    for k in 0..ticks {
        let tick = expert_step(&mut w, &mut expert, k, 0.5);
        let p = w.base_pose().translation;
        let rpy = sim_core::closed_loop::rpy(w.base_pose().rotation);
        let feet: Vec<String> = (0..4)
            .map(|l| {
                let f = w
                    .physics
                    .colliders
                    .get(w.robot.feet[l])
                    .map_or(rapier3d::math::Vector::ZERO, |c| c.position().translation);
                let planned = tick.footholds[l]
                    .map_or(String::new(), |t| format!(">{:+.2},{:.2}", t[0], t[2]));
                format!(
                    "{}{:+.2},{:.2}/{:.2} {:4.0}N{planned}",
                    if tick.stance[l] { "S" } else { "w" },
                    f.x,
                    f.z,
                    w.terrain.height_at(f.x, f.y),
                    w.contacts().feet_n[l]
                )
            })
            .collect();
        println!(
            "{k:4} body {:3.0}N {:?}{:2} x {:+.2} y {:+.2} z {:.2} pitch {:+.2} roll {:+.2} vx {:+.2} | {}",
            w.contacts().body_max_n,
            tick.clock.gait(),
            tick.clock.tick(),
            p.x,
            p.y,
            p.z,
            rpy[1],
            rpy[0],
            w.base_velocity().x,
            feet.join(" | ")
        );
        if !w.is_finite() || rpy[0].abs() > 1.0 || rpy[1].abs() > 1.0 {
            break;
        }
    }
}
