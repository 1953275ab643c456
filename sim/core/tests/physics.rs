//! Validation of the physics against analytic values: free fall, a PD step response, standing in both
//! postures, and the height scan against rapier ray casts. These pin the simulator so that training
//! learns on something true.

use controller::layout::{JOINTS, JointKind, LEGS, LocomotionMode, NUM_JOINTS, joint_index};
use rapier3d::math::{Pose, Vector};
use rapier3d::prelude::*;
use sim_core::robot::{MassRandomisation, RobotModel, default_urdf_path};
use sim_core::sensors::height_scan;
use sim_core::spawn::{actuator_frame, place_on_ground, posture};
use sim_core::terrain::{ROUGH_SET, SubTerrain, Terrain, Tile};
use sim_core::world::{GRAVITY_M_S2, PhysicsConfig, SimWorld};

fn model() -> RobotModel {
    RobotModel::from_urdf_file(&default_urdf_path()).expect("URDF loads and matches the layout")
}

#[test]
fn urdf_matches_the_controller_layout() {
    let robot = urdf_rs::read_file(default_urdf_path()).unwrap();
    for spec in JOINTS.iter() {
        let j = robot
            .joints
            .iter()
            .find(|j| j.name == spec.name)
            .unwrap_or_else(|| panic!("{} missing", spec.name));
        if spec.is_position() {
            assert_eq!(j.joint_type, urdf_rs::JointType::Revolute, "{}", spec.name);
            assert!(
                (j.limit.lower as f32 - spec.lower_rad).abs() < 1e-6
                    && (j.limit.upper as f32 - spec.upper_rad).abs() < 1e-6
            );
        } else {
            assert_eq!(
                j.joint_type,
                urdf_rs::JointType::Continuous,
                "{}",
                spec.name
            );
        }
        assert!(
            (j.limit.effort as f32 - spec.effort_limit_nm).abs() < 1e-4,
            "{}",
            spec.name
        );
        assert!(
            (j.limit.velocity as f32 - spec.velocity_limit_rad_s).abs() < 1e-4,
            "{}",
            spec.name
        );
    }
    let m = model();
    assert_eq!(
        m.bodies.len(),
        21,
        "base + 5 moving links per leg (chair, passenger, feet merged)"
    );
    assert!(
        (m.total_mass_kg() - 107.0).abs() < 1e-3,
        "30 + 4 x 5 + 7 + 50 kg"
    );
    for (i, &b) in m.joint_body.iter().enumerate() {
        assert_eq!(m.bodies[b].joint.as_ref().unwrap().layout_index, i);
    }
}

#[test]
fn wheeled_posture_has_the_reference_wheel_base_and_track() {
    let m = model();
    let balls = m.contact_balls(&posture(LocomotionMode::Wheeled));
    let wheels = &balls[4..];
    let fl = wheels[0].0;
    let rr = wheels[3].0;
    assert!(
        ((fl.x - rr.x) - 0.64).abs() < 1e-3,
        "wheel base {}",
        fl.x - rr.x
    );
    assert!(((fl.y - rr.y) - 0.60).abs() < 1e-3, "track {}", fl.y - rr.y);
}

#[test]
fn free_fall_follows_the_integrator_exactly() {
    // No terrain under a robot 50 m up, drives off: the centre of mass falls under gravity alone.
    let m = model();
    let q = posture(LocomotionMode::Walking);
    let cfg = PhysicsConfig::default();
    let mut w = SimWorld::new(
        &m,
        Terrain::flat(),
        Pose::from_translation(Vector::new(0.0, 0.0, 50.0)),
        &q,
        MassRandomisation::default(),
        cfg,
    );
    // The base frame's origin: with the drives off and no ground, nothing moves the links relative to
    // each other, so every point of the robot falls alike.
    let z0 = w.base_pose().translation.z;
    let (h, steps_per_tick) = (cfg.dt_s, cfg.substeps);
    let mut worst_discrete = 0.0f32;
    for n in 1..=50u32 {
        w.step_tick();
        let z = w.base_pose().translation.z;
        // Symplectic Euler over k physics steps of h: v_k = -g k h, z_k = z_0 - g h^2 k (k + 1) / 2.
        let k = n * steps_per_tick;
        let discrete = z0 - GRAVITY_M_S2 * h * h * (k * (k + 1)) as f32 / 2.0;
        worst_discrete = worst_discrete.max((z - discrete).abs());
        // Against the continuous solution the integrator is ahead by g h t / 2.
        let t = k as f32 * h;
        let continuous = z0 - 0.5 * GRAVITY_M_S2 * t * t;
        assert!(
            (z - continuous).abs() <= 0.5 * GRAVITY_M_S2 * h * t + 1e-3,
            "t {t}"
        );
    }
    assert!(
        worst_discrete < 2e-3,
        "free fall off the integrator's solution by {worst_discrete} m"
    );
}

// `pd_step_error`: a single PD-driven link (`Rig`) against the analytic second-order response.
include!("common/one_link_rig.rs");
include!("common/pd_model.rs");

#[test]
fn pd_step_response_matches_the_analytic_second_order_system() {
    // A hip-like load: 0.5 kg m^2, kp 500, kd 5 (REFERENCE 1.5): natural frequency 5 Hz, damping 0.16.
    let fine = pd_step_error(PhysicsConfig::REFERENCE_200HZ, 0.5, 500.0, 5.0);
    let default = pd_step_error(PhysicsConfig::default(), 0.5, 500.0, 5.0);
    let long = pd_step_error(PhysicsConfig::ONE_STEP_20MS, 0.5, 500.0, 5.0);
    println!(
        "PD step max error / step: 200 Hz {fine:.3}, default 5 ms x 4 {default:.3}, 20 ms {long:.3}"
    );
    // Measured 0.051 at 200 Hz with rapier's 4 solver substeps: the drive is the analytic PD.
    assert!(fine < 0.06, "200 Hz: {fine}");
    // Measured 0.372 at one 20 ms step: the implicit drive over-damps a 5 Hz joint mode
    // (omega dt = 0.63); sim/README.md tabulates it. The default's four 5 ms steps come closer.
    assert!(long < 0.40, "20 ms: {long}");
    assert!(default < long, "default {default} against 20 ms {long}");
}

struct StandResult {
    height_error_m: f32,
    drift_m: f32,
    force_error: f32,
    calf_deflection_rad: f32,
}

fn stand(mode: LocomotionMode) -> StandResult {
    let m = model();
    let q = posture(mode);
    let mut w = sim_core::spawn::standing_world(
        &m,
        Terrain::flat(),
        mode,
        [0.0; 3],
        PhysicsConfig::default(),
    );
    let p0 = w.base_pose().translation;
    let ticks = 500; // 10 s
    let mut force_sum = 0.0;
    let mut samples = 0;
    for k in 0..ticks {
        w.step_tick();
        if k >= ticks - 50 {
            let c = w.contacts();
            force_sum += c.feet_n.iter().chain(&c.wheels_n).sum::<f32>();
            samples += 1;
        }
    }
    let (q_now, _) = w.joint_state();
    let p = w.base_pose().translation;
    let weight = m.total_mass_kg() * GRAVITY_M_S2;
    let calf = joint_index(JointKind::Lower, LEGS[0]);
    StandResult {
        height_error_m: (p.z - m.standing_height_m(&q_now)).abs(),
        drift_m: ((p.x - p0.x).powi(2) + (p.y - p0.y).powi(2)).sqrt(),
        force_error: (force_sum / samples as f32 - weight).abs() / weight,
        calf_deflection_rad: q[calf] - q_now[calf],
    }
}

#[test]
fn stands_ten_seconds_in_the_walking_posture() {
    let r = stand(LocomotionMode::Walking);
    println!(
        "walking: height error {:.4} m, drift {:.4} m, force error {:.4}, calf deflection {:.3} rad",
        r.height_error_m, r.drift_m, r.force_error, r.calf_deflection_rad
    );
    assert!(r.height_error_m < 0.02);
    assert!(r.drift_m < 0.05);
    assert!(r.force_error < 0.02);
    // Statics: a front foot carries about a quarter of 107 kg (262 N) 0.2255 m ahead of the knee,
    // 59 N m, so kp 500 lets the calf deflect about 0.12 rad.
    assert!(
        (r.calf_deflection_rad - 0.12).abs() < 0.03,
        "calf deflection {}",
        r.calf_deflection_rad
    );
}

#[test]
fn stands_ten_seconds_in_the_wheeled_posture() {
    let r = stand(LocomotionMode::Wheeled);
    println!(
        "wheeled: height error {:.4} m, drift {:.4} m, force error {:.4}",
        r.height_error_m, r.drift_m, r.force_error
    );
    assert!(r.height_error_m < 0.02);
    assert!(r.drift_m < 0.05);
    assert!(r.force_error < 0.02);
    assert!(
        r.calf_deflection_rad.abs() < 0.01,
        "the load goes through the thigh, not the calf"
    );
}

#[test]
fn height_scan_equals_rapier_ray_casts_and_analytic_heights() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let kinds = SubTerrain::TRAINING
        .into_iter()
        .chain([SubTerrain::Staircase, SubTerrain::SunkenStaircase]);
    for kind in kinds {
        let terrain = Terrain::single(Tile::generate(kind, 0.8, [0.0, 0.0], &ROUGH_SET, &mut rng));
        let m = model();
        let q = posture(LocomotionMode::Walking);
        let mut w = SimWorld::new(
            &m,
            terrain,
            Pose::IDENTITY,
            &q,
            MassRandomisation::default(),
            PhysicsConfig::default(),
        );
        w.step_tick(); // builds the broad phase for queries
        let filter = QueryFilter::only_fixed();
        let mut compared = 0;
        for _ in 0..400 {
            let (x, y) = (
                rng.random_range(-4.5f32..4.5),
                rng.random_range(-4.5f32..4.5),
            );
            let h = w.terrain.height_at(x, y);
            // Skip points within 1 mm of a vertical face, where either side is right.
            let near_edge = [(1e-3, 0.0), (-1e-3, 0.0), (0.0, 1e-3), (0.0, -1e-3)]
                .iter()
                .any(|(dx, dy)| (w.terrain.height_at(x + dx, y + dy) - h).abs() > 1e-3);
            if near_edge {
                continue;
            }
            let ray = Ray::new(Vector::new(x, y, 20.0), Vector::new(0.0, 0.0, -1.0));
            let (_, toi) = w
                .physics
                .cast_ray(&ray, 40.0, true, filter)
                .expect("the ray hits the terrain");
            assert!(
                (20.0 - toi - h).abs() < 1e-4,
                "{kind:?} at ({x}, {y}): ray {} analytic {h}",
                20.0 - toi
            );
            compared += 1;
        }
        assert!(compared > 300, "{kind:?}: {compared}");
        // The scan reads base height minus these heights at the yaw-aligned grid points.
        place_on_ground(&mut w, 0.3, -0.2, 0.7, &q);
        let scan = height_scan(&w);
        let base = w.base_pose();
        for (k, v) in scan.as_flattened().iter().enumerate() {
            let [px, py] = controller::layout::height_scan_point_m(k);
            let p = base.translation
                + sim_core::sensors::yaw_rotation(base.rotation) * Vector::new(px, py, 0.0);
            assert!((v - (base.translation.z - w.terrain.height_at(p.x, p.y))).abs() < 1e-6);
        }
    }
}

#[test]
fn every_joint_is_driven() {
    // Each joint, commanded 0.2 rad (wheels 5 rad/s) away from the posture with the robot hanging in
    // the air, moves towards its target: the motors reach the right joints with the right signs.
    let m = model();
    let q0 = posture(LocomotionMode::Walking);
    for i in 0..NUM_JOINTS {
        let mut w = SimWorld::new(
            &m,
            Terrain::flat(),
            Pose::from_translation(Vector::new(0.0, 0.0, 30.0)),
            &q0,
            MassRandomisation::default(),
            PhysicsConfig::default(),
        );
        let mut target = q0;
        let step = if JOINTS[i].is_position() { 0.2 } else { 5.0 };
        target[i] += step;
        w.set_command(actuator_frame(&target, LocomotionMode::Walking));
        for _ in 0..15 {
            w.step_tick();
        }
        let (q, qd) = w.joint_state();
        let moved = if JOINTS[i].is_position() {
            q[i] - q0[i]
        } else {
            qd[i]
        };
        assert!(
            moved > 0.5 * step,
            "{}: moved {moved} of {step}",
            JOINTS[i].name
        );
    }
}

#[test]
fn every_link_inertia_is_physical_and_the_wheel_rotors_are_armature() {
    // The triangle inequality of principal moments (MuJoCo refuses a model that breaks it): each
    // moment at most the sum of the other two.
    let m = model();
    for body in &m.bodies {
        let i = body.mass_properties.principal_inertia();
        for k in 0..3 {
            assert!(
                i[k] <= i[(k + 1) % 3] + i[(k + 2) % 3] + 1e-7,
                "{}: principal moments {i:?}",
                body.name
            );
        }
    }
    // The rotor inertia is on each wheel's degree of freedom, nowhere else.
    let w = SimWorld::new(
        &m,
        Terrain::flat(),
        Pose::IDENTITY,
        &posture(LocomotionMode::Wheeled),
        MassRandomisation::default(),
        PhysicsConfig::default(),
    );
    let (mb, _) = w.physics.multibody_joints.get(w.robot.joints[0]).unwrap();
    let mut wheel_dofs = Vec::new();
    for (i, j) in JOINTS.iter().enumerate() {
        let (_, link) = w.physics.multibody_joints.get(w.robot.joints[i]).unwrap();
        let dof = mb.link(link).unwrap().assembly_id();
        let armature = mb.armature()[dof];
        if j.kind == JointKind::Wheel {
            assert_eq!(
                armature,
                sim_core::robot::WHEEL_ROTOR_INERTIA_KGM2,
                "{}",
                j.name
            );
            wheel_dofs.push(dof);
        } else {
            assert_eq!(armature, 0.0, "{}", j.name);
        }
    }
    let total: f32 = mb.armature().iter().sum();
    assert!((total - 4.0 * sim_core::robot::WHEEL_ROTOR_INERTIA_KGM2).abs() < 1e-6);
    assert_eq!(wheel_dofs.len(), 4);
}
