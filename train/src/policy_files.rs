//! Reading policy files for the commands and runners: checked as the controller checks them.

use std::path::Path;

use controller::layout::ActionKind;
use controller::policy::int8::Int8PolicyFile;
use controller::policy::{Policy, PolicyFile};

use crate::TrainError;

/// The parameters of the policy file `bytes` (read from `path`), checked as the controller checks
/// them.
pub fn read_params(path: &Path, bytes: &[u8]) -> Result<Vec<f32>, TrainError> {
    let file = PolicyFile::parse(bytes).map_err(TrainError::policy(path))?;
    let mut params = vec![0.0; file.param_count()];
    file.read_params(&mut params)
        .map_err(TrainError::policy(path))?;
    Ok(params)
}

/// The bytes and parameters of the policy file at `path`: an f32 file's parameters, or none for
/// an int8 file (read in place by `sim_core::policy_io::policy_of`).
pub fn load_policy_file(path: &Path) -> Result<(Vec<u8>, Vec<f32>), TrainError> {
    let bytes = std::fs::read(path).map_err(TrainError::io(path))?;
    if Int8PolicyFile::is_int8(&bytes) {
        Int8PolicyFile::parse(&bytes).map_err(TrainError::policy(path))?;
        return Ok((bytes, Vec::new()));
    }
    let params = read_params(path, &bytes)?;
    Ok((bytes, params))
}

/// The policy file at `path` (already loaded as `bytes`), which must be a `kind` policy.
pub fn parse_kind<'a>(
    path: &Path,
    bytes: &'a [u8],
    kind: ActionKind,
) -> Result<PolicyFile<'a>, TrainError> {
    let file = PolicyFile::parse(bytes).map_err(TrainError::policy(path))?;
    if file.header().action_kind != kind {
        return Err(TrainError::Mismatch(format!(
            "{} is a {:?} policy, expected {kind:?}",
            path.display(),
            file.header().action_kind
        )));
    }
    Ok(file)
}

/// The policy of `file` over `params` (read from `path`).
pub fn policy_of<'a>(
    path: &Path,
    file: &'a PolicyFile<'a>,
    params: &'a [f32],
) -> Result<Policy<'a>, TrainError> {
    Policy::new(file, params).map_err(TrainError::policy(path))
}

/// The student network of the policy file at `path`, which must be a student of sizes `dims` (the
/// distillation config's).
pub fn initial_student(path: &Path, dims: &[usize]) -> Result<crate::modules::Mlp, TrainError> {
    network_of(path, ActionKind::Student, dims)
}

/// The network of the policy file at `path`, which must be a `kind` policy of layer sizes `dims`.
pub fn network_of(
    path: &Path,
    kind: ActionKind,
    dims: &[usize],
) -> Result<crate::modules::Mlp, TrainError> {
    let (bytes, params) = load_policy_file(path)?;
    let file = parse_kind(path, &bytes, kind)?;
    let header = file.header();
    if header.shape.dims() != dims {
        return Err(TrainError::Mismatch(format!(
            "{} has layer sizes {:?}, the config's {kind:?} network {dims:?}",
            path.display(),
            header.shape.dims()
        )));
    }
    crate::modules::Mlp::from_params(dims, &params)
        .ok_or_else(|| TrainError::malformed(path, "parameters do not fit its sizes"))
}
