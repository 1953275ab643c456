//! The walking gait prior: a trot clock and a foot-lift trajectory, turned into thigh and calf offsets
//! that the controller adds to the walking policy's targets (a trajectory generator plus a learned
//! residual, the hybrid approach the paper discusses in section 2 and issue 4 allows).
//!
//! The clock counts control ticks, so its phase is exact and identical on every target. Diagonal legs
//! swing together (FL with RR, FR with RL); each swing lasts half a period and lifts the foot by
//! `SWING_HEIGHT_M (1 - cos 2 pi s) / 2` at swing progress `s`, which starts and ends at zero height
//! and zero speed. The foot also strides with the command: during stance it moves backwards under the
//! body at the commanded velocity of its ground point (`(vx - wz y, vy + wz x)`), during swing it is
//! carried forwards again, so with a zero residual the robot walks roughly at the commanded velocity.
//! Foot targets are turned into joint offsets about the walking posture by the closed-form inverse
//! kinematics of the equal-length thigh and calf (sagittal) and a hip angle (lateral).
//!
//! The gait runs only while the command asks for motion (planar speed or yaw rate above
//! [`GAIT_COMMAND_THRESHOLD`]): its amplitude ramps up over [`GAIT_RAMP_TICKS`] when motion is asked for
//! and back down when the command drops to zero, so a stopped robot stands on four feet (and can
//! transform). The policy sees `amplitude x (sin 2 pi phi, cos 2 pi phi)`, zero when the gait is off,
//! and adds a residual of up to `0.1 x 10` rad to every joint, so it can shape, lengthen or cancel
//! each step. In wheeled mode and during transformations the clock stands at zero with zero amplitude.

use crate::layout::{JointKind, LEGS, Leg, NUM_JOINTS, WALKING_POSE_RAD, joint_index};
use crate::stance::kinematics::{CALF_LENGTH_M, THIGH_LENGTH_M, foot_centre_m};
use crate::time::CONTROL_PERIOD;

/// Gait period in control ticks: 40 ticks of 20 ms, 0.8 s (1.25 Hz, the base frequency of the
/// trajectory generator of Lee et al., Science Robotics 2020).
pub const GAIT_PERIOD_TICKS: u16 = 40;
/// Largest foot lift of a swing, m. The stance legs sag by several centimetres under the 107 kg robot
/// on two feet at kp 500, so a 0.06 m lift barely cleared the ground (open loop the trot then went
/// nowhere: a scripted probe measured a mean speed of -0.07 m/s for 0.5 commanded); 0.10 m clears it and
/// is close to the highest stair riser of the curriculum (0.12 m). The policy's residual adds the rest.
pub const SWING_HEIGHT_M: f32 = 0.10;
/// Fraction of the period a leg is in swing (a trot: two feet always on the ground).
pub const SWING_FRACTION: f32 = 0.5;
/// Longest stride of a foot relative to the body, m (either axis): 1 m/s for the 0.4 s stance; the
/// commanded range (REFERENCE 5.3) goes to 1 m/s.
pub const MAX_STRIDE_M: f32 = 0.4;
/// Ticks for the gait amplitude to ramp between off and full, 20 ticks (0.4 s, one swing).
pub const GAIT_RAMP_TICKS: u16 = 20;
/// Command magnitude above which the gait runs: planar speed in m/s or yaw rate in rad/s (the
/// reference's threshold for the air-time reward, REFERENCE 4, `||cmd_xy|| > 0.1`).
pub const GAIT_COMMAND_THRESHOLD: f32 = 0.1;

/// Whether a velocity command `[vx m/s, vy m/s, yaw rate rad/s]` asks the gait to run.
pub fn command_moves(velocity: [f32; 3]) -> bool {
    libm::sqrtf(velocity[0] * velocity[0] + velocity[1] * velocity[1]) > GAIT_COMMAND_THRESHOLD
        || libm::fabsf(velocity[2]) > GAIT_COMMAND_THRESHOLD
}

const _: () = assert!(
    THIGH_LENGTH_M == CALF_LENGTH_M,
    "the closed-form IK assumes equal links"
);

/// Phase offset of each leg, in periods, in [`LEGS`] order: diagonal pairs half a period apart.
const fn leg_phase_offset(leg: Leg) -> f32 {
    match leg {
        Leg::FL | Leg::RR => 0.0,
        Leg::FR | Leg::RL => 0.5,
    }
}

/// The trot clock: control ticks since walking began, modulo the gait period, and the amplitude ramp.
/// Integer counters, so the phase is exact and identical on every target.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GaitClock {
    tick: u16,
    ramp: u16,
}

impl GaitClock {
    /// Phase in periods, in `[0, 1)`.
    pub fn phase(&self) -> f32 {
        f32::from(self.tick) / f32::from(GAIT_PERIOD_TICKS)
    }

    /// Amplitude in `[0, 1]`: 0 off, 1 full.
    pub fn amplitude(&self) -> f32 {
        f32::from(self.ramp) / f32::from(GAIT_RAMP_TICKS)
    }

    /// The phase observation, `amplitude x (sin 2 pi phi, cos 2 pi phi)`.
    pub fn observation(&self) -> [f32; 2] {
        let angle = core::f32::consts::TAU * self.phase();
        let a = self.amplitude();
        [a * libm::sinf(angle), a * libm::cosf(angle)]
    }

    /// Advances one control tick, ramping the amplitude up if `moving` (the command asks for
    /// motion, [`command_moves`]) and down otherwise. The clock runs only while the amplitude is
    /// above zero, so every start is a start from phase zero.
    pub fn advance(&mut self, moving: bool) {
        self.ramp = if moving {
            (self.ramp + 1).min(GAIT_RAMP_TICKS)
        } else {
            self.ramp.saturating_sub(1)
        };
        self.tick = if self.ramp == 0 {
            0
        } else {
            (self.tick + 1) % GAIT_PERIOD_TICKS
        };
    }

    /// Off, at phase zero.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Joint offsets of the trajectory at the current phase and amplitude for the velocity command
    /// `[vx m/s, vy m/s, yaw rate rad/s]`, rad: hips, thighs (upper1) and calves (lower); zero for
    /// every other joint, and for all when the gait is off.
    pub fn offsets_rad(&self, velocity: [f32; 3]) -> [f32; NUM_JOINTS] {
        let mut out = [0.0; NUM_JOINTS];
        if self.ramp == 0 {
            return out;
        }
        let a = self.amplitude();
        let stance_s =
            (1.0 - SWING_FRACTION) * f32::from(GAIT_PERIOD_TICKS) * CONTROL_PERIOD.as_secs_f32();
        let [vx, vy, wz] = velocity;
        for leg in LEGS {
            let leg_phase = self.phase() + leg_phase_offset(leg);
            let [px, py, _] = foot_centre_m(leg, &WALKING_POSE_RAD);
            let stride = |v: f32| (a * v * stance_s).clamp(-MAX_STRIDE_M, MAX_STRIDE_M);
            let along = stride_fraction(leg_phase);
            let (dx_m, dy_m) = (along * stride(vx - wz * py), along * stride(vy + wz * px));
            let lift_m = a * foot_lift_m(leg_phase);

            let hip = joint_index(JointKind::Hip, leg);
            let upper1 = joint_index(JointKind::Upper1, leg);
            let lower = joint_index(JointKind::Lower, leg);
            let (thigh_rad, calf_rad) = (WALKING_POSE_RAD[upper1], WALKING_POSE_RAD[lower]);
            let [x_m, z_m] = foot_in_leg_plane_m(thigh_rad, calf_rad);
            let (new_thigh_rad, new_calf_rad) = leg_ik_rad(x_m + dx_m, z_m + lift_m);
            out[upper1] = new_thigh_rad - thigh_rad;
            out[lower] = new_calf_rad - calf_rad;
            // A hip angle turns the leg plane about x: the foot moves sideways by height x angle.
            out[hip] = libm::atan2f(dy_m, -(z_m + lift_m));
        }
        out
    }
}

/// Foot lift at a leg phase (any real number of periods), m.
pub fn foot_lift_m(leg_phase: f32) -> f32 {
    let phase = leg_phase - libm::floorf(leg_phase);
    if phase >= SWING_FRACTION {
        return 0.0;
    }
    let progress = phase / SWING_FRACTION;
    SWING_HEIGHT_M * 0.5 * (1.0 - libm::cosf(core::f32::consts::TAU * progress))
}

/// Where a foot is along its stride at a leg phase, as a fraction of the stride: from -1/2 (behind)
/// to +1/2 (ahead) during the swing, smoothly, and back at constant speed during the stance.
pub fn stride_fraction(leg_phase: f32) -> f32 {
    let phase = leg_phase - libm::floorf(leg_phase);
    if phase < SWING_FRACTION {
        let progress = phase / SWING_FRACTION;
        0.5 * (1.0 - libm::cosf(core::f32::consts::PI * progress)) - 0.5
    } else {
        0.5 - (phase - SWING_FRACTION) / (1.0 - SWING_FRACTION)
    }
}

/// Foot centre relative to the thigh joint in the leg plane, `[x forward, z up]` in m, at thigh
/// (upper1) and calf (lower) angles in rad: both joints turn about y, positive pitching the link's
/// end backwards, as in [`crate::stance::kinematics`].
pub fn foot_in_leg_plane_m(thigh_rad: f32, calf_rad: f32) -> [f32; 2] {
    // With equal links the foot lies along the bisector: |foot| = 2 L cos(calf / 2), at thigh + calf / 2.
    let reach_m = 2.0 * THIGH_LENGTH_M * libm::cosf(0.5 * calf_rad);
    let direction_rad = thigh_rad + 0.5 * calf_rad;
    [
        -reach_m * libm::sinf(direction_rad),
        -reach_m * libm::cosf(direction_rad),
    ]
}

/// Thigh and calf angles that put the foot at `[x_m, z_m]` in the leg plane, knee bent backwards
/// (calf negative) as in every posture. Out-of-reach points are pulled onto the reachable sphere.
pub fn leg_ik_rad(x_m: f32, z_m: f32) -> (f32, f32) {
    let reach_m = libm::sqrtf(x_m * x_m + z_m * z_m);
    let cos_half_knee = (reach_m / (2.0 * THIGH_LENGTH_M)).clamp(0.0, 1.0);
    let calf_rad = -2.0 * libm::acosf(cos_half_knee);
    let direction_rad = libm::atan2f(-x_m, -z_m);
    (direction_rad - 0.5 * calf_rad, calf_rad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ik_inverts_fk_about_the_walking_posture() {
        for (thigh, calf) in [(0.8, -1.5), (1.0, -1.5), (0.6, -1.9), (1.2, -1.0)] {
            let [x, z] = foot_in_leg_plane_m(thigh, calf);
            let (t, c) = leg_ik_rad(x, z);
            assert!(
                (t - thigh).abs() < 1e-4 && (c - calf).abs() < 1e-4,
                "{t} {c}"
            );
        }
    }

    #[test]
    fn swing_lifts_the_foot_by_the_trajectory_height() {
        let mut clock = GaitClock::default();
        // FL swings first; after the ramp-up, half a period later, at a quarter period it is at the
        // top of its swing with the full amplitude.
        for _ in 0..GAIT_PERIOD_TICKS + GAIT_PERIOD_TICKS / 4 {
            clock.advance(true);
        }
        assert_eq!(clock.amplitude(), 1.0);
        let offsets = clock.offsets_rad([0.0; 3]);
        let fl = [
            joint_index(JointKind::Upper1, Leg::FL),
            joint_index(JointKind::Lower, Leg::FL),
        ];
        let before = foot_in_leg_plane_m(WALKING_POSE_RAD[fl[0]], WALKING_POSE_RAD[fl[1]]);
        let after = foot_in_leg_plane_m(
            WALKING_POSE_RAD[fl[0]] + offsets[fl[0]],
            WALKING_POSE_RAD[fl[1]] + offsets[fl[1]],
        );
        assert!((after[1] - before[1] - SWING_HEIGHT_M).abs() < 1e-4);
        assert!((after[0] - before[0]).abs() < 1e-4, "straight up");
        // The diagonal partner swings with it; the other pair stands.
        let rr = joint_index(JointKind::Lower, Leg::RR);
        let fr = joint_index(JointKind::Lower, Leg::FR);
        assert!(offsets[rr] < -0.1 && offsets[fr] == 0.0);
    }

    #[test]
    fn clock_wraps_and_lift_is_smooth_at_the_ends() {
        let mut clock = GaitClock::default();
        for _ in 0..GAIT_PERIOD_TICKS {
            clock.advance(true);
        }
        assert_eq!(clock.phase(), 0.0, "one period");
        assert_eq!(clock.amplitude(), 1.0);
        assert_eq!(foot_lift_m(0.0), 0.0);
        assert!(foot_lift_m(0.01) < 1e-3 && foot_lift_m(0.49) < 1e-3);
        assert_eq!(foot_lift_m(0.75), 0.0);
        assert!((foot_lift_m(1.25) - SWING_HEIGHT_M).abs() < 1e-6);
    }

    #[test]
    fn stance_feet_move_back_at_the_commanded_speed() {
        let mut clock = GaitClock::default();
        for _ in 0..2 * GAIT_PERIOD_TICKS {
            clock.advance(true);
        }
        // Phase 0: FL starts its swing, FR (offset 0.5) starts its stance.
        let fr = [
            joint_index(JointKind::Upper1, Leg::FR),
            joint_index(JointKind::Lower, Leg::FR),
        ];
        let foot_x = |c: &GaitClock| {
            let o = c.offsets_rad([0.5, 0.0, 0.0]);
            foot_in_leg_plane_m(
                WALKING_POSE_RAD[fr[0]] + o[fr[0]],
                WALKING_POSE_RAD[fr[1]] + o[fr[1]],
            )[0]
        };
        let x0 = foot_x(&clock);
        for _ in 0..GAIT_PERIOD_TICKS / 2 - 1 {
            clock.advance(true);
        }
        let x1 = foot_x(&clock);
        let stance_ticks = f32::from(GAIT_PERIOD_TICKS / 2 - 1);
        let speed = (x0 - x1) / (stance_ticks * CONTROL_PERIOD.as_secs_f32());
        assert!((speed - 0.5).abs() < 0.01, "{speed}");
        assert!(
            (x0 - x1 - 0.2 * stance_ticks / 20.0).abs() < 2e-3,
            "stride 0.2 m"
        );
    }

    #[test]
    fn a_zero_command_ramps_the_gait_off_and_stops_the_clock() {
        assert!(command_moves([0.2, 0.0, 0.0]) && command_moves([0.0, 0.0, -0.3]));
        assert!(!command_moves([0.05, 0.05, 0.05]));
        let mut clock = GaitClock::default();
        assert_eq!(clock.observation(), [0.0, 0.0], "off: no phase observed");
        assert_eq!(clock.offsets_rad([0.5, 0.0, 0.0]), [0.0; NUM_JOINTS]);
        for _ in 0..30 {
            clock.advance(true);
        }
        for k in 1..=GAIT_RAMP_TICKS {
            clock.advance(false);
            let want = f32::from(GAIT_RAMP_TICKS - k) / f32::from(GAIT_RAMP_TICKS);
            assert_eq!(clock.amplitude(), want);
        }
        assert_eq!(clock, GaitClock::default(), "off and back at phase zero");
    }
}
