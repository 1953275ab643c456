use controller::layout::LocomotionMode;
use sim::robot::{MassRandomisation, RobotModel, default_urdf_path};
use sim::spawn::{hold_frame, place_on_ground, posture};
use sim::terrain::Terrain;
use sim::world::{PhysicsConfig, SimWorld};

fn main() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    println!("total mass {:.2} kg", model.total_mass_kg());
    let args: Vec<f32> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let mut cfg = PhysicsConfig::default();
    if args.len() >= 5 {
        cfg = PhysicsConfig {
            dt_s: args[0],
            substeps: args[1] as u32,
            solver_iterations: args[2] as usize,
            pgs_iterations: args[3] as usize,
            stabilization_iterations: args[4] as usize,
        };
    }
    for mode in [LocomotionMode::Walking, LocomotionMode::Wheeled] {
        let q = posture(mode);
        let mut w = SimWorld::new(
            &model,
            Terrain::flat(),
            rapier3d::math::Pose::IDENTITY,
            &q,
            MassRandomisation::default(),
            cfg,
        );
        place_on_ground(&mut w, 0.0, 0.0, 0.0, &q);
        let p0 = w.base_pose().translation;
        w.set_command(hold_frame(&q, mode));
        let t = std::time::Instant::now();
        let ticks = 500;
        for k in 0..ticks {
            w.step_tick();
            if k % 50 == 49 || k < 3 {
                let balls = sim::spawn::contact_balls(&w);
                let pen: Vec<f32> = balls
                    .iter()
                    .map(|(p, r)| ((p.z - r) * 1000.0).round())
                    .collect();
                print!("bottom(mm)={pen:?} ");
                let p = w.base_pose();
                let (qq, _) = w.joint_state();
                let c = w.contacts();
                let fsum: f32 = c.feet_n.iter().chain(&c.wheels_n).sum();
                let (rx, ry, _) = p.rotation.to_euler(rapier3d::glamx::EulerRot::XYZ);
                println!(
                    "{mode:?} t={:.2} z={:.4} dx={:.4} dy={:.4} roll={:.4} pitch={:.4} F={:.1}N (W={:.1}) q_calf={:.3} feet={:?} wheels={:?}",
                    w.time_s(),
                    p.translation.z,
                    p.translation.x - p0.x,
                    p.translation.y - p0.y,
                    rx,
                    ry,
                    fsum,
                    model.total_mass_kg() * 9.81,
                    qq[12],
                    c.feet_n.map(|f| f.round()),
                    c.wheels_n.map(|f| f.round())
                );
            }
        }
        println!(
            "{mode:?}: {:.0} ticks/s",
            ticks as f64 / t.elapsed().as_secs_f64()
        );
    }
}
