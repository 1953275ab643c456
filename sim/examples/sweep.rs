//! Speed and fidelity of physics settings: `cargo run --release -p sim --example sweep`.
use controller::layout::LocomotionMode;
use rapier3d::math::Vector;
use rapier3d::prelude::*;
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::spawn::standing_world;
use sim_core::terrain::Terrain;
use sim_core::world::PhysicsConfig;

// The same single-joint PD model as `tests/physics.rs`.
include!("../core/tests/common/one_link_rig.rs");
include!("../core/tests/common/pd_model.rs");

fn main() {
    let m = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let cfgs = [
        (0.02, 1, 1, 8, 0),
        (0.02, 1, 1, 4, 0),
        (0.02, 1, 1, 2, 0),
        (0.02, 1, 2, 2, 0),
        (0.02, 1, 2, 4, 0),
        (0.01, 2, 1, 2, 0),
        (0.01, 2, 1, 1, 0),
        (0.01, 2, 2, 1, 0),
        (0.005, 4, 1, 1, 0),
        (0.005, 4, 1, 8, 0),
        (0.005, 4, 4, 1, 1),
    ];
    println!("dt  sub it pgs stab | ticks/s | PD err | walk z drift | wheel drift");
    for (dt, sub, it, pgs, stab) in cfgs {
        let cfg = PhysicsConfig {
            dt_s: dt,
            substeps: sub,
            solver_iterations: it,
            pgs_iterations: pgs,
            stabilization_iterations: stab,
            ..PhysicsConfig::default()
        };
        let pd = pd_step_error(cfg, 0.5, 500.0, 5.0);
        let mut out = Vec::new();
        let mut rate = 0.0;
        for mode in [LocomotionMode::Walking, LocomotionMode::Wheeled] {
            let mut w = standing_world(&m, Terrain::flat(), mode, [0.0; 3], cfg);
            let p0 = w.base_pose().translation;
            let t = std::time::Instant::now();
            for _ in 0..500 {
                w.step_tick();
            }
            rate += 500.0 / t.elapsed().as_secs_f64() / 2.0;
            let p = w.base_pose().translation;
            out.push((p.z, ((p.x - p0.x).powi(2) + (p.y - p0.y).powi(2)).sqrt()));
        }
        println!(
            "{dt} {sub} {it} {pgs} {stab} | {rate:7.0} | {pd:.3} | {:.4} {:.4} | {:.4}",
            out[0].0, out[0].1, out[1].1
        );
    }
}
