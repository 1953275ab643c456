//! `cargo run --release -p sim -- bench`: physics steps/s and policy steps/s, one environment on one
//! thread and one environment per worker on all cores.

use std::time::Instant;

use controller::Pipeline;
use controller::frame::Command;
use controller::layout::{ActionKind, LocomotionMode, MAX_ACTION_DIM};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::math::Pose;
use rayon::prelude::*;

use crate::policy_io::PolicyData;
use crate::robot::{MassRandomisation, RobotModel};
use crate::sensors::{SensorNoise, read_sensors};
use crate::spawn::{hold_frame, place_on_ground, posture};
use crate::terrain::{ROUGH_SET, SubTerrain, Terrain, Tile};
use crate::world::{PhysicsConfig, SimWorld};

/// Ticks per measurement and environment.
const TICKS: usize = 1000;

fn new_world(model: &RobotModel, seed: u64, physics: PhysicsConfig) -> SimWorld {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let tile = Tile::generate(
        SubTerrain::RandomRough,
        0.5,
        [0.0, 0.0],
        &ROUGH_SET,
        &mut rng,
    );
    let q = posture(LocomotionMode::Walking);
    let mut w = SimWorld::new(
        model,
        Terrain::single(tile),
        Pose::IDENTITY,
        &q,
        MassRandomisation::default(),
        physics,
    );
    place_on_ground(&mut w, 0.0, 0.0, 0.0, &q);
    w.set_command(hold_frame(&q, LocomotionMode::Walking));
    w
}

/// What one environment does per tick in a measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Workload {
    /// Physics only.
    Physics,
    /// Sensors (noise on), the controller pipeline with a zero action, physics: what a trainer's
    /// rollout costs besides its batched network.
    EnvStep,
    /// The full closed loop with the student MLP inside the controller.
    ClosedLoop,
}

fn run_env(
    model: &RobotModel,
    student: &PolicyData,
    seed: u64,
    physics: PhysicsConfig,
    work: Workload,
) {
    let mut w = new_world(model, seed, physics);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pipeline = Pipeline::new(ActionKind::Walking);
    let mut controller = controller::Controller::new(student.policy());
    let cmd = Command::idle(LocomotionMode::Walking);
    for k in 0..TICKS {
        match work {
            Workload::Physics => {}
            Workload::EnvStep => {
                let f = read_sensors(&w, k as u32, &SensorNoise::REFERENCE, &mut rng);
                let out = match pipeline.observe(&f, &cmd) {
                    Ok(obs) => {
                        std::hint::black_box(obs);
                        pipeline.act(&[0.0; MAX_ACTION_DIM])
                    }
                    Err(fault) => pipeline.hold(fault),
                };
                w.set_command(out);
            }
            Workload::ClosedLoop => {
                let f = read_sensors(&w, k as u32, &SensorNoise::NONE, &mut rng);
                w.set_command(controller.step(&f, &cmd));
            }
        }
        w.step_tick();
    }
}

/// Measures `work`: returns ticks/s on one thread and summed over `envs` environments in parallel.
pub fn measure(
    model: &RobotModel,
    student: &PolicyData,
    physics: PhysicsConfig,
    work: Workload,
    envs: usize,
) -> (f64, f64) {
    let t = Instant::now();
    run_env(model, student, 1, physics, work);
    let single = TICKS as f64 / t.elapsed().as_secs_f64();
    let t = Instant::now();
    (0..envs)
        .into_par_iter()
        .for_each(|i| run_env(model, student, i as u64 + 2, physics, work));
    let parallel = (TICKS * envs) as f64 / t.elapsed().as_secs_f64();
    (single, parallel)
}

/// Prints the benchmark table.
pub fn print_bench(model: &RobotModel, student: &PolicyData) {
    let threads = rayon::current_num_threads();
    let envs = 2 * threads;
    println!("sim benchmark: {TICKS} ticks per environment, rough terrain, walking posture held");
    println!(
        "{:<34} {:>18} {:>12} {:>22}",
        "physics setting / workload",
        "physics steps/tick",
        "1 env, 1 thr",
        format!("{envs} envs, {threads} threads")
    );
    for (name, physics) in [
        ("default (20 ms x 1, 1 it, 8 PGS)", PhysicsConfig::default()),
        ("reference (5 ms x 4, 4 it)", PhysicsConfig::REFERENCE_200HZ),
    ] {
        for work in [Workload::Physics, Workload::EnvStep, Workload::ClosedLoop] {
            let (one, many) = measure(model, student, physics, work, envs);
            println!(
                "{:<34} {:>18} {:>9.0}/s {:>19.0}/s",
                format!("{name} {work:?}"),
                physics.substeps,
                one,
                many
            );
        }
    }
}
