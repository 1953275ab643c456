//! Diagnosis (not a test): the walking expert on a staircase, one line per step: for every
//! touch-down, the leg, the planned foothold, where the foot really landed, the tread it is on and
//! its distance to that tread's edges, and whether its contact sensor saw it. Then how the run ended.
//!
//! `cargo run --release -p sim --example staircase_steps -- RISER TREAD [SEED] [SPEED]`
use controller::layout::LEGS;
use experts::walking::WalkingExpert;
use experts::walking::kinematics::foot_m;
use rand::SeedableRng;
use sim::staircase::{StaircaseOptions, expert_step, world_on_approach};
use sim_core::robot::{RobotModel, default_urdf_path};

fn main() {
    let args: Vec<f32> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let riser = args.first().copied().unwrap_or(0.18);
    let tread = args.get(1).copied().unwrap_or(0.28);
    let seed = args.get(2).copied().unwrap_or(1.0) as u64;
    let speed = args.get(3).copied().unwrap_or(0.5);
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let masses = sim_core::passenger::PassengerConfig::REFERENCE.draw_masses(&mut rng);
    let options = StaircaseOptions {
        riser_m: riser,
        tread_m: tread,
        speed_m_s: speed,
    };
    let (mut w, stairs) = world_on_approach(&model, &options, masses);
    let mut expert = WalkingExpert::default();
    let mut was_stance = [true; 4];
    let mut planned: [Option<[f32; 3]>; 4] = [None; 4];
    // The tread a point is on, and its distance to the riser behind (lower x edge) and the nosing
    // ahead (upper x edge), by the staircase's strips.
    let strips = stairs.strips(4.0);
    let tread_of = |x: f32| {
        strips
            .iter()
            .position(|&(a, b, _)| x >= a && x < b)
            .map(|i| (i, x - strips[i].0, strips[i].1 - x))
    };
    for k in 0..4500 {
        let tick = expert_step(&mut w, &mut expert, k, speed);
        let (q, _) = w.joint_state();
        let pose = w.base_pose();
        let contacts = *w.contacts();
        for (l, &leg) in LEGS.iter().enumerate() {
            if !tick.stance[l] {
                planned[l] = tick.footholds[l];
            }
            if tick.stance[l] && !was_stance[l] {
                let f = foot_m(leg, &q);
                let fw = pose.transform_point(rapier3d::math::Vector::new(f[0], f[1], f[2]));
                let h = w.terrain.height_at(fw.x, fw.y);
                let pl = planned[l].unwrap_or([f32::NAN; 3]);
                let (i, back, front) = tread_of(fw.x).unwrap_or((99, 0.0, 0.0));
                println!(
                    "t {:5.2} {:?} planned x {:+.3} z {:+.3} | landed x {:+.3} z-ground {:+.3} strip {i:2} ({back:.3} from its start, {front:.3} to its end) contact {:.0} N | base x {:+.2} z {:.2} pitch {:+.2}",
                    k as f32 * 0.02,
                    leg,
                    pl[0],
                    pl[2],
                    fw.x,
                    fw.z - h,
                    contacts.feet_n[l],
                    pose.translation.x,
                    pose.translation.z,
                    sim_core::closed_loop::rpy(pose.rotation)[1],
                );
            }
            was_stance[l] = tick.stance[l];
        }
        let up = pose.rotation * rapier3d::math::Vector::Z;
        if up.z < 1.0f32.cos() || contacts.body_max_n > 1.0 {
            println!(
                "FELL at t {:.2}: base x {:.2}, body contact {:.0} N, tilt {:.2}",
                k as f32 * 0.02,
                pose.translation.x,
                contacts.body_max_n,
                up.z.acos()
            );
            return;
        }
        if pose.translation.x > stairs.flight_foot_m() + 0.6 {
            println!("EXIT at t {:.2}", k as f32 * 0.02);
            return;
        }
    }
    println!("TIME LIMIT, base x {:.2}", w.base_pose().translation.x);
}
