//! A run folder's `config.toml` is the run's: the options that override the config (`--epochs`,
//! `--seed`) are folded in before it is written, so loading it back reproduces the settings the
//! run used.

use clap::Parser;
use train::cli::{Cli, run};
use train::config::TrainConfig;

#[test]
fn distill_saves_the_epochs_and_seed_it_runs_with() {
    let dir = std::env::temp_dir().join(format!("tqw-saved-config-{}", std::process::id()));
    let wheeled = sim_core::policy_io::fixture_policy("wheeled.postcard");
    let cli = Cli::try_parse_from([
        "train",
        "distill",
        "--walking-expert",
        "--wheeled",
        wheeled.to_str().expect("a UTF-8 path"),
        "--envs",
        "2",
        "--steps",
        "3",
        "--epochs",
        "2",
        "--seed",
        "11",
        "--out",
        dir.to_str().expect("a UTF-8 path"),
    ])
    .expect("valid options");
    run(cli).expect("a tiny distillation runs");
    let saved = TrainConfig::load(Some(&dir.join("config.toml")), &[]).expect("config.toml loads");
    assert_eq!(saved.distill.max_epochs, 2);
    assert_eq!(saved.distill.seed, 11);
    // Everything else is the defaults it ran with.
    let defaults = TrainConfig::default();
    assert_eq!(saved.ppo, defaults.ppo);
    assert_eq!(saved.distill.batch_size, defaults.distill.batch_size);
    assert!(dir.join("student.postcard").exists());
    std::fs::remove_dir_all(&dir).ok();
}
