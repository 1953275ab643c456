//! The controller's status word, sent with every actuator frame, and the fault of a tick whose
//! input or output was unusable. Its own module, above `frame`, `failsafe` and `mode`, whose types it
//! gathers, so that none of those imports another through it.

use crate::failsafe::{Action, Condition};
use crate::frame::{CommandError, FrameError};
use crate::layout::LocomotionMode;
use crate::mode::ModeState;

/// What went wrong in a tick whose output is a hold instead of the policy's action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum StepFault {
    /// The sensor frame was rejected.
    Frame(FrameError),
    /// The command was rejected.
    Command(CommandError),
    /// The policy produced a non-finite output.
    PolicyOutput,
}

/// The controller's status word, sent with every actuator frame.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Status {
    /// Mode of the policy's one-hot this tick (the origin's during a transformation).
    pub mode: LocomotionMode,
    /// What drives the joints: the policy walking or rolling, a transformation, or a safe stop.
    pub state: ModeState,
    /// The fail-safe's action this tick.
    pub action: Action,
    /// The condition behind `action` (`None` when nothing is wrong).
    pub reason: Option<Condition>,
    /// Stance margin of the supporting contacts, m (positive: statically supported); the last known
    /// value when this tick's frame was not usable.
    pub stance_margin_m: f32,
    /// `Some` when this tick's input was rejected or the policy's output unusable.
    pub fault: Option<StepFault>,
}

impl Status {
    /// The status of a tick in which the policy acted in `mode` and nothing was wrong.
    pub const fn running(mode: LocomotionMode) -> Self {
        Self {
            mode,
            state: ModeState::of(mode),
            action: Action::None,
            reason: None,
            stance_margin_m: 0.0,
            fault: None,
        }
    }
}
