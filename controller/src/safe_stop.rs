//! How a safe stop is carried out, and the pose it holds when no policy can balance the robot
//! (`docs/design.md`, "A stop that holds on a step").
//!
//! - **Walking, healthy policy and inputs**: the policy keeps balancing at zero velocity command for
//!   as long as it stays healthy: its trot clock runs on to a four-foot moment and stands, and it
//!   steps again if pushed. On a staircase no fixed posture holds the robot up as well as the
//!   balance it was trained for; a held flat-ground posture tipped it over (`sim --scenario course`,
//!   50 of 51 falls with the old stop in control).
//! - **Wheeled, healthy policy**: the policy brakes at zero command until the robot is still or
//!   [`crate::SAFE_STOP_BRAKE_TIME`] has passed; then the posture holds on braked wheels, which is a
//!   static stance on the smooth ground the robot rolls on.
//! - **No policy to trust** (its output failed, its frames are missing, a transformation was
//!   aborted): the robot holds where it stands. Each leg whose foot carried load in the last valid
//!   frame keeps its last position target, which is the measured angle plus the deflection its drive
//!   holds the load with; a leg in the air goes to its posture angles, which put the foot down under
//!   its hip. An aborted transformation freezes its last targets as before.

use crate::layout::{JOINTS, LocomotionMode, NUM_JOINTS, NUM_LEGS};
use crate::mode;
use crate::stance::CONTACT_FORCE_THRESHOLD_N;
use crate::time::Instant;

/// How a safe stop is being carried out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum StopPhase {
    /// Not stopping.
    Off,
    /// The policy is in control at zero velocity (it and its inputs are healthy): walking, for as
    /// long as it stays so; wheeled, until the robot is still or the brake time has passed.
    Balancing {
        /// When the stop started.
        since: Instant,
    },
    /// A fixed pose is held, wheels braked ([`hold_pose`], or the frozen targets of an aborted
    /// transformation).
    Holding {
        /// The position targets held (wheel entries are ignored: the wheels are braked).
        targets: [f32; NUM_JOINTS],
    },
}

/// Which feet carry load in a frame: contact force above [`CONTACT_FORCE_THRESHOLD_N`].
pub(crate) fn feet_loaded(foot_contact_force_n: &[f32; NUM_LEGS]) -> [bool; NUM_LEGS] {
    foot_contact_force_n.map(|f| f > CONTACT_FORCE_THRESHOLD_N)
}

/// The pose a stop holds without a policy, in `mode`: wheeled, the posture; walking, per leg, the
/// last position target `last` where `loaded` says its foot carried load, the posture's angles
/// where it did not. Without last targets, the posture.
pub(crate) fn hold_pose(
    mode: LocomotionMode,
    last: Option<&[f32; NUM_JOINTS]>,
    loaded: [bool; NUM_LEGS],
) -> [f32; NUM_JOINTS] {
    let posture = mode::posture(mode);
    let (LocomotionMode::Walking, Some(last)) = (mode, last) else {
        return posture;
    };
    let mut targets = posture;
    for (j, spec) in JOINTS.iter().enumerate() {
        if spec.is_position() && loaded.get(spec.leg as usize).copied().unwrap_or(false) {
            targets[j] = last[j];
        }
    }
    targets
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::{NUM_POSITION_JOINTS, WALKING_POSE_RAD, WHEELED_POSE_RAD};

    #[test]
    fn loaded_legs_keep_their_targets_and_a_leg_in_the_air_takes_the_posture() {
        let mut last = WALKING_POSE_RAD;
        for t in last.iter_mut().take(NUM_POSITION_JOINTS) {
            *t += 0.2;
        }
        let loaded = [true, false, true, true];
        let pose = hold_pose(LocomotionMode::Walking, Some(&last), loaded);
        for (j, spec) in JOINTS.iter().enumerate().take(NUM_POSITION_JOINTS) {
            let expected = if spec.leg as usize == 1 {
                WALKING_POSE_RAD[j]
            } else {
                last[j]
            };
            assert_eq!(pose[j], expected, "{}", spec.name);
        }
        assert_eq!(
            hold_pose(LocomotionMode::Wheeled, Some(&last), loaded),
            WHEELED_POSE_RAD
        );
        assert_eq!(
            hold_pose(LocomotionMode::Walking, None, loaded),
            WALKING_POSE_RAD
        );
    }

    #[test]
    fn a_foot_is_loaded_above_the_contact_threshold() {
        let t = CONTACT_FORCE_THRESHOLD_N;
        assert_eq!(
            feet_loaded(&[0.0, t, t + 1.0, 500.0]),
            [false, false, true, true]
        );
    }
}
