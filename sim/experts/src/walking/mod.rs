//! The privileged, model-based walking expert (ARCHITECTURE 7, "Experts, then learners"): it
//! reads the true state of the world and writes exactly the walking teacher's action
//! (`0.1 a + walking offsets` on hips, thighs and calves), so that a network can be cloned from it.
//!
//! Built so far: the leg kinematics it plans with ([`kinematics`]), the distribution of a body
//! wrench over the stance feet ([`forces`]), the standing balance that holds the walking stance
//! with the legs' load folded into the position targets ([`StandingBalance`]), and a trot with
//! Raibert footholds on the terrain's height ([`WalkingExpert`]), moved off step and box edges
//! ([`foothold`]). A walk for stairs (one foot at a time, [`GaitParams::stair_walk`]) is built but off:
//! it does not yet climb (`docs/design.md`, "Staircase").

pub mod foothold;
pub mod forces;
mod gait;
pub mod kinematics;
mod standing;

pub use gait::{GaitParams, WalkingExpert, WalkingExperts, WalkingTick};
pub use standing::{BalanceGains, BalanceTick, StandingBalance};
