//! The controller's stance kinematics (constants, no URDF at run time) against the URDF: foot and
//! wheel centres through `sim`'s URDF forward kinematics, and the nominal centre of mass through the
//! URDF's inertial origins.

use controller::layout::{JOINTS, LEGS, NUM_JOINTS};
use controller::stance::{
    FOOT_RADIUS_M, NOMINAL_COM_M, WHEEL_RADIUS_M, foot_centre_m, wheel_centre_m,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim_core::robot::{RobotModel, default_urdf_path};

#[test]
fn foot_and_wheel_centres_match_the_urdf_at_random_joint_angles() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut worst = 0.0f32;
    for _ in 0..500 {
        let q: [f32; NUM_JOINTS] = core::array::from_fn(|i| {
            let (lo, hi) = JOINTS[i].soft_limits_rad();
            if JOINTS[i].is_position() {
                rng.random_range(lo..hi)
            } else {
                rng.random_range(-10.0..10.0)
            }
        });
        let balls = model.contact_balls(&q);
        for (l, &leg) in LEGS.iter().enumerate() {
            for (ours, theirs) in [
                (foot_centre_m(leg, &q), balls[l].0),
                (wheel_centre_m(leg, &q), balls[4 + l].0),
            ] {
                let d = (0..3)
                    .map(|k| (ours[k] - theirs[k]).abs())
                    .fold(0.0, f32::max);
                worst = worst.max(d);
            }
        }
    }
    // f32 forward kinematics of two different chains of rotations: 1e-5 m is rounding only.
    assert!(worst < 1e-5, "largest difference {worst} m");
}

#[test]
fn foot_and_wheel_radii_match_the_urdf() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let balls = model.contact_balls(&[0.0; NUM_JOINTS]);
    for (l, _) in LEGS.iter().enumerate() {
        assert_eq!(balls[l].1, FOOT_RADIUS_M);
        assert_eq!(balls[4 + l].1, WHEEL_RADIUS_M);
    }
}

#[test]
fn nominal_com_is_base_chair_and_passenger_from_the_urdf() {
    let robot = urdf_rs::read_file(default_urdf_path()).unwrap();
    let (mut m, mut mx, mut mz) = (0.0f64, 0.0f64, 0.0f64);
    for link in &robot.links {
        if ["base", "chair", "passenger"].contains(&link.name.as_str()) {
            let i = &link.inertial;
            m += i.mass.value;
            mx += i.mass.value * i.origin.xyz[0];
            mz += i.mass.value * i.origin.xyz[2];
        }
    }
    assert!((m - 87.0).abs() < 1e-9, "{m}");
    assert!((mx / m - f64::from(NOMINAL_COM_M[0])).abs() < 1e-6);
    assert!((mz / m - f64::from(NOMINAL_COM_M[2])).abs() < 1e-6);
    assert_eq!(NOMINAL_COM_M[1], 0.0);
}
