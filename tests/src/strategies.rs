//! proptest strategies: plausible frames (valid most of the time) and hostile ones (any bits).

use controller::frame::{Command, Imu, ModeRequest, SensorFrame};
use controller::layout::{HEIGHT_SCAN_NX, HEIGHT_SCAN_NY, JOINTS, LocomotionMode, NUM_JOINTS};
use controller::time::Instant;
use proptest::prelude::*;

/// Any f32 at all: NaN, infinities, subnormals, huge values, with extra weight on the specials.
pub fn any_f32() -> impl Strategy<Value = f32> + Clone {
    prop_oneof![
        4 => -10.0f32..10.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => any::<f32>(),
        1 => prop_oneof![Just(1e30f32), Just(-1e30f32), Just(f32::MIN_POSITIVE), Just(-0.0f32)],
    ]
}

/// A value in `[lo, hi]`, replaced by [`any_f32`] with probability `1/bad_one_in`.
pub fn mostly_in(lo: f32, hi: f32, bad_one_in: u32) -> impl Strategy<Value = f32> + Clone {
    prop_oneof![bad_one_in => lo..=hi, 1 => any_f32()]
}

fn arr<const N: usize>(s: impl Strategy<Value = f32>) -> impl Strategy<Value = [f32; N]> {
    proptest::collection::vec(s, N).prop_map(|v| v.try_into().expect("length N"))
}

/// Joint positions inside the hard limits (wheels: any angle), with occasional garbage.
pub fn joint_positions(bad_one_in: u32) -> impl Strategy<Value = [f32; NUM_JOINTS]> {
    let per_joint: Vec<_> = JOINTS
        .iter()
        .map(|j| {
            let (lo, hi) = if j.is_position() {
                (j.lower_rad, j.upper_rad)
            } else {
                (-100.0, 100.0)
            };
            mostly_in(lo, hi, bad_one_in).boxed()
        })
        .collect();
    per_joint.prop_map(|v| v.try_into().expect("20 joints"))
}

/// A sensor frame whose fields are mostly plausible; each float is garbage with probability
/// `1/bad_one_in`, and the stamp is arbitrary.
pub fn sensor_frame(bad_one_in: u32) -> impl Strategy<Value = SensorFrame> {
    let imu = (
        arr::<3>(mostly_in(-5.0, 5.0, bad_one_in)),
        arr::<3>(mostly_in(-30.0, 30.0, bad_one_in)),
        arr::<3>(mostly_in(-1.0, 1.0, bad_one_in)),
    )
        .prop_map(|(w, a, g)| {
            // Normalise the plausible gravity vectors, keep the garbage ones as they are.
            let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            let g = if n.is_finite() && n > 0.1 {
                g.map(|x| x / n)
            } else {
                g
            };
            Imu {
                angular_velocity_rad_s: w,
                linear_acceleration_m_s2: a,
                projected_gravity: g,
            }
        });
    let joints = (
        joint_positions(bad_one_in),
        arr::<NUM_JOINTS>(mostly_in(-20.0, 20.0, bad_one_in)),
        arr::<NUM_JOINTS>(mostly_in(-200.0, 200.0, bad_one_in)),
    );
    let contacts = (
        arr::<4>(mostly_in(0.0, 1500.0, bad_one_in)),
        arr::<4>(mostly_in(0.0, 1500.0, bad_one_in)),
    );
    let scan = proptest::collection::vec(
        mostly_in(-1.0, 3.0, bad_one_in),
        HEIGHT_SCAN_NX * HEIGHT_SCAN_NY,
    );
    (
        any::<u32>(),
        any::<u64>(),
        imu,
        arr::<3>(mostly_in(-2.0, 2.0, bad_one_in)),
        joints,
        contacts,
        scan,
    )
        .prop_map(|(seq, t, imu, v, (q, qd, tau), (feet, wheels), scan)| {
            let mut height_scan_m = [[0.0; HEIGHT_SCAN_NX]; HEIGHT_SCAN_NY];
            height_scan_m.as_flattened_mut().copy_from_slice(&scan);
            SensorFrame {
                seq,
                time: Instant::from_micros(t),
                imu,
                base_linear_velocity_m_s: v,
                joint_position_rad: q,
                joint_velocity_rad_s: qd,
                joint_torque_nm: tau,
                foot_contact_force_n: feet,
                wheel_contact_force_n: wheels,
                height_scan_m,
            }
        })
}

/// A locomotion mode.
pub fn mode() -> impl Strategy<Value = LocomotionMode> {
    prop_oneof![Just(LocomotionMode::Wheeled), Just(LocomotionMode::Walking)]
}

/// A mode request: either mode pinned, or the robot's own choice.
pub fn mode_request() -> impl Strategy<Value = ModeRequest> {
    prop_oneof![
        Just(ModeRequest::Wheeled),
        Just(ModeRequest::Walking),
        Just(ModeRequest::Auto)
    ]
}

/// A command, mostly inside the envelope, sometimes garbage.
pub fn command(bad_one_in: u32) -> impl Strategy<Value = Command> {
    (
        mostly_in(-2.5, 2.5, bad_one_in),
        mostly_in(-1.5, 1.5, bad_one_in),
        mostly_in(-2.5, 2.5, bad_one_in),
        mode_request(),
        any::<bool>(),
        prop::bool::weighted(0.05),
    )
        .prop_map(|(vx, vy, w, m, stop, reset)| Command {
            vx_m_s: vx,
            vy_m_s: vy,
            yaw_rate_rad_s: w,
            requested_mode: m,
            stop,
            reset,
        })
}
