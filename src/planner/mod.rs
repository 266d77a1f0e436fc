//! Waypoint planner building blocks.
//!
//! [`profile`] holds the in-house one-dimensional rest-to-rest motion
//! profiles (trapezoidal and jerk-limited "double S"), the helper that
//! synchronises several axes to one common duration, and the error type.
//! Everything in here is pure math: no I/O, no allocation on the success path.
//!
//! The public types are re-exported here, so `hexaslide::planner::Trapezoid`
//! and `hexaslide::planner::profile::Trapezoid` name the same type.

pub mod blend;
pub mod check;
pub mod geometry;
pub mod path;
pub mod plan;
pub mod profile;
pub mod rapid;
pub mod sampling;
pub mod timing;
pub mod trajectory;
pub mod types;

pub use profile::{
    AxisLimits, AxisProfile, JerkLimited, Limit, MotionProfile, ProfileError, STRETCH_REL_TOL, State,
    Synchronized, Synchronized6, Trapezoid,
};
pub use trajectory::{
    Binding, LimitSource, Move, PathInput, PathLimits, Phase, PhaseKind, Piece, PieceKind, Trajectory,
    TrajectoryError, Waypoint, plan_trajectory,
};
