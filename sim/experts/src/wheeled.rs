//! The analytic wheeled driver: the reference's four-wheel steering (REFERENCE 3.2: per wheel
//! `v = (vx - wz y, vy + wz x)`, steering `atan2`, speed `|v| / r`) plus, on slopes, a thigh lean of
//! [`LEAN_PER_PITCH`] times the base pitch and a hip abduction of [`ABDUCTION_PER_ROLL`] times the
//! base roll ([`add_slope_posture`]). It proved the wheel physics before any training, and the
//! wheeled teacher is its clone ([`AnalyticDriver`] labels in the teacher's action space). Not part of
//! the controller.

use controller::frame::ActuatorFrame;
use controller::layout::{
    ActionKind, JOINTS, JointKind, LEGS, LocomotionMode, NUM_JOINTS, NUM_LEGS, NUM_POSITION_JOINTS,
    NUM_WHEELS, WHEEL_SPEED_SCALE_RAD_S, WHEELED_ACTION_SCALE, WHEELED_POSE_RAD,
    WHEELED_POSITION_JOINTS, WHEELED_STEERING_SCALE, joint_index,
};
use rapier3d::math::Vector;

use crate::Labeller;

use sim_core::env::VecEnv;
use sim_core::robot::RobotModel;
use sim_core::spawn::{actuator_frame, posture};

/// How far the thighs lean per radian of base pitch: nose-up pitch leans the body forward over the
/// wheels (positive thigh angle puts the knees behind the hips). On the 0.4 slope the loaded robot's
/// centre of mass, 0.65 m up, leaves 4 degrees of tipping margin, which the thighs' PD compliance uses
/// up; the wheeled policy learns this posture control (paper section 3.3), the scripted driver has it
/// written in.
pub const LEAN_PER_PITCH: f32 = 1.0;
/// Largest lean, rad.
pub const MAX_LEAN_RAD: f32 = 0.5;
/// How far every hip abducts per radian of base roll, either way round: on a side slope the stance
/// widens and the body sinks between the wheels, which keeps the driver from rolling over while it
/// crabs across the steepest slopes (`docs/design.md`, "Cloning data").
pub const ABDUCTION_PER_ROLL: f32 = 1.5;
/// Largest abduction, rad.
pub const MAX_ABDUCTION_RAD: f32 = 0.5;

/// Adds the slope posture to joint targets `t`: the thighs lean by [`LEAN_PER_PITCH`] times the base
/// pitch (rad, nose up positive) and every hip abducts by [`ABDUCTION_PER_ROLL`] times the magnitude of
/// the base roll (rad). Returns the thigh lean, rad.
pub fn add_slope_posture(t: &mut [f32; NUM_JOINTS], pitch_rad: f32, roll_rad: f32) -> f32 {
    let lean = (LEAN_PER_PITCH * pitch_rad).clamp(-MAX_LEAN_RAD, MAX_LEAN_RAD);
    let abduction = (ABDUCTION_PER_ROLL * roll_rad.abs()).min(MAX_ABDUCTION_RAD);
    for leg in LEGS {
        t[joint_index(JointKind::Upper1, leg)] += lean;
        // Abduction is positive on the left hips, negative on the right (the postures' convention).
        t[joint_index(JointKind::Hip, leg)] += if leg.is_left() { abduction } else { -abduction };
    }
    lean
}

/// Base pitch (nose up positive) and roll, rad, from the projected gravity (unit, body frame).
pub fn pitch_roll_rad(projected_gravity: [f32; 3]) -> (f32, f32) {
    let [gx, gy, gz] = projected_gravity;
    ((-gx).clamp(-1.0, 1.0).asin(), (-gy).atan2(-gz))
}

/// Analytic four-wheel steering around the wheeled posture.
#[derive(Clone, Debug)]
pub struct AnalyticDriver {
    /// Wheel contact points in the base frame (x, y), m, per leg.
    wheel_xy_m: [[f32; 2]; NUM_LEGS],
    /// Wheel radius, m.
    wheel_radius_m: f32,
}

impl AnalyticDriver {
    /// The driver for `model`'s wheeled posture.
    pub fn new(model: &RobotModel) -> Self {
        let balls = model.contact_balls(&posture(LocomotionMode::Wheeled));
        let wheels = &balls[NUM_LEGS..];
        let wheel_xy_m = core::array::from_fn(|l| [wheels[l].0.x, wheels[l].0.y]);
        Self {
            wheel_xy_m,
            wheel_radius_m: wheels[0].1,
        }
    }

    /// Joint targets for body velocity `(vx, vy)` m/s and yaw rate `wz` rad/s: per wheel
    /// `v = (vx - wz y, vy + wz x)`, steering `atan2(v_y, v_x)` folded into +-pi/2 by reversing the
    /// wheel, wheel speed `|v| / r`.
    pub fn targets(&self, vx: f32, vy: f32, wz: f32) -> [f32; NUM_JOINTS] {
        let mut t = posture(LocomotionMode::Wheeled);
        for (l, leg) in LEGS.iter().enumerate() {
            let [x, y] = self.wheel_xy_m[l];
            let v = Vector::new(vx - wz * y, vy + wz * x, 0.0);
            let speed = v.length();
            let (mut steer, mut s) = if speed < 1e-4 {
                (0.0, 0.0)
            } else {
                (v.y.atan2(v.x), speed)
            };
            if steer > core::f32::consts::FRAC_PI_2 {
                steer -= core::f32::consts::PI;
                s = -s;
            } else if steer < -core::f32::consts::FRAC_PI_2 {
                steer += core::f32::consts::PI;
                s = -s;
            }
            let steer_joint = joint_index(JointKind::Upper2, *leg);
            let (lo, hi) = JOINTS[steer_joint].soft_limits_rad();
            t[steer_joint] = steer.clamp(lo, hi);
            let wheel = joint_index(JointKind::Wheel, *leg);
            let lim = JOINTS[wheel].velocity_limit_rad_s;
            t[wheel] = (s / self.wheel_radius_m).clamp(-lim, lim);
        }
        t
    }

    /// The actuator frame for [`Self::targets`].
    pub fn frame(&self, vx: f32, vy: f32, wz: f32) -> ActuatorFrame {
        actuator_frame(&self.targets(vx, vy, wz), LocomotionMode::Wheeled)
    }

    /// [`Self::frame`] with the slope posture ([`add_slope_posture`]) for the base `pitch_rad` (nose
    /// up positive) and `roll_rad`, and the calves folded by as much as the thighs lean.
    pub fn frame_on_slope(
        &self,
        vx: f32,
        vy: f32,
        wz: f32,
        pitch_rad: f32,
        roll_rad: f32,
    ) -> ActuatorFrame {
        let mut t = self.targets(vx, vy, wz);
        let lean = add_slope_posture(&mut t, pitch_rad, roll_rad);
        for leg in LEGS {
            // Keep the folded calves' absolute angle, or the lean swings the feet into the slope.
            t[joint_index(JointKind::Lower, leg)] -= lean;
        }
        actuator_frame(&t, LocomotionMode::Wheeled)
    }
}

/// Offset of the projected gravity (body frame, unit) in the wheeled teacher's observation.
fn projected_gravity_offset() -> usize {
    ActionKind::Wheeled
        .terms()
        .iter()
        .take_while(|t| t.name != "projected_gravity")
        .map(|t| t.dim)
        .sum()
}

/// The analytic driver's action in the wheeled teacher's raw action space (hips, thighs, steering,
/// then wheels; REFERENCE 3.1) for the command `(vx m/s, vy m/s, yaw rate rad/s)` and the base's
/// projected gravity (from which the pitch, nose up positive, and the roll are read).
pub fn analytic_action(
    driver: &AnalyticDriver,
    command: [f32; 3],
    projected_gravity: [f32; 3],
) -> [f32; 16] {
    let mut t = driver.targets(command[0], command[1], command[2]);
    let (pitch_rad, roll_rad) = pitch_roll_rad(projected_gravity);
    // The teacher's mapping holds the calves at the wheeled pose's; the lean is not folded into them.
    add_slope_posture(&mut t, pitch_rad, roll_rad);
    let mut a = [0.0; 16];
    for (i, &j) in WHEELED_POSITION_JOINTS.iter().enumerate() {
        let scale = if JOINTS[j].kind == JointKind::Upper2 {
            WHEELED_STEERING_SCALE
        } else {
            WHEELED_ACTION_SCALE
        };
        a[i] = (t[j] - WHEELED_POSE_RAD[j]) / scale;
    }
    for w in 0..NUM_WHEELS {
        a[WHEELED_POSITION_JOINTS.len() + w] = t[NUM_POSITION_JOINTS + w] / WHEEL_SPEED_SCALE_RAD_S;
    }
    a
}

impl Labeller for AnalyticDriver {
    fn kind(&self) -> ActionKind {
        ActionKind::Wheeled
    }

    /// [`analytic_action`] for every environment of a wheeled teacher's `VecEnv`, from its command
    /// and the projected gravity of its observation.
    fn label(&mut self, env: &VecEnv) -> Vec<f32> {
        let g = projected_gravity_offset();
        env.commands()
            .iter()
            .zip(env.observations().chunks(env.obs_dim()))
            .flat_map(|(c, o)| analytic_action(self, *c, [o[g], o[g + 1], o[g + 2]]))
            .collect()
    }
}
