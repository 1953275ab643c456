//! `cargo run --release -p train -- <command>`: PPO teachers, clones of the model-based experts,
//! the mode-conditioned student, evaluations and Table 4 (`train --help`; `train::cli` has the
//! commands).

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    match train::cli::run(train::cli::Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
