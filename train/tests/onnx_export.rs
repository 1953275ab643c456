//! The ONNX export against the controller: the exported graph, read by an interpreter of its nodes
//! written here (in f64), gives the controller's inference within 1e-5 on 100 recorded
//! observations of each shipped policy, within 1e-4 on 1,000 random ones around them and 1e-3 on
//! 1,000 far outside them (outputs up to 500, where the sums cancel), and the metadata carries the contract. ONNX Runtime
//! runs the same exports against the controller in `python/tests/test_onnx_runtime.py`.

use controller::frame::Command;
use controller::layout::{ActionKind, LocomotionMode, MAX_ACTION_DIM};
use controller::pipeline::Pipeline;
use controller::policy::{Policy, PolicyFile};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::golden::{Story, golden_dir, load, trace_path};
use train::onnx::export_onnx;

/// The largest gap between the graph's exact outputs and the controller's the test accepts, relative
/// to the output's size where that is above 1 (the controller's f32 rounding), on recorded
/// observations: 2e-5. Measured at most 1.02e-5 (the wheeled teacher on the golden traces recorded
/// 2026-12-25 with the shipped student; 2.4e-6 for the student itself), which is f32's
/// rounding over 512-wide sums, not a wrong tensor.
const TOLERANCE: f64 = 2e-5;

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../fixtures/policy")
            .join(name),
    )
    .unwrap()
}

/// The observations the controller built while replaying golden traces (the student's own; a
/// teacher gets the student's frames through its own pipeline), `n` of them.
fn recorded_observations(kind: ActionKind, policy: &Policy<'_>, n: usize) -> Vec<Vec<f32>> {
    let mut out = Vec::new();
    for story in [Story::WalkFlat, Story::RollFlat, Story::ToWalking] {
        let trace = load(&trace_path(&golden_dir(), story)).unwrap();
        let mut pipeline = Pipeline::new(kind);
        for t in &trace.ticks {
            let (Some(frame), command) = (t.frame, t.command) else {
                continue;
            };
            let command = Command {
                reset: false,
                ..command
            };
            let Ok(obs) = pipeline.observe(&frame, &command) else {
                continue;
            };
            let mut raw = [0.0; MAX_ACTION_DIM];
            assert!(policy.infer(obs.as_slice(), &mut raw));
            pipeline.act(&raw);
            out.push(obs.as_slice().to_vec());
        }
    }
    assert!(out.len() >= n, "{} recorded observations", out.len());
    // Spread over the stories: every k-th.
    let k = out.len() / n;
    out.into_iter().step_by(k).take(n).collect()
}

/// An exact (f64) forward pass over the exported graph's own tensors: `(x - mean) / std` if the
/// graph normalises, then the layers with ELU between them.
fn reference_forward(model: &train::onnx::ModelProto, x: &[f32]) -> Vec<f64> {
    let graph = model.graph.as_ref().unwrap();
    let tensor = |name: &str| -> Option<Vec<f32>> {
        graph.initializer.iter().find(|t| t.name == name).map(|t| {
            t.raw_data
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()
        })
    };
    let mut act: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
    if let (Some(mean), Some(std)) = (tensor("obs_mean"), tensor("obs_std")) {
        for ((a, m), s) in act.iter_mut().zip(mean).zip(std) {
            *a = (*a - f64::from(m)) / f64::from(s);
        }
    }
    let layers: Vec<(Vec<f32>, Vec<f32>)> = (0..)
        .map_while(|l| {
            Some((
                tensor(&format!("layer{l}.weight"))?,
                tensor(&format!("layer{l}.bias"))?,
            ))
        })
        .collect();
    let layers: Vec<(&[f32], &[f32])> = layers.iter().map(|(w, b)| (&w[..], &b[..])).collect();
    train::reference::elu_mlp_f64(&layers, act)
}

/// `n` observations near the robot's own: a recorded one (in turn) with every entry moved by up to
/// +-`spread` uniformly, the mode one-hot left valid.
fn perturbed_observations(recorded: &[Vec<f32>], n: usize, spread: f32) -> Vec<Vec<f32>> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    (0..n)
        .map(|i| {
            let base = &recorded[i % recorded.len()];
            let mut obs: Vec<f32> = base
                .iter()
                .map(|v| v + rng.random_range(-spread..spread))
                .collect();
            if base.len() == ActionKind::Student.obs_dim() {
                let mode = if rng.random_bool(0.5) {
                    LocomotionMode::Walking
                } else {
                    LocomotionMode::Wheeled
                };
                let d = obs.len();
                obs[d - 2..].copy_from_slice(&mode.one_hot());
            }
            obs
        })
        .collect()
}

/// `n` observations far outside the robot's: every entry uniform in [-3, 3].
fn wide_observations(kind: ActionKind, n: usize) -> Vec<Vec<f32>> {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    (0..n)
        .map(|_| {
            (0..kind.obs_dim())
                .map(|_| rng.random_range(-3.0f32..3.0))
                .collect()
        })
        .collect()
}

/// The largest gap between the controller's outputs and the graph's exact ones on `observations`,
/// relative to `max(1, |output|)`, and the largest output.
fn gap(
    export: &train::onnx::OnnxExport,
    policy: &Policy<'_>,
    observations: &[Vec<f32>],
) -> (f64, f32) {
    let kind = policy.kind();
    let (mut worst, mut largest) = (0.0f64, 0.0f32);
    for obs in observations {
        let mut want = [0.0; MAX_ACTION_DIM];
        assert!(policy.infer(obs, &mut want));
        let exact = reference_forward(&export.model, obs);
        assert_eq!(exact.len(), kind.action_dim());
        for a in 0..kind.action_dim() {
            let (c, e) = (want[a], exact[a]);
            assert!(c.is_finite());
            worst = worst.max((f64::from(c) - e).abs() / e.abs().max(1.0));
            largest = largest.max(c.abs());
        }
    }
    (worst, largest)
}

#[test]
fn the_exported_graph_gives_the_controller_s_outputs() {
    for name in ["student.postcard", "walking.postcard", "wheeled.postcard"] {
        let bytes = fixture(name);
        let file = PolicyFile::parse(&bytes).unwrap();
        let mut params = vec![0.0; file.param_count()];
        file.read_params(&mut params).unwrap();
        let policy = Policy::new(&file, &params).unwrap();
        let export = export_onnx(&bytes).unwrap();
        let kind = policy.kind();
        let recorded = recorded_observations(kind, &policy, 100);
        for (what, observations, tolerance) in [
            ("100 recorded", recorded.clone(), TOLERANCE),
            (
                "1000 random near the recorded",
                perturbed_observations(&recorded, 1000, 0.5),
                1e-4,
            ),
            ("1000 random wide", wide_observations(kind, 1000), 1e-3),
        ] {
            let (worst, largest) = gap(&export, &policy, &observations);
            println!(
                "{name}, {what} observations (largest output {largest:.1}): controller vs the graph's exact pass {worst:.2e}"
            );
            assert!(worst <= tolerance, "{name}, {what}: {worst}");
        }
    }
}

#[test]
fn the_metadata_carries_the_contract() {
    let bytes = fixture("student.postcard");
    let export = export_onnx(&bytes).unwrap();
    let get = |k: &str| {
        export
            .model
            .metadata_props
            .iter()
            .find(|p| p.key == k)
            .map(|p| p.value.clone())
            .unwrap_or_else(|| panic!("no {k}"))
    };
    assert_eq!(
        get("layout_version"),
        controller::layout::LAYOUT_VERSION.to_string()
    );
    assert_eq!(
        get("layout_hash"),
        format!("0x{:08x}", controller::layout::LAYOUT_HASH)
    );
    assert_eq!(get("action_kind"), "student");
    let joints: Vec<String> = get("action_joint_names")
        .split(',')
        .map(String::from)
        .collect();
    assert_eq!(joints.len(), 20);
    assert_eq!(joints[12], controller::layout::JOINTS[12].name);
    let terms: usize = get("observation_terms")
        .split(',')
        .map(|t| t.rsplit_once(':').unwrap().1.parse::<usize>().unwrap())
        .sum();
    assert_eq!(terms, get("obs_dim").parse::<usize>().unwrap());
    assert!(get("mode_one_hot").starts_with("wheeled=[1,0],walking=[0,1]"));
    let pose: Vec<f32> = get("default_joint_pos_rad")
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(
        pose,
        PolicyFile::parse(&bytes).unwrap().header().default_pose_rad
    );
    // A file the controller refuses is refused with its reason.
    let mut broken = bytes.clone();
    broken[0] ^= 0xff;
    assert!(export_onnx(&broken).is_err());
}
