//! `cargo bench -p controller`: latency of `Controller::step` and of the MLP alone, and the MLP's
//! throughput, for the paper-size student (260-512-256-128-20) and the teacher size (128-128-128),
//! in f32 and in int8 (the step with this machine's best int8 kernel; the MLP with each kernel),
//! and the mode selector's share of the step.
//!
//! Each figure is the median (and 99th percentile) of single-call timings after a warm-up; the
//! weights are the untrained fixtures' (seeded) or, in int8, seeded random ones, which time exactly
//! like trained ones.

#[path = "../support/untrained.rs"]
mod untrained;

use std::hint::black_box;
use std::time::Instant as WallClock;

use controller::Controller;
use controller::frame::{Command, ModeRequest, SensorFrame};
use controller::layout::{ActionKind, INTERMEDIATE_POSE_RAD, LocomotionMode, MAX_ACTION_DIM};
use controller::mode_select::{ModeSelector, SelectorInput};
use controller::policy::int8::{
    Int8Kernel, Int8LayerRef, Int8PolicyFile, encode_int8_policy, int8_encoded_len,
};
use controller::policy::{NetworkShape, Policy, PolicyFile, PolicyHeader};
use controller::time::{CONTROL_PERIOD, Instant};
use rand::{RngExt, SeedableRng};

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

/// An int8 policy file of `kind` with seeded random weights (without a normaliser).
fn int8_policy_bytes(kind: ActionKind) -> Vec<u8> {
    let header = PolicyHeader::for_kind(kind, false);
    let d = header.shape.dims();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(36);
    let layers: Vec<(Vec<f32>, Vec<f32>, Vec<i8>)> = d
        .windows(2)
        .map(|w| {
            let (n_in, n_out) = (w[0], w[1]);
            let scales = vec![0.4 / 127.0 / (n_in as f32).sqrt(); n_out];
            let weights = (0..n_in * n_out)
                .map(|_| rng.random_range(-127i8..=127))
                .collect();
            (scales, vec![0.01; n_out], weights)
        })
        .collect();
    let refs: [Int8LayerRef<'_>; 4] = core::array::from_fn(|l| Int8LayerRef {
        scales: &layers[l].0,
        biases: &layers[l].1,
        weights: &layers[l].2,
    });
    let mut out = vec![0u8; int8_encoded_len(&header).expect("a compiled shape")];
    let n = encode_int8_policy(&header, None, &refs, &mut out).expect("valid");
    out.truncate(n);
    out
}

/// The median and 99th percentile of `Controller::step` over `policy`, rolling at 0.5 m/s in the
/// wheeled mode, pinned or (`auto`) chosen by the mode selector.
fn time_step(policy: Policy<'_>, auto: bool) -> (f64, f64) {
    let mut controller = Controller::new(policy);
    let command = Command {
        vx_m_s: 0.5,
        requested_mode: if auto {
            ModeRequest::Auto
        } else {
            ModeRequest::pinned(LocomotionMode::Wheeled)
        },
        ..Command::idle(LocomotionMode::Wheeled)
    };
    let mut seq = 0u32;
    time_it(|| {
        seq += 1;
        let now = Instant::from_micros(u64::from(seq) * CONTROL_PERIOD.total_micros());
        let frame = SensorFrame::resting(seq, now, INTERMEDIATE_POSE_RAD);
        let out = controller.step(now, black_box(Some(&frame)), black_box(&command));
        assert!(out.status.fault.is_none());
        black_box(out);
    })
}

/// The mode selector's share of the student's step: the step rolling with the mode pinned and
/// with it left to the selector, and the selector alone on the same (flat) scan.
fn selector_rows() {
    let bytes = untrained::untrained_policy_bytes(ActionKind::Student, false, 1);
    let file = PolicyFile::parse(&bytes).expect("valid");
    let mut params = vec![0.0; file.param_count()];
    file.read_params(&mut params).expect("fits");
    let policy = Policy::new(&file, &params).expect("matches");
    let (pinned, _) = time_step(policy, false);
    let (auto, auto_p99) = time_step(policy, true);
    let frame = SensorFrame::resting(0, Instant::ZERO, INTERMEDIATE_POSE_RAD);
    let alone = |scan_noise_m: f32| {
        let mut selector = ModeSelector::new(LocomotionMode::Wheeled);
        time_it(|| {
            black_box(selector.update(black_box(&SelectorInput {
                scan: &frame.height_scan_m,
                scan_noise_m,
                mode: LocomotionMode::Wheeled,
                transforming: false,
                planar_speed_m_s: 0.3,
                motion_asked: true,
            })));
        })
    };
    let ((clean, clean_p99), (noisy, _)) = (alone(0.0), alone(0.1));
    println!(
        "mode selector: student step rolling {pinned:.2} us pinned, {auto:.2}/{auto_p99:.2} us auto \
         ({:+.1} %); the selector alone {clean:.2}/{clean_p99:.2} us ({:.1} % of the pinned step), \
         {noisy:.2} us filtering a +-0.1 m scan ({:.1} %)",
        100.0 * (auto / pinned - 1.0),
        100.0 * clean / pinned,
        100.0 * noisy / pinned
    );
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
    selector_rows();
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

        let (step_med, step_p99) = time_step(policy, false);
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
        let int8_bytes = int8_policy_bytes(kind);
        let int8_file = Int8PolicyFile::parse(&int8_bytes).expect("valid");
        let int8 = Policy::from_int8(&int8_file).expect("valid");
        let (step_med, step_p99) = time_step(int8, false);
        for kernel in Int8Kernel::available() {
            let policy = int8.with_int8_kernel(kernel);
            let (mlp_med, mlp_p99) = time_it(|| {
                black_box(policy.infer(black_box(&obs), &mut action));
            });
            let best = kernel == Int8Kernel::best();
            println!(
                "{:<9} {:>24} {:>8} {:>14} {:>6.2}/{:<6.2}us {:>14} {:>9.2}",
                format!("{kind:?}"),
                format!("int8, {kernel:?}"),
                m,
                if best {
                    format!("{step_med:>6.2}/{step_p99:<6.2}us")
                } else {
                    String::new()
                },
                mlp_med,
                mlp_p99,
                "",
                m as f64 / (mlp_med * 1e3)
            );
        }
    }
}
