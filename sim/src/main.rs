//! `cargo run --release -p sim`: run a scenario with the controller in the loop and write a run
//! folder; the subcommands (`bench`, `sway`, `golden`, `table5`, `faults`) are the lab's other jobs
//! (`sim --help`).

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    match cli::run(cli::Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
