//! Does the walking expert's gait clock make it clonable? Collects rows under the expert (walking
//! training environments), then fits the same 128-128-128 clone twice, on the teacher observation
//! alone and with the clock's `(sin 2 pi phase, cos 2 pi phase)` appended, and prints both
//! validation losses (0.5 MSE in raw action units). Offline only: the controller has no clock yet.
//! `cargo run --release -p train --example phase_cloning`

use sim::env::{EnvConfig, VecEnv};
use sim::robot::{RobotModel, default_urdf_path};
use sim::walking_expert::WalkingExperts;
use train::algorithms::{Dataset, DistillConfig, Distiller};

fn main() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).expect("URDF");
    let (envs, steps) = (128, 400);
    let mut env = VecEnv::new(model, EnvConfig::walking(envs, 7));
    let mut experts = WalkingExperts::new(envs);
    let od = env.obs_dim();
    let (mut plain, mut clocked) = (Dataset::default(), Dataset::default());
    plain.obs_dim = od;
    clocked.obs_dim = od + 2;
    plain.act_dim = env.action_dim();
    clocked.act_dim = env.action_dim();
    for _ in 0..steps {
        let labels = experts.actions(&env);
        let phases = experts.phases();
        for (i, obs) in env.observations().chunks(od).enumerate() {
            plain.obs.extend_from_slice(obs);
            clocked.obs.extend_from_slice(obs);
            let a = 2.0 * core::f32::consts::PI * phases[i];
            clocked.obs.extend([a.sin(), a.cos()]);
        }
        plain.act.extend_from_slice(&labels);
        clocked.act.extend_from_slice(&labels);
        env.step(&labels);
    }
    for (name, data) in [
        ("observation alone", &plain),
        ("with the gait clock", &clocked),
    ] {
        let mut d = Distiller::new(
            data.obs_dim,
            data.act_dim,
            DistillConfig {
                hidden: vec![128, 128, 128],
                learning_rate: 1e-3,
                max_epochs: 150,
                seed: 3,
                ..DistillConfig::default()
            },
        );
        let logs = d.fit(data, |_| {});
        let best = logs
            .iter()
            .map(|l| l.validation_loss)
            .fold(f32::INFINITY, f32::min);
        println!(
            "{name}: {} rows, best validation loss {best:.4} after {} epochs",
            data.len(),
            logs.len()
        );
    }
}
