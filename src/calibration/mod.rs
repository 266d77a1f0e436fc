//! Geometric calibration (issue 22): the 54 geometric parameters of the robot file (per leg:
//! the rail line, its encoder zero, the platform joint, the link length) fitted to
//! measurements of the real machine: laser-tracker poses, target points on the platform, or
//! ball-bar lengths, each with the six encoder readings.
//!
//! - [`params`]: the parameters, their names, and the robot spec they describe;
//! - [`residual`]: the residuals and their analytic Jacobian (inverse calibration for full
//!   poses; forward kinematics and the implicit function theorem for points and ball bars);
//! - [`poses`]: pose selection (greedy D-optimal among random poses that keep every limit);
//! - [`solve`]: the weighted Levenberg-Marquardt fit, identifiability (SVD of the column-scaled
//!   weighted Jacobian), the minimum-norm gauge and the covariance;
//!
//! Pure: no I/O, no wire types. The API layer maps requests onto [`Measurement`] and
//! [`Options`].

pub mod params;
pub mod poses;
pub mod residual;
pub mod solve;

pub use params::{Groups, Parameters};
pub use poses::{Probe, Region, SelectOptions, Selection, select_poses};
pub use residual::{BallBar, Measurement, Noise, Observation, PointObservation, residuals};
pub use solve::{Calibration, Combination, ErrorStats, KindErrors, Options, ParameterReport, calibrate};

use crate::cancel::Cancelled;
use crate::model::ModelError;

/// Why a calibration has no answer. Each variant names the request field where there is one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrationError {
    /// A number or list that is wrong on its own (not finite, negative noise, an empty list).
    #[error("{field}: {reason}")]
    Invalid {
        /// Field path, e.g. `measurements[3].points[0].target[1]`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A measurement far from anything the nominal machine could produce (a wrong target, frame
    /// or unit).
    #[error("{field}: {reason}")]
    Implausible {
        /// Field path.
        field: String,
        /// What is wrong, with the numbers.
        reason: String,
    },
    /// A pose the machine cannot reach, or encoder readings forward kinematics cannot place.
    #[error("{field}: {reason}")]
    Unreachable {
        /// Field path.
        field: String,
        /// Why.
        reason: String,
    },
    /// Fewer residual equations than parameters to fit.
    #[error(
        "measurements: {equations} measurement equations cannot determine {parameters} parameters: add measurements (a pose gives 6 equations, a target point 3, a ball bar 1) or fit fewer parameter groups"
    )]
    TooFewEquations {
        /// Equations the measurements give.
        equations: usize,
        /// Parameters to fit.
        parameters: usize,
    },
    /// The nominal robot, or a robot the fit reached, is not a valid machine.
    #[error("robot: {0}")]
    Robot(ModelError),
    /// The fit did not converge.
    #[error(
        "measurements: the fit did not converge in {iterations} iterations (last weighted residual RMS {rms:.6e}, last step {step:.3e} m or rad)"
    )]
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// RMS of the weighted residuals (units of the noise) at the last accepted iterate.
        rms: f64,
        /// Largest parameter change of the last step (m or rad).
        step: f64,
    },
    /// The request was cancelled.
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
}

impl CalibrationError {
    /// The path of the offending field ("" for a cancelled request).
    pub fn field(&self) -> String {
        match self {
            Self::Invalid { field, .. }
            | Self::Implausible { field, .. }
            | Self::Unreachable { field, .. } => field.clone(),
            Self::TooFewEquations { .. } | Self::NotConverged { .. } => "measurements".into(),
            Self::Robot(e) => format!("robot.{}", e.field()),
            Self::Cancelled(_) => String::new(),
        }
    }
}
