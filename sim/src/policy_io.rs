//! Loading policy files for the simulator.

use std::path::{Path, PathBuf};

use controller::policy::{Policy, PolicyFile};

use crate::error::SimError;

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

    /// The policy, borrowing the parameters.
    pub fn policy(&self) -> Policy<'_> {
        let file = PolicyFile::parse(&self.bytes).expect("checked at load");
        Policy::new(&file, &self.params).expect("parameters read from this file")
    }
}
