//! Loading policy files for the simulator.

use std::path::{Path, PathBuf};

use controller::policy::{Policy, PolicyFile};

use crate::error::SimError;

/// The output bias of [`PolicyData::with_outputs_pinned`]: far beyond the action clip, so no
/// observation brings an output back inside it.
pub const PINNED_OUTPUT: f32 = 1.0e3;

/// `fixtures/policy/<name>` in this repository.
pub fn fixture_policy(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/policy")
        .join(name)
}

/// The shipped student if it exists, else the untrained student (with `true`: untrained).
pub fn default_policy_path() -> (PathBuf, bool) {
    let trained = fixture_policy("student.postcard");
    if trained.exists() {
        (trained, false)
    } else {
        (fixture_policy("untrained_student.postcard"), true)
    }
}

/// A checked policy file and its parameters in RAM.
#[derive(Clone, Debug)]
pub struct PolicyData {
    bytes: Vec<u8>,
    params: Vec<f32>,
}

impl PolicyData {
    /// Reads and checks the file at `path`.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let bytes = std::fs::read(path).map_err(SimError::PolicyIo)?;
        Self::from_bytes(bytes)
    }

    /// Checks `bytes`.
    pub fn from_bytes(bytes: Vec<u8>) -> Result<Self, SimError> {
        let file = PolicyFile::parse(&bytes)?;
        let mut params = vec![0.0; file.param_count()];
        file.read_params(&mut params)?;
        Ok(Self { bytes, params })
    }

    /// This policy with its output layer's biases replaced by `signs[i] * PINNED_OUTPUT` (the
    /// layer's weights kept): every action sits at the clip whatever the observation, as after a
    /// corrupted output layer. `signs` has one entry per action; a sign of 0 keeps that bias.
    pub fn with_outputs_pinned(&self, signs: &[f32]) -> Result<Self, SimError> {
        let file = PolicyFile::parse(&self.bytes)?;
        let header = *file.header();
        let n_out = usize::from(header.shape.output);
        if signs.len() != n_out {
            return Err(SimError::Config(format!(
                "{} signs for {n_out} policy outputs",
                signs.len()
            )));
        }
        let mut params = self.params.clone();
        let biases = params.len() - n_out;
        for (b, &sign) in params[biases..].iter_mut().zip(signs) {
            if sign != 0.0 {
                *b = sign.signum() * PINNED_OUTPUT;
            }
        }
        let mut out = vec![0u8; self.bytes.len()];
        let n = controller::policy::encode_policy(&header, &params, &mut out)?;
        out.truncate(n);
        Self::from_bytes(out)
    }

    /// The policy, borrowing the parameters.
    pub fn policy(&self) -> Policy<'_> {
        let file = PolicyFile::parse(&self.bytes).expect("checked at load");
        Policy::new(&file, &self.params).expect("parameters read from this file")
    }
}
