//! Importing an rsl_rl checkpoint (`fixtures/rsl_rl/`, written by `scripts/make_rsl_rl_fixture.py` in
//! PyTorch's zip format) and the same actor exported as ONNX (`scripts/make_onnx_fixture.py`, the
//! protobuf written by hand in Python): the imported policy gives the checkpoint's actions, checked
//! against outputs Python computed from the same tensors and against the parity report's own forward
//! pass; and every mismatch is a clear error that names what is wrong.

use std::path::{Path, PathBuf};

use controller::layout::MAX_ACTION_DIM;
use controller::policy::{Policy, PolicyFile};
use train::import::{
    CheckedLayout, ImportLayout, Imported, actor_of, import_actor, parity, read_actor,
    read_onnx_actor,
};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/rsl_rl")
        .join(name)
}

fn layout_text() -> String {
    std::fs::read_to_string(fixture("walking_tiny.toml")).unwrap()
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
        let mut obs = vec![0.0f32; obs_ckpt.len()];
        for (j, &(i, s)) in layout.obs_from.iter().enumerate() {
            obs[i] = obs_ckpt[j] / s;
        }
        let mut got = [0.0f32; MAX_ACTION_DIM];
        assert!(policy.infer(&obs, &mut got));
        for (j, &k) in layout.action_to.iter().enumerate() {
            let expected = f64::from(layout.action_scale) * want[j];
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
    assert!(err(layout(&|t| t.replace("scale = 0.25", "scale = -0.25"))).contains("scale"));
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
    let layout = CheckedLayout {
        normaliser_eps: 0.0,
        ..ImportLayout::parse(&layout_text())
            .unwrap()
            .check()
            .unwrap()
    };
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
