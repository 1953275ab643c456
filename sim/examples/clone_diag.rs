//! Diagnosis (not a test): a walking policy on the staircase with the walking expert beside it in
//! the shadow, as DAgger labels it. Every `EVERY` ticks one line: the base (x, forward speed, pitch,
//! height over the ground), which feet the clock has down, and per leg how far the policy's joint
//! targets are from the expert's label on the same state (largest of hip, thigh, calf, rad), with the
//! expert's and the policy's mean thigh and calf targets. From tick `HANDOVER` on (if given) the
//! expert drives instead, from the state the policy left: whether the expert climbs out of the
//! policy's stall tells a label that the network did not learn from a state that the expert cannot
//! leave either.
//!
//! `cargo run --release -p sim --example clone_diag -- POLICY RISER SEED [HANDOVER] [EVERY] [noise]`
use controller::frame::Command;
use controller::layout::{LocomotionMode, WALKING_JOINTS};
use experts::walking::WalkingExpert;
use rand::SeedableRng;
use sim::staircase::{StaircaseOptions, staircase_command, staircase_start, staircase_terrain};
use sim_core::closed_loop::{ClosedLoop, rpy};
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::PolicyData;
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::sensors::SensorNoise;
use sim_core::spawn::{actuator_frame, world_at};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let policy_path = args
        .first()
        .cloned()
        .unwrap_or_else(|| "fixtures/policy/student.postcard".to_string());
    let riser: f32 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(0.18);
    let seed: u64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(1);
    let handover: usize = args
        .get(3)
        .and_then(|a| a.parse().ok())
        .unwrap_or(usize::MAX);
    let every: usize = args.get(4).and_then(|a| a.parse().ok()).unwrap_or(5);
    let noise = if args.iter().any(|a| a == "noise") {
        SensorNoise::REFERENCE
    } else {
        SensorNoise::NONE
    };
    let policy = PolicyData::load(std::path::Path::new(&policy_path)).expect("policy file");
    let model = RobotModel::from_urdf_file(&default_urdf_path()).expect("robot");
    let options = StaircaseOptions {
        riser_m: riser,
        ..StaircaseOptions::default()
    };
    // The scenario's own draws, in its order: start, then the passenger.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (terrain, stairs) = staircase_terrain(&options);
    let start = staircase_start(&stairs, &mut rng);
    let masses = PassengerConfig::REFERENCE.draw_masses(&mut rng);
    let physics = sim_core::world::PhysicsConfig::default();
    let world = world_at(
        &model,
        terrain,
        LocomotionMode::Walking,
        start,
        masses,
        physics,
    );
    let controller =
        controller::Controller::new(policy.policy()).with_initial_mode(LocomotionMode::Walking);
    let mut cl = ClosedLoop::new(world, controller, noise, PassengerConfig::REFERENCE, seed);
    let tick_s = physics.dt_s * physics.substeps as f32;
    let mut expert = WalkingExpert::default();
    let flight_foot = stairs.flight_foot_m();
    println!(
        "# riser {riser} m, seed {seed}, first riser at x {:+.2}, landing from {:+.2}; columns: t x vx pitch z-over-ground stance | per leg max |policy - expert| rad | thigh/calf mean expert vs policy",
        -flight_foot,
        -flight_foot + 8.0 * options.tread_m
    );
    for tick in 0..4500usize {
        let yaw = rpy(cl.world.base_pose().rotation)[2];
        let [vx, vy, wz] = staircase_command(options.speed_m_s, yaw);
        let command = Command {
            vx_m_s: vx,
            vy_m_s: vy,
            yaw_rate_rad_s: wz,
            ..Command::idle(LocomotionMode::Walking)
        };
        let driving_expert = tick >= handover;
        let label = if driving_expert {
            let label = expert.tick(&cl.world, [vx, vy, wz], tick_s);
            let frame = actuator_frame(&label.targets, LocomotionMode::Walking);
            cl.tick_driven(&command, &mut |_, _| frame);
            label
        } else {
            // The expert's label on the state before the tick, by the clock the controller's
            // pipeline stepped in it (as DAgger labels): the world is restored from a snapshot.
            let before = postcard::to_allocvec(&cl.world).expect("snapshot");
            cl.tick(&command);
            let world: sim_core::world::SimWorld = postcard::from_bytes(&before).expect("restore");
            let clock = cl.controller.pipeline().gait_clock();
            expert.follow(&world, [vx, vy, wz], clock, tick_s)
        };
        let policy_targets = cl.last_output.map(|o| o.targets()).unwrap_or_default();
        let pose = cl.world.base_pose();
        let p = pose.translation;
        let v = pose.rotation.inverse() * cl.world.base_velocity();
        if tick % every == 0 {
            let mut per_leg = [0.0f32; 4];
            let (mut thigh, mut calf) = ([0.0f32; 2], [0.0f32; 2]);
            for (i, &j) in WALKING_JOINTS.iter().enumerate() {
                let d = (policy_targets[j] - label.targets[j]).abs();
                per_leg[i / 3] = per_leg[i / 3].max(d);
                match i % 3 {
                    1 => {
                        thigh[0] += label.targets[j] / 4.0;
                        thigh[1] += policy_targets[j] / 4.0;
                    }
                    2 => {
                        calf[0] += label.targets[j] / 4.0;
                        calf[1] += policy_targets[j] / 4.0;
                    }
                    _ => {}
                }
            }
            let stance: String = label
                .stance
                .iter()
                .map(|&s| if s { 'S' } else { '.' })
                .collect();
            println!(
                "t {:6.2} x {:+.2} vx {:+.2} pitch {:+.2} z {:.2} {stance} | {:.2} {:.2} {:.2} {:.2} | thigh {:+.2} vs {:+.2} calf {:+.2} vs {:+.2}{}",
                cl.world.time_s(),
                p.x,
                v.x,
                rpy(pose.rotation)[1],
                p.z - cl.world.terrain.height_at(p.x, p.y),
                per_leg[0],
                per_leg[1],
                per_leg[2],
                per_leg[3],
                thigh[0],
                thigh[1],
                calf[0],
                calf[1],
                if driving_expert { " EXPERT" } else { "" },
            );
        }
        if cl.fallen() {
            println!(
                "FELL at t {:.2} x {:+.2}: {:?}",
                cl.world.time_s(),
                p.x,
                cl.fall_cause()
            );
            return;
        }
        if p.x > flight_foot + sim::staircase::EXIT_PAST_FOOT_M {
            println!("EXIT at t {:.2}", cl.world.time_s());
            return;
        }
    }
    println!("TIME LIMIT at x {:+.2}", cl.world.base_pose().translation.x);
}
