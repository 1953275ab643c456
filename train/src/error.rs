//! The one error type of `train`'s library and command line: what went wrong, with the file it
//! concerns. `main` prints it once.

use std::path::{Path, PathBuf};

use controller::policy::PolicyError;

/// Why a `train` step failed.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A file or folder could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A policy file the controller refuses, or a network it cannot write as one.
    #[error("{}: {source}", path.display())]
    Policy {
        /// The file (or the one being written).
        path: PathBuf,
        /// The controller's reason.
        source: PolicyError,
    },
    /// A file that does not decode: a checkpoint, an environment snapshot, a config or a report.
    #[error("{}: {reason}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A config value or override that no run can use.
    #[error("{0}")]
    Config(String),
    /// Options that contradict each other, or an option's value out of its range.
    #[error("{0}")]
    Usage(String),
    /// A valid file that is not what the step needs: another kind of policy, other network sizes,
    /// a checkpoint of another environment.
    #[error("{0}")]
    Mismatch(String),
}

impl TrainError {
    /// An I/O error on `path`.
    pub fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        move |source| Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A policy error on `path`.
    pub fn policy(path: &Path) -> impl FnOnce(PolicyError) -> Self + '_ {
        move |source| Self::Policy {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A decoding error on `path`.
    pub fn malformed(path: &Path, reason: impl std::fmt::Display) -> Self {
        Self::Malformed {
            path: path.to_path_buf(),
            reason: reason.to_string(),
        }
    }
}
