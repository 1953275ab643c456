//! The walking expert. Its standing balance holds the walking stance with the legs' load
//! folded into the targets, so the robot neither sags like the plain PD hold nor tips, and stands
//! through a push on the passenger; its trot follows forward, backward, lateral and turning commands
//! on flat ground and stops with them, climbs stairs of up to 0.1 m and out of the long course's
//! deepest pit (0.143 m steps), and crosses the highest boxes; its swings down a tread end near the
//! lower tread; up a flight it walks at its stair speed whatever it is asked, without stalling; its
//! stair walk (off by default) lifts one foot at a time near a staircase and trots again on the flat.

use controller::layout::{JointKind, LEGS, LocomotionMode, WALKING_POSE_RAD, joint_index};
use experts::walking::StandingBalance;
use rapier3d::math::Vector;
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::spawn::{actuator_frame, standing_world};
use sim_core::terrain::Terrain;
use sim_core::world::{Disturbance, PhysicsConfig, SimWorld};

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
    // 175 N sideways for 0.5 s on the passenger's centre of mass, about 0.9 m up (measured: the
    // balance tilts 0.094 rad and stands, the plain PD hold rolls over from 150 N on; at 200 N both
    // roll over, as a stance that does not step must; at the old 20 ms step, whose drive damped more,
    // the balance stood 200 N).
    let (expert, plain) = (stand(true, 175.0), stand(false, 175.0));
    println!(
        "175 N: the balance tilts {:.3} rad (fell {}), the plain PD hold {:.3} rad (fell {})",
        expert.worst_tilt_rad, expert.fell, plain.worst_tilt_rad, plain.fell
    );
    assert!(!expert.fell);
    assert!(expert.worst_tilt_rad < 0.3);
    assert!(
        plain.fell,
        "the control: without the balance the same push rolls the robot over"
    );
}

struct Walked {
    /// Rise of the base over the walk, m.
    rise_m: f32,
    /// Yaw turned over the walk, rad.
    yaw_turned_rad: f32,
    mean_vx_m_s: f32,
    lateral_m: f32,
    worst_tilt_rad: f32,
    fell: bool,
    final_speed_m_s: f32,
}

/// Stands 1 s, walks `seconds` at `vx` (body frame), then stands 3 s: what the expert did.
fn walk(terrain: Terrain, command: [f32; 3], seconds: f32) -> Walked {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let mut w = standing_world(
        &model,
        terrain,
        LocomotionMode::Walking,
        [0.0; 3],
        PhysicsConfig::default(),
    );
    let mut expert = experts::walking::WalkingExpert::default();
    let (mut worst_tilt, mut fell) = (0.0f32, false);
    let ticks = ((seconds + 4.0) / 0.02) as usize;
    let (mut x_start, mut x_end) = (0.0, 0.0);
    let (mut z_start, mut z_end) = (0.0, 0.0);
    let (mut yaw_turned, mut last_yaw) = (
        0.0f32,
        sim_core::closed_loop::rpy(w.base_pose().rotation)[2],
    );
    for k in 0..ticks {
        let t = k as f32 * 0.02;
        let moving = (1.0..1.0 + seconds).contains(&t);
        if (t - 1.0).abs() < 0.01 {
            x_start = w.base_pose().translation.x;
            z_start = w.base_pose().translation.z;
        }
        if (t - 1.0 - seconds).abs() < 0.01 {
            x_end = w.base_pose().translation.x;
            z_end = w.base_pose().translation.z;
        }
        let yaw = sim_core::closed_loop::rpy(w.base_pose().rotation)[2];
        if moving {
            let d = yaw - last_yaw;
            yaw_turned += (d + core::f32::consts::PI).rem_euclid(2.0 * core::f32::consts::PI)
                - core::f32::consts::PI;
        }
        last_yaw = yaw;
        let cmd = if moving { command } else { [0.0; 3] };
        let tick = expert.tick(&w, cmd, 0.02);
        w.set_command(actuator_frame(&tick.targets, LocomotionMode::Walking));
        w.step_tick();
        let up = w.base_pose().rotation * Vector::Z;
        worst_tilt = worst_tilt.max(up.z.clamp(-1.0, 1.0).acos());
        fell |= !w.is_finite() || up.z < 0.5 || w.contacts().body_max_n > 1.0;
        if fell {
            break;
        }
    }
    let v = w.base_velocity();
    Walked {
        rise_m: z_end - z_start,
        yaw_turned_rad: yaw_turned,
        mean_vx_m_s: (x_end - x_start) / seconds,
        lateral_m: w.base_pose().translation.y.abs(),
        worst_tilt_rad: worst_tilt,
        fell,
        final_speed_m_s: (v.x * v.x + v.y * v.y).sqrt(),
    }
}

#[test]
fn the_expert_walks_on_flat_ground_and_stops() {
    let seconds = 8.0;
    for cmd in [
        [0.3f32, 0.0, 0.0],
        [0.6, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [-0.3, 0.0, 0.0],
        [0.0, 0.4, 0.0],
        [0.3, 0.0, 0.5],
    ] {
        let r = walk(Terrain::flat(), cmd, seconds);
        println!(
            "{cmd:?}: mean {:.3} m/s, lateral {:.3} m, yaw {:.2} rad, tilt {:.3} rad, fell {}, speed after the stop {:.3} m/s",
            r.mean_vx_m_s,
            r.lateral_m,
            r.yaw_turned_rad,
            r.worst_tilt_rad,
            r.fell,
            r.final_speed_m_s
        );
        assert!(!r.fell && r.worst_tilt_rad < 0.25, "{cmd:?}");
        assert!(
            r.final_speed_m_s < 0.05,
            "{cmd:?}: it stops when the command does"
        );
        // Measured within 15 % of every command (the start from standstill included).
        let within = |got: f32, want: f32| (got - want).abs() <= 0.2 * want.abs();
        if cmd[2] != 0.0 {
            assert!(within(r.yaw_turned_rad / seconds, cmd[2]), "{cmd:?}");
        } else if cmd[1] != 0.0 {
            assert!(within(r.lateral_m / seconds, cmd[1]), "{cmd:?}");
        } else {
            assert!(within(r.mean_vx_m_s, cmd[0]), "{cmd:?}");
            assert!(r.lateral_m < 0.2, "{cmd:?}");
        }
    }
}

#[test]
fn the_expert_climbs_steps() {
    use rand::SeedableRng;
    use sim_core::terrain::{ROUGH_SET, SubTerrain, Tile};
    for d in [0.2f32, 0.45, 0.8] {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let tile = Tile::generate(
            SubTerrain::InvertedPyramidStairs,
            d,
            [0.0, 0.0],
            &ROUGH_SET,
            &mut rng,
        );
        let r = walk(Terrain::single(tile), [0.3, 0.0, 0.0], 10.0);
        let step_m = 0.01 + d * 0.11;
        println!(
            "difficulty {d} ({step_m:.3} m steps): rose {:.3} m, mean {:.3} m/s, tilt {:.3} rad, fell {}",
            r.rise_m, r.mean_vx_m_s, r.worst_tilt_rad, r.fell
        );
        // From the 3 m platform at 0.3 m/s for 10 s: the rings begin 1.5 m out, 0.3 m apart.
        assert!(!r.fell, "difficulty {d}");
        assert!(r.rise_m > 3.0 * step_m, "difficulty {d}: rose {}", r.rise_m);
    }
}

#[test]
fn the_expert_climbs_out_of_the_course_s_deepest_pit() {
    use rand::SeedableRng;
    use sim_core::terrain::{COURSE_SET, SubTerrain, Tile};
    // The long course's inverted stairs at difficulty 0.95: 0.143 m steps, taller than any the
    // training's terrains have. From the pit's floor asked for 0.5 m/s (it walks at its stair
    // speed, 0.3 m/s, near the steps), with the base pitched with the ground's slope
    // (`GaitParams::terrain_pitch_gain`), it climbs all five rings; level, it stood at the first
    // riser (rose 0.0 m).
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let tile = Tile::generate(
        SubTerrain::InvertedPyramidStairs,
        0.95,
        [0.0, 0.0],
        &COURSE_SET,
        &mut rng,
    );
    let step_m = 0.01 + 0.95 * 0.14;
    let r = walk(Terrain::single(tile), [0.5, 0.0, 0.0], 15.0);
    println!(
        "rose {:.3} m, mean {:.3} m/s, tilt {:.3} rad, fell {}",
        r.rise_m, r.mean_vx_m_s, r.worst_tilt_rad, r.fell
    );
    assert!(!r.fell);
    assert!(r.rise_m > 4.5 * step_m, "rose {}", r.rise_m);
}

#[test]
fn the_expert_crosses_the_highest_boxes() {
    use rand::SeedableRng;
    use sim_core::terrain::{ROUGH_SET, SubTerrain, Tile};
    // Boxes of +-0.115 m (difficulty 0.95), from the 2 m platform out over the grid at 0.5 and
    // 1.0 m/s, forward and diagonally, two fields each: with its swings over the highest ground on
    // their way and its footholds off the edges (`GaitParams` defaults), it falls at most once in
    // the eight runs and goes on in the others (at its stair speed: the boxes are steps to it). A single run on these boxes is chaotic (the terrain pitch's
    // deadband, which leaves these boxes level but for a few ticks, turned seed 3 into a fall); `train eval
    // --walking-expert --terrains boxes` gives the rate: 2 of 200 episodes over all ten levels.
    let mut falls = Vec::new();
    for (seed, command) in [
        (1u64, [0.5f32, 0.0, 0.0]),
        (2, [1.0, 0.0, 0.0]),
        (3, [0.7, 0.4, 0.0]),
        (4, [0.5, 0.0, 0.3]),
        (5, [0.5, 0.0, 0.0]),
        (6, [1.0, 0.0, 0.0]),
        (7, [0.7, 0.4, 0.0]),
        (8, [0.5, 0.0, 0.3]),
    ] {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let tile = Tile::generate(SubTerrain::Boxes, 0.95, [0.0, 0.0], &ROUGH_SET, &mut rng);
        let r = walk(Terrain::single(tile), command, 6.0);
        println!(
            "seed {seed}, {command:?}: mean {:.3} m/s, tilt {:.3} rad, fell {}",
            r.mean_vx_m_s, r.worst_tilt_rad, r.fell
        );
        if r.fell {
            falls.push(seed);
        } else if command[2] == 0.0 {
            let asked = command[0].min(experts::walking::GaitParams::default().stair_max_speed_m_s);
            assert!(r.mean_vx_m_s > 0.5 * asked, "seed {seed}: it went on");
        }
    }
    assert!(falls.len() <= 1, "fell on seeds {falls:?}");
}

#[test]
fn footholds_on_an_edge_move_to_flat_ground_nearby() {
    use experts::walking::foothold::{SEARCH_RADIUS_M, off_edges, relief_m};
    use rand::SeedableRng;
    use sim_core::terrain::{ROUGH_SET, SubTerrain, Tile};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let stairs = Terrain::single(Tile::generate(
        SubTerrain::PyramidStairs,
        0.9,
        [0.0, 0.0],
        &ROUGH_SET,
        &mut rng,
    ));
    // Walk out from the platform along x until the height drops: a step edge.
    let mut x = 0.0f32;
    while (stairs.height_at(x + 0.01, 0.0) - stairs.height_at(x, 0.0)).abs() < 0.05 {
        x += 0.01;
        assert!(x < 3.0, "no edge found");
    }
    assert!(relief_m(&stairs, x, 0.0) > 0.05, "on the edge");
    let (fx, fy) = off_edges(&stairs, x, 0.0);
    let moved = ((fx - x).powi(2) + fy.powi(2)).sqrt();
    assert!(
        moved > 0.0 && moved <= SEARCH_RADIUS_M + 1e-4,
        "moved {moved}"
    );
    assert!(relief_m(&stairs, fx, fy) <= 0.015, "onto flat ground");
    assert_eq!(off_edges(&stairs, x, 0.0), (fx, fy), "deterministic");
    // A foothold on flat ground stays where it is.
    assert_eq!(off_edges(&stairs, 0.0, 0.0), (0.0, 0.0));
    assert_eq!(off_edges(&Terrain::flat(), 0.37, -0.2), (0.37, -0.2));
    // On random rough's bumps a foothold moves only onto flat ground, and stays where none is near.
    let rough = Terrain::single(Tile::generate(
        SubTerrain::RandomRough,
        0.5,
        [0.0, 0.0],
        &ROUGH_SET,
        &mut rng,
    ));
    let (mut stayed, mut moved) = (0, 0);
    for i in 0..40 {
        let (x, y) = (-2.0 + 0.1037 * i as f32, 0.61);
        let (fx, fy) = off_edges(&rough, x, y);
        if (fx, fy) == (x, y) {
            stayed += 1;
        } else {
            assert!(relief_m(&rough, fx, fy) <= 0.015, "moved onto flat ground");
            moved += 1;
        }
    }
    assert!(stayed > 0 && moved > 0, "stayed {stayed}, moved {moved}");
}

#[test]
fn near_a_staircase_the_stair_walk_lifts_one_foot_at_a_time_and_trots_again_on_the_flat() {
    use controller::gait::Gait;
    use experts::walking::{GaitParams, WalkingExpert};
    use sim::staircase::{StaircaseOptions, expert_step, world_on_approach};
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let (mut w, _) = world_on_approach(
        &model,
        &StaircaseOptions::default(),
        sim_core::robot::MassRandomisation::default(),
    );
    let mut expert = WalkingExpert::default();
    expert.gait = GaitParams {
        stair_walk: true,
        ..GaitParams::default()
    };
    let (mut walk_ticks, mut max_vx) = (0, 0.0f32);
    for k in 0..150 {
        let tick = expert_step(&mut w, &mut expert, k, 0.5);
        assert_eq!(
            tick.clock.gait(),
            Gait::Walk,
            "tick {k}: the first riser is 0.6 m ahead"
        );
        assert!(tick.stance.iter().filter(|&&s| !s).count() <= 1, "tick {k}");
        walk_ticks += usize::from(tick.clock.stepping());
        max_vx = max_vx.max(w.base_velocity().x);
        assert!(w.contacts().body_max_n <= 1.0, "tick {k}: no body contact");
    }
    assert!(walk_ticks > 100, "it walked: {walk_ticks} ticks");
    assert!(
        w.base_pose().translation.x > -3.2,
        "it walked toward the stairs"
    );
    assert!(max_vx < 0.6, "at the walk's pace: {max_vx} m/s");
    // On flat ground the same expert trots.
    let walked = {
        let mut w = standing_world(
            &model,
            Terrain::flat(),
            LocomotionMode::Walking,
            [0.0; 3],
            PhysicsConfig::default(),
        );
        let mut gaits = Vec::new();
        for _ in 0..50 {
            let tick = expert.tick(&w, [0.5, 0.0, 0.0], 0.02);
            gaits.push(tick.clock.gait());
            w.set_command(actuator_frame(&tick.targets, LocomotionMode::Walking));
            w.step_tick();
        }
        gaits
    };
    assert!(
        walked.iter().skip(20).all(|&g| g == Gait::Trot),
        "{walked:?}"
    );
}

/// Up and down a flight of 0.18 m risers from the approach, the trot's steps down a tread: for
/// each, how high its foot still was over the foothold its swing last aimed at when the clock put it
/// down, m.
/// The walking expert with `gait` on the approach of a 0.18 m / 0.28 m staircase (the scenario's
/// default), with the staircase.
fn expert_before_a_flight(
    gait: experts::walking::GaitParams,
) -> (
    SimWorld,
    sim_core::terrain::Staircase,
    experts::walking::WalkingExpert,
) {
    use sim::staircase::{StaircaseOptions, world_on_approach};
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let (w, stairs) = world_on_approach(
        &model,
        &StaircaseOptions::default(),
        sim_core::robot::MassRandomisation::default(),
    );
    let mut expert = experts::walking::WalkingExpert::default();
    expert.gait = gait;
    (w, stairs, expert)
}

fn step_down_heights_m(swing_reach_fraction: f32) -> Vec<f32> {
    use sim::staircase::expert_step;
    let (mut w, _, mut expert) = expert_before_a_flight(experts::walking::GaitParams {
        swing_reach_fraction,
        ..Default::default()
    });
    let foot = |w: &SimWorld, l: usize| {
        w.physics
            .colliders
            .get(w.robot.feet[l])
            .map_or(Vector::ZERO, |c| c.position().translation)
    };
    let mut lift_off_z = [None::<f32>; 4];
    let mut aimed: [Option<[f32; 3]>; 4] = [None; 4];
    let mut heights = Vec::new();
    // The feet where the expert saw them when it decided each tick.
    let mut seen: [Vector; 4] = core::array::from_fn(|l| foot(&w, l));
    for k in 0..2000 {
        let tick = expert_step(&mut w, &mut expert, k, 0.5);
        for l in 0..4 {
            if let Some(to) = tick.footholds[l] {
                lift_off_z[l].get_or_insert(seen[l].z);
                aimed[l] = Some(to);
            } else if let (Some(z0), Some(to)) = (lift_off_z[l].take(), aimed[l].take()) {
                // The first stance tick: where the swing ended.
                if to[2] < z0 - 0.1 {
                    heights.push(seen[l].z - to[2]);
                }
            }
        }
        seen = core::array::from_fn(|l| foot(&w, l));
        let p = w.base_pose().translation;
        if p.x > 3.0 || p.z < 0.2 {
            break;
        }
    }
    heights
}

#[test]
fn a_swing_down_a_tread_ends_near_the_lower_tread() {
    let median = |mut m: Vec<f32>| {
        m.sort_by(f32::total_cmp);
        m[m.len() / 2]
    };
    let early = step_down_heights_m(experts::walking::GaitParams::default().swing_reach_fraction);
    let late = step_down_heights_m(1.0);
    assert!(early.len() >= 8, "steps down: {early:?}");
    // Measured: medians 0.05 m with the early move across, 0.10 m with the move across until
    // touch-down (the foot still over the nosing of the tread it left); 0.05 and 0.14 m before the
    // stair gain, 0.06 and 0.16 m before the stair speed.
    let (early_m, late_m) = (median(early), median(late));
    assert!(early_m < 0.08, "{early_m} m");
    assert!(early_m < 0.6 * late_m, "{early_m} m against {late_m} m");
}

/// The walking expert up a 0.18 m / 0.28 m flight from its approach, asked for `speed_m_s`: the
/// tick its base reached the landing (within `ticks`), and its fastest speed along the flight
/// averaged over a second.
fn climb(gait: experts::walking::GaitParams, speed_m_s: f32, ticks: usize) -> (Option<usize>, f32) {
    use sim::staircase::expert_step;
    let (mut w, stairs, mut expert) = expert_before_a_flight(gait);
    let (foot, landing) = (-stairs.flight_foot_m(), -stairs.landing_edge_m());
    let mut on_flight_x: Vec<f32> = Vec::new();
    for k in 0..ticks {
        expert_step(&mut w, &mut expert, k, speed_m_s);
        let x = w.base_pose().translation.x;
        if x > landing {
            let fastest = on_flight_x
                .windows(51)
                .map(|s| (s[50] - s[0]) / 1.0)
                .fold(0.0, f32::max);
            return (Some(k), fastest);
        }
        if x > foot {
            on_flight_x.push(x);
        }
    }
    (None, 0.0)
}

#[test]
fn up_a_flight_the_expert_climbs_at_its_climb_speed_and_does_not_stall() {
    use experts::walking::GaitParams;
    let gait = GaitParams::default();
    let (climb_speed_m_s, _) = gait.stair_climb;
    // Asked for 1 m/s, it climbs at most at its climb speed (0.4 m/s) and reaches the landing.
    // Measured: at tick 459 (9.2 s), at most 0.33 m/s over any second on the flight; at 0.3 m/s
    // with half the gain (the stair limits of the way down, as every flight had them before) at
    // tick 1565 (31.3 s).
    let (reached, fastest) = climb(gait, 1.0, 2000);
    let reached = reached.expect("reaches the landing within 40 s");
    assert!(fastest < climb_speed_m_s + 0.1, "{fastest} m/s");
    assert!(reached > 300, "tick {reached}");
    let creeping = GaitParams {
        stair_climb: (gait.stair_max_speed_m_s, gait.stair_velocity_gain_per_s),
        ..gait
    };
    let (crept, _) = climb(creeping, 1.0, 2000);
    let crept = crept.expect("the slow climb reaches the landing too");
    assert!(crept > reached + 250, "ticks {crept} against {reached}");
    let uncapped = GaitParams {
        stair_climb: (f32::INFINITY, gait.velocity_gain_per_s),
        ..gait
    };
    let (_, fastest) = climb(uncapped, 1.0, 1500);
    assert!(fastest > 0.6, "{fastest} m/s");
    // Slowly, with the base pitched at most 0.3 rad and footholds moved off edges to the nearest
    // flat spot, the trot stalls with its front feet three treads up and its hind legs stretched
    // at the first riser (measured: 56 of 60 runs timed out).
    let stalling = GaitParams {
        terrain_pitch_gain: 0.75,
        max_terrain_pitch_rad: 0.3,
        edges_toward_motion: false,
        ..creeping
    };
    assert_eq!(climb(stalling, 1.0, 2000).0, None);
}

#[test]
fn down_a_flight_the_expert_walks_slower_than_asked() {
    use experts::walking::GaitParams;
    // Over the whole staircase asked for 1 m/s, the fastest second from the landing's edge to the
    // foot of the flight down: with the stair limits (0.3 m/s and half the gain where a step down is
    // near) and without them. The descent runs ahead of its limit, but far under the unlimited
    // one's (measured: 0.54 m/s against 1.82 m/s).
    let gait = GaitParams::default();
    let limited = fastest_descent_m_s(gait).expect("reaches the exit within 80 s");
    let unlimited = fastest_descent_m_s(GaitParams {
        stair_max_speed_m_s: f32::INFINITY,
        ..gait
    })
    .unwrap_or(f32::INFINITY);
    assert!(limited > 0.15, "{limited} m/s");
    assert!(
        limited < unlimited - 0.2,
        "{limited} m/s against {unlimited} m/s"
    );
}

/// The walking expert with `gait` over the staircase from its approach, asked for 1 m/s: its
/// fastest speed over any second on the flight down (`None`: no exit within 80 s).
fn fastest_descent_m_s(gait: experts::walking::GaitParams) -> Option<f32> {
    use sim::staircase::expert_step;
    let (mut w, stairs, mut expert) = expert_before_a_flight(gait);
    let (edge, foot) = (stairs.landing_edge_m(), stairs.flight_foot_m());
    let mut down_x: Vec<f32> = Vec::new();
    for k in 0..4000 {
        expert_step(&mut w, &mut expert, k, 1.0);
        let x = w.base_pose().translation.x;
        if x > edge && x < foot {
            down_x.push(x);
        }
        if x > foot + 0.6 {
            return Some(down_x.windows(51).map(|s| s[50] - s[0]).fold(0.0, f32::max));
        }
    }
    None
}
