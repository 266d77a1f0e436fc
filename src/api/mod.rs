//! The wire layer: JSON and TOML data-transfer types, and their conversion to and from the
//! core. Field names here are the public contract of `hexaslide evaluate`, `POST /v1/evaluate`
//! and the robot files.

pub mod bulk;
pub mod calibration;
pub mod calibration_poses;
pub mod capacity;
pub mod csv;
pub mod error;
pub mod evaluate;
pub mod fk;
pub mod gcode;
pub mod model_file;
pub mod plan;
pub mod robots;
pub mod stream;
pub mod waypoint;

pub use error::{ApiError, ErrorKind, from_json, from_toml, has_negative_zero};
pub use evaluate::{EvaluateRequest, EvaluateResponse, evaluate};
pub use fk::{FkRequest, FkResponse, forward};
pub use model_file::RobotFile;
pub use robots::{DEFAULT_ROBOT, RobotRef, Robots};
