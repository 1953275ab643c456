//! A run as a Rerun recording (`--record run.rrd`, feature `record`): the robot's links posed every
//! tick, the terrain, the passenger, the feet and their contact forces, the walking expert's
//! planned footholds where it drives, the height scan, and the controller's signals as time series,
//! on one timeline of simulated time (`sim_time`). `docs/design.md`, "Recordings", lists the
//! entities.
//!
//! The recorder buffers the run and writes it as columns when it ends (`RecordingStream::
//! send_columns`): a course run of 8,968 ticks is 128 chunks, written once, instead of about 120 log
//! calls a tick.

#[cfg(not(feature = "record"))]
mod absent;
#[cfg(feature = "record")]
mod recorder;
#[cfg(feature = "record")]
mod series;

#[cfg(not(feature = "record"))]
pub use absent::Recorder;
#[cfg(feature = "record")]
pub use recorder::{Recorder, SCAN_EVERY_TICKS, TIMELINE};

/// Whether this build records (`--record`): the `record` feature.
pub const AVAILABLE: bool = cfg!(feature = "record");

/// The error of a recording asked of a lab built without its recorder.
pub fn unavailable() -> sim_core::SimError {
    sim_core::SimError::Config(
        "recordings need the lab built with its recorder: cargo run --profile record -p sim --features record -- ..."
            .into(),
    )
}
