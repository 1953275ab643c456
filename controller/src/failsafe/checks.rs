//! The separate checks that fill [`FaultFlags`], with every threshold and the reason for its value.
//! Each check reads one thing; the ones that need persistence keep their own timer.

use super::{Condition, FaultFlags};
use crate::frame::{SensorFrame, ValidFrame};
use crate::layout::{ACTION_CLIP, MAX_ACTION_DIM, NUM_JOINTS, NUM_POSITION_JOINTS};
use crate::time::{Duration, Instant};

/// Tilt over the ground (the angle between body z and the vertical, the body's pitch measured from
/// the ground's under the height scan, [`crate::ground::ground_pitch_rad`]) that raises a warning,
/// rad (17 deg): beyond the steepest slope of the training terrains (0.4 rise, 22 deg, seen across
/// the body diagonal at about 16 deg) only when something is off.
pub const TILT_WARN_RAD: f32 = 0.3;
/// Tilt over the ground that stops the robot, rad (34 deg): halfway from the warning to the point
/// where the loaded robot's centre of mass leaves the wheel track (atan(0.30 / 0.31 m) = 44 deg
/// sideways). Roll is measured from the vertical: the ground's pitch is the only part taken out.
pub const TILT_STOP_RAD: f32 = 0.6;
/// Tilt from the vertical that stops the robot whatever the ground, rad (46 deg): a base pitched
/// with a flight of 0.23 m risers (0.69 rad) by the walking expert's 0.5 rad, with 0.3 rad to spare;
/// beyond it, less than 0.2 rad is left before [`TILT_FALLEN_RAD`].
pub const TILT_ABSOLUTE_STOP_RAD: f32 = 0.8;
/// Tilt at which the robot counts as fallen, rad (57 deg): the training environments' termination
/// threshold (`sim_core::env::EnvConfig::max_tilt_rad`).
pub const TILT_FALLEN_RAD: f32 = 1.0;
/// Angular rate (norm of the gyro vector) that raises a warning, rad/s: above what the policies show
/// on the training terrains with the REFERENCE 6 disturbances (a warning: it stops nothing).
pub const ANGULAR_RATE_WARN_RAD_S: f32 = 1.5;
/// Angular rate that stops the robot, rad/s: a tumble, not a gait.
pub const ANGULAR_RATE_STOP_RAD_S: f32 = 4.0;
/// A position joint further than this from last tick's target is not following, rad: above the lag of
/// a thigh at full torque under kp 500 (200 N m / 500 = 0.4 rad), below the 0.65 rad of a wheeled-mode
/// calf whose drive has died and whose foot has dropped onto the ground (`sim/core/tests/safety.rs`).
pub const TRACKING_ERROR_LIMIT_RAD: f32 = 0.5;
/// ... for at least this long: longer than a swing phase's transient (about 0.3 s).
pub const TRACKING_ERROR_TIME: Duration = Duration::from_millis(500);
/// Share of the policy's outputs at the action clip that counts as saturated: half of them. The
/// check needs no persistence time: a trained policy's raw actions are of order one against the
/// clip's 10, and a saturated output is rejected in its tick like a non-finite one.
pub const SATURATION_FRACTION: f32 = 0.5;

/// The cosine of the tilt in `frame` (1 upright, 0 on its side, below 0 upside down); 1 for a
/// degenerate gravity vector, which validation rejects before this is called.
pub fn cos_tilt(frame: &SensorFrame) -> f32 {
    let g = frame.imu.projected_gravity;
    let norm = libm::sqrtf(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    if norm > 0.5 { -g[2] / norm } else { 1.0 }
}

/// The cosine of the tilt over ground pitched by `ground_pitch_rad` (nose up positive): `cos(roll)
/// cos(pitch + ground pitch)` for the body's roll and pitch (positive nose down), from the frame's
/// gravity alone; [`cos_tilt`] for a body pitched to within 0.1 rad of 90 deg (its x axis about
/// vertical), where the split into roll and pitch is lost.
pub fn cos_tilt_over_ground(frame: &SensorFrame, ground_pitch_rad: f32) -> f32 {
    let g = frame.imu.projected_gravity;
    let norm = libm::sqrtf(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    if norm <= 0.5 {
        return 1.0;
    }
    let [gx, gy, gz] = [g[0] / norm, g[1] / norm, g[2] / norm];
    // gravity in the body = (sin p, -sin r cos p, -cos r cos p); the body's z in the heading frame
    // = (cos r sin p, -sin r, cos r cos p).
    let cos_p = libm::sqrtf((1.0 - gx * gx).max(0.0));
    if cos_p < 0.1 {
        return -gz;
    }
    let body_z = [-gz * gx / cos_p, gy / cos_p, -gz];
    // The vertical of ground that rises ahead at the pitch: tipped back toward -x.
    let normal = [
        -libm::sinf(ground_pitch_rad),
        0.0,
        libm::cosf(ground_pitch_rad),
    ];
    body_z[0] * normal[0] + body_z[2] * normal[2]
}

/// Tilt and angular-rate checks of a validated frame.
pub fn check_attitude(frame: &ValidFrame<'_>, flags: &mut FaultFlags) {
    let frame = frame.frame();
    let c = cos_tilt(frame);
    let over_ground = cos_tilt_over_ground(frame, crate::ground::ground_pitch_rad(frame));
    if over_ground < libm::cosf(TILT_WARN_RAD) {
        flags.raise(Condition::TiltHigh);
    }
    if over_ground < libm::cosf(TILT_STOP_RAD) || c < libm::cosf(TILT_ABSOLUTE_STOP_RAD) {
        flags.raise(Condition::TiltExcessive);
    }
    if c < libm::cosf(TILT_FALLEN_RAD) {
        flags.raise(Condition::Fallen);
    }
    let w = frame.imu.angular_velocity_rad_s;
    let rate = libm::sqrtf(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    if rate > ANGULAR_RATE_WARN_RAD_S {
        flags.raise(Condition::AngularRateHigh);
    }
    if rate > ANGULAR_RATE_STOP_RAD_S {
        flags.raise(Condition::AngularRateExcessive);
    }
}

/// A timer for a condition that must persist: raised once its cause has been present for `after`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Persistence {
    after: Duration,
    since: Option<Instant>,
}

impl Persistence {
    /// A timer that fires after `after` of continuous presence.
    pub const fn new(after: Duration) -> Self {
        Self { after, since: None }
    }

    /// Updates with whether the cause is `present` at `now`; returns whether the condition holds.
    pub fn update(&mut self, now: Instant, present: bool) -> bool {
        if !present {
            self.since = None;
            return false;
        }
        let since = *self.since.get_or_insert(now);
        now.checked_since(since)
            .is_some_and(|d| d.total_micros() >= self.after.total_micros())
    }

    /// Forgets the cause.
    pub fn clear(&mut self) {
        self.since = None;
    }
}

/// The stance check: a negative support margin (`margin_m`, m) where static support is expected
/// (`support_expected`: wheeled mode, or at rest, and no transformation running) raises
/// [`Condition::StanceMargin`].
pub fn check_stance(margin_m: f32, support_expected: bool, flags: &mut FaultFlags) {
    if support_expected && margin_m < 0.0 {
        flags.raise(Condition::StanceMargin);
    }
}

/// Whether any position joint of a validated frame is further than `limit_rad` from `targets_rad`
/// (the fail-safe's [`TRACKING_ERROR_LIMIT_RAD`], which a transformation's abort uses too).
pub fn tracking_error_present(
    frame: &ValidFrame<'_>,
    targets_rad: &[f32; NUM_JOINTS],
    limit_rad: f32,
) -> bool {
    frame.frame().joint_position_rad[..NUM_POSITION_JOINTS]
        .iter()
        .zip(&targets_rad[..NUM_POSITION_JOINTS])
        .any(|(q, t)| (q - t).abs() > limit_rad)
}

/// Whether at least [`SATURATION_FRACTION`] of the first `dim` raw outputs sit at the action clip.
pub fn saturation_present(raw: &[f32; MAX_ACTION_DIM], dim: usize) -> bool {
    let dim = dim.min(MAX_ACTION_DIM);
    let at_clip = raw
        .iter()
        .take(dim)
        .filter(|a| a.abs() >= ACTION_CLIP)
        .count();
    dim > 0 && at_clip as f32 >= SATURATION_FRACTION * dim as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::WALKING_POSE_RAD;

    fn tilted(angle_rad: f32) -> SensorFrame {
        let mut f = SensorFrame::resting(0, Instant::ZERO, WALKING_POSE_RAD);
        f.imu.projected_gravity = [libm::sinf(angle_rad), 0.0, -libm::cosf(angle_rad)];
        f
    }

    #[test]
    fn tilt_thresholds_are_ordered_and_each_fires() {
        for (angle, expect) in [
            (0.2, [false, false, false]),
            (0.4, [true, false, false]),
            (0.8, [true, true, false]),
            (1.2, [true, true, true]),
        ] {
            let mut flags = FaultFlags::default();
            let frame = tilted(angle);
            let valid = ValidFrame::new(&frame, None, &crate::frame::FrameLimits::DEFAULT)
                .expect("a tilted resting frame is valid");
            check_attitude(&valid, &mut flags);
            assert_eq!(
                [flags.tilt_high, flags.tilt_excessive, flags.fallen],
                expect,
                "{angle}"
            );
        }
    }

    /// A frame pitched by `pitch_rad` (nose down positive) and rolled by `roll_rad` over ground
    /// rising ahead at `slope` (rise per run).
    fn pitched_over(pitch_rad: f32, roll_rad: f32, slope: f32) -> SensorFrame {
        let mut f = SensorFrame::resting(0, Instant::ZERO, WALKING_POSE_RAD);
        let (sp, cp) = (libm::sinf(pitch_rad), libm::cosf(pitch_rad));
        let (sr, cr) = (libm::sinf(roll_rad), libm::cosf(roll_rad));
        f.imu.projected_gravity = [sp, -sr * cp, -cr * cp];
        for (k, h) in f.height_scan_m.as_flattened_mut().iter_mut().enumerate() {
            *h = 0.55 - slope * crate::layout::height_scan_point_m(k)[0];
        }
        f
    }

    fn tilt_flags(frame: &SensorFrame) -> [bool; 3] {
        let mut flags = FaultFlags::default();
        let valid = ValidFrame::new(frame, None, &crate::frame::FrameLimits::DEFAULT)
            .expect("a tilted resting frame is valid");
        check_attitude(&valid, &mut flags);
        [flags.tilt_high, flags.tilt_excessive, flags.fallen]
    }

    #[test]
    fn the_tilt_is_measured_from_the_ground_s_pitch_and_the_vertical_s_roll() {
        let flight = 0.18 / 0.28; // 0.57 rad
        // Pitched nose up with a flight: no warning; the same pitch on flat ground warns.
        assert_eq!(tilt_flags(&pitched_over(-0.5, 0.0, flight)), [false; 3]);
        assert_eq!(
            tilt_flags(&pitched_over(-0.5, 0.0, 0.0)),
            [true, false, false]
        );
        // Nose down on a flight that rises ahead: 0.3 rad from the vertical is 0.87 from the
        // ground, a stop.
        assert_eq!(
            tilt_flags(&pitched_over(0.3, 0.0, flight)),
            [true, true, false]
        );
        // Roll is from the vertical, whatever the ground's pitch.
        assert_eq!(
            tilt_flags(&pitched_over(-0.57, 0.65, flight)),
            [true, true, false]
        );
        assert_eq!(
            tilt_flags(&pitched_over(-0.57, 0.4, flight)),
            [true, false, false]
        );
        // A scan that looks steeper than any stairs (a wall): the pitch it explains stops at
        // 0.7 rad, and 0.8 rad from the vertical stops the robot whatever the ground.
        assert_eq!(tilt_flags(&pitched_over(-0.75, 0.0, 3.0)), [false; 3]);
        assert_eq!(
            tilt_flags(&pitched_over(-0.85, 0.0, 3.0)),
            [false, true, false]
        );
        // On flat ground the thresholds are those of the vertical.
        for angle in [0.2f32, 0.4, 0.8, 1.2] {
            assert_eq!(
                tilt_flags(&pitched_over(angle, 0.0, 0.0)),
                tilt_flags(&tilted(angle)),
                "{angle}"
            );
        }
    }

    #[test]
    fn persistence_needs_continuous_presence() {
        let mut p = Persistence::new(Duration::from_millis(100));
        assert!(!p.update(Instant::from_millis(0), true));
        assert!(!p.update(Instant::from_millis(60), true));
        assert!(!p.update(Instant::from_millis(80), false));
        assert!(!p.update(Instant::from_millis(100), true));
        assert!(p.update(Instant::from_millis(200), true));
    }
}
