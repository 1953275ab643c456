//! The simulator's error type: every failure names what failed and, for files, which file.

use std::path::{Path, PathBuf};

/// Everything that can go wrong setting up, running or reporting a simulation.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The URDF file could not be read or parsed.
    #[error("URDF: {0}")]
    Urdf(String),
    /// The URDF is readable but does not describe the robot the controller's layout expects.
    #[error("robot model: {0}")]
    RobotModel(String),
    /// A policy file was rejected by the controller.
    #[error("policy file rejected: {0}")]
    Policy(#[from] controller::policy::PolicyError),
    /// A configuration or command-line value is invalid (name and reason).
    #[error("configuration: {0}")]
    Config(String),
    /// A file or folder could not be read.
    #[error("reading {}: {source}", path.display())]
    Read {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's answer.
        source: std::io::Error,
    },
    /// A file or folder could not be written or created.
    #[error("writing {}: {source}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's answer.
        source: std::io::Error,
    },
    /// An output could not be encoded or drawn (JSON, a plot, an image).
    #[error("encoding {what}: {reason}")]
    Encode {
        /// What was being encoded.
        what: String,
        /// Why it failed.
        reason: String,
    },
    /// An environment snapshot could not be written, or does not fit the environments it is
    /// restored into.
    #[error("environment snapshot: {0}")]
    Snapshot(String),
    /// A golden trace could not be decoded or is of another format version.
    #[error("golden trace {}: {reason}", path.display())]
    GoldenTrace {
        /// The trace file.
        path: PathBuf,
        /// Why it was rejected.
        reason: String,
    },
    /// A replay of the golden traces differs from the stored ones (what differs, trace by trace).
    #[error("golden traces differ:\n{0}")]
    GoldenMismatch(String),
}

impl SimError {
    /// A failed read of `path`.
    pub fn read(path: &Path, source: std::io::Error) -> Self {
        SimError::Read {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A failed write (or folder creation) of `path`.
    pub fn write(path: &Path, source: std::io::Error) -> Self {
        SimError::Write {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A failed encoding of `what`.
    pub fn encode(what: impl Into<String>, reason: impl std::fmt::Display) -> Self {
        SimError::Encode {
            what: what.into(),
            reason: reason.to_string(),
        }
    }
}

/// Writes `contents` to `path`, naming the file on failure.
pub fn write_file(path: &Path, contents: impl AsRef<[u8]>) -> Result<(), SimError> {
    std::fs::write(path, contents).map_err(|e| SimError::write(path, e))
}

/// Creates `dir` and its parents, naming the folder on failure.
pub fn create_dir(dir: &Path) -> Result<(), SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::write(dir, e))
}
