//! Ride comfort (`docs/design.md`, "Ride comfort"): the protocol's conditions, a ride through
//! each with a seat accelerometer at the physics rate, ISO 2631-1's figures of what the seat
//! measured, and the report (`sim comfort`).

pub mod course;
pub mod figures;
pub mod iso2631;
pub mod protocol;
pub mod report;
pub mod ride;
pub mod targets;

pub use figures::RideFigures;
pub use protocol::{Condition, Ground, Manoeuvre, PROTOCOL};
pub use ride::{Ride, RideEnd, RideOptions, ride};
