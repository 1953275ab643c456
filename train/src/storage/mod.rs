//! Rollout storage.

mod rollout;

pub use rollout::{RolloutStorage, compute_gae};
