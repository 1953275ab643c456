//! The rapier side of the second-simulator check (`scripts/mujoco_check.py`): prints, as
//! JSON, the robot's drive table (posture, gains, effort limits, armature) and three measurements
//! at each physics setting: the walking stance after 5 s (base height, front-left calf sag, drift),
//! a drop of the standing robot from 5 cm (lowest base height, height after 3 s), and a 0.2 rad step
//! of the front-left calf's target with the robot floating without gravity (overshoot and peak time).
//! `cargo run --release -p sim --example cross_check > rapier.json`.

use controller::layout::{JOINTS, JointKind, LEGS, LocomotionMode, NUM_JOINTS, joint_index};
use rapier3d::math::{Pose, Vector};
use sim_core::robot::{RobotModel, WHEEL_ROTOR_INERTIA_KGM2, default_urdf_path};
use sim_core::spawn::{hold_frame, posture, standing_world};
use sim_core::terrain::Terrain;
use sim_core::world::{PhysicsConfig, SimWorld};

fn stand(model: &RobotModel, physics: PhysicsConfig) -> serde_json::Value {
    let mut w = standing_world(
        model,
        Terrain::flat(),
        LocomotionMode::Walking,
        [0.0; 3],
        physics,
    );
    let p0 = w.base_pose().translation;
    run(&mut w, 5.0);
    let p = w.base_pose().translation;
    let calf = joint_index(JointKind::Lower, LEGS[0]);
    let (q, _) = w.joint_state();
    serde_json::json!({
        "start_base_z_m": p0.z,
        "base_z_m": p.z,
        "calf_sag_rad": posture(LocomotionMode::Walking)[calf] - q[calf],
        "drift_m": ((p.x - p0.x).powi(2) + (p.y - p0.y).powi(2)).sqrt(),
    })
}

fn drop(model: &RobotModel, physics: PhysicsConfig) -> serde_json::Value {
    let q = posture(LocomotionMode::Walking);
    let mut w = standing_world(
        model,
        Terrain::flat(),
        LocomotionMode::Walking,
        [0.0; 3],
        physics,
    );
    let start = w.base_pose().translation + Vector::new(0.0, 0.0, 0.05);
    w.reset_robot(Pose::from_translation(start), &q);
    w.set_command(hold_frame(&q, LocomotionMode::Walking));
    let mut lowest = f32::INFINITY;
    let ticks = (3.0 / tick_s(&w)) as usize;
    for _ in 0..ticks {
        w.step_tick();
        lowest = lowest.min(w.base_pose().translation.z);
    }
    serde_json::json!({
        "start_base_z_m": start.z,
        "lowest_base_z_m": lowest,
        "final_base_z_m": w.base_pose().translation.z,
    })
}

fn calf_step(model: &RobotModel, physics: PhysicsConfig) -> serde_json::Value {
    let mut q = posture(LocomotionMode::Walking);
    let mut w = SimWorld::new(
        model,
        Terrain::flat(),
        Pose::from_translation(Vector::new(0.0, 0.0, 3.0)),
        &q,
        Default::default(),
        physics,
    );
    w.physics.gravity = Vector::ZERO;
    let calf = joint_index(JointKind::Lower, LEGS[0]);
    let (start, step) = (q[calf], 0.2);
    q[calf] += step;
    w.set_command(hold_frame(&q, LocomotionMode::Walking));
    let (mut peak, mut peak_t) = (f32::NEG_INFINITY, 0.0);
    let ticks = (1.0 / tick_s(&w)) as usize;
    for k in 1..=ticks {
        w.step_tick();
        let now = w.joint_state().0[calf] - start;
        if now > peak {
            peak = now;
            peak_t = k as f32 * tick_s(&w);
        }
    }
    serde_json::json!({
        "step_rad": step,
        "overshoot": (peak - step) / step,
        "peak_time_s": peak_t,
    })
}

fn tick_s(w: &SimWorld) -> f32 {
    w.config().dt_s * w.config().substeps as f32
}

fn run(w: &mut SimWorld, seconds: f32) {
    for _ in 0..(seconds / tick_s(w)) as usize {
        w.step_tick();
    }
}

fn main() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).expect("the URDF loads");
    let q = posture(LocomotionMode::Walking);
    let joints: Vec<serde_json::Value> = (0..NUM_JOINTS)
        .map(|i| {
            let j = &JOINTS[i];
            serde_json::json!({
                "name": j.name,
                "wheel": j.kind == JointKind::Wheel,
                "posture_rad": q[i],
                "kp_nm_rad": j.kp_nm_rad,
                "kd_nm_s_rad": j.kd_nm_s_rad,
                "effort_nm": j.effort_limit_nm,
                "armature_kgm2": if j.kind == JointKind::Wheel { WHEEL_ROTOR_INERTIA_KGM2 } else { 0.0 },
            })
        })
        .collect();
    let settings = PhysicsConfig::compared();
    let rapier: serde_json::Map<String, serde_json::Value> = settings
        .iter()
        .map(|&(name, physics)| {
            (
                name.to_string(),
                serde_json::json!({
                    "stand": stand(&model, physics),
                    "drop": drop(&model, physics),
                    "calf_step": calf_step(&model, physics),
                }),
            )
        })
        .collect();
    let out = serde_json::json!({
        "urdf": default_urdf_path(),
        "total_mass_kg": model.total_mass_kg(),
        "joints": joints,
        "rapier": rapier,
    });
    println!("{}", serde_json::to_string_pretty(&out).expect("JSON"));
}
