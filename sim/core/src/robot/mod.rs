//! The wheelchair robot: its model read from URDF, and its rapier3d multibody.

mod build;
mod model;
mod state;

pub use build::{
    ColliderRole, MassRandomisation, ROBOT_FRICTION, ROBOT_GROUP, RobotHandles, TERRAIN_GROUP,
    WHEEL_ROTOR_INERTIA_KGM2, build_robot, locked_in_walking_model,
};
pub use model::{BodyModel, ColliderModel, JointModel, RobotModel, ShapeModel, default_urdf_path};
pub use state::{JointFault, apply_motors, joint_state, set_robot_state};
