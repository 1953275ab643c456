//! `train quantize`: an f32 policy file as an int8 one, calibrated and measured in closed loop.

use std::path::PathBuf;

use controller::policy::Policy;
use controller::policy::int8::Int8PolicyFile;
use sim_core::robot::RobotModel;

use crate::TrainError;
use crate::eval::closed_loop_observations;
use crate::policy_files::{load_policy_file, policy_of};
use crate::quantize::{QuantiseOptions, accuracy, quantise_file};

/// `train quantize`'s options.
#[derive(clap::Args, Debug)]
pub struct QuantizeArgs {
    /// The f32 policy file (default: the shipped student).
    #[arg(long, default_value = "fixtures/policy/student.postcard")]
    pub policy: PathBuf,
    /// Output int8 policy file; its accuracy report goes beside it (`<out>.accuracy.json`).
    #[arg(long)]
    pub out: PathBuf,
    /// Environments per mode whose observations calibrate (a student's two modes each; the f32
    /// policy driving, as `train eval` sets them up).
    #[arg(long, default_value_t = 50)]
    pub calibration_envs: usize,
    /// Ticks each calibration environment runs.
    #[arg(long, default_value_t = 100)]
    pub calibration_ticks: usize,
    /// Seed of the calibration environments.
    #[arg(long, default_value_t = 36)]
    pub calibration_seed: u64,
    /// Environments per mode whose observations measure the accuracy (other seeds than the
    /// calibration's).
    #[arg(long, default_value_t = 50)]
    pub eval_envs: usize,
    /// Ticks each measuring environment runs.
    #[arg(long, default_value_t = 100)]
    pub eval_ticks: usize,
    /// Seed of the measuring environments.
    #[arg(long, default_value_t = 1036)]
    pub eval_seed: u64,
    /// Round each weight to the nearest step instead of GPTQ's compensated rounding.
    #[arg(long)]
    pub round_to_nearest: bool,
    /// GPTQ's damping, as a fraction of the Hessian's mean diagonal.
    #[arg(long, default_value_t = 0.01)]
    pub damping: f64,
}

/// `train quantize`: writes the int8 file and its accuracy report, and prints both.
pub fn cmd_quantize(model: RobotModel, a: QuantizeArgs) -> Result<(), TrainError> {
    let (bytes, params) = load_policy_file(&a.policy)?;
    if params.is_empty() {
        return Err(TrainError::Mismatch(format!(
            "{} is already an int8 policy file",
            a.policy.display()
        )));
    }
    let file =
        controller::policy::PolicyFile::parse(&bytes).map_err(TrainError::policy(&a.policy))?;
    let reference = policy_of(&a.policy, &file, &params)?;
    let calibration = closed_loop_observations(
        &model,
        &reference,
        a.calibration_envs,
        a.calibration_ticks,
        a.calibration_seed,
    );
    let options = QuantiseOptions {
        gptq: !a.round_to_nearest,
        damping: a.damping,
    };
    let int8_bytes = quantise_file(&bytes, &params, &calibration, options)
        .map_err(TrainError::policy(&a.policy))?;
    std::fs::write(&a.out, &int8_bytes).map_err(TrainError::io(&a.out))?;
    let int8_file = Int8PolicyFile::parse(&int8_bytes).map_err(TrainError::policy(&a.out))?;
    let int8 = Policy::from_int8(&int8_file).map_err(TrainError::policy(&a.out))?;
    let observations =
        closed_loop_observations(&model, &reference, a.eval_envs, a.eval_ticks, a.eval_seed);
    let report = accuracy(&reference, &int8, &observations);
    let report_path = a.out.with_extension("accuracy.json");
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| TrainError::malformed(&report_path, e))?;
    std::fs::write(&report_path, json).map_err(TrainError::io(&report_path))?;
    println!(
        "int8 {} ({} bytes, {:.1} % of {} bytes), from {}, calibrated on {} observations ({})",
        a.out.display(),
        int8_bytes.len(),
        100.0 * int8_bytes.len() as f64 / bytes.len() as f64,
        bytes.len(),
        a.policy.display(),
        calibration.len(),
        if options.gptq {
            "GPTQ"
        } else {
            "rounded to nearest"
        }
    );
    println!(
        "accuracy on {} other closed-loop observations: largest error {:.3} % of an action's f32 range, rms {:.3} %, an observation's largest: median {:.3} %, 99 % {:.3} % ({})",
        report.observations,
        100.0 * report.max_relative_error,
        100.0 * report.rms_relative_error,
        100.0 * report.median_observation_error,
        100.0 * report.p99_observation_error,
        report_path.display()
    );
    Ok(())
}
