//! The fail-safe policy: which action each condition asks for, and whether it may hold first.
//!
//! Kept apart from the mechanism ([`super::Failsafe`]) so the table can be read, reviewed and tested
//! on its own (PX4's `failsafe/framework.h` versus `failsafe.cpp`).

use super::{Action, Condition};

/// What one condition asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rule {
    /// The action once any hold delay has passed.
    pub action: Action,
    /// `true` when the condition may be transient (a lost or corrupt frame, one bad inference): the
    /// engine answers with [`Action::Hold`] until the hold delay runs out. `false` for conditions
    /// that must act at once (`cannot_be_deferred` in PX4).
    pub deferrable: bool,
}

const fn rule(action: Action, deferrable: bool) -> Rule {
    Rule { action, deferrable }
}

/// The rule of `condition`. Exhaustive: a new condition does not compile without its rule.
pub const fn rule_for(condition: Condition) -> Rule {
    match condition {
        // Leaning on a slope or a kerb: tell the operator, keep the policy in control.
        Condition::TiltHigh => rule(Action::Warn, false),
        // About to tip over: stop now.
        Condition::TiltExcessive => rule(Action::SafeStop, false),
        // On its side: stiff joints would fight the ground and the passenger.
        Condition::Fallen => rule(Action::Damp, false),
        // A push or a bump: the policy is trained for it (REFERENCE 6 disturbances).
        Condition::AngularRateHigh => rule(Action::Warn, false),
        // Spinning or tumbling: stop now.
        Condition::AngularRateExcessive => rule(Action::SafeStop, false),
        // Not statically supported where it should be: nothing better than the policy can be done.
        Condition::StanceMargin => rule(Action::Warn, false),
        // Sensor and command faults may be one lost or corrupt frame: hold, stop after the delay.
        Condition::FrameMissing => rule(Action::SafeStop, true),
        Condition::FrameRejected => rule(Action::SafeStop, true),
        Condition::CommandRejected => rule(Action::SafeStop, true),
        // A joint not following for half a second is broken or blocked (its check already waited).
        Condition::TrackingError => rule(Action::SafeStop, false),
        // One bad inference may be numerical; a run of them is a broken policy. The same for an
        // output pinned at the clip: in closed loop, a policy left to drive so for 0.5 s tipped
        // the robot over in 5 of 6 trials (`sim -- faults`), before any warning was due.
        Condition::PolicyNonFinite => rule(Action::SafeStop, true),
        Condition::PolicySaturated => rule(Action::SafeStop, true),
        // Nothing to run.
        Condition::InvalidPolicy => rule(Action::SafeStop, false),
        // The mode manager gave up a transformation mid-way.
        Condition::TransformAborted => rule(Action::SafeStop, false),
        // The robot drives on under its policy in the mode it is in; the operator is told.
        Condition::TransformTimedOut => rule(Action::Warn, false),
        // A jammed or seized joint, or a locked wheel: the gait it is asked for cannot be walked or
        // rolled. Its check already watched a whole window.
        Condition::JointStuck => rule(Action::SafeStop, false),
        // A leg without its motor, or with an encoder the controller cannot trust: the gait cannot
        // go on. Walking, the policy balances at zero velocity; mid-transformation, the stop kneels.
        Condition::DriveFault => rule(Action::SafeStop, false),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_transient_faults_may_hold_first() {
        for c in Condition::ALL {
            let r = rule_for(c);
            if r.deferrable {
                assert!(
                    r.action > Action::Hold,
                    "{c:?}: deferring to a milder action"
                );
            }
        }
        assert_eq!(rule_for(Condition::Fallen).action, Action::Damp);
    }
}
