//! Static stability: is the robot supported by its contacts right now, and by how much?
//!
//! The support polygon is the convex hull of the touching contacts (feet in walking, knee wheels in
//! wheeled mode, whichever touch during a transformation) projected on the plane normal to gravity;
//! the stance margin is the signed distance of the projected centre of mass to its boundary, positive
//! inside. Closed form, no solver, no allocation: `tests/tests/stance_oracle.rs` checks it against a
//! friction-cone feasibility SOCP solved by clarabel, which never enters this crate.
//!
//! Contact positions come from [`kinematics`], whose constants a test checks against the URDF.

pub mod kinematics;
mod polygon;

pub use kinematics::{
    CONTACT_FORCE_THRESHOLD_N, NOMINAL_COM_M, foot_centre_m, support_points, wheel_centre_m,
};
pub use polygon::{MAX_CONTACTS, NO_SUPPORT_MARGIN_M, support_margin_m};

use crate::frame::SensorFrame;

/// Which contacts count as support.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SupportSet {
    /// The feet that touch (walking).
    Feet,
    /// The knee wheels that touch (wheeled).
    Wheels,
    /// Every foot and wheel that touches (during a transformation).
    Any,
}

/// The stance of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stance {
    /// Signed margin of the centre of mass to the support polygon's boundary, m (positive inside;
    /// [`NO_SUPPORT_MARGIN_M`] without any contact).
    pub margin_m: f32,
    /// Number of contacts in the polygon.
    pub contacts: u8,
}

/// The stance of `frame` with the contacts of `set`, for the nominal centre of mass. The frame must
/// have been validated (finite joint angles and gravity direction); a degenerate gravity direction
/// gives [`NO_SUPPORT_MARGIN_M`].
pub fn evaluate(frame: &SensorFrame, set: SupportSet) -> Stance {
    let mut points = [[0.0f32; 3]; MAX_CONTACTS];
    let n = support_points(frame, set, &mut points);
    let g = frame.imu.projected_gravity;
    let up = [-g[0], -g[1], -g[2]];
    Stance {
        margin_m: support_margin_m(&points[..n], NOMINAL_COM_M, up),
        contacts: n as u8,
    }
}
