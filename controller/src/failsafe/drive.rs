//! The dead-drive check: a drive whose torque reading stays far below what its PD law asks has lost
//! its motor (a dead amplifier, a cut phase or cable). The tracking check ([`super::checks`]) sees
//! it only after the joint has been 0.5 rad off for 0.5 s, and a leg that dies mid-stride drops its
//! corner in less (`docs/design.md`, "Dead drives").
//!
//! Each tick the check computes, for every leg joint, the torque the stiffness part of the PD law
//! asked of its drive: `kp (target - q)` within the drive's torque limit
//! ([`crate::layout::JointSpec::drive_torque_nm`]), at the frame's angle, for each of the last
//! [`DRIVE_COMMANDS_KEPT`] commands the controller sent ([`DriveCheck::remember`]), and compares the
//! least of them with the torque the drive reports ([`crate::frame::SensorFrame::joint_torque_nm`]).
//! A tick *starves* a joint when that least torque is at least [`DRIVE_ASKED_MIN_FRACTION`] of its
//! effort limit and the reading at most [`DRIVE_GIVEN_RATIO`] of it, either way round, unless the
//! joint is closing on that target at [`DRIVE_CLOSING_RATE_RAD_S`] or faster. After
//! [`DRIVE_DEAD_TICKS`] starved ticks in a row the drive is faulty, and stays so until
//! [`DriveCheck::clear`] (a reset): a motor does not heal by itself.
//!
//! The same test finds a joint encoder that disagrees with the drive's own (a slipped encoder): the
//! drive holds its target by its own encoder and reports little torque, while the controller's angle
//! says it should push hard. A frame that arrives late answers an older command: hence every
//! remembered command must starve the joint. Healthy runs must not trip it; the runs that show they
//! do not are in `docs/design.md`, "Dead drives".

use crate::frame::{ActuatorFrame, ValidFrame};
use crate::layout::{JOINTS, JointKind, NUM_POSITION_JOINTS};

/// Least torque asked of a drive, as a fraction of its effort limit, for the tick to judge it: 0.1
/// (20-30 N m), four times what the encoder's noise (the reference's +-0.01 rad) makes of the
/// stiffest gain (kp 500).
pub const DRIVE_ASKED_MIN_FRACTION: f32 = 0.1;
/// A drive that gives at most this fraction of the torque it was asked for is starving the joint:
/// a quarter.
pub const DRIVE_GIVEN_RATIO: f32 = 0.25;
/// Starved ticks in a row after which a drive is dead: 2 (40 ms, a ninth of a trot's stride); two
/// are enough only with [`DRIVE_CLOSING_RATE_RAD_S`] (`docs/design.md`, "Dead drives").
pub const DRIVE_DEAD_TICKS: u8 = 2;
/// A joint closing on a remembered target at this rate or faster is not judged against it, rad/s: it
/// is being driven there, and its damping cancels the stiffness in the reading (kd 5 cancels kp 500
/// at 4 rad/s when the joint is the 0.04 rad off that asks a tenth of the effort limit). Above the
/// frame's joint-rate noise (the reference's +-1.5 rad/s), so a sagging dead joint is still judged.
pub const DRIVE_CLOSING_RATE_RAD_S: f32 = 2.0;
/// Commands remembered, the last first: a frame up to three ticks late reports the torque of a
/// command this old, and a tick starves a joint only against every one of them.
pub const DRIVE_COMMANDS_KEPT: usize = 4;

/// The leg drives' last position targets (the last first), their latest stiffness (which changes
/// only between the policy, a posture and a stop), starved-tick counters and the dead drives
/// found; about 0.4 KiB.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveCheck {
    targets_rad: [Option<[f32; NUM_POSITION_JOINTS]>; DRIVE_COMMANDS_KEPT],
    kp_nm_rad: [f32; NUM_POSITION_JOINTS],
    starved_ticks: [u8; NUM_POSITION_JOINTS],
    dead: [bool; NUM_POSITION_JOINTS],
}

impl Default for DriveCheck {
    fn default() -> Self {
        Self::new()
    }
}

impl DriveCheck {
    /// Nothing asked yet, no drive dead.
    pub const fn new() -> Self {
        Self {
            targets_rad: [None; DRIVE_COMMANDS_KEPT],
            kp_nm_rad: [0.0; NUM_POSITION_JOINTS],
            starved_ticks: [0; NUM_POSITION_JOINTS],
            dead: [false; NUM_POSITION_JOINTS],
        }
    }

    /// Keeps what `out` asks of the leg drives, for the next ticks' judgements.
    pub fn remember(&mut self, out: &ActuatorFrame) {
        self.targets_rad.rotate_right(1);
        if let Some(latest) = self.targets_rad.first_mut() {
            *latest = Some(out.position_target_rad);
        }
        for (kp, out_kp) in self.kp_nm_rad.iter_mut().zip(&out.kp_nm_rad) {
            *kp = *out_kp;
        }
    }

    /// Judges the last tick's torques from `frame`; returns whether any drive is dead.
    ///
    /// Only the stiffness part of the PD law is judged, and only on the leg joints: the damping
    /// part reads the frame's joint rates, whose noise (the reference's +-1.5 rad/s) times the
    /// posture's damping (20 N m s/rad) is as large as the threshold, and times the wheels' (100)
    /// larger than a wheel's whole effort limit. A dead wheel drive leaves a free wheel, which this
    /// check does not see.
    pub fn update(&mut self, frame: &ValidFrame<'_>) -> bool {
        let f = frame.frame();
        let joints = JOINTS
            .iter()
            .zip(&self.kp_nm_rad)
            .zip(&mut self.starved_ticks)
            .zip(&mut self.dead)
            .enumerate();
        for (i, (((spec, &kp), starved), dead)) in joints {
            let (Some(&q), Some(&qd), Some(&given)) = (
                f.joint_position_rad.get(i),
                f.joint_velocity_rad_s.get(i),
                f.joint_torque_nm.get(i),
            ) else {
                continue;
            };
            // The least of what the remembered commands asked (a late frame answers an older one);
            // not judged until all of them are known.
            let mut least_wanted = f32::INFINITY;
            for targets in &self.targets_rad {
                let Some(&target) = targets.as_ref().and_then(|t| t.get(i)) else {
                    least_wanted = 0.0;
                    break;
                };
                let wanted = spec.drive_torque_nm(target, kp, 0.0, q, qd);
                // A joint closing on the target fast is driven (its damping cancels the stiffness
                // in the reading), not starved.
                let closing_rad_s = if target > q { qd } else { -qd };
                if closing_rad_s >= DRIVE_CLOSING_RATE_RAD_S {
                    least_wanted = 0.0;
                }
                least_wanted = least_wanted.min(wanted.abs());
            }
            let judged = least_wanted >= DRIVE_ASKED_MIN_FRACTION * spec.effort_limit_nm;
            // Magnitudes only: a drive that pushes hard the other way is alive.
            if judged && given.abs() <= DRIVE_GIVEN_RATIO * least_wanted {
                *starved = starved.saturating_add(1);
            } else {
                *starved = 0;
            }
            if *starved >= DRIVE_DEAD_TICKS {
                *dead = true;
            }
        }
        self.any_dead()
    }

    /// Whether any drive has been found dead since the last [`Self::clear`].
    pub fn any_dead(&self) -> bool {
        self.dead.iter().any(|&d| d)
    }

    /// Whether a drive of `kind` has been found dead since the last [`Self::clear`].
    pub fn any_dead_of(&self, kind: JointKind) -> bool {
        self.dead
            .iter()
            .zip(&JOINTS)
            .any(|(&d, j)| d && j.kind == kind)
    }

    /// The leg drives found dead, by joint index.
    pub fn dead(&self) -> &[bool; NUM_POSITION_JOINTS] {
        &self.dead
    }

    /// Starts over, as at start-up (a reset).
    pub fn clear(&mut self) {
        *self = Self::new();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{FrameLimits, SensorFrame};
    use crate::layout::{JointKind, Leg, NUM_JOINTS, WALKING_POSE_RAD, joint_index};
    use crate::status::Status;
    use crate::time::Instant;

    const CALF: usize = joint_index(JointKind::Lower, Leg::FL);

    fn asked(target: [f32; NUM_JOINTS]) -> ActuatorFrame {
        ActuatorFrame {
            seq: 0,
            position_target_rad: core::array::from_fn(|i| target[i]),
            wheel_velocity_target_rad_s: [0.0; 4],
            kp_nm_rad: JOINTS.map(|j| j.kp_nm_rad),
            kd_nm_s_rad: JOINTS.map(|j| j.kd_nm_s_rad),
            status: Status::running(crate::layout::LocomotionMode::Walking),
        }
    }

    /// The tick a drive that gives nothing from the start is found in: the first ticks fill the
    /// remembered commands, the next starve.
    const FIRST_FOUND: u32 = DRIVE_COMMANDS_KEPT as u32 + DRIVE_DEAD_TICKS as u32 - 1;

    /// Runs `ticks` ticks with the calf 0.3 rad off its target, reporting `given(wanted)`.
    fn run(ticks: u32, given: impl Fn(f32) -> f32) -> (DriveCheck, Option<u32>) {
        run_closing(ticks, 0.0, given)
    }

    /// [`run`], the calf moving towards its target at `closing_rad_s`.
    fn run_closing(
        ticks: u32,
        closing_rad_s: f32,
        given: impl Fn(f32) -> f32,
    ) -> (DriveCheck, Option<u32>) {
        let mut check = DriveCheck::new();
        let target = WALKING_POSE_RAD;
        let mut q = WALKING_POSE_RAD;
        q[CALF] += 0.3;
        let spec = JOINTS[CALF];
        let wanted = spec.drive_torque_nm(target[CALF], spec.kp_nm_rad, 0.0, q[CALF], 0.0);
        let mut found = None;
        for k in 0..ticks {
            let mut f = SensorFrame::resting(k, Instant::from_micros(20_000 * u64::from(k)), q);
            f.joint_torque_nm[CALF] = given(wanted);
            f.joint_velocity_rad_s[CALF] = -closing_rad_s;
            let v = ValidFrame::new(&f, None, &FrameLimits::DEFAULT).expect("a valid frame");
            if check.update(&v) && found.is_none() {
                found = Some(k);
            }
            check.remember(&asked(target));
        }
        (check, found)
    }

    #[test]
    fn a_drive_that_gives_nothing_is_dead_after_its_dead_ticks() {
        let (check, found) = run(10, |_| 0.0);
        assert_eq!(found, Some(FIRST_FOUND));
        assert!(check.dead()[CALF]);
        assert_eq!(check.dead().iter().filter(|&&d| d).count(), 1);
    }

    #[test]
    fn a_healthy_drive_with_a_noisy_or_lagging_reading_is_not() {
        assert_eq!(run(50, |w| w - 2.0).1, None);
        assert_eq!(run(50, |w| 0.3 * w).1, None);
    }

    #[test]
    fn a_drive_that_pushes_hard_the_other_way_is_alive() {
        // A late frame's reading answers an older command.
        assert_eq!(run(10, |w| -0.5 * w).1, None);
        assert_eq!(run(10, |w| -0.1 * w).1, Some(FIRST_FOUND));
    }

    #[test]
    fn a_joint_closing_on_its_target_fast_is_not_judged() {
        // Its damping cancels the stiffness: the reading is small, the drive healthy.
        let fast = DRIVE_CLOSING_RATE_RAD_S + 1.0;
        assert_eq!(run_closing(20, fast, |_| 0.0).1, None);
        // At the rates the frame's noise gives, or sagging away, it is judged.
        assert_eq!(run_closing(10, 1.5, |_| 0.0).1, Some(FIRST_FOUND));
        assert_eq!(run_closing(10, -3.0, |_| 0.0).1, Some(FIRST_FOUND));
    }

    #[test]
    fn a_drive_asked_for_little_is_not_judged() {
        let mut check = DriveCheck::new();
        let q = WALKING_POSE_RAD;
        for k in 0..10 {
            let f = SensorFrame::resting(k, Instant::from_micros(20_000 * u64::from(k)), q);
            let v = ValidFrame::new(&f, None, &FrameLimits::DEFAULT).expect("a valid frame");
            assert!(
                !check.update(&v),
                "tick {k}: at its target, nothing is asked"
            );
            check.remember(&asked(q));
        }
    }

    #[test]
    fn a_dead_drive_stays_dead_until_cleared() {
        let (mut check, _) = run(8, |_| 0.0);
        assert!(check.any_dead());
        check.clear();
        assert!(!check.any_dead());
    }
}
