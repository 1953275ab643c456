//! Observation and action layouts of the three policy kinds, and the layout hash that policy files carry.

use super::joints::{JOINTS, NUM_JOINTS};

/// Height-scan grid points along body x (REFERENCE 2.4: 1.6 m at 0.1 m, 17 points).
pub const HEIGHT_SCAN_NX: usize = 17;
/// Height-scan grid points along body y (REFERENCE 2.4: 1.0 m at 0.1 m, 11 points).
pub const HEIGHT_SCAN_NY: usize = 11;
/// Number of height-scan rays, 187.
pub const HEIGHT_SCAN_LEN: usize = HEIGHT_SCAN_NX * HEIGHT_SCAN_NY;
/// Height-scan grid spacing in m (REFERENCE 2.4).
pub const HEIGHT_SCAN_RESOLUTION_M: f32 = 0.1;
/// Body-frame (x, y) of ray 0, m: the grid spans x in [-0.8, 0.8], y in [-0.5, 0.5] (REFERENCE 2.4).
pub const HEIGHT_SCAN_ORIGIN_M: [f32; 2] = [-0.8, -0.5];
/// Offset subtracted from (base height - ground height), m (REFERENCE 2.4: `base_z - hit_z - 0.5`).
pub const HEIGHT_SCAN_OFFSET_M: f32 = 0.5;
/// Clip of the height-scan observation, m (REFERENCE 2.4: the repo overrides Isaac Lab's 1.0 with 5.0).
pub const HEIGHT_SCAN_CLIP_M: f32 = 5.0;
/// Raw policy outputs are clipped to `[-ACTION_CLIP, ACTION_CLIP]` before they are used or fed back.
/// The reference does not clip (REFERENCE 3) but drops distillation samples with `max|a| > 10`
/// (REFERENCE 7.2), so 10 bounds every action it ever learnt from.
pub const ACTION_CLIP: f32 = 10.0;

/// Body-frame (x, y) of height-scan ray `k` in m: x varies fastest (REFERENCE 2.4, ordering "xy").
pub const fn height_scan_point_m(k: usize) -> [f32; 2] {
    [
        HEIGHT_SCAN_ORIGIN_M[0] + HEIGHT_SCAN_RESOLUTION_M * (k % HEIGHT_SCAN_NX) as f32,
        HEIGHT_SCAN_ORIGIN_M[1] + HEIGHT_SCAN_RESOLUTION_M * (k / HEIGHT_SCAN_NX) as f32,
    ]
}

/// One named block of an observation vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObsTerm {
    /// The reference's term name (REFERENCE 2.1).
    pub name: &'static str,
    /// Number of entries.
    pub dim: usize,
}

const fn term(name: &'static str, dim: usize) -> ObsTerm {
    ObsTerm { name, dim }
}

const BASE_LIN_VEL: ObsTerm = term("base_lin_vel", 3);
const BASE_ANG_VEL: ObsTerm = term("base_ang_vel", 3);
const PROJECTED_GRAVITY: ObsTerm = term("projected_gravity", 3);
const VELOCITY_COMMANDS: ObsTerm = term("velocity_commands", 3);
const JOINT_VEL: ObsTerm = term("joint_vel", NUM_JOINTS);
const HEIGHT_SCAN: ObsTerm = term("height_scan", HEIGHT_SCAN_LEN);
/// The trot clock ([`crate::gait::GaitClock::observation`]): `(sin, cos)` of its phase and whether it
/// steps. Not in the reference (its teacher keeps no clock); `docs/design.md`, "Gait clock".
const GAIT_CLOCK: ObsTerm = term("gait_clock", crate::gait::GAIT_OBS_DIM);

/// Walking teacher: joint positions of its 12 controlled joints relative to the walking pose, joint
/// velocities of all 20 joints, its own previous raw 12-d action, and the gait clock at the end.
pub const WALKING_TERMS: [ObsTerm; 9] = [
    BASE_LIN_VEL,
    BASE_ANG_VEL,
    PROJECTED_GRAVITY,
    VELOCITY_COMMANDS,
    term("joint_pos", 12),
    JOINT_VEL,
    term("actions", 12),
    HEIGHT_SCAN,
    GAIT_CLOCK,
];

/// Wheeled teacher: joint positions of its 12 position-controlled joints relative to the wheeled pose,
/// joint velocities of all 20, its own previous raw 16-d action.
pub const WHEELED_TERMS: [ObsTerm; 8] = [
    BASE_LIN_VEL,
    BASE_ANG_VEL,
    PROJECTED_GRAVITY,
    VELOCITY_COMMANDS,
    term("joint_pos", 12),
    JOINT_VEL,
    term("actions", 16),
    HEIGHT_SCAN,
];

/// Student: joint positions of the 16 non-wheel joints relative to the intermediate pose, joint
/// velocities of all 20, its previous raw 20-d action, the gait clock (standing at its start in
/// wheeled mode), and the mode one-hot at the end (REFERENCE 2.1 and 2.5, over this robot's 20
/// joints).
pub const STUDENT_TERMS: [ObsTerm; 10] = [
    BASE_LIN_VEL,
    BASE_ANG_VEL,
    PROJECTED_GRAVITY,
    VELOCITY_COMMANDS,
    term("joint_pos", 16),
    JOINT_VEL,
    term("actions", 20),
    HEIGHT_SCAN,
    GAIT_CLOCK,
    term("mode", 2),
];

#[expect(
    clippy::indexing_slicing,
    reason = "a const fn evaluated into a const: an index out of range fails the build, not a tick"
)]
const fn total(terms: &[ObsTerm]) -> usize {
    let mut s = 0;
    let mut i = 0;
    while i < terms.len() {
        s += terms[i].dim;
        i += 1;
    }
    s
}

/// Walking teacher observation size (246).
pub const WALKING_OBS_DIM: usize = total(&WALKING_TERMS);
/// Wheeled teacher observation size (247).
pub const WHEELED_OBS_DIM: usize = total(&WHEELED_TERMS);
/// Student observation size (260).
pub const STUDENT_OBS_DIM: usize = total(&STUDENT_TERMS);
/// Walking teacher action size.
pub const WALKING_ACTION_DIM: usize = 12;
/// Wheeled teacher action size.
pub const WHEELED_ACTION_DIM: usize = 16;
/// Student action size: 16 absolute position targets then 4 raw wheel values.
pub const STUDENT_ACTION_DIM: usize = NUM_JOINTS;
/// Largest observation of any kind; sizes the controller's observation buffer.
pub const MAX_OBS_DIM: usize = STUDENT_OBS_DIM;
/// Largest action of any kind.
pub const MAX_ACTION_DIM: usize = STUDENT_ACTION_DIM;

const _: () = assert!(WALKING_OBS_DIM == 246 && WHEELED_OBS_DIM == 247 && STUDENT_OBS_DIM == 260);
const _: () = assert!(MAX_OBS_DIM >= WALKING_OBS_DIM && MAX_OBS_DIM >= WHEELED_OBS_DIM);

/// Which policy a file holds, and so which observation layout and action mapping it uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum ActionKind {
    /// Walking teacher: 12 actions, `0.1 a + walking offsets` on hips, upper1, lowers.
    Walking = 0,
    /// Wheeled teacher: 16 actions, `0.05 a + wheeled offsets` on hips, upper1, `0.2 a` on upper2,
    /// `10 a` rad/s wheels.
    Wheeled = 1,
    /// Mode-conditioned student: 20 actions, absolute targets for the 16 position joints, `10 a` rad/s
    /// wheels.
    Student = 2,
}

impl ActionKind {
    /// Observation size of this kind.
    pub const fn obs_dim(self) -> usize {
        match self {
            ActionKind::Walking => WALKING_OBS_DIM,
            ActionKind::Wheeled => WHEELED_OBS_DIM,
            ActionKind::Student => STUDENT_OBS_DIM,
        }
    }
    /// Action size of this kind.
    pub const fn action_dim(self) -> usize {
        match self {
            ActionKind::Walking => WALKING_ACTION_DIM,
            ActionKind::Wheeled => WHEELED_ACTION_DIM,
            ActionKind::Student => STUDENT_ACTION_DIM,
        }
    }
    /// Observation terms of this kind, in concatenation order.
    pub const fn terms(self) -> &'static [ObsTerm] {
        match self {
            ActionKind::Walking => &WALKING_TERMS,
            ActionKind::Wheeled => &WHEELED_TERMS,
            ActionKind::Student => &STUDENT_TERMS,
        }
    }
}

/// Version of the layout contract; bump it on any change of joint order, term order or sizes.
/// 2: the gait clock in the walking teacher's and the student's observations.
pub const LAYOUT_VERSION: u16 = 2;

#[expect(
    clippy::indexing_slicing,
    reason = "a const fn evaluated into a const: an index out of range fails the build, not a tick"
)]
const fn fnv1a(mut h: u32, bytes: &[u8]) -> u32 {
    let mut i = 0;
    while i < bytes.len() {
        h ^= bytes[i] as u32;
        h = h.wrapping_mul(0x0100_0193);
        i += 1;
    }
    h
}

#[expect(
    clippy::indexing_slicing,
    reason = "a const fn evaluated into a const: an index out of range fails the build, not a tick"
)]
const fn hash_terms(mut h: u32, terms: &[ObsTerm]) -> u32 {
    let mut i = 0;
    while i < terms.len() {
        h = fnv1a(h, terms[i].name.as_bytes());
        h = fnv1a(h, &(terms[i].dim as u32).to_le_bytes());
        i += 1;
    }
    h
}

#[expect(
    clippy::indexing_slicing,
    reason = "a const fn evaluated into a const: an index out of range fails the build, not a tick"
)]
const fn layout_hash() -> u32 {
    // FNV-1a (32 bit) over the joint names in order and every kind's term names and sizes in order:
    // a silent reorder in any crate changes it, and policy files carry it.
    let mut h = 0x811c_9dc5;
    let mut i = 0;
    while i < NUM_JOINTS {
        h = fnv1a(h, JOINTS[i].name.as_bytes());
        i += 1;
    }
    h = hash_terms(h, &WALKING_TERMS);
    h = hash_terms(h, &WHEELED_TERMS);
    hash_terms(h, &STUDENT_TERMS)
}

/// Hash of the layout contract (joint order and observation layouts), carried by every policy file.
pub const LAYOUT_HASH: u32 = layout_hash();

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn height_scan_grid_corners() {
        assert_eq!(height_scan_point_m(0), [-0.8, -0.5]);
        let last = height_scan_point_m(HEIGHT_SCAN_LEN - 1);
        assert!((last[0] - 0.8).abs() < 1e-6 && (last[1] - 0.5).abs() < 1e-6);
        assert!(
            (height_scan_point_m(17)[1] - (-0.4)).abs() < 1e-6,
            "x varies fastest"
        );
    }

    #[test]
    fn kinds_agree_with_tables() {
        for k in [
            ActionKind::Walking,
            ActionKind::Wheeled,
            ActionKind::Student,
        ] {
            assert_eq!(total(k.terms()), k.obs_dim());
            let actions = k.terms().iter().find(|t| t.name == "actions").unwrap();
            assert_eq!(actions.dim, k.action_dim());
        }
    }
}
