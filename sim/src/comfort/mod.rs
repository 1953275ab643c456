//! Ride comfort (`docs/design.md`, "Ride comfort"): ISO 2631-1's weightings and exposure figures.

pub mod iso2631;
