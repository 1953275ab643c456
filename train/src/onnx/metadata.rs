//! The controller's contract as ONNX metadata properties: what a runtime outside `tqw` needs to feed
//! the graph and to turn its output into joint targets (the keys follow mjlab's exported policies:
//! joint names, observation terms, default pose, scales).

use controller::layout::{
    ACTION_CLIP, ActionKind, HEIGHT_SCAN_CLIP_M, HEIGHT_SCAN_NX, HEIGHT_SCAN_NY,
    HEIGHT_SCAN_OFFSET_M, HEIGHT_SCAN_ORIGIN_M, HEIGHT_SCAN_RESOLUTION_M, JOINTS, LocomotionMode,
    WALKING_JOINTS, WHEELED_ACTION_JOINTS,
};
use controller::policy::PolicyFile;
use controller::time::CONTROL_PERIOD;

use super::proto::StringStringEntryProto;

/// The action kind's name in the metadata.
pub fn kind_name(kind: ActionKind) -> &'static str {
    match kind {
        ActionKind::Walking => "walking",
        ActionKind::Wheeled => "wheeled",
        ActionKind::Student => "student",
    }
}

/// The joints (indices into `controller::layout::JOINTS`) of `kind`'s actions, in action order.
pub fn action_joints(kind: ActionKind) -> Vec<usize> {
    match kind {
        ActionKind::Walking => WALKING_JOINTS.to_vec(),
        ActionKind::Wheeled => WHEELED_ACTION_JOINTS.to_vec(),
        ActionKind::Student => (0..JOINTS.len()).collect(),
    }
}

fn floats(v: &[f32]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// The metadata properties of an exported `file`, sorted by key.
pub fn contract_properties(file: &PolicyFile<'_>) -> Vec<StringStringEntryProto> {
    let h = file.header();
    let kind = h.action_kind;
    let joints = action_joints(kind);
    let mut props = vec![
        ("tqw.format", "1".to_string()),
        ("layout_version", h.layout_version.to_string()),
        ("layout_hash", format!("0x{:08x}", h.layout_hash)),
        ("policy_crc", format!("0x{:08x}", file.checksum())),
        ("action_kind", kind_name(kind).to_string()),
        ("obs_dim", kind.obs_dim().to_string()),
        ("action_dim", kind.action_dim().to_string()),
        (
            "observation_terms",
            kind.terms()
                .iter()
                .map(|t| format!("{}:{}", t.name, t.dim))
                .collect::<Vec<_>>()
                .join(","),
        ),
        (
            "action_joint_names",
            joints
                .iter()
                .map(|&j| JOINTS[j].name)
                .collect::<Vec<_>>()
                .join(","),
        ),
        (
            "joint_names",
            JOINTS.iter().map(|j| j.name).collect::<Vec<_>>().join(","),
        ),
        ("default_joint_pos_rad", floats(&h.default_pose_rad)),
        ("action_offset_rad", floats(&h.offsets_rad)),
        ("action_position_scale", h.position_scale.to_string()),
        ("action_steering_scale", h.steering_scale.to_string()),
        (
            "action_wheel_speed_scale_rad_s",
            h.wheel_speed_scale_rad_s.to_string(),
        ),
        ("action_clip", ACTION_CLIP.to_string()),
        (
            "normaliser",
            if h.normaliser {
                "in the graph: (obs - obs_mean) / obs_std".to_string()
            } else {
                "none".to_string()
            },
        ),
        (
            "height_scan",
            format!(
                "{HEIGHT_SCAN_NX}x{HEIGHT_SCAN_NY} points, x fastest, {HEIGHT_SCAN_RESOLUTION_M} m apart from ({}, {}) m in the base's yaw frame; value base height - ground - {HEIGHT_SCAN_OFFSET_M} m, clipped to +-{HEIGHT_SCAN_CLIP_M} m",
                HEIGHT_SCAN_ORIGIN_M[0], HEIGHT_SCAN_ORIGIN_M[1]
            ),
        ),
        ("control_period_s", CONTROL_PERIOD.as_secs_f32().to_string()),
    ];
    if kind == ActionKind::Student {
        props.push((
            "mode_one_hot",
            format!(
                "wheeled=[{}],walking=[{}] (the last two observation entries)",
                floats(&LocomotionMode::Wheeled.one_hot()),
                floats(&LocomotionMode::Walking.one_hot())
            ),
        ));
    }
    props.sort_by(|a, b| a.0.cmp(b.0));
    props
        .into_iter()
        .map(|(key, value)| StringStringEntryProto {
            key: key.into(),
            value,
        })
        .collect()
}
