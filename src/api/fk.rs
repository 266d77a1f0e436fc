//! `hexaslide fk` / `POST /v1/fk`: slider positions -> platform pose.

use serde::{Deserialize, Serialize};

use super::error::ApiError;
use super::evaluate::SingularityOut;
use super::robots::{RobotRef, Robots};
use crate::kinematics::forward::{FK_MAX_ITERATIONS, FK_TOLERANCE};
use crate::kinematics::{FkOptions, ForwardKinematicsError, forward_kinematics, singularity};
use crate::model::LEGS;

/// Largest iteration budget a request may ask for.
pub const MAX_FK_ITERATIONS: usize = 1000;

/// Forward-kinematics request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FkRequest {
    /// Robot name or inline robot; default "paper".
    #[serde(default)]
    pub robot: RobotRef,
    /// lambda_i (m), legs in order.
    pub slider_position: [f64; LEGS],
    /// Starting guess [x, y, z, psi, theta, phi]; default the robot's home pose.
    #[serde(default)]
    pub initial: Option<[f64; 6]>,
    /// Convergence tolerance on max_i |lambda_i(pose) - lambda_i| (m); default 1e-12.
    #[serde(default)]
    pub tolerance: Option<f64>,
    /// Iteration budget (1..=1000); default 50.
    #[serde(default)]
    pub max_iterations: Option<usize>,
}

/// Forward-kinematics answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FkResponse {
    /// Robot name.
    pub robot: String,
    /// The pose [x, y, z, psi, theta, phi] (m, rad).
    pub pose: [f64; 6],
    /// Newton steps taken.
    pub iterations: usize,
    /// Final residual max_i |lambda_i(pose) - lambda_i| (m).
    pub residual: f64,
    /// Singularity measures at the pose.
    pub singularity: SingularityOut,
}

/// Runs a forward-kinematics request.
pub fn forward(robots: &Robots, req: &FkRequest) -> Result<FkResponse, ApiError> {
    let robot = robots.resolve(&req.robot)?;
    let tolerance = req.tolerance.unwrap_or(FK_TOLERANCE);
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(ApiError::invalid("tolerance", format!("must be a finite number > 0, got {tolerance}")));
    }
    let max_iterations = req.max_iterations.unwrap_or(FK_MAX_ITERATIONS);
    if !(1..=MAX_FK_ITERATIONS).contains(&max_iterations) {
        return Err(ApiError::invalid(
            "max_iterations",
            format!("must be between 1 and {MAX_FK_ITERATIONS}, got {max_iterations}"),
        ));
    }
    if let Some(init) = &req.initial {
        for (i, v) in init.iter().enumerate() {
            if !v.is_finite() {
                return Err(ApiError::invalid(
                    format!("initial[{i}]"),
                    format!("must be a finite number, got {v}"),
                ));
            }
        }
    }
    let opts = FkOptions { initial: req.initial, tolerance, max_iterations };
    let sol = forward_kinematics(&robot, &req.slider_position, &opts).map_err(|e| match e {
        ForwardKinematicsError::NotFinite { index, .. } => {
            ApiError::invalid(format!("slider_position[{index}]"), e.to_string())
        }
        ForwardKinematicsError::BadInitial(_) => ApiError::infeasible("initial", e.to_string()),
        _ => ApiError::infeasible("slider_position", e.to_string()),
    })?;
    let sing =
        singularity(&robot, &sol.pose).map_err(|e| ApiError::infeasible("slider_position", e.to_string()))?;
    Ok(FkResponse {
        robot: robot.name().to_string(),
        pose: sol.pose,
        iterations: sol.iterations,
        residual: sol.residual,
        singularity: (&sing).into(),
    })
}
