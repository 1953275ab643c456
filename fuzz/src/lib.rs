//! The fuzz targets of tqw as plain functions over bytes, so that three drivers share them:
//! libFuzzer (`fuzz/libfuzzer`, built by `scripts/fuzz.sh`), the corpus replay test
//! (`fuzz/tests/corpus.rs`, in every `cargo test`), and any other engine a user prefers.
//!
//! Each target panics on a broken property, which is what a fuzzer reports as a crash:
//! - [`targets::policy_file`]: `PolicyFile::parse` on any bytes; an accepted file gives a policy
//!   that runs and a finite output.
//! - [`targets::wire`]: the `SensorFrame` / `Command` wire decoders and the frame and command
//!   validation; whatever decodes re-encodes to the same bytes.
//! - [`targets::hil_link`]: the HIL link (COBS deframing, CRC, message decoding, the sequence check
//!   and the link clock) on any byte stream; every accepted message round-trips.
//! - [`targets::controller_step`]: the shipped student's `Controller::step` over an arbitrary
//!   sequence of frames, commands, gaps, clock jumps and resets ([`step_input`]); every output
//!   finite and within the joint and velocity limits, and the status word consistent with the
//!   fail-safe's table ([`status_check`]).

pub mod status_check;
pub mod step_input;
pub mod student;
pub mod targets;
