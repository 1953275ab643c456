//! `cargo bench -p controller`: latency of `Controller::step` and of the MLP alone, and the MLP's
//! throughput, for the paper-size student (260-512-256-128-20) and the teacher size (128-128-128).
//!
//! Each figure is the median (and 99th percentile) of single-call timings after a warm-up; the
//! weights are the untrained fixtures' (seeded), which time exactly like trained ones.

#[path = "../support/untrained.rs"]
mod untrained;

use std::hint::black_box;
use std::time::Instant as WallClock;

use controller::Controller;
use controller::frame::{Command, SensorFrame};
use controller::layout::{ActionKind, INTERMEDIATE_POSE_RAD, LocomotionMode, MAX_ACTION_DIM};
use controller::policy::{NetworkShape, Policy, PolicyFile};
use controller::time::{CONTROL_PERIOD, Instant};

const WARMUP: usize = 500;
const SAMPLES: usize = 5000;

fn percentile(sorted_ns: &[u64], p: f64) -> f64 {
    sorted_ns[((sorted_ns.len() - 1) as f64 * p).round() as usize] as f64 / 1000.0
}

fn time_it(mut f: impl FnMut()) -> (f64, f64) {
    for _ in 0..WARMUP {
        f();
    }
    let mut ns: Vec<u64> = (0..SAMPLES)
        .map(|_| {
            let t = WallClock::now();
            f();
            t.elapsed().as_nanos() as u64
        })
        .collect();
    ns.sort_unstable();
    (percentile(&ns, 0.5), percentile(&ns, 0.99))
}

fn macs(shape: &NetworkShape) -> usize {
    let d = [
        shape.input,
        shape.hidden[0],
        shape.hidden[1],
        shape.hidden[2],
        shape.output,
    ]
    .map(usize::from);
    d.windows(2).map(|w| w[0] * w[1]).sum()
}

fn main() {
    // `cargo bench` passes `--bench`; accept and ignore harness arguments.
    println!(
        "controller step benchmark ({SAMPLES} samples after {WARMUP} warm-up calls, one thread)"
    );
    println!(
        "{:<9} {:>24} {:>8} {:>14} {:>14} {:>14} {:>9}",
        "policy", "shape", "MACs", "step med/p99", "mlp med/p99", "", "GMAC/s"
    );
    for kind in [
        ActionKind::Student,
        ActionKind::Walking,
        ActionKind::Wheeled,
    ] {
        let bytes = untrained::untrained_policy_bytes(kind, false, 1);
        let file = PolicyFile::parse(&bytes).expect("valid");
        let mut params = vec![0.0; file.param_count()];
        file.read_params(&mut params).expect("fits");
        let policy = Policy::new(&file, &params).expect("matches");
        let shape = file.header().shape;

        let obs = vec![0.1f32; kind.obs_dim()];
        let mut action = [0.0; MAX_ACTION_DIM];
        let (mlp_med, mlp_p99) = time_it(|| {
            black_box(policy.infer(black_box(&obs), &mut action));
        });

        let mut controller = Controller::new(policy);
        let command = Command {
            vx_m_s: 0.5,
            ..Command::idle(LocomotionMode::Wheeled)
        };
        let mut seq = 0u32;
        let (step_med, step_p99) = time_it(|| {
            seq += 1;
            let now = Instant::from_micros(u64::from(seq) * CONTROL_PERIOD.total_micros());
            let frame = SensorFrame::resting(seq, now, INTERMEDIATE_POSE_RAD);
            let out = controller.step(now, black_box(Some(&frame)), black_box(&command));
            assert!(out.status.fault.is_none());
            black_box(out);
        });
        let m = macs(&shape);
        let shape_s = format!(
            "{}-{}-{}-{}-{}",
            shape.input, shape.hidden[0], shape.hidden[1], shape.hidden[2], shape.output
        );
        println!(
            "{:<9} {:>24} {:>8} {:>6.2}/{:<6.2}us {:>6.2}/{:<6.2}us {:>14} {:>9.2}",
            format!("{kind:?}"),
            shape_s,
            m,
            step_med,
            step_p99,
            mlp_med,
            mlp_p99,
            "",
            m as f64 / (mlp_med * 1e3)
        );
    }
}
