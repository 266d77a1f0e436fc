//! Kinematics of the platform (Section 2.1), the sliders (2.2) and the links (2.3), and the
//! forward kinematics and Jacobian built on them.

pub mod forward;
pub mod inverse;
pub mod platform;

pub use forward::{
    FkOptions, FkSolution, ForwardKinematicsError, Singularity, forward_kinematics, jacobian, singularity,
};
pub use inverse::{
    IkError, Kinematics, LegMotion, LinkModel, UnreachableLeg, inverse_kinematics,
    inverse_kinematics_position,
};
pub use platform::{PlatformMotion, PoseState};
