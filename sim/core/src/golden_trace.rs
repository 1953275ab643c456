//! The stored form of a golden trace (`fixtures/golden/*.postcard`; `docs/design.md`, "Golden
//! traces"): per control tick, the time, the sensor frame the controller was given, the operator's
//! command, the controller's output and a CRC-32 of that output's wire form. The lab (`sim golden`)
//! records and replays them; the HIL host and the Python package read them.

use std::path::Path;

use controller::frame::{ActuatorFrame, Command, SensorFrame};
use controller::layout::LocomotionMode;

use crate::error::SimError;

/// Version of the stored form; a trace of another version is rejected, not misread.
pub const GOLDEN_FORMAT_VERSION: u32 = 1;

/// One control tick of a trace.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GoldenTick {
    /// The controller's clock, µs.
    pub now_us: u64,
    /// The frame it was given (`None`: none arrived).
    pub frame: Option<SensorFrame>,
    /// The operator's command.
    pub command: Command,
    /// Its output.
    pub output: ActuatorFrame,
    /// CRC-32 (ISO-HDLC) of the output's postcard form.
    pub output_crc: u32,
}

/// A stored trace.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GoldenTrace {
    /// [`GOLDEN_FORMAT_VERSION`].
    pub format: u32,
    /// The story's name (the file's stem).
    pub name: String,
    /// What happens in it.
    pub description: String,
    /// The mode the controller starts in.
    pub initial_mode: LocomotionMode,
    /// CRC-32 of the policy file it was recorded with.
    pub policy_crc: u32,
    /// The ticks.
    pub ticks: Vec<GoldenTick>,
}

/// CRC-32 (ISO-HDLC) of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC).checksum(bytes)
}

/// Reads a trace, rejecting another format version.
pub fn load(path: &Path) -> Result<GoldenTrace, SimError> {
    let bad = |reason: String| SimError::GoldenTrace {
        path: path.to_path_buf(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| SimError::read(path, e))?;
    let trace: GoldenTrace = postcard::from_bytes(&bytes).map_err(|e| bad(e.to_string()))?;
    if trace.format != GOLDEN_FORMAT_VERSION {
        return Err(bad(format!(
            "format {} (this build reads {GOLDEN_FORMAT_VERSION}); bless the traces anew",
            trace.format
        )));
    }
    Ok(trace)
}

/// Writes `trace` to `path`.
pub fn save(path: &Path, trace: &GoldenTrace) -> Result<(), SimError> {
    let bytes = postcard::to_allocvec(trace).map_err(|e| SimError::GoldenTrace {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    std::fs::write(path, bytes).map_err(|e| SimError::write(path, e))
}
