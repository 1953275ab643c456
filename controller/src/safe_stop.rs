//! How a safe stop is carried out, and the pose it holds when no policy can balance the robot
//! (`docs/design.md`, "A stop that holds on a step").
//!
//! - **Walking, healthy policy and inputs**: the policy keeps balancing at zero velocity command for
//!   as long as it stays healthy: its trot clock runs on to a four-foot moment and stands, and it
//!   steps again if pushed. On a staircase no fixed posture holds the robot up as well as the
//!   balance it was trained for (`sim/tests/stair_stop.rs`).
//! - **Wheeled, healthy policy**: the policy brakes at zero command until the robot is still or
//!   [`crate::SAFE_STOP_BRAKE_TIME`] has passed; then the posture holds on braked wheels, which is a
//!   static stance on the smooth ground the robot rolls on.
//! - **No policy to trust** (its output failed, its frames are missing, a transformation was
//!   aborted): the mode's posture is held (an aborted transformation freezes its last targets).
//!   Two holds "where the robot stands" were measured against it and lost on flat ground; on a
//!   flight of stairs, blind, all three fall.

use crate::layout::{
    JOINTS, JointKind, Leg, NUM_JOINTS, NUM_POSITION_JOINTS, WHEELED_POSE_RAD, joint_index,
};
use crate::mode::{min_jerk, progress};
use crate::time::{Duration, Instant};

/// The pose a stop kneels into on a dead drive, rad: the wheeled posture, whose knee wheels carry
/// the body a hand's width off the ground on four wide points (the dead leg's as it falls).
pub const KNEEL_POSE_RAD: [f32; NUM_JOINTS] = WHEELED_POSE_RAD;
/// How long the kneel takes from the pose of the stop's start to [`KNEEL_POSE_RAD`].
pub const KNEEL_TIME: Duration = Duration::from_millis(1000);

/// Walking on a dead knee: the thigh angle its leg holds, rad, the wheeled posture's, which puts the
/// knee wheel straight under the hip.
///
/// A dead calf folds under the load within a few tenths of a second, and its corner drops onto the
/// knee wheel wherever the thigh has it; with the thigh where the policy keeps it (0.8-1.2 rad) the
/// wheel lands 0.2 m below the stance height, behind the hip, and the roll drifts over that corner
/// as the policy trots on. Under the hip the wheel carries the corner 0.07 m lower than a foot, the
/// calf folds out of its way, and the policy balances on it (`docs/design.md`, "Dead drives").
#[expect(
    clippy::indexing_slicing,
    reason = "const evaluation: an index out of range fails the build, not a tick"
)]
pub const DEAD_KNEE_UPPER1_RAD: f32 = WHEELED_POSE_RAD[joint_index(JointKind::Upper1, Leg::FL)];

/// Sets the thigh target of every leg whose calf drive is dead (`dead`, by position joint) to
/// [`DEAD_KNEE_UPPER1_RAD`].
pub(crate) fn stand_dead_knees_on_wheels(
    targets: &mut [f32; NUM_JOINTS],
    dead: &[bool; NUM_POSITION_JOINTS],
) {
    for (&is_dead, joint) in dead.iter().zip(&JOINTS) {
        if is_dead
            && joint.kind == JointKind::Lower
            && let Some(t) = targets.get_mut(joint_index(JointKind::Upper1, joint.leg))
        {
            *t = DEAD_KNEE_UPPER1_RAD;
        }
    }
}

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
    /// A drive is dead: the healthy legs lower the body onto the knee wheels, from the targets of
    /// the stop's start to [`KNEEL_POSE_RAD`] in [`KNEEL_TIME`] (a minimum-jerk blend), wheels
    /// braked, and hold it there.
    Kneeling {
        /// The position targets the kneel started from.
        from: [f32; NUM_JOINTS],
        /// When it started.
        since: Instant,
    },
    /// A fixed pose is held, wheels braked: the mode's posture, or the frozen targets of an aborted
    /// transformation.
    Holding {
        /// The position targets held (wheel entries are ignored: the wheels are braked).
        targets: [f32; NUM_JOINTS],
    },
}

/// The kneel's targets at `now` for a kneel that started at `since` from `from`, rad.
pub(crate) fn kneel_targets(
    from: &[f32; NUM_JOINTS],
    since: Instant,
    now: Instant,
) -> [f32; NUM_JOINTS] {
    let s = min_jerk(progress(now, since, KNEEL_TIME));
    let mut out = *from;
    for (t, goal) in out.iter_mut().zip(KNEEL_POSE_RAD) {
        *t += s * (goal - *t);
    }
    out
}
