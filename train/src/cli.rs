//! `train`'s command line: one `cmd_*` per subcommand, each returning `Result<(), TrainError>`;
//! `main` prints the error once.

mod bench;
mod distill;
mod eval;
mod export;
mod export_onnx;
mod import;

mod ppo;
mod quantize;
mod table4;
mod warm_start;

use clap::{Parser, Subcommand, ValueEnum};
use controller::layout::{ActionKind, LocomotionMode};
use sim_core::robot::{RobotModel, default_urdf_path};

use crate::TrainError;

pub use bench::BenchArgs;
pub use distill::DistillArgs;
pub use eval::EvalArgs;
pub use export::{ExportArgs, ProvenanceArgs};
pub use export_onnx::ExportOnnxArgs;
pub use import::ImportArgs;
pub use ppo::PpoArgs;
pub use quantize::QuantizeArgs;
pub use table4::Table4Args;
pub use warm_start::WarmStartArgs;

/// The command line.
#[derive(Parser, Debug)]
#[command(
    name = "train",
    about = "PPO teachers and mode-conditioned distillation for the tqw controller"
)]
pub struct Cli {
    /// The repository's fixtures folder (URDF, policies; default: the `fixtures/` of the working
    /// folder or of its nearest parent that has one, or `$TQW_FIXTURES`).
    #[arg(long, global = true)]
    pub fixtures: Option<std::path::PathBuf>,
    /// The subcommand.
    #[command(subcommand)]
    pub command: Cmd,
}

/// The config options every training subcommand takes.
#[derive(clap::Args, Debug)]
pub struct ConfigArgs {
    /// TOML config file (sections `[ppo]`, `[distill]`, `[rewards]`; every key optional, see
    /// train/configs/).
    #[arg(long)]
    pub config: Option<std::path::PathBuf>,
    /// Override one config value, `section.key=value` (TOML value); repeatable.
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
}

impl ConfigArgs {
    /// The config file (or the defaults) with the overrides applied.
    pub fn load(&self) -> Result<crate::config::TrainConfig, TrainError> {
        crate::config::TrainConfig::load(self.config.as_deref(), &self.set)
    }

    /// Whether any setting was given (a resumed run keeps its checkpoint's otherwise).
    pub fn given(&self) -> bool {
        self.config.is_some() || !self.set.is_empty()
    }
}

/// A locomotion mode on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Mode {
    /// Walking.
    Walking,
    /// Wheeled.
    Wheeled,
}

impl Mode {
    /// The controller's mode.
    pub fn locomotion(self) -> LocomotionMode {
        match self {
            Mode::Walking => LocomotionMode::Walking,
            Mode::Wheeled => LocomotionMode::Wheeled,
        }
    }

    /// The teacher of this mode.
    pub fn teacher(self) -> ActionKind {
        match self {
            Mode::Walking => ActionKind::Walking,
            Mode::Wheeled => ActionKind::Wheeled,
        }
    }
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Cmd {
    /// Distil a walking and a wheeled teacher into the mode-conditioned student.
    Distill(DistillArgs),
    /// Start a teacher by cloning a model-based expert (`--mode wheeled`: the analytic
    /// four-wheel-steering driver of REFERENCE 3.2 with a slope posture; `--mode walking`: the
    /// walking expert), then write it as a PPO run at iteration 0 for `ppo --mode <mode> --resume`.
    WarmStart(WarmStartArgs),
    /// The paper's Table 4: the shipped walking and wheeled teachers and the student in each mode,
    /// evaluated on the same seeds; reward sums, tracking and falls beside the paper's figures.
    /// Writes table4.md, table4.json and report.md (default folder runs/table4).
    Table4(Table4Args),
    /// Evaluate a policy file over seeded episodes (controller inference, noise and disturbances on).
    Eval(EvalArgs),
    /// Print rollout samples/s, the PPO update time for the reference batch, and the student's
    /// forward+backward samples/s.
    Bench(BenchArgs),
    /// Export the teacher of a PPO checkpoint as a policy file (no training).
    Export(ExportArgs),
    /// Export a policy file as an ONNX model (Gemm + Elu, the normaliser as Sub and Div nodes), with
    /// the controller's contract (joint names, observation terms, default pose, offsets, scales,
    /// mode one-hot) as metadata properties.
    ExportOnnx(ExportOnnxArgs),
    /// Import an rsl_rl / Isaac Lab checkpoint (PyTorch's zip format) or an exported TorchScript or ONNX
    /// policy, read without Python, as a policy file, mapped onto the controller's contract by a layout
    /// file; writes a parity report against the source's own forward pass beside it.
    Import(ImportArgs),
    /// Write the provenance JSON of a policy file from its run folder and evaluations.
    Provenance(ProvenanceArgs),
    /// Train a teacher with PPO.
    Ppo(PpoArgs),
    /// Quantise an f32 policy file to int8 (int8 weights with a scale per output row, int16
    /// activations, int32 sums), and measure its actions against the f32 policy's on the
    /// observations the f32 policy meets in closed loop (both modes for a student); writes
    /// `<out>.accuracy.json` beside the file.
    Quantize(QuantizeArgs),
}

/// Runs the subcommand of `cli`.
pub fn run(cli: Cli) -> Result<(), TrainError> {
    if let Some(dir) = &cli.fixtures {
        sim_core::fixtures::set_dir(dir).map_err(|e| TrainError::malformed(dir, e))?;
    }
    sim_core::fixtures::check()
        .map_err(|e| TrainError::malformed(std::path::Path::new("fixtures"), e))?;
    let urdf = default_urdf_path();
    let model = RobotModel::from_urdf_file(&urdf).map_err(|e| TrainError::malformed(&urdf, e))?;
    match cli.command {
        Cmd::Distill(a) => distill::cmd_distill(model, a),
        Cmd::WarmStart(a) => warm_start::cmd_warm_start(model, a),
        Cmd::Table4(a) => table4::cmd_table4(&model, a),
        Cmd::Eval(a) => eval::cmd_eval(model, a),
        Cmd::Bench(a) => bench::cmd_bench(model, a),
        Cmd::Export(a) => export::cmd_export(a),
        Cmd::ExportOnnx(a) => export_onnx::cmd_export_onnx(a),
        Cmd::Import(a) => import::cmd_import(model, a),
        Cmd::Provenance(a) => export::cmd_provenance(a),
        Cmd::Ppo(a) => ppo::cmd_ppo(model, a),
        Cmd::Quantize(a) => quantize::cmd_quantize(model, a),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_consistent_and_import_takes_one_source() {
        Cli::command().debug_assert();
        let parse = |args: &[&str]| Cli::try_parse_from(args);
        let base = [
            "train",
            "import",
            "--layout",
            "l.toml",
            "--out",
            "p.postcard",
        ];
        let none = parse(&base).expect_err("no source");
        for flag in ["--rsl-rl", "--torchscript", "--onnx"] {
            assert!(none.to_string().contains(flag), "{none}");
        }
        let with = |extra: &[&'static str]| [&base[..], extra].concat();
        assert!(parse(&with(&["--rsl-rl", "a.pt"])).is_ok());
        assert!(parse(&with(&["--torchscript", "a.pt"])).is_ok());
        assert!(parse(&with(&["--onnx", "a.onnx"])).is_ok());
        assert!(parse(&with(&["--rsl-rl", "a.pt", "--onnx", "a.onnx"])).is_err());
        assert!(parse(&with(&["--torchscript", "a.pt", "--rsl-rl", "b.pt"])).is_err());
    }
}
