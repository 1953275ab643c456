//! The fail-safe: separate checks fill a flat set of [`FaultFlags`]; a fixed [`policy`] maps each
//! active condition to an [`Action`]; the engine ([`Failsafe`]) picks the worst, holds before acting on the
//! deferrable ones, and latches stops until an explicit reset. PX4's commander failsafe is the model:
//! mechanism (`engine`) apart from policy (`policy`), time passed in, never read.
//!
//! ```text
//! checks (attitude, rate, stance, frames, tracking, stuck joints, dead drives, policy output) -> FaultFlags
//!   -> policy: Condition -> (Action, deferrable) -> engine: worst wins, hold delay, latch -> Decision
//! ```

mod action;
pub mod checks;
mod condition;
pub mod drive;
mod engine;
pub mod policy;
pub mod stuck;

pub use action::Action;
pub use condition::{Condition, FaultFlags};
pub use engine::{Decision, Failsafe, HOLD_DELAY, HOLD_REFILL_SLOWDOWN};
