//! The paper's Section 4 study: actuator forces on the 100 mm circle at a given speed, with the
//! parts due to link inertia (Section 4.2) and to friction at the sliders, universal and
//! spherical joints (Section 4.3).

use crate::dynamics::{Contributions, DynamicsError, DynamicsOptions, force_contributions, inverse_dynamics};
use crate::kinematics::{IkError, LinkModel, inverse_kinematics};
use crate::model::{LEGS, Robot};
use crate::trajectories::circle;

/// Circle radius of Section 4 (m).
pub const STUDY_RADIUS: f64 = 0.1;
/// Duration (s) and step (s) of Section 4's simulations: 601 samples.
pub const STUDY_DURATION: f64 = 3.0;
/// Step of Section 4's simulations (s).
pub const STUDY_STEP: f64 = 0.005;
/// The speeds of Figs. 9-11 (rpm), and 40 rpm of Fig. 7.
pub const STUDY_RPMS: [f64; 3] = [20.0, 40.0, 60.0];

/// One instant of the study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyRow {
    /// Time (s).
    pub t: f64,
    /// Total actuator force (N).
    pub total: [f64; LEGS],
    /// All the parts.
    pub parts: Contributions,
}

/// Why the study could not run (only with a robot that cannot follow the circle).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// The circle leaves the workspace.
    #[error("t = {t} s: {source}")]
    Kinematics {
        /// Time (s).
        t: f64,
        /// Cause.
        source: IkError,
    },
    /// The dynamics failed.
    #[error("t = {t} s: {source}")]
    Dynamics {
        /// Time (s).
        t: f64,
        /// Cause.
        source: DynamicsError,
    },
}

/// Samples Section 4's circle at `rpm` and splits the forces. Friction on, link inertia on.
pub fn circle_study(robot: &Robot, rpm: f64, link_model: LinkModel) -> Result<Vec<StudyRow>, StudyError> {
    let steps = (STUDY_DURATION / STUDY_STEP).round() as usize;
    let opts = DynamicsOptions::default();
    (0..=steps)
        .map(|k| {
            let t = k as f64 * STUDY_STEP;
            let kin = inverse_kinematics(robot, &circle(robot, STUDY_RADIUS, rpm, t), link_model)
                .map_err(|source| StudyError::Kinematics { t, source })?;
            let d =
                inverse_dynamics(robot, &kin, &opts).map_err(|source| StudyError::Dynamics { t, source })?;
            let parts = force_contributions(robot, &kin, &opts, &d)
                .map_err(|source| StudyError::Dynamics { t, source })?;
            Ok(StudyRow { t, total: d.force, parts })
        })
        .collect()
}
