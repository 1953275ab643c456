//! The contract shared by `controller`, `sim` and `train`: joint order, mode joint sets, postures,
//! limits, gains, and the observation and action layouts.
//!
//! Everything here is `const` data. Every number from the paper or the reference implementation names
//! its source (a "REFERENCE n.m" section of `docs/reference.md`) beside it; every number this project chose says why.

mod joints;
mod obs;
mod poses;

pub use joints::{
    JOINTS, JointKind, JointSpec, LEGS, Leg, NUM_JOINTS, NUM_LEGS, NUM_POSITION_JOINTS, NUM_WHEELS,
    SOFT_LIMIT_FACTOR, joint_index,
};
pub use obs::{
    ACTION_CLIP, ActionKind, HEIGHT_SCAN_CLIP_M, HEIGHT_SCAN_LEN, HEIGHT_SCAN_NX, HEIGHT_SCAN_NY,
    HEIGHT_SCAN_OFFSET_M, HEIGHT_SCAN_ORIGIN_M, HEIGHT_SCAN_RESOLUTION_M, LAYOUT_HASH,
    LAYOUT_VERSION, MAX_ACTION_DIM, MAX_OBS_DIM, ObsTerm, STUDENT_ACTION_DIM, STUDENT_OBS_DIM,
    STUDENT_TERMS, WALKING_ACTION_DIM, WALKING_OBS_DIM, WALKING_TERMS, WHEELED_ACTION_DIM,
    WHEELED_OBS_DIM, WHEELED_TERMS, height_scan_point_m,
};
pub use poses::{
    INTERMEDIATE_POSE_RAD, LocomotionMode, STUDENT_JOINT_POS_JOINTS, STUDENT_POSITION_SCALE,
    WALKING_ACTION_SCALE, WALKING_JOINTS, WALKING_POSE_RAD, WHEEL_SPEED_SCALE_RAD_S,
    WHEELED_ACTION_JOINTS, WHEELED_ACTION_SCALE, WHEELED_CALF_RAD, WHEELED_POSE_RAD,
    WHEELED_POSITION_JOINTS, WHEELED_STEERING_SCALE,
};
