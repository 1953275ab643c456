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

use sim_core::policy_io::PolicyData;
use sim_core::robot::{MassRandomisation, RobotModel};
use sim_core::sensors::{SensorNoise, read_sensors};
use sim_core::spawn::{place_on_ground, posture, standing_world};
use sim_core::terrain::{ROUGH_SET, SubTerrain, Terrain, Tile};
use sim_core::world::{PhysicsConfig, SimWorld};

/// Ticks per measurement and environment.
const TICKS: usize = 1000;

fn new_world(
    model: &RobotModel,
    seed: u64,
    physics: PhysicsConfig,
    terrain: SubTerrain,
) -> SimWorld {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let tile = Tile::generate(terrain, 0.5, [0.0, 0.0], &ROUGH_SET, &mut rng);
    standing_world(
        model,
        Terrain::single(tile),
        LocomotionMode::Walking,
        [0.0; 3],
        physics,
    )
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
    terrain: SubTerrain,
    work: Workload,
) {
    let mut w = new_world(model, seed, physics, terrain);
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
                let now = controller::time::Instant::from_micros(
                    k as u64 * controller::time::CONTROL_PERIOD.total_micros(),
                );
                w.set_command(controller.step(now, Some(&f), &cmd));
            }
        }
        w.step_tick();
    }
}

/// Measures `work` on a `terrain` tile: returns ticks/s on one thread and summed over `envs`
/// environments in parallel.
pub fn measure(
    model: &RobotModel,
    student: &PolicyData,
    physics: PhysicsConfig,
    terrain: SubTerrain,
    work: Workload,
    envs: usize,
) -> (f64, f64) {
    let t = Instant::now();
    run_env(model, student, 1, physics, terrain, work);
    let single = TICKS as f64 / t.elapsed().as_secs_f64();
    let t = Instant::now();
    (0..envs)
        .into_par_iter()
        .for_each(|i| run_env(model, student, i as u64 + 2, physics, terrain, work));
    let parallel = (TICKS * envs) as f64 / t.elapsed().as_secs_f64();
    (single, parallel)
}

/// Mean time of an episode reset, in microseconds: `(full rebuild of world and terrain, direct state
/// write of the robot)`, on a `kind` tile.
pub fn reset_cost_us(model: &RobotModel, kind: SubTerrain) -> (f64, f64) {
    let q = posture(LocomotionMode::Walking);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = 50;
    let t = Instant::now();
    let mut w = None;
    for _ in 0..n {
        let tile = Tile::generate(kind, 0.7, [0.0, 0.0], &ROUGH_SET, &mut rng);
        let mut world = SimWorld::new(
            model,
            Terrain::single(tile),
            Pose::IDENTITY,
            &q,
            MassRandomisation::default(),
            PhysicsConfig::default(),
        );
        place_on_ground(&mut world, 0.1, 0.2, 0.3, &q);
        w = Some(world);
    }
    let rebuild = t.elapsed().as_secs_f64() * 1e6 / f64::from(n);
    let mut world = w.expect("built");
    let t = Instant::now();
    for _ in 0..n {
        place_on_ground(&mut world, 0.1, 0.2, 0.3, &q);
    }
    (rebuild, t.elapsed().as_secs_f64() * 1e6 / f64::from(n))
}

/// Steps/s of the training environment ([`sim_core::env::VecEnv`], walking, noise, passenger and
/// disturbances on) with `envs` environments on the rayon pool, zero actions, `kinds` sub-terrains at
/// the curriculum's starting levels (0 to 5), over `steps` steps after a warm-up of 20; resets
/// included.
pub fn vec_env_steps_per_s(
    model: &RobotModel,
    kinds: Vec<SubTerrain>,
    envs: usize,
    steps: usize,
) -> f64 {
    let mut cfg = sim_core::env::EnvConfig::walking(envs, 1);
    cfg.curriculum.kinds = kinds;
    cfg.curriculum.enabled = false;
    let mut env = sim_core::env::VecEnv::new(model.clone(), cfg);
    let actions = vec![0.0; envs * env.action_dim()];
    for _ in 0..20 {
        env.step(&actions);
    }
    let t = Instant::now();
    for _ in 0..steps {
        std::hint::black_box(env.step(&actions));
    }
    (steps * envs) as f64 / t.elapsed().as_secs_f64()
}

/// Prints the benchmark table.
pub fn print_bench(model: &RobotModel, student: &PolicyData) {
    println!("episode reset (mean of 50):");
    for kind in [
        SubTerrain::Flat,
        SubTerrain::Boxes,
        SubTerrain::RandomRough,
        SubTerrain::PyramidStairs,
    ] {
        let (rebuild, write) = reset_cost_us(model, kind);
        println!(
            "  {kind:?}: rebuild world + terrain {rebuild:.0} us, direct state write {write:.0} us"
        );
    }
    let threads = rayon::current_num_threads();
    let envs = 2 * threads;
    println!("training environment (VecEnv, walking, zero actions, levels 0-5, resets included):");
    for (name, kinds) in [
        ("random rough", vec![SubTerrain::RandomRough]),
        (
            "the six sub-terrains",
            sim_core::env::CurriculumConfig::walking().kinds,
        ),
    ] {
        // 500 steps of 4 environments, 100 of 256: a few seconds each.
        for (envs, steps) in [(4, 500), (256, 100)] {
            let rate = vec_env_steps_per_s(model, kinds.clone(), envs, steps);
            println!("  {name}, {envs} envs, {threads} thr: {rate:.0} steps/s");
        }
    }
    println!(
        "ticks/s: {TICKS} ticks per environment, walking posture held (physics steps = ticks x steps/tick)"
    );
    println!(
        "{:<10} {:<12} {:<11} {:>6} {:>14} {:>20}",
        "physics",
        "terrain",
        "workload",
        "steps",
        "1 env, 1 thr",
        format!("{envs} envs, {threads} thr")
    );
    let settings = [
        ("default", PhysicsConfig::default()),
        ("20 ms", PhysicsConfig::ONE_STEP_20MS),
        ("200 Hz", PhysicsConfig::REFERENCE_200HZ),
    ];
    for (name, physics) in settings {
        for terrain in [SubTerrain::Flat, SubTerrain::RandomRough] {
            for work in [Workload::Physics, Workload::EnvStep, Workload::ClosedLoop] {
                if name == "200 Hz" && work == Workload::ClosedLoop {
                    continue;
                }
                let (one, many) = measure(model, student, physics, terrain, work, envs);
                let (t, w) = (format!("{terrain:?}"), format!("{work:?}"));
                println!(
                    "{name:<10} {t:<12} {w:<11} {:>6} {one:>12.0}/s {many:>18.0}/s",
                    physics.substeps
                );
            }
        }
    }
}
