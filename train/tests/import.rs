//! Importing an rsl_rl checkpoint (`fixtures/rsl_rl/`, written by `scripts/make_rsl_rl_fixture.py` in
//! PyTorch's zip format) and the same actor exported as ONNX (`scripts/make_onnx_fixture.py`, the
//! protobuf written by hand in Python): the imported policy gives the checkpoint's actions, checked
//! against outputs Python computed from the same tensors and against the parity report's own forward
//! pass; and every mismatch is a clear error that names what is wrong.

use std::path::{Path, PathBuf};

use controller::layout::MAX_ACTION_DIM;
use controller::policy::{Policy, PolicyFile};
use train::import::{
    CheckedLayout, ImportLayout, Imported, ObsSource, actor_of, closed_loop_parity, import_actor,
    parity, read_actor, read_onnx_actor, read_torchscript_actor,
};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/rsl_rl")
        .join(name)
}

fn layout_text() -> String {
    std::fs::read_to_string(fixture("walking_tiny.toml")).unwrap()
}

/// The fixture's layout for an export, whose normaliser brings its own `std + eps` (the layout's
/// eps then 0, as `train import` sets it for `--torchscript` and `--onnx`).
fn exported_layout() -> CheckedLayout {
    CheckedLayout {
        normaliser_eps: 0.0,
        ..ImportLayout::parse(&layout_text())
            .unwrap()
            .check()
            .unwrap()
    }
}

#[test]
fn an_rsl_rl_checkpoint_imports_with_its_own_actions() {
    let layout = ImportLayout::parse(&layout_text())
        .unwrap()
        .check()
        .unwrap();
    let actor = read_actor(&fixture("walking_tiny.pt")).unwrap();
    assert_eq!(actor.layers.len(), 4);
    assert!(actor.normaliser.is_some());
    let imported = import_actor(&actor, &layout).unwrap();
    let report = parity(&actor, &layout, &imported, 1000, 1);
    println!("parity: {report:?}");
    assert!(report.max_abs_error < 1e-5, "{report:?}");
    // And on the observations the imported policy meets driving in the simulator.
    let model =
        sim_core::robot::RobotModel::from_urdf_file(&sim_core::robot::default_urdf_path()).unwrap();
    let in_loop = closed_loop_parity(&model, &actor, &layout, &imported, 2, 5, 1);
    assert_eq!(in_loop.observations, 10);
    assert!(in_loop.max_relative_error < 1e-5, "{in_loop:?}");

    assert_gives_python_s_actions(&imported, &layout);
}

/// Python's forward pass over the same tensors (rsl_rl's formula), on checkpoint-order
/// observations: the imported policy on the same observations in the controller's order.
fn assert_gives_python_s_actions(imported: &Imported, layout: &CheckedLayout) {
    let file = PolicyFile::parse(&imported.bytes).unwrap();
    let mut params = vec![0.0; file.param_count()];
    file.read_params(&mut params).unwrap();
    let policy = Policy::new(&file, &params).unwrap();
    let cases: Vec<serde_json::Value> = serde_json::from_str(
        &std::fs::read_to_string(fixture("walking_tiny.expected.json")).unwrap(),
    )
    .unwrap();
    for case in cases {
        let obs_ckpt: Vec<f32> = case["obs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap() as f32)
            .collect();
        let want: Vec<f64> = case["actions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let mut obs = vec![0.0f32; layout.kind.obs_dim()];
        for (j, source) in layout.obs_from.iter().enumerate() {
            let ObsSource::Controller {
                index,
                scale,
                offset,
            } = source
            else {
                panic!("the fixture's layout holds no input")
            };
            obs[*index] = (obs_ckpt[j] - offset) / scale;
        }
        let mut got = [0.0f32; MAX_ACTION_DIM];
        assert!(policy.infer(&obs, &mut got));
        for (j, t) in layout.action_to.iter().enumerate() {
            let k = t.index;
            let expected = f64::from(t.scale) * want[j] + f64::from(t.offset);
            assert!(
                (f64::from(got[k]) - expected).abs() < 1e-5,
                "action {j} -> {k}: {} vs {expected}",
                got[k]
            );
        }
    }
}

#[test]
fn mismatches_are_errors_that_name_what_is_wrong() {
    let layout = |edit: &dyn Fn(String) -> String| {
        ImportLayout::parse(&edit(layout_text())).and_then(|l| l.check())
    };
    let err = |r: Result<_, train::import::ImportError>| r.expect_err("an error").to_string();
    assert!(
        err(layout(&|t| t.replace(
            "{ term = \"gait_clock\" },",
            "{ term = \"base_height\" },"
        )))
        .contains("\"base_height\"")
    );
    assert!(
        err(layout(&|t| t.replace("{ term = \"gait_clock\" },", ""))).contains("\"gait_clock\"")
    );
    assert!(err(layout(&|t| t.replace("\"RR_lower\"", "\"RR_knee\""))).contains("\"RR_knee\""));
    assert!(err(layout(&|t| t.replace("\"RR_lower\"", "\"RR_wheel\""))).contains("does not drive"));
    assert!(err(layout(&|t| t.replace("\"RR_lower\"", "\"FL_lower\""))).contains("twice"));
    assert!(err(layout(&|t| t.replace("scale = 0.25", "scale = 0.0"))).contains("scale"));
    assert!(
        err(layout(
            &|t| t.replace("activation = \"elu\"", "activation = \"tanh\"")
        ))
        .contains("ELU")
    );
    // The walking actor is not a wheeled one: other sizes.
    let wheeled =
        ImportLayout::parse(&layout_text().replace("kind = \"walking\"", "kind = \"student\""));
    assert!(
        wheeled.unwrap().check().is_err(),
        "the student's terms differ"
    );
    let actor = read_actor(&fixture("walking_tiny.pt")).unwrap();
    let mut small = actor.clone();
    small.layers.pop();
    let checked = ImportLayout::parse(&layout_text())
        .unwrap()
        .check()
        .unwrap();
    assert!(
        import_actor(&small, &checked)
            .err()
            .unwrap()
            .to_string()
            .contains("sizes")
    );
    // A checkpoint whose layer has no bias names the tensor.
    let e = read_actor(&fixture("no_bias.pt"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("actor.0.bias"), "{e}");
    // Not a checkpoint at all.
    assert!(read_actor(&fixture("walking_tiny.toml")).is_err());
}

#[test]
fn the_newer_mlp_model_layout_reads_as_the_same_actor() {
    // rsl-rl-lib 6.1 saves `actor_state_dict` with `mlp.N` and `obs_normalizer`; the fixture holds
    // the same tensors as the `model_state_dict` one.
    let legacy = read_actor(&fixture("walking_tiny.pt")).unwrap();
    let newer = read_actor(&fixture("walking_tiny_mlp_model.pt")).unwrap();
    assert_eq!(newer, legacy);
    assert_eq!(newer.layers.len(), 4);
    assert!(newer.normaliser.is_some());
}

#[test]
fn isaac_lab_s_onnx_export_imports_with_the_checkpoint_s_actions() {
    // The ONNX graphs divide by their own std + eps, so the layout's eps is not used.
    let layout = exported_layout();
    let checkpoint = read_actor(&fixture("walking_tiny.pt")).unwrap();
    for name in ["walking_tiny.onnx", "walking_tiny_matmul.onnx"] {
        let actor = read_onnx_actor(&fixture(name)).unwrap();
        // The layers bit for bit (the MatMul form transposed back), the divisor std + eps.
        assert_eq!(actor.layers, checkpoint.layers, "{name}");
        let (mean, divisor) = actor.normaliser.as_ref().unwrap();
        let (ck_mean, ck_std) = checkpoint.normaliser.as_ref().unwrap();
        assert_eq!(mean, ck_mean, "{name}");
        for (d, s) in divisor.iter().zip(ck_std) {
            assert!(
                (d - (s + 0.01)).abs() < 1e-6,
                "{name}: {d} against {s} + 0.01"
            );
        }
        let imported = import_actor(&actor, &layout).unwrap();
        let report = parity(&actor, &layout, &imported, 1000, 1);
        assert!(report.max_abs_error < 1e-5, "{name}: {report:?}");
        assert_gives_python_s_actions(&imported, &layout);
    }
}

#[test]
fn this_project_s_own_onnx_export_reads_back_as_its_tensors() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/policy/walking.postcard");
    let bytes = std::fs::read(path).unwrap();
    let export = train::onnx::export_onnx(&bytes).unwrap();
    let actor = actor_of(&export.model).unwrap();
    let file = PolicyFile::parse(&bytes).unwrap();
    let mut params = vec![0.0; file.param_count()];
    file.read_params(&mut params).unwrap();
    let tensors = sim_core::policy_io::policy_tensors(&file, &params).unwrap();
    assert_eq!(actor.layers.len(), tensors.layers.len());
    for (a, t) in actor.layers.iter().zip(&tensors.layers) {
        assert_eq!((a.inputs, a.outputs), (t.n_in, t.n_out));
        assert_eq!((&a.weight, &a.bias), (&t.weight, &t.bias));
    }
    assert_eq!(actor.normaliser, tensors.normaliser);
}

#[test]
fn onnx_graphs_the_controller_cannot_run_are_refused_by_name() {
    let e = read_onnx_actor(&fixture("relu.onnx"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("relu0 (Relu)") && e.contains("ELU"), "{e}");
    // Not ONNX at all, and a model cut short.
    let e = read_onnx_actor(&fixture("walking_tiny.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not an ONNX model"), "{e}");
    let bytes = std::fs::read(fixture("walking_tiny.onnx")).unwrap();
    let cut = std::env::temp_dir().join(format!("tqw-cut-{}.onnx", std::process::id()));
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    assert!(read_onnx_actor(&cut).is_err());
    let _ = std::fs::remove_file(&cut);
    // An operation outside a policy's chain, and two layers without an activation between them.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/policy/walking.postcard");
    let mut model = train::onnx::export_onnx(&std::fs::read(path).unwrap())
        .unwrap()
        .model;
    let graph = model.graph.as_mut().unwrap();
    let elu = graph.node.iter().position(|n| n.op_type == "Elu").unwrap();
    graph.node[elu].op_type = "Softplus".into();
    let e = actor_of(&model).unwrap_err();
    assert!(
        e.contains("(Softplus)") && e.contains("not part of a policy"),
        "{e}"
    );
    let graph = model.graph.as_mut().unwrap();
    graph.node[elu].op_type = "Identity".into();
    let e = actor_of(&model).unwrap_err();
    assert!(e.contains("without an activation"), "{e}");
}

#[test]
fn isaac_lab_s_torchscript_export_imports_with_the_checkpoint_s_actions() {
    // The exporter's normaliser carries its own eps, folded into the divisor on reading.
    let layout = exported_layout();
    let checkpoint = read_actor(&fixture("walking_tiny.pt")).unwrap();
    let actor = read_torchscript_actor(&fixture("walking_tiny_jit.pt")).unwrap();
    assert_eq!(actor.layers, checkpoint.layers);
    let (mean, divisor) = actor.normaliser.as_ref().unwrap();
    let (ck_mean, ck_std) = checkpoint.normaliser.as_ref().unwrap();
    assert_eq!(mean, ck_mean);
    for (d, s) in divisor.iter().zip(ck_std) {
        assert_eq!(*d, s + 0.01);
    }
    let imported = import_actor(&actor, &layout).unwrap();
    let report = parity(&actor, &layout, &imported, 1000, 1);
    assert!(report.max_abs_error < 1e-5, "{report:?}");
    assert_gives_python_s_actions(&imported, &layout);
    // rsl_rl's newer MLPModel as the actor: its `mlp` and `obs_normalizer`, the same tensors.
    let newer = read_torchscript_actor(&fixture("walking_tiny_mlp_model_jit.pt")).unwrap();
    assert_eq!(newer, actor);
}

#[test]
fn torchscript_files_the_controller_cannot_run_are_refused_by_name() {
    let e = |name: &str| {
        read_torchscript_actor(&fixture(name))
            .unwrap_err()
            .to_string()
    };
    let relu = e("relu_jit.pt");
    assert!(
        relu.contains("actor.1 (ReLU)") && relu.contains("ELU"),
        "{relu}"
    );
    let wrapper = e("wrapper_jit.pt");
    assert!(
        wrapper.contains("PreprocessPolicyWrapper") && wrapper.contains("policy_wk"),
        "{wrapper}"
    );
    // Each importer names the other when given the other's file.
    assert!(e("walking_tiny.pt").contains("--rsl-rl"));
    let checkpoint = read_actor(&fixture("walking_tiny_jit.pt"))
        .unwrap_err()
        .to_string();
    assert!(checkpoint.contains("--torchscript"), "{checkpoint}");
    // Not a zip, and an archive cut short.
    assert!(e("walking_tiny.toml").contains("not a zip"));
    let bytes = std::fs::read(fixture("walking_tiny_jit.pt")).unwrap();
    let cut = std::env::temp_dir().join(format!("tqw-cut-{}.pt", std::process::id()));
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    assert!(read_torchscript_actor(&cut).is_err());
    let _ = std::fs::remove_file(&cut);
}

/// The controller's policy on `obs` (its own order).
fn run(imported: &Imported, obs: &[f32]) -> [f32; MAX_ACTION_DIM] {
    let file = PolicyFile::parse(&imported.bytes).unwrap();
    let mut params = vec![0.0; file.param_count()];
    file.read_params(&mut params).unwrap();
    let policy = Policy::new(&file, &params).unwrap();
    let mut y = [0.0f32; MAX_ACTION_DIM];
    assert!(policy.infer(obs, &mut y));
    y
}

#[test]
fn held_inputs_unused_terms_and_offsets_fold_into_the_first_and_last_layers() {
    // The fixture's gait clock becomes three inputs held at 0.5 the controller does not feed, its
    // linear velocity comes with an offset, its angular velocity the other way round, and its
    // actions with an offset: through the normaliser and without one.
    let text = layout_text()
        .replace("scale = 0.25", "scale = -0.25")
        .replace(
            "{ term = \"gait_clock\" },",
            "{ constant = 0.5, dim = 3, name = \"clock\" },",
        )
        .replace(
            "{ term = \"base_lin_vel\" },",
            "{ term = \"base_lin_vel\", offset = [0.1, -0.2, 0.3] },",
        )
        .replace(
            "action_scale = 2.5",
            "action_scale = 2.5\naction_offset = 0.2\nunused = [\"gait_clock\"]",
        );
    let layout = ImportLayout::parse(&text).unwrap().check().unwrap();
    assert_eq!(layout.unused, ["gait_clock"]);
    let held: Vec<&str> = layout.held_inputs().iter().map(|h| h.1).collect();
    assert_eq!(held, ["clock[0]", "clock[1]", "clock[2]"]);
    for name in ["walking_tiny.pt", "no normaliser"] {
        let mut actor = read_actor(&fixture("walking_tiny.pt")).unwrap();
        if name == "no normaliser" {
            actor.normaliser = None;
        }
        let imported = import_actor(&actor, &layout).unwrap();
        let report = parity(&actor, &layout, &imported, 500, 3);
        assert!(report.max_relative_error < 1e-5, "{name}: {report:?}");
        assert_eq!(report.held_inputs[0], "clock[0] = 0.5");
        // The unused gait clock moves nothing.
        let clock = controller::layout::ActionKind::Walking
            .terms()
            .iter()
            .take_while(|t| t.name != "gait_clock")
            .map(|t| t.dim)
            .sum::<usize>();
        let mut obs = vec![0.1f32; layout.kind.obs_dim()];
        let a = run(&imported, &obs);
        obs[clock..clock + 3].copy_from_slice(&[0.9, -0.9, 1.0]);
        assert_eq!(a, run(&imported, &obs), "{name}");
    }
}

/// A seeded actor of the given sizes, PyTorch's default initialisation (uniform in +-1/sqrt(in)).
fn random_actor(dims: &[usize], seed: u64) -> train::import::Actor {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let layers = dims
        .windows(2)
        .map(|d| {
            let bound = 1.0 / (d[0] as f32).sqrt();
            let mut draw = |n: usize| -> Vec<f32> {
                (0..n).map(|_| rng.random_range(-bound..bound)).collect()
            };
            train::import::LinearLayer {
                weight: draw(d[0] * d[1]),
                bias: draw(d[1]),
                inputs: d[0],
                outputs: d[1],
            }
        })
        .collect();
    train::import::Actor {
        layers,
        normaliser: None,
    }
}

#[test]
fn the_reference_student_s_layout_maps_its_277_inputs_by_name() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/layouts/reference-student.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let layout = ImportLayout::parse(&text).unwrap().check().unwrap();
    assert_eq!(layout.obs_from.len(), 277);
    assert_eq!(layout.unused, ["gait_clock"]);
    // 8 chair joints and 4 wheel angles in joint_pos, 8 chair joints in joint_vel.
    assert_eq!(layout.held_inputs().len(), 20);
    let index = |j: usize| match &layout.obs_from[j] {
        ObsSource::Controller { index, scale, .. } => (*index, *scale),
        ObsSource::Held { label, .. } => panic!("input {j} is held ({label})"),
    };
    let joints = &controller::layout::JOINTS;
    let joint = |name: &str| joints.iter().position(|j| j.name == name).unwrap();
    // The controller's student: 12 base values, joint_pos of its 16 non-wheel joints (in joint
    // order), joint_vel of all 20, its 20 actions, the height scan, the gait clock, the mode.
    let (pos, vel, act) = (12, 28, 48);
    assert!(
        matches!(&layout.obs_from[12], ObsSource::Held { label, .. } if label == "joint_pos[ChairArm_joint]")
    );
    assert_eq!(index(13), (pos + joint("FL_hip"), 1.0));
    assert_eq!(index(12 + 11), (pos + joint("FL_upper2"), 1.0)); // LFUpper2_joint
    assert_eq!(index(12 + 23), (pos + joint("RR_lower"), 1.0)); // RR_calf_joint
    assert!(
        matches!(&layout.obs_from[12 + 17], ObsSource::Held { label, .. } if label == "joint_pos[LFTire1_joint]")
    );
    assert_eq!(index(40 + 17), (vel + joint("FL_wheel"), 1.0)); // LFTire1_joint
    assert_eq!(index(40 + 22), (vel + joint("RR_wheel"), 1.0)); // RRTire1_joint
    assert_eq!(index(68), (act, 1.0));
    assert_eq!(index(68 + 16), (act + 16, 0.1));
    assert_eq!(index(88), (act + 20, 1.0));
    // The mode one-hot last, [1, 0] wheeled as the controller's.
    let mode = controller::layout::STUDENT_OBS_DIM - 2;
    assert_eq!((index(275), index(276)), ((mode, 1.0), (mode + 1, 1.0)));
    assert_eq!(layout.action_to[16].scale, 10.0);
    assert_eq!(layout.action_to[0].scale, 1.0);
    // An actor of the reference's sizes imports at f32 precision.
    let actor = random_actor(&[277, 512, 256, 128, 20], 7);
    let imported = import_actor(&actor, &layout).unwrap();
    let report = parity(&actor, &layout, &imported, 200, 1);
    assert!(report.max_relative_error < 1e-5, "{report:?}");
    // Its students without the mode vector: the same inputs but the last two, the mode unused.
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/layouts/reference-student-275.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let no_mode = ImportLayout::parse(&text).unwrap().check().unwrap();
    assert_eq!(no_mode.obs_from[..], layout.obs_from[..275]);
    assert_eq!(no_mode.unused, ["gait_clock", "mode"]);
    let actor = random_actor(&[275, 512, 256, 128, 20], 8);
    let imported = import_actor(&actor, &no_mode).unwrap();
    let mut obs = vec![0.1f32; controller::layout::STUDENT_OBS_DIM];
    let wheeled = run(&imported, &obs);
    obs[mode..].copy_from_slice(&[0.0, 1.0]);
    assert_eq!(wheeled, run(&imported, &obs), "the mode moves nothing");
}

#[test]
fn joint_layouts_refuse_what_they_cannot_map_by_name() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/layouts/reference-student.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let err = |t: String| {
        ImportLayout::parse(&t)
            .and_then(|l| l.check())
            .unwrap_err()
            .to_string()
    };
    // A chair joint neither held nor named.
    let e = err(text.replacen("ChairArm_joint = 0.0, ", "", 1));
    assert!(
        e.contains("\"ChairArm_joint\"") && e.contains("hold it"),
        "{e}"
    );
    // A joint held that is not in the list.
    let e = err(text.replacen(
        "ChairArm_joint = 0.0,",
        "ChairArm_joint = 0.0, Tail_joint = 0.0,",
        1,
    ));
    assert!(e.contains("\"Tail_joint\""), "{e}");
    // A name mapped onto a joint the robot does not have.
    let e = err(text.replace(
        "FL_hip_joint = \"FL_hip\"",
        "FL_hip_joint = \"FL_hip_roll\"",
    ));
    assert!(e.contains("\"FL_hip_roll\""), "{e}");
    // A controller term both used and unused, and one neither.
    let e = err(text.replace(
        "unused = [\"gait_clock\"]",
        "unused = [\"gait_clock\", \"height_scan\"]",
    ));
    assert!(e.contains("twice"), "{e}");
    let e = err(text.replace("unused = [\"gait_clock\"]", "unused = []"));
    assert!(e.contains("\"gait_clock\"") && e.contains("unused"), "{e}");
    // Per-value numbers that do not fit.
    let e = err(text.replacen("0.1, 0.1, 0.1, 0.1]", "0.1, 0.1, 0.1]", 1));
    assert!(e.contains("19 numbers for 20 values"), "{e}");
}
