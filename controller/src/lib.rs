//! The on-robot control step of the transformable quadruped wheelchair.
//!
//! `#![no_std]`, no `alloc`, no panics on any input: one [`Controller::step`] per 20 ms tick turns a
//! [`frame::SensorFrame`] and a [`frame::Command`] into a [`frame::ActuatorFrame`], running a
//! fixed-size MLP loaded from a checked policy file. The same source gives the same bits on the host
//! and on a Cortex-M4F (no `std` maths, fixed accumulation order; see [`policy`]).
//!
//! ```text
//! SensorFrame, Command -> validate -> checks (attitude, stance, tracking) -> mode plan
//!     -> observe -> policy (MLP), when the plan runs it -> fail-safe decision
//!     -> actuate: policy action | transformation trajectory | hold | safe stop | damp
//!     -> ActuatorFrame + status word
//! ```
//!
//! Modules: [`layout`] (the contract shared with `sim` and `train`), [`time`], [`frame`] (the wire
//! types and their validation), [`status`] (the status word), [`gait`] (the trot clock the walking
//! policies observe), [`ramp`] (the command ramp), [`policy`], [`observe`] (pre-processing),
//! [`actuate`] (post-processing), [`Pipeline`] (the two around any policy, with the state kept
//! between ticks), [`stance`] (the support-polygon check), [`mode`] (the mode manager and the
//! transformation), [`failsafe`] (conditions, actions, latches), and [`Controller`] (all of them
//! around the MLP, phase by phase).
#![cfg_attr(not(test), no_std)]
#![deny(unsafe_code)]
#![deny(missing_docs)]
// Panic-freedom (ARCHITECTURE 5, "Panic-freedom"): no unwrap, expect, panic or unchecked
// index outside the tests. Each allowed index says why it is in range; the link-time check
// (`scripts/panic_check.sh`) proves that no panic path survives in the firmware's entry points.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented,
        clippy::indexing_slicing
    )
)]

pub mod actuate;
mod bound;
mod controller;
pub mod failsafe;
pub mod frame;
pub mod gait;
pub mod ground;
pub mod layout;
pub mod mode;
pub mod mode_select;
pub mod observe;
pub mod pipeline;
pub mod policy;
pub mod ramp;
pub mod reverse;
pub mod rolling;
mod safe_stop;
pub mod sag;
pub mod stance;
pub mod status;
pub mod time;

pub use controller::{
    Controller, DAMP_KD_NM_S_RAD, POSTURE_KD_NM_S_RAD, SAFE_STOP_BRAKE_TIME,
    TRANSFORM_WHEEL_KD_NM_S_RAD,
};
pub use pipeline::Pipeline;
pub use safe_stop::{DEAD_KNEE_UPPER1_RAD, KNEEL_POSE_RAD, KNEEL_TIME};
