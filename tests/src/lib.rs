//! Shared helpers for the cross-crate tests in `tests/tests/`: fixture loading, untrained policies,
//! and proptest strategies for frames and commands.

#[path = "../../controller/support/untrained.rs"]
pub mod untrained;

pub mod strategies;

use std::path::PathBuf;

use controller::policy::{PolicyError, PolicyFile};

/// Path of a file under the repository's `fixtures/` folder.
pub fn fixture_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures")
        .join(rel)
}

/// A policy file's bytes and its parameters, decoded into RAM.
pub struct LoadedPolicy {
    /// The file's bytes.
    pub bytes: Vec<u8>,
    /// Its parameters as f32.
    pub params: Vec<f32>,
}

impl LoadedPolicy {
    /// Parses `bytes` and copies its parameters out.
    pub fn from_bytes(bytes: Vec<u8>) -> Result<Self, PolicyError> {
        let file = PolicyFile::parse(&bytes)?;
        let mut params = vec![0.0; file.param_count()];
        file.read_params(&mut params)?;
        Ok(Self { bytes, params })
    }

    /// Reads and parses a fixture policy, e.g. `"policy/untrained_student.postcard"`.
    pub fn fixture(rel: &str) -> Self {
        let bytes = std::fs::read(fixture_path(rel)).expect("fixture readable");
        Self::from_bytes(bytes).expect("fixture policy valid")
    }

    /// A ready controller over this policy.
    pub fn controller(&self) -> controller::Controller<'_> {
        let file = PolicyFile::parse(&self.bytes).expect("valid");
        controller::Controller::new(
            controller::policy::Policy::new(&file, &self.params).expect("params match"),
        )
    }
}
