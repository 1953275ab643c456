//! How steep a slope each posture stands on, across it and along it: the physical limit behind the
//! teachers' falls on the steepest curriculum levels. Gravity is tilted slowly (0.05 rad/s)
//! under the robot standing on flat ground in its posture with the nominal 50 kg passenger, held by the
//! posture's PD servos with the wheels braked, until the base leans 0.3 rad off the ground or a body
//! part touches it; the slope is `tan` of the tilt at that moment.
//!
//! `cargo test --release -p sim-core --test tipping -- --nocapture` prints the figures.

use controller::layout::{JointKind, LEGS, LocomotionMode, NUM_JOINTS, joint_index};
use rapier3d::math::{Pose, Vector};
use sim_core::robot::{MassRandomisation, RobotModel, default_urdf_path};
use sim_core::spawn::{hold_frame, place_on_ground, posture};
use sim_core::terrain::Terrain;
use sim_core::world::{PhysicsConfig, SimWorld};

/// Tilt rate of gravity, rad/s: slow enough that the figures are static ones.
const TILT_RATE_RAD_S: f32 = 0.05;

/// The slope (rise over run) at which the robot held at `q` tips, with gravity tilted about the world
/// `axis` by `sign` (world x: across the slope, a roll; world y: along it, a pitch).
fn tipping_slope(
    m: &RobotModel,
    mode: LocomotionMode,
    q: &[f32; NUM_JOINTS],
    axis: Vector,
    sign: f32,
) -> f32 {
    let cfg = PhysicsConfig::default();
    let mut w = SimWorld::new(
        m,
        Terrain::flat(),
        Pose::IDENTITY,
        q,
        MassRandomisation::default(),
        cfg,
    );
    place_on_ground(&mut w, 0.0, 0.0, 0.0, q);
    w.set_command(hold_frame(q, mode));
    for _ in 0..50 {
        w.step_tick(); // settle
    }
    let mut tilt_rad = 0.0;
    while tilt_rad < 1.0 {
        w.tilt_gravity(axis, sign * tilt_rad);
        w.step_tick();
        let up = w.base_pose().rotation * Vector::Z;
        if w.contacts().body_max_n > 1.0 || up.z < 0.3f32.cos() {
            return tilt_rad.tan();
        }
        tilt_rad += TILT_RATE_RAD_S * cfg.dt_s * cfg.substeps as f32;
    }
    f32::INFINITY
}

/// Tipping slopes `[across (left side down), across (right side down), nose down, nose up]`.
fn tipping_slopes(m: &RobotModel, mode: LocomotionMode, q: &[f32; NUM_JOINTS]) -> [f32; 4] {
    [
        tipping_slope(m, mode, q, Vector::X, 1.0),
        tipping_slope(m, mode, q, Vector::X, -1.0),
        tipping_slope(m, mode, q, Vector::Y, 1.0),
        tipping_slope(m, mode, q, Vector::Y, -1.0),
    ]
}

/// The walking posture with the hips at `hip_rad` (left +, right -).
fn walking_with_hips(hip_rad: f32) -> [f32; NUM_JOINTS] {
    let mut q = posture(LocomotionMode::Walking);
    for leg in LEGS {
        q[joint_index(JointKind::Hip, leg)] = if leg.is_left() { hip_rad } else { -hip_rad };
    }
    q
}

#[test]
fn postures_tip_where_their_support_ends() {
    let m = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let walking_mode = LocomotionMode::Walking;
    let wheeled = tipping_slopes(
        &m,
        LocomotionMode::Wheeled,
        &posture(LocomotionMode::Wheeled),
    );
    let walking = tipping_slopes(&m, walking_mode, &posture(walking_mode));
    let reference = tipping_slopes(&m, walking_mode, &walking_with_hips(0.0));
    let wider = tipping_slopes(&m, walking_mode, &walking_with_hips(0.2));
    for (name, s) in [
        ("wheeled", wheeled),
        ("walking (hips 0.1)", walking),
        ("walking, the reference's hips 0", reference),
        ("walking, hips 0.2", wider),
    ] {
        println!(
            "{name}: tips across at slope {:.3} / {:.3}, along at {:.3} (nose down) / {:.3} (nose up)",
            s[0], s[1], s[2], s[3]
        );
    }
    // Measured at the default four 5 ms steps: wheeled 0.472 / 0.471 across, 0.412 / 0.376 along
    // (0.497 / 0.500 and 0.420 / 0.384 at one 20 ms step, whose drive damps more). The steepest curriculum slope
    // (0.4) leaves it a little margin across and almost none nose up: with a 60 kg passenger, the
    // disturbances and the accelerations of driving, levels 8-9 are at the edge of what it can stand.
    assert!(
        wheeled[..2].iter().all(|&s| (0.45..0.55).contains(&s)),
        "{wheeled:?}"
    );
    assert!(
        wheeled[2..].iter().all(|&s| (0.35..0.45).contains(&s)),
        "{wheeled:?}"
    );
    // Measured: the reference's walking posture (hips 0) 0.136 / 0.136 across, 0.317 / 0.331 along.
    // Its feet stand 0.38 m apart (the B2's hip spacing) under a centre of mass 0.8 m up: a 9 degree
    // side slope tips it even on four feet, whereas the sub-terrains reach 0.4.
    assert!(
        reference[..2].iter().all(|&s| (0.12..0.2).contains(&s)),
        "{reference:?}"
    );
    assert!(
        reference[2..].iter().all(|&s| (0.28..0.4).contains(&s)),
        "{reference:?}"
    );
    // Measured: this project's walking posture (hips 0.1) 0.233 across, about 1.7 times the reference's; hips 0.2
    // would give 0.329. Along the slope the hips change nothing.
    assert!(
        walking[..2].iter().all(|&s| s > 1.4 * reference[0]),
        "{walking:?}"
    );
    assert!(wider[..2].iter().all(|&s| s > walking[0]), "{wider:?}");
    for s in [walking, wider] {
        assert!(
            s[2..]
                .iter()
                .zip(&reference[2..])
                .all(|(a, b)| (a - b).abs() < 0.03),
            "{s:?}"
        );
    }
}
