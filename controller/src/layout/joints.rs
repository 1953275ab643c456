//! The 20-joint table: names, order, kinds, legs, limits and drive gains.

/// Number of leg joints (five per leg; the chair is rigid: docs/design.md, "Layout contract").
pub const NUM_JOINTS: usize = 20;
/// Number of legs.
pub const NUM_LEGS: usize = 4;
/// Number of position-controlled joints (hip, upper1, upper2, lower per leg); indices `0..16`.
pub const NUM_POSITION_JOINTS: usize = 16;
/// Number of velocity-controlled wheel joints; indices `16..20`.
pub const NUM_WHEELS: usize = 4;

/// Isaac Lab's soft joint limit factor: the usable range is the middle 90 % of the URDF range
/// (REFERENCE 1.4, `soft_joint_pos_limit_factor = 0.9`).
pub const SOFT_LIMIT_FACTOR: f32 = 0.9;

/// A leg, in the order the layout uses everywhere: front-left, front-right, rear-left, rear-right.
///
/// The reference names the wheel modules LF, RF, LR, RR; they pair with FL, FR, RL, RR (REFERENCE 1.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u8)]
pub enum Leg {
    /// Front left.
    FL = 0,
    /// Front right.
    FR = 1,
    /// Rear left.
    RL = 2,
    /// Rear right.
    RR = 3,
}

/// All legs in layout order.
pub const LEGS: [Leg; NUM_LEGS] = [Leg::FL, Leg::FR, Leg::RL, Leg::RR];

impl Leg {
    /// `true` for the legs on the +y (left) side of the body.
    pub const fn is_left(self) -> bool {
        matches!(self, Leg::FL | Leg::RL)
    }
    /// `true` for the legs on the +x (front) side of the body.
    pub const fn is_front(self) -> bool {
        matches!(self, Leg::FL | Leg::FR)
    }
    /// The leg's prefix in joint names (`"FL"`, ...).
    pub const fn name(self) -> &'static str {
        match self {
            Leg::FL => "FL",
            Leg::FR => "FR",
            Leg::RL => "RL",
            Leg::RR => "RR",
        }
    }
}

/// What a joint does. The discriminant is the joint's block in the type-major order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u8)]
pub enum JointKind {
    /// Hip abduction/adduction, axis x (B2 `*_hip_joint`).
    Hip = 0,
    /// Thigh flexion, axis y (B2 `*_thigh_joint`; the paper's `upper1_joint`).
    Upper1 = 1,
    /// Wheel steering, axis z of the wheel module at the knee (the paper's `upper2_joint`; not on a B2).
    Upper2 = 2,
    /// Calf (knee) flexion, axis y (B2 `*_calf_joint`; the paper's `lower_joint`).
    Lower = 3,
    /// Wheel spin, velocity-controlled, continuous.
    Wheel = 4,
}

impl JointKind {
    /// The kind's suffix in joint names.
    pub const fn name(self) -> &'static str {
        match self {
            JointKind::Hip => "hip",
            JointKind::Upper1 => "upper1",
            JointKind::Upper2 => "upper2",
            JointKind::Lower => "lower",
            JointKind::Wheel => "wheel",
        }
    }
}

/// Index of a joint in the type-major layout: `hip[0..4], upper1[4..8], upper2[8..12], lower[12..16],
/// wheel[16..20]`, legs FL, FR, RL, RR inside each block.
pub const fn joint_index(kind: JointKind, leg: Leg) -> usize {
    kind as usize * NUM_LEGS + leg as usize
}

/// One joint's static description.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpec {
    /// Joint name as in the URDF, `"<leg>_<kind>"`, e.g. `"FL_hip"`.
    pub name: &'static str,
    /// Joint kind.
    pub kind: JointKind,
    /// Leg.
    pub leg: Leg,
    /// Lower position limit in rad (`-inf` for the continuous wheel).
    pub lower_rad: f32,
    /// Upper position limit in rad (`+inf` for the continuous wheel).
    pub upper_rad: f32,
    /// Actuator effort limit in N m.
    pub effort_limit_nm: f32,
    /// Actuator velocity limit in rad/s.
    pub velocity_limit_rad_s: f32,
    /// Position gain in N m/rad (0 for the velocity-driven wheel).
    pub kp_nm_rad: f32,
    /// Velocity gain in N m s/rad.
    pub kd_nm_s_rad: f32,
}

impl JointSpec {
    /// Whether the joint is position-controlled (everything but the wheel).
    pub const fn is_position(&self) -> bool {
        !matches!(self.kind, JointKind::Wheel)
    }

    /// The soft position limits in rad: the middle [`SOFT_LIMIT_FACTOR`] of the hard range, as Isaac
    /// Lab computes them. Continuous joints return the infinite hard limits.
    pub fn soft_limits_rad(&self) -> (f32, f32) {
        if !self.is_position() {
            return (self.lower_rad, self.upper_rad);
        }
        let mid = 0.5 * (self.lower_rad + self.upper_rad);
        let half = 0.5 * (self.upper_rad - self.lower_rad) * SOFT_LIMIT_FACTOR;
        (mid - half, mid + half)
    }

    /// The torque limit of the joint's drive at joint rate `qd_rad_s` for a torque pushing the
    /// positive way or not, N m: a DC motor's (Isaac Lab's `DCMotor`, REFERENCE 1.5), whose
    /// accelerating torque falls linearly to zero at the velocity limit while its braking torque
    /// stays at the effort limit.
    pub fn torque_limit_nm(&self, qd_rad_s: f32, pushes_positive: bool) -> f32 {
        let accelerating = (qd_rad_s >= 0.0) == pushes_positive;
        if accelerating {
            self.effort_limit_nm
                * (1.0 - qd_rad_s.abs() / self.velocity_limit_rad_s).clamp(0.0, 1.0)
        } else {
            self.effort_limit_nm
        }
    }

    /// The torque the actuator frame's PD law asks of the joint's drive
    /// ([`crate::frame::ActuatorFrame`]), N m, before its limit: `kp (target - q) - kd qd` for a
    /// position joint, `kd (target - qd)` for a wheel (its target a rate, rad/s).
    pub fn pd_torque_nm(&self, target: f32, kp: f32, kd: f32, q_rad: f32, qd_rad_s: f32) -> f32 {
        if self.is_position() {
            kp * (target - q_rad) - kd * qd_rad_s
        } else {
            kd * (target - qd_rad_s)
        }
    }

    /// The torque the joint's drive applies, N m: [`Self::pd_torque_nm`] within
    /// [`Self::torque_limit_nm`].
    pub fn drive_torque_nm(&self, target: f32, kp: f32, kd: f32, q_rad: f32, qd_rad_s: f32) -> f32 {
        let push = self.pd_torque_nm(target, kp, kd, q_rad, qd_rad_s);
        let limit = self.torque_limit_nm(qd_rad_s, push >= 0.0);
        // min/max, not clamp: no bound check to panic on (a NaN rate gives NaN, not a panic).
        push.max(-limit).min(limit)
    }
}

/// Per-kind limits and gains.
struct KindSpec {
    lower_rad: f32,
    upper_rad: f32,
    effort_limit_nm: f32,
    velocity_limit_rad_s: f32,
    kp_nm_rad: f32,
    kd_nm_s_rad: f32,
}

const fn kind_spec(kind: JointKind) -> KindSpec {
    match kind {
        // REFERENCE A (B2 URDF hip: -0.87..0.87 rad, 200 N m, 23 rad/s) and 1.5 (kp 500, kd 5).
        JointKind::Hip => KindSpec {
            lower_rad: -0.87,
            upper_rad: 0.87,
            effort_limit_nm: 200.0,
            velocity_limit_rad_s: 23.0,
            kp_nm_rad: 500.0,
            kd_nm_s_rad: 5.0,
        },
        // REFERENCE A (B2 thigh: -0.94..4.69 rad, 200 N m, 23 rad/s) and 1.5 (kp 500, kd 5).
        JointKind::Upper1 => KindSpec {
            lower_rad: -0.94,
            upper_rad: 4.69,
            effort_limit_nm: 200.0,
            velocity_limit_rad_s: 23.0,
            kp_nm_rad: 500.0,
            kd_nm_s_rad: 5.0,
        },
        // REFERENCE A/1.5 steering: kp 1000, 300 N m, 30 rad/s. The reference uses kd 0, which only
        // works with PhysX's implicit joint damping; kd 10 (damping ratio about 0.3 for the 0.3 kg m^2
        // wheel module) is this project's choice. Limits are not in the reference: +-1.75 rad keeps
        // +-pi/2 (lateral rolling) inside the 0.9 soft range (+-1.575 rad).
        JointKind::Upper2 => KindSpec {
            lower_rad: -1.75,
            upper_rad: 1.75,
            effort_limit_nm: 300.0,
            velocity_limit_rad_s: 30.0,
            kp_nm_rad: 1000.0,
            kd_nm_s_rad: 10.0,
        },
        // REFERENCE A (B2 calf: -2.82..-0.43 rad, 320 N m, 14 rad/s) and 1.5 (kp 500, kd 5).
        JointKind::Lower => KindSpec {
            lower_rad: -2.82,
            upper_rad: -0.43,
            effort_limit_nm: 320.0,
            velocity_limit_rad_s: 14.0,
            kp_nm_rad: 500.0,
            kd_nm_s_rad: 5.0,
        },
        // REFERENCE 1.5: velocity limit 55 rad/s. The reference's kd 0.3 cannot climb a 0.4 slope
        // with the 107 kg robot (it needs about 10 N m per wheel, i.e. 33 rad/s of speed error).
        // kd 100 N m s/rad with a 60 N m limit is this project's choice: the rear wheels carry two
        // thirds of the load up the slope and need about 15 N m each, 0.15 rad/s of error at kd 100
        // (0.4 at kd 40). Measured up the steepest slope for 0.5 m/s (sim/experts/tests/wheeled.rs, with the
        // wheel's reflected rotor inertia of scripts/make_urdf.py): kd 40 0.456, kd 100 0.476,
        // kd 200 0.482 m/s; the rest is the lightly loaded front wheels' slip.
        JointKind::Wheel => KindSpec {
            lower_rad: f32::NEG_INFINITY,
            upper_rad: f32::INFINITY,
            effort_limit_nm: 60.0,
            velocity_limit_rad_s: 55.0,
            kp_nm_rad: 0.0,
            kd_nm_s_rad: 100.0,
        },
    }
}

const fn kind_of(i: usize) -> JointKind {
    match i / NUM_LEGS {
        0 => JointKind::Hip,
        1 => JointKind::Upper1,
        2 => JointKind::Upper2,
        3 => JointKind::Lower,
        _ => JointKind::Wheel,
    }
}

const JOINT_NAMES: [&str; NUM_JOINTS] = [
    "FL_hip",
    "FR_hip",
    "RL_hip",
    "RR_hip", //
    "FL_upper1",
    "FR_upper1",
    "RL_upper1",
    "RR_upper1", //
    "FL_upper2",
    "FR_upper2",
    "RL_upper2",
    "RR_upper2", //
    "FL_lower",
    "FR_lower",
    "RL_lower",
    "RR_lower", //
    "FL_wheel",
    "FR_wheel",
    "RL_wheel",
    "RR_wheel",
];

#[expect(
    clippy::indexing_slicing,
    reason = "a const fn evaluated into a const: an index out of range fails the build, not a tick"
)]
const fn build_joints() -> [JointSpec; NUM_JOINTS] {
    let mut out = [JointSpec {
        name: "",
        kind: JointKind::Hip,
        leg: Leg::FL,
        lower_rad: 0.0,
        upper_rad: 0.0,
        effort_limit_nm: 0.0,
        velocity_limit_rad_s: 0.0,
        kp_nm_rad: 0.0,
        kd_nm_s_rad: 0.0,
    }; NUM_JOINTS];
    let mut i = 0;
    while i < NUM_JOINTS {
        let kind = kind_of(i);
        let spec = kind_spec(kind);
        out[i] = JointSpec {
            name: JOINT_NAMES[i],
            kind,
            leg: LEGS[i % NUM_LEGS],
            lower_rad: spec.lower_rad,
            upper_rad: spec.upper_rad,
            effort_limit_nm: spec.effort_limit_nm,
            velocity_limit_rad_s: spec.velocity_limit_rad_s,
            kp_nm_rad: spec.kp_nm_rad,
            kd_nm_s_rad: spec.kd_nm_s_rad,
        };
        i += 1;
    }
    out
}

/// The joint table in layout order (docs/design.md, "Layout contract").
pub const JOINTS: [JointSpec; NUM_JOINTS] = build_joints();

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_leg_and_kind() {
        for (i, j) in JOINTS.iter().enumerate() {
            assert_eq!(joint_index(j.kind, j.leg), i);
            let (leg, kind) = j.name.split_once('_').unwrap();
            assert_eq!(leg, j.leg.name());
            assert_eq!(kind, j.kind.name());
        }
    }

    #[test]
    fn position_joints_come_first() {
        assert!(
            JOINTS[..NUM_POSITION_JOINTS]
                .iter()
                .all(|j| j.is_position())
        );
        assert!(
            JOINTS[NUM_POSITION_JOINTS..]
                .iter()
                .all(|j| !j.is_position())
        );
    }

    #[test]
    fn soft_limits_are_ninety_percent_of_b2_calf() {
        let calf = JOINTS[joint_index(JointKind::Lower, Leg::RR)];
        let (lo, hi) = calf.soft_limits_rad();
        // mid -1.625, half range 1.195 * 0.9 = 1.0755.
        assert!((lo - (-2.7005)).abs() < 1e-5 && (hi - (-0.5495)).abs() < 1e-5);
    }
}
