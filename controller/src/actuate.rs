//! Action post-processing: a policy's raw action onto the 20 joints, then soft limits and a per-tick
//! rate limit.
//!
//! This is the paper's "post-process" (section 4.5, REFERENCE 3.1), written once:
//! - walking teacher (12): `0.1 a + walking offsets` on hips, upper1, lowers; steering 0; wheels braked;
//! - wheeled teacher (16): `0.05 a + wheeled offsets` on hips, upper1, upper2; calves -2.0;
//!   steering `0.2 a`, wheel speed `10 a` rad/s (`WHEEL_SPEED_SCALE_RAD_S`);
//! - student (20): absolute targets for the 16 position joints, wheel speed `10 a` rad/s; in walking
//!   mode the wheels are braked whatever the student outputs (the walking teacher it imitates commands
//!   zero, and a spinning wheel under a walking leg is a hazard).
//!
//! Wheel speeds are clipped to the wheel velocity limit, position targets to the soft joint limits.

use crate::bound::within;
use crate::layout::{
    ACTION_CLIP, ActionKind, JOINTS, JointKind, LocomotionMode, MAX_ACTION_DIM, NUM_JOINTS,
    NUM_POSITION_JOINTS, NUM_WHEELS, WALKING_ACTION_SCALE, WALKING_JOINTS, WALKING_POSE_RAD,
    WHEEL_SPEED_SCALE_RAD_S, WHEELED_ACTION_SCALE, WHEELED_POSE_RAD, WHEELED_POSITION_JOINTS,
    WHEELED_STEERING_SCALE,
};
use crate::time::CONTROL_PERIOD;

/// Largest wheel acceleration the rate limiter lets through, rad/s^2. 100 rad/s^2 is 10 m/s^2 at the
/// 0.1 m wheel radius: above what tyre friction (0.8) can transmit, so it only removes steps the
/// tyres could not follow anyway.
pub const WHEEL_ACCELERATION_LIMIT_RAD_S2: f32 = 100.0;

/// Clips a raw policy output to `[-ACTION_CLIP, ACTION_CLIP]`; returns `None` if any entry is
/// non-finite.
pub fn clip_raw(raw: &[f32; MAX_ACTION_DIM]) -> Option<[f32; MAX_ACTION_DIM]> {
    if raw.iter().any(|a| !a.is_finite()) {
        return None;
    }
    Some(raw.map(|a| a.clamp(-ACTION_CLIP, ACTION_CLIP)))
}

fn wheel_speed(a: f32) -> f32 {
    let limit = JOINTS[NUM_POSITION_JOINTS].velocity_limit_rad_s;
    within(WHEEL_SPEED_SCALE_RAD_S * a, -limit, limit)
}

/// Maps a (clipped, finite) raw action of a `kind` policy onto 20 joint targets: rad for joints
/// `0..16`, rad/s for the wheels. Before limits.
#[expect(
    clippy::indexing_slicing,
    reason = "indices from the layout's joint tables, each below NUM_JOINTS (asserted in `layout::poses`)"
)]
pub fn map_action(
    kind: ActionKind,
    mode: LocomotionMode,
    a: &[f32; MAX_ACTION_DIM],
) -> [f32; NUM_JOINTS] {
    match kind {
        ActionKind::Walking => {
            // Steering and wheels keep the pose's 0; wheels therefore brake.
            let mut t = WALKING_POSE_RAD;
            for (i, &j) in WALKING_JOINTS.iter().enumerate() {
                t[j] = WALKING_ACTION_SCALE * a[i] + WALKING_POSE_RAD[j];
            }
            t
        }
        ActionKind::Wheeled => {
            // Calves keep the pose's -2.0.
            let mut t = WHEELED_POSE_RAD;
            for (i, &j) in WHEELED_POSITION_JOINTS.iter().enumerate() {
                let scale = if JOINTS[j].kind == JointKind::Upper2 {
                    WHEELED_STEERING_SCALE
                } else {
                    WHEELED_ACTION_SCALE
                };
                t[j] = scale * a[i] + WHEELED_POSE_RAD[j];
            }
            for w in 0..NUM_WHEELS {
                t[NUM_POSITION_JOINTS + w] = wheel_speed(a[WHEELED_POSITION_JOINTS.len() + w]);
            }
            t
        }
        ActionKind::Student => {
            let mut t = [0.0; NUM_JOINTS];
            t[..NUM_POSITION_JOINTS].copy_from_slice(&a[..NUM_POSITION_JOINTS]);
            if mode == LocomotionMode::Wheeled {
                for w in 0..NUM_WHEELS {
                    t[NUM_POSITION_JOINTS + w] = wheel_speed(a[NUM_POSITION_JOINTS + w]);
                }
            }
            t
        }
    }
}

/// A teacher's (clipped) raw action in the student's action space: absolute targets for the 16
/// position joints, then the raw wheel values (the wheeled teacher's own, zero for walking). This is
/// the paper's post-process that turns teacher data into 20-d distillation labels (section 4.5,
/// REFERENCE 3.1 export wrappers); for the student it is the identity.
#[expect(
    clippy::indexing_slicing,
    reason = "indices from the layout's joint tables, each below NUM_JOINTS (asserted in `layout::poses`)"
)]
pub fn as_student_action(
    kind: ActionKind,
    mode: LocomotionMode,
    a: &[f32; MAX_ACTION_DIM],
) -> [f32; MAX_ACTION_DIM] {
    if kind == ActionKind::Student {
        return *a;
    }
    let targets = map_action(kind, mode, a);
    let mut out = [0.0; MAX_ACTION_DIM];
    out[..NUM_POSITION_JOINTS].copy_from_slice(&targets[..NUM_POSITION_JOINTS]);
    if kind == ActionKind::Wheeled {
        out[NUM_POSITION_JOINTS..].copy_from_slice(
            &a[WHEELED_POSITION_JOINTS.len()..WHEELED_POSITION_JOINTS.len() + NUM_WHEELS],
        );
    }
    out
}

/// Clips position targets to their joints' soft limits and wheel speed targets to the wheels'
/// velocity limit: every target the controller sends passes through here, a bumpless start from a
/// measured wheel speed included (validation allows up to twice the limit; [`map_action`] clips the
/// policies' own).
pub fn clip_to_limits(targets: &mut [f32; NUM_JOINTS]) {
    for (t, j) in targets.iter_mut().zip(&JOINTS) {
        *t = if j.is_position() {
            let (lo, hi) = j.soft_limits_rad();
            within(*t, lo, hi)
        } else {
            within(*t, -j.velocity_limit_rad_s, j.velocity_limit_rad_s)
        };
    }
}

/// Largest change of each target per control tick: a position joint's velocity limit times the
/// period (no target the joint could not reach within a tick), and [`WHEEL_ACCELERATION_LIMIT_RAD_S2`]
/// times the period for the wheels.
pub fn max_step_per_tick() -> [f32; NUM_JOINTS] {
    let dt = CONTROL_PERIOD.as_secs_f32();
    JOINTS.map(|j| {
        if j.is_position() {
            j.velocity_limit_rad_s * dt
        } else {
            WHEEL_ACCELERATION_LIMIT_RAD_S2 * dt
        }
    })
}

/// Moves each of `targets` at most [`max_step_per_tick`] away from `previous`.
pub fn rate_limit(targets: &mut [f32; NUM_JOINTS], previous: &[f32; NUM_JOINTS]) {
    for ((t, p), m) in targets.iter_mut().zip(previous).zip(max_step_per_tick()) {
        *t = within(*t, p - m, p + m);
    }
}
