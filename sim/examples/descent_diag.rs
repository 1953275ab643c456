//! Diagnosis (not a test): the walking expert walking down a pyramid of stairs from its platform,
//! straight and at angles, at a few difficulties; prints where and how each walk ends.
use controller::layout::LocomotionMode;
use rand::SeedableRng;
use rapier3d::math::Vector;
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::spawn::{actuator_frame, standing_world};
use sim_core::terrain::{COURSE_SET, SubTerrain, Terrain, Tile};
use sim_core::world::PhysicsConfig;

fn main() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let args: Vec<String> = std::env::args().collect();
    let speed: f32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0.5);
    let verbose = args.get(2).is_some();
    for difficulty in [0.75f32, 0.85, 0.95] {
        for yaw in [0.0f32, 0.2, 0.5, 0.785] {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
            let tile = Tile::generate(
                SubTerrain::PyramidStairs,
                difficulty,
                [0.0, 0.0],
                &COURSE_SET,
                &mut rng,
            );
            let mut w = standing_world(
                &model,
                Terrain::single(tile),
                LocomotionMode::Walking,
                [0.0, 0.0, yaw],
                PhysicsConfig::default(),
            );
            let mut expert = experts::walking::WalkingExpert::default();
            let mut worst = (0.0f32, 0.0f32, 0.0f32);
            let mut end = "ok";
            for k in 0..600 {
                let cmd = if k < 50 { [0.0; 3] } else { [speed, 0.0, 0.0] };
                let tick = expert.tick(&w, cmd, 0.02);
                w.set_command(actuator_frame(&tick.targets, LocomotionMode::Walking));
                w.step_tick();
                let p = w.base_pose().translation;
                let rpy = sim_core::closed_loop::rpy(w.base_pose().rotation);
                let up = w.base_pose().rotation * Vector::Z;
                let tilt = up.z.clamp(-1.0, 1.0).acos();
                let r = (p.x * p.x + p.y * p.y).sqrt();
                if verbose && k % 5 == 0 && r > 1.0 && r < 3.5 {
                    println!(
                        "   t {:.2} r {:.2} z {:.2} roll {:+.2} pitch {:+.2} tilt {:.2} stance {:?} v {:.2}",
                        k as f32 * 0.02,
                        r,
                        p.z,
                        rpy[0],
                        rpy[1],
                        tilt,
                        tick.stance.map(u8::from),
                        w.base_velocity().length()
                    );
                }
                if verbose && (2.1..2.6).contains(&r) && difficulty > 0.9 && yaw == 0.0 {
                    let (q, _) = w.joint_state();
                    let pose = w.base_pose();
                    let feet: Vec<String> = controller::layout::LEGS
                        .iter()
                        .map(|&leg| {
                            let f = experts::walking::kinematics::foot_m(leg, &q);
                            let pw = pose.transform_point(Vector::new(f[0], f[1], f[2]));
                            let h = w.terrain.height_at(pw.x, pw.y);
                            // Distance to the next lower step's edge along x (edges at 1.5 + 0.3 k).
                            let edge = (pw.x - 1.5).rem_euclid(0.3);
                            format!(
                                "x {:.3} z-h {:+.3} to-edge {:.3}",
                                pw.x,
                                pw.z - h,
                                0.3 - edge
                            )
                        })
                        .collect();
                    println!(
                        "      k {k} stance {:?} {}",
                        tick.stance.map(u8::from),
                        feet.join(" | ")
                    );
                }
                if tilt > worst.0 {
                    worst = (tilt, r, rpy[1]);
                }
                if tilt > 0.6 {
                    end = "tilt>0.6";
                    break;
                }
                if w.contacts().body_max_n > 1.0 {
                    end = "body contact";
                    break;
                }
                if r > 3.6 {
                    break;
                }
            }
            let p = w.base_pose().translation;
            println!(
                "difficulty {difficulty:.2} yaw {yaw:.2}: {end:13} at r {:.2} m, worst tilt {:.2} at r {:.2} (pitch {:+.2})",
                (p.x * p.x + p.y * p.y).sqrt(),
                worst.0,
                worst.1,
                worst.2
            );
        }
    }
}
