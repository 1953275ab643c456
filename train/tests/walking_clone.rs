//! The shipped walking teacher is the walking expert's clone: on states it never trained on (the
//! expert driving, from a seed no collection used), the controller's MLP gives the expert's actions
//! within a stated error.

mod common;

use controller::layout::{ACTION_CLIP, ActionKind, MAX_ACTION_DIM, WALKING_ACTION_DIM};
use controller::policy::{Policy, PolicyFile};
use sim_core::env::EnvConfig;
use sim_core::robot::{RobotModel, default_urdf_path};

/// The largest RMS error, raw action units (`0.1 rad` of joint target each), over all held-out rows
/// and joints that the shipped clone may have against the expert. Measured 0.312 (0.031 rad) for
/// `fixtures/policy/walking.postcard` (`train/logs/walking-ws-box3`) against labels of RMS 2.04, on
/// states spread over all ten levels as its collections were: below the clone's fit error on its own
/// validation rows (0.5 MSE 0.086, RMS 0.42), which include the states its own driving reached.
const CLONE_RMS_BOUND: f32 = 0.35;

#[test]
fn the_shipped_walking_teacher_reproduces_the_expert_on_held_out_states() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    // 16 environments x 200 ticks (4 s each, from the standing start, at levels spread over all ten),
    // no action noise, seed 9,999 (the shipped clone's collections used seed 41).
    // The expert as the shipped clone was made from it: before the swings down a tread moved across
    // early (`GaitParams::swing_reach_fraction`, 2026-12-23) and before its stair speed, its steeper
    // pitch up a flight and its footholds moved forward off edges (2026-12-24), which the clone has
    // not learnt; with the first the error is 0.351. A re-clone (issue 31's re-ship) restores the
    // default here.
    let gait = experts::walking::GaitParams::as_first_cloned();
    let data = common::walking_expert_rows(
        model,
        EnvConfig::walking(16, 9_999).at_every_level(),
        gait,
        0.0,
        200,
    );
    let bytes = std::fs::read(sim_core::policy_io::fixture_policy("walking.postcard")).unwrap();
    let file = PolicyFile::parse(&bytes).unwrap();
    let mut params = vec![0.0; file.param_count()];
    file.read_params(&mut params).unwrap();
    let policy = Policy::new(&file, &params).unwrap();
    assert_eq!(policy.kind(), ActionKind::Walking);

    let (mut err_sq, mut label_sq, mut n) = (0.0f64, 0.0f64, 0usize);
    for (obs, label) in data
        .obs
        .chunks(data.obs_dim)
        .zip(data.act.chunks(WALKING_ACTION_DIM))
    {
        let mut raw = [0.0; MAX_ACTION_DIM];
        assert!(policy.infer(obs, &mut raw));
        for (a, l) in raw.iter().zip(label) {
            let (a, l) = (
                a.clamp(-ACTION_CLIP, ACTION_CLIP),
                l.clamp(-ACTION_CLIP, ACTION_CLIP),
            );
            err_sq += f64::from((a - l) * (a - l));
            label_sq += f64::from(l * l);
            n += 1;
        }
    }
    let rms = (err_sq / n as f64).sqrt() as f32;
    let label_rms = (label_sq / n as f64).sqrt() as f32;
    println!(
        "clone against expert on {} held-out rows: RMS error {rms:.3} (labels' RMS {label_rms:.3})",
        data.len()
    );
    assert!(rms < CLONE_RMS_BOUND, "RMS error {rms} against the expert");
    assert!(
        rms < 0.2 * label_rms,
        "the labels carry the gait: {label_rms}"
    );
}
