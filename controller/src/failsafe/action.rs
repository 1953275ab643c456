//! The fail-safe's actions, ordered by severity.

/// What the fail-safe makes the controller do, ordered by severity: the worst active one wins.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    serde::Serialize,
    serde::Deserialize,
)]
#[repr(u8)]
pub enum Action {
    /// Nothing is wrong.
    #[default]
    None = 0,
    /// Something is unusual; the policy keeps control and the status word says why.
    Warn = 1,
    /// The policy is paused: previous position targets kept, wheels ramped to zero.
    Hold = 2,
    /// Bring the robot to rest and keep it standing (walking) or kneeling (wheeled) with braked
    /// wheels. Latches until an explicit reset while the conditions are clear.
    SafeStop = 3,
    /// Make the leg joints compliant (no stiffness, damping only) and brake the wheels: for a robot
    /// that has fallen, where holding a posture would fight the ground. Latches like `SafeStop`.
    Damp = 4,
}

impl Action {
    /// `true` for the actions that latch until a reset.
    pub const fn latches(self) -> bool {
        matches!(self, Action::SafeStop | Action::Damp)
    }
}
