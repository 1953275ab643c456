//! Fault injection in closed loop (`cargo run --release -p sim -- faults --trials 100`): every fault
//! kind at a random tick while walking, rolling and transforming, with the passenger randomised;
//! per kind and activity the detection latency, the fail-safe's action against the one its table
//! gives, the time to standstill and the falls (`docs/design.md`, "Fault injection").
//!
//! A trial runs on flat ground with the reference's passenger randomisation and no sensor noise:
//! 1 s at rest, then the activity (walking at 0.5 m/s, rolling at 1 m/s, or a transformation to the
//! other mode), the fault at a random tick of it, and 4 s after the fault.

mod campaign;
mod report;
mod trial;

pub use campaign::{FaultCampaign, run_campaign};
pub use report::{CellSummary, NO_FALL_TARGET, PUSH_IMPULSE_BINS_N_S};
pub use trial::{
    Activity, Expectation, FaultKind, OBSERVE_TICKS, ROLLING_SPEED_M_S, STANDSTILL_SPEED_M_S,
    TrialOutcome, WALKING_SPEED_M_S, run_trial, run_trial_observed,
};
