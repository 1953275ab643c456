//! A seat accelerometer: the specific force at the chair's seat, sampled at every physics step
//! (`docs/design.md`, "Ride comfort"). What ISO 2631-1 asks to be measured under a seated person;
//! differentiating the passenger's position twice at the 50 Hz control rate (the paper's sway
//! analysis) sees nothing above 25 Hz and amplifies the sampling's noise.

use rapier3d::dynamics::RigidBody;
use rapier3d::math::Vector;

use crate::closed_loop::rpy;

/// The seat's surface in the base frame, m: the top of the chair's seat cushion in the robot's URDF
/// (a 0.06 m thick box centred 0.20 m above the base origin), under the passenger's centre of mass
/// (`sim/core/tests/seat.rs` checks it against the model).
pub const SEAT_POINT_BASE_M: [f32; 3] = [0.0, 0.0, 0.23];

/// One physics step's reading.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SeatSample {
    /// Specific force (acceleration minus gravity) at the seat point in the base frame (x forward,
    /// y left, z up), m/s^2: `(0, 0, 9.81)` at rest on level ground.
    pub specific_force_m_s2: [f32; 3],
    /// The seat's roll and pitch from level, rad (Z-Y-X angles of the base).
    pub roll_pitch_rad: [f32; 2],
}

/// The accelerometer's state: the seat point's last velocity and the samples not yet taken.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SeatAccelerometer {
    last_velocity_m_s: Option<Vector>,
    samples: Vec<SeatSample>,
}

impl SeatAccelerometer {
    /// An accelerometer with no reading yet: its first sample comes one physics step after the
    /// first [`Self::sample`] (a difference needs two velocities).
    pub fn new() -> Self {
        Self::default()
    }

    /// Reads the base `body` after a physics step of `dt_s` under `gravity_m_s2`: the seat point's
    /// velocity difference over the step is its acceleration.
    pub fn sample(&mut self, body: &RigidBody, gravity_m_s2: Vector, dt_s: f32) {
        let pose = body.position();
        let point = pose.transform_point(Vector::from_array(SEAT_POINT_BASE_M));
        let velocity = body.velocity_at_point(point);
        if let Some(last) = self.last_velocity_m_s {
            let acceleration = (velocity - last) / dt_s;
            let force = pose.rotation.inverse() * (acceleration - gravity_m_s2);
            let [roll, pitch, _] = rpy(pose.rotation);
            self.samples.push(SeatSample {
                specific_force_m_s2: force.to_array(),
                roll_pitch_rad: [roll, pitch],
            });
        }
        self.last_velocity_m_s = Some(velocity);
    }

    /// The samples since the last call, oldest first.
    pub fn take(&mut self) -> Vec<SeatSample> {
        std::mem::take(&mut self.samples)
    }

    /// Forgets the last velocity (after the robot was moved: a teleport is no acceleration).
    pub fn restart(&mut self) {
        self.last_velocity_m_s = None;
    }
}
