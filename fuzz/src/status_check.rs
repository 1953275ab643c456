//! The status word against the fail-safe's table: what [`check_status`] asserts after every tick.

use controller::Controller;
use controller::failsafe::policy::rule_for;
use controller::failsafe::{Action, Decision};
use controller::status::Status;

/// Asserts that `status`, the output of `controller`'s last tick, is one the fail-safe's table
/// allows: no action without a reason and no reason without an action; a latched stop is the one
/// the engine holds; any other action is its reason's rule (or `Hold` while a deferrable rule waits).
pub fn check_status(controller: &Controller<'_>, status: &Status) {
    match status.reason {
        None => assert_eq!(
            status.action,
            Action::None,
            "an action without a reason: {status:?}"
        ),
        Some(reason) => {
            assert_ne!(
                status.action,
                Action::None,
                "a reason without an action: {status:?}"
            );
            if status.action.latches() {
                assert_eq!(
                    controller.failsafe().latched(),
                    Some(Decision {
                        action: status.action,
                        reason: status.reason
                    }),
                    "a stop reported but not latched"
                );
            } else {
                let rule = rule_for(reason);
                assert!(
                    status.action == rule.action
                        || (rule.deferrable && status.action == Action::Hold),
                    "{reason:?} answered with {:?}, the table says {rule:?}",
                    status.action
                );
                assert!(
                    controller.failsafe().latched().is_none(),
                    "a latched stop not reported: {status:?}"
                );
            }
        }
    }
    assert!(status.stance_margin_m.is_finite());
}
