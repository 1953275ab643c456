//! The bench's error: what failed, with the file, the link's answer or the check that did not hold.

use std::path::PathBuf;

use hil_proto::LinkError;

use crate::qemu::QemuError;

/// Everything that stops the bench.
#[derive(Debug, thiserror::Error)]
pub enum HilError {
    /// A file could not be read.
    #[error("reading {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's answer.
        source: std::io::Error,
    },
    /// The policy file or the robot model was rejected.
    #[error(transparent)]
    Sim(#[from] sim_core::SimError),
    /// The policy file was rejected by the controller.
    #[error("policy file rejected: {0}")]
    Policy(#[from] controller::policy::PolicyError),
    /// QEMU or its serial link failed.
    #[error("QEMU: {0}")]
    Qemu(#[from] QemuError),
    /// A message did not fit a frame.
    #[error("encoding a frame: {0:?}")]
    Encode(LinkError),
    /// The firmware answered out of turn (what was expected, what came).
    #[error("{0}")]
    Protocol(String),
    /// A check of the bench did not hold (a policy mismatch, an unsafe fault output, counts that
    /// differ).
    #[error("{0}")]
    Check(String),
}

impl HilError {
    /// A failed read of `path`.
    pub fn read(path: &std::path::Path, source: std::io::Error) -> Self {
        HilError::Read {
            path: path.to_path_buf(),
            source,
        }
    }
}
