//! Importing an rsl_rl checkpoint (`fixtures/rsl_rl/`, written by `scripts/make_rsl_rl_fixture.py` in
//! PyTorch's zip format): the imported policy gives the checkpoint's actions, checked against outputs
//! Python computed from the same tensors and against the parity report's own forward pass; and every
//! mismatch is a clear error that names what is wrong.

use std::path::{Path, PathBuf};

use controller::layout::MAX_ACTION_DIM;
use controller::policy::{Policy, PolicyFile};
use train::import::{ImportLayout, import_actor, parity, read_actor};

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

    // Python's forward pass over the same tensors (rsl_rl's formula), on checkpoint-order
    // observations: the imported policy on the same observations in the controller's order.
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
