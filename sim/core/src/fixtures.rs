//! Where the repository's fixtures are (the robot's URDF, the shipped policies, the golden traces),
//! found at run time rather than baked into the binaries at build time, so that no build machine's
//! path ends up in a binary or in a report.
//!
//! In order: the folder given by [`set_dir`] (a `--fixtures` option), the `TQW_FIXTURES`
//! environment variable, and the first `fixtures/` holding the robot's URDF in the working folder or
//! one of its parents (a clone's root, or a crate folder under it, as `cargo test` runs).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The environment variable naming the fixtures folder.
pub const FIXTURES_ENV: &str = "TQW_FIXTURES";
/// The file that marks a fixtures folder.
const MARKER: &str = "quadruped_wheelchair.urdf";

static CHOSEN: OnceLock<PathBuf> = OnceLock::new();

/// Sets the fixtures folder for the rest of the process (a command line's `--fixtures`); the first
/// call wins. Fails, naming the folder, when it does not hold the robot's URDF.
pub fn set_dir(dir: &Path) -> Result<(), crate::SimError> {
    if !dir.join(MARKER).is_file() {
        return Err(crate::SimError::Config(format!(
            "--fixtures {}: no {MARKER} in it",
            dir.display()
        )));
    }
    let _ = CHOSEN.set(dir.to_path_buf());
    Ok(())
}

/// The fixtures folder. When none is found it answers `fixtures` (relative), so that the first
/// read fails naming `fixtures/...` and the error says where it looked.
pub fn dir() -> PathBuf {
    if let Some(dir) = CHOSEN.get() {
        return dir.clone();
    }
    if let Some(dir) = std::env::var_os(FIXTURES_ENV) {
        return PathBuf::from(dir);
    }
    let here = std::env::current_dir().unwrap_or_default();
    here.ancestors()
        .map(|a| a.join("fixtures"))
        .find(|f| f.join(MARKER).is_file())
        .unwrap_or_else(|| PathBuf::from("fixtures"))
}

/// The fixtures folder, or an error saying where it was looked for and how to name it.
pub fn check() -> Result<PathBuf, crate::SimError> {
    let dir = dir();
    if dir.join(MARKER).is_file() {
        Ok(dir)
    } else {
        Err(crate::SimError::Config(format!(
            "no fixtures folder (one holding {MARKER}) in the working folder or its parents; \
             run from a clone of the repository, pass --fixtures <dir> or set {FIXTURES_ENV}"
        )))
    }
}

/// `dir()/<relative>`.
pub fn path(relative: &str) -> PathBuf {
    dir().join(relative)
}

/// The repository the fixtures belong to (the fixtures folder's parent), as reports show paths
/// relative to it.
pub fn repository_root() -> PathBuf {
    let dir = dir();
    match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}
