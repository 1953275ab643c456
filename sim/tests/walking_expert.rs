//! The walking expert's standing balance (issue 17): on flat ground it holds the walking stance
//! with the legs' load folded into the targets, so the robot neither sags like the plain PD hold
//! nor tips, and it stands through a push on the passenger.

use controller::layout::{JointKind, LEGS, LocomotionMode, WALKING_POSE_RAD, joint_index};
use rapier3d::math::Vector;
use sim::robot::{RobotModel, default_urdf_path};
use sim::spawn::{actuator_frame, standing_world};
use sim::terrain::Terrain;
use sim::walking_expert::StandingBalance;
use sim::world::{Disturbance, PhysicsConfig, SimWorld};

struct Stood {
    /// Base height over the mean foot centre height, m.
    height_over_feet_m: f32,
    /// The posture's own (the kinematic height, no sag), m.
    nominal_m: f32,
    calf_sag_rad: f32,
    worst_tilt_rad: f32,
    drift_m: f32,
    fell: bool,
}

fn stand(expert: bool, push_n: f32) -> Stood {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let mut w: SimWorld = standing_world(
        &model,
        Terrain::flat(),
        LocomotionMode::Walking,
        [0.0; 3],
        PhysicsConfig::default(),
    );
    let balance = StandingBalance::default();
    let p0 = w.base_pose().translation;
    let mut worst_tilt = 0.0f32;
    for k in 0..500 {
        let t = k as f32 * 0.02;
        w.disturbance = if (2.0..2.5).contains(&t) {
            Disturbance {
                force_n: Vector::new(0.0, push_n, 0.0),
                torque_nm: Vector::ZERO,
            }
        } else {
            Disturbance::default()
        };
        if expert {
            w.set_command(actuator_frame(
                &balance.tick(&w).targets,
                LocomotionMode::Walking,
            ));
        }
        w.step_tick();
        let up = w.base_pose().rotation * Vector::Z;
        worst_tilt = worst_tilt.max(up.z.clamp(-1.0, 1.0).acos());
    }
    let (q, _) = w.joint_state();
    let pose = w.base_pose();
    let feet_z: f32 = LEGS
        .iter()
        .map(|&l| {
            pose.transform_point(Vector::from(controller::stance::foot_centre_m(l, &q)))
                .z
        })
        .sum::<f32>()
        / 4.0;
    let nominal = -LEGS
        .iter()
        .map(|&l| controller::stance::foot_centre_m(l, &WALKING_POSE_RAD)[2])
        .sum::<f32>()
        / 4.0;
    let calf = joint_index(JointKind::Lower, LEGS[0]);
    let p = pose.translation;
    Stood {
        height_over_feet_m: p.z - feet_z,
        nominal_m: nominal,
        calf_sag_rad: WALKING_POSE_RAD[calf] - q[calf],
        worst_tilt_rad: worst_tilt,
        drift_m: ((p.x - p0.x).powi(2) + (p.y - p0.y).powi(2)).sqrt(),
        fell: !w.is_finite() || worst_tilt > 0.8 || w.contacts().body_max_n > 1.0,
    }
}

#[test]
fn the_balance_holds_the_walking_stance_without_the_sag() {
    let plain = stand(false, 0.0);
    let expert = stand(true, 0.0);
    for (name, s) in [("plain PD hold", &plain), ("standing balance", &expert)] {
        println!(
            "{name}: base {:.4} m over the feet (posture {:.4}), calf sag {:.3} rad, tilt {:.3} rad, drift {:.3} m",
            s.height_over_feet_m, s.nominal_m, s.calf_sag_rad, s.worst_tilt_rad, s.drift_m
        );
    }
    assert!(!expert.fell);
    // The plain hold sags by centimetres; the balance stands at the posture's height.
    assert!(plain.nominal_m - plain.height_over_feet_m > 0.02);
    assert!((expert.nominal_m - expert.height_over_feet_m).abs() < 0.01);
    assert!(expert.calf_sag_rad.abs() < 0.03, "{}", expert.calf_sag_rad);
    assert!(expert.worst_tilt_rad < 0.05);
    assert!(expert.drift_m < 0.05);
}

#[test]
fn the_balance_stands_through_a_push_on_the_passenger() {
    // 200 N sideways for 0.5 s on the passenger's centre of mass, about 0.9 m up (measured: the
    // balance tilts 0.12 rad and stands, the plain PD hold rolls over; at 300 N both roll over, as a
    // stance that does not step must).
    let (expert, plain) = (stand(true, 200.0), stand(false, 200.0));
    println!(
        "200 N: the balance tilts {:.3} rad (fell {}), the plain PD hold {:.3} rad (fell {})",
        expert.worst_tilt_rad, expert.fell, plain.worst_tilt_rad, plain.fell
    );
    assert!(!expert.fell);
    assert!(expert.worst_tilt_rad < 0.3);
    assert!(
        plain.fell,
        "the control: without the balance the same push rolls the robot over"
    );
}
