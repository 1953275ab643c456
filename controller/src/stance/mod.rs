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
mod support;

pub use kinematics::{
    CONTACT_FORCE_THRESHOLD_N, FOOT_RADIUS_M, NOMINAL_COM_M, WHEEL_RADIUS_M, foot_centre_m,
    support_points, wheel_centre_m,
};
pub use polygon::{MAX_CONTACTS, NO_SUPPORT_MARGIN_M, support_margin_m};
pub use support::{Stance, SupportSet, TickStance, evaluate};
