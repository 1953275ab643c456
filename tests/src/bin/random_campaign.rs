//! A deterministic random-input campaign against `Controller::step`: `--steps N` control ticks (10^7
//! by default) on the host, in episodes of 1,000 ticks with a fresh controller each, over the three
//! shipped policies. Each tick's inputs are drawn from a seeded ChaCha8 stream: frames that are mostly
//! plausible with, per float, a small chance of garbage (NaN, infinities, huge values), stamps that
//! mostly advance and sometimes repeat or jump back, missing frames, commands with garbage, mode
//! requests, stops and resets. It prints the panics, the non-finite outputs and the outputs outside
//! the joint and velocity limits, each of which must be 0, and exits 1 if any is not.
//!
//! `cargo run --release -p tqw-tests --bin random_campaign -- --steps 10000000 --seed 1`

use std::panic::{AssertUnwindSafe, catch_unwind};

use controller::frame::{ActuatorFrame, Command, ModeRequest, SensorFrame};
use controller::layout::{INTERMEDIATE_POSE_RAD, JOINTS, NUM_POSITION_JOINTS};
use controller::time::{CONTROL_PERIOD, Instant};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tqw_tests::LoadedPolicy;

/// Ticks per episode (a fresh controller each).
const EPISODE_TICKS: u64 = 1_000;

/// What a run of ticks found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Findings {
    ticks: u64,
    panics: u64,
    non_finite: u64,
    out_of_limits: u64,
    faults_reported: u64,
}

impl Findings {
    fn add(&mut self, o: Findings) {
        self.ticks += o.ticks;
        self.panics += o.panics;
        self.non_finite += o.non_finite;
        self.out_of_limits += o.out_of_limits;
        self.faults_reported += o.faults_reported;
    }
}

/// A float that is usually `lo..hi` and, with probability `bad`, garbage.
fn value(rng: &mut ChaCha8Rng, lo: f32, hi: f32, bad: f64) -> f32 {
    if rng.random_bool(bad) {
        match rng.random_range(0..6) {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => f32::NEG_INFINITY,
            3 => f32::from_bits(rng.random()),
            4 => 1e30 * if rng.random_bool(0.5) { 1.0 } else { -1.0 },
            _ => hi + (hi - lo) * rng.random_range(1.0..10.0f32),
        }
    } else {
        rng.random_range(lo..hi)
    }
}

fn fill(rng: &mut ChaCha8Rng, out: &mut [f32], lo: f32, hi: f32, bad: f64) {
    for v in out {
        *v = value(rng, lo, hi, bad);
    }
}

/// The next frame: mostly plausible, its floats garbage with probability `bad` each.
fn frame(rng: &mut ChaCha8Rng, seq: &mut u32, time_us: &mut u64, bad: f64) -> SensorFrame {
    // Stamps: mostly one tick on, sometimes the same, sometimes back, sometimes a jump.
    match rng.random_range(0..100) {
        0 => {}
        1 => {
            *seq = seq.wrapping_sub(3);
            *time_us = time_us.saturating_sub(60_000);
        }
        2 => {
            *seq = rng.random();
            *time_us += rng.random_range(0..10_000_000);
        }
        _ => {
            *seq = seq.wrapping_add(1);
            *time_us += CONTROL_PERIOD.total_micros();
        }
    }
    let mut f = SensorFrame::resting(*seq, Instant::from_micros(*time_us), INTERMEDIATE_POSE_RAD);
    fill(rng, &mut f.imu.angular_velocity_rad_s, -3.0, 3.0, bad);
    fill(rng, &mut f.imu.linear_acceleration_m_s2, -20.0, 20.0, bad);
    let g = [
        rng.random_range(-0.5..0.5f32),
        rng.random_range(-0.5..0.5f32),
        -1.0,
    ];
    let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    f.imu.projected_gravity = g.map(|x| x / n);
    if rng.random_bool(bad * 3.0) {
        fill(rng, &mut f.imu.projected_gravity, -2.0, 2.0, 0.5);
    }
    fill(rng, &mut f.base_linear_velocity_m_s, -1.5, 1.5, bad);
    for (i, q) in f.joint_position_rad.iter_mut().enumerate() {
        let j = &JOINTS[i];
        let (lo, hi) = if j.is_position() {
            (j.lower_rad, j.upper_rad)
        } else {
            (-50.0, 50.0)
        };
        *q = value(rng, lo, hi, bad);
    }
    fill(rng, &mut f.joint_velocity_rad_s, -10.0, 10.0, bad);
    fill(rng, &mut f.joint_torque_nm, -150.0, 150.0, bad);
    fill(rng, &mut f.foot_contact_force_n, 0.0, 800.0, bad);
    fill(rng, &mut f.wheel_contact_force_n, 0.0, 800.0, bad);
    fill(
        rng,
        f.height_scan_m.as_flattened_mut(),
        -0.5,
        2.0,
        bad / 10.0,
    );
    f
}

fn command(rng: &mut ChaCha8Rng, bad: f64) -> Command {
    Command {
        vx_m_s: value(rng, -1.5, 1.5, bad),
        vy_m_s: value(rng, -1.0, 1.0, bad),
        yaw_rate_rad_s: value(rng, -2.0, 2.0, bad),
        requested_mode: match rng.random_range(0..3u8) {
            0 => ModeRequest::Wheeled,
            1 => ModeRequest::Walking,
            _ => ModeRequest::Auto,
        },
        stop: rng.random_bool(0.02),
        reset: rng.random_bool(0.01),
    }
}

/// (non-finite, outside the limits) for one output.
fn violations(out: &ActuatorFrame) -> (bool, bool) {
    let floats = out
        .position_target_rad
        .iter()
        .chain(&out.wheel_velocity_target_rad_s)
        .chain(&out.kp_nm_rad)
        .chain(&out.kd_nm_s_rad)
        .chain(core::iter::once(&out.status.stance_margin_m));
    let non_finite = floats.clone().any(|v| !v.is_finite());
    let positions = out.position_target_rad.iter().enumerate().any(|(i, t)| {
        let (lo, hi) = JOINTS[i].soft_limits_rad();
        !(lo..=hi).contains(t)
    });
    let wheels = out
        .wheel_velocity_target_rad_s
        .iter()
        .enumerate()
        .any(|(w, v)| v.abs() > JOINTS[NUM_POSITION_JOINTS + w].velocity_limit_rad_s);
    let gains = out
        .kp_nm_rad
        .iter()
        .chain(&out.kd_nm_s_rad)
        .any(|g| *g < 0.0);
    (non_finite, positions || wheels || gains)
}

/// Episodes `first..first + count` of the campaign (episode `e` seeded from `seed` and `e`, so the
/// findings do not depend on how the episodes are split between threads).
fn run_episodes(policies: &[LoadedPolicy], seed: u64, first: u64, count: u64) -> Findings {
    let mut found = Findings::default();
    for e in first..first + count {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ e.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let policy = &policies[(e % policies.len() as u64) as usize];
        // One in four episodes is hostile (garbage one float in 20); the rest are mostly clean.
        let bad = if e % 4 == 0 { 0.05 } else { 0.001 };
        let mut c = policy.controller();
        let (mut seq, mut time_us) = (0u32, 1_000_000u64);
        for _ in 0..EPISODE_TICKS {
            let f = frame(&mut rng, &mut seq, &mut time_us, bad);
            let cmd = command(&mut rng, bad);
            let delivered = !rng.random_bool(0.02);
            let now = Instant::from_micros(time_us);
            let stepped = catch_unwind(AssertUnwindSafe(|| {
                c.step(now, delivered.then_some(&f), &cmd)
            }));
            found.ticks += 1;
            match stepped {
                Err(_) => {
                    found.panics += 1;
                    c = policy.controller();
                }
                Ok(out) => {
                    let (non_finite, outside) = violations(&out);
                    if std::env::var("CAMPAIGN_EPISODE").ok() == Some(e.to_string()) {
                        eprintln!(
                            "tick {} delivered {delivered} reset {} {:?} {:?} {:?} {:?} steer {:?} wheels {:?}",
                            found.ticks,
                            cmd.reset,
                            out.status.state,
                            out.status.action,
                            out.status.reason,
                            out.status.fault,
                            &out.position_target_rad[8..12],
                            out.wheel_velocity_target_rad_s
                        );
                    }
                    if (non_finite || outside) && std::env::var_os("CAMPAIGN_VERBOSE").is_some() {
                        eprintln!("episode {e} policy {}: {out:?}", e % policies.len() as u64);
                    }
                    found.non_finite += u64::from(non_finite);
                    found.out_of_limits += u64::from(outside);
                    found.faults_reported += u64::from(out.status.fault.is_some());
                }
            }
        }
    }
    found
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str, default: u64| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let steps = arg("--steps", 10_000_000);
    let seed = arg("--seed", 1);
    let threads = arg("--threads", 2).max(1);
    let policies: Vec<LoadedPolicy> = ["student", "walking", "wheeled"]
        .iter()
        .map(|name| LoadedPolicy::fixture(&format!("policy/{name}.postcard")))
        .collect();
    let episodes = steps.div_ceil(EPISODE_TICKS);
    let per_thread = episodes.div_ceil(threads);
    // Panics are caught and counted; keep the default hook from printing each one.
    std::panic::set_hook(Box::new(|_| {}));
    let started = std::time::Instant::now();
    let mut total = Findings::default();
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let first = t * per_thread;
                let count = per_thread.min(episodes.saturating_sub(first));
                let policies = &policies;
                s.spawn(move || run_episodes(policies, seed, first, count))
            })
            .collect();
        for h in handles {
            total.add(h.join().expect("a campaign thread"));
        }
    });
    let wall = started.elapsed().as_secs_f64();
    println!(
        "control steps {} (seed {seed}, {threads} threads, {:.0} s, {:.0} steps/s)",
        total.ticks,
        wall,
        total.ticks as f64 / wall
    );
    println!("panics               {}", total.panics);
    println!("non-finite outputs   {}", total.non_finite);
    println!("out-of-limit outputs {}", total.out_of_limits);
    println!(
        "ticks with a fault reported (rejected input or output, a held or stopped tick) {}",
        total.faults_reported
    );
    if total.panics + total.non_finite + total.out_of_limits > 0 {
        std::process::exit(1);
    }
}
