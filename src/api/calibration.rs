//! `hexaslide calibrate` / `POST /v1/calibrate` (issue 22): the robot's geometry fitted to
//! measurements of the real machine. The wire types and their mapping onto
//! [`crate::calibration`]; the fit itself is there.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::error::ApiError;
use super::model_file::RobotFile;
use super::robots::{RobotRef, Robots};
use crate::calibration::{
    self, BallBar, Calibration, CalibrationError, ErrorStats, Groups, KindErrors, Measurement, Noise,
    Observation, Options, PointObservation,
};
use crate::cancel::Cancel;
use crate::model::LEGS;

/// Most measurements a request may hold, in `measurements` and in `validation` each.
pub const MAX_MEASUREMENTS: usize = 5_000;
/// Most target points one measurement may list.
pub const MAX_POINTS: usize = 64;
/// Largest iteration budget a request may ask for.
pub const MAX_CALIBRATION_ITERATIONS: usize = 1000;

/// A calibration request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrateRequest {
    /// The nominal robot: a name or an inline robot file; default "paper".
    #[serde(default)]
    pub robot: RobotRef,
    /// The measurements the fit uses.
    pub measurements: Vec<MeasurementIn>,
    /// Standard deviations of the noise (each optional).
    #[serde(default)]
    pub noise: NoiseIn,
    /// Held-out measurements, never used in the fit: their errors before and after.
    #[serde(default)]
    pub validation: Vec<MeasurementIn>,
    /// The parameter groups to fit; default all four.
    #[serde(default)]
    pub parameters: Option<Vec<GroupIn>>,
    /// The calibrated robot's name; default `<nominal name>-calibrated`.
    #[serde(default)]
    pub name: Option<String>,
    /// Iteration budget (1..=1000); default 50.
    #[serde(default)]
    pub max_iterations: Option<usize>,
}

/// One measurement: six encoder readings and exactly one of `pose`, `points`, `ball_bar`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementIn {
    /// The six slider positions the encoders read (m).
    pub slider_position: [f64; LEGS],
    /// The measured pose of C, `[x, y, z, psi, theta, phi]` (a tracker with a 6-DOF probe).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<[f64; 6]>,
    /// Reflectors on the platform: where each was measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<PointIn>>,
    /// A telescopic ball bar between a base point and a platform point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_bar: Option<BallBarIn>,
}

/// A target point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointIn {
    /// The target in the platform frame (m, from C).
    pub target: [f64; 3],
    /// Where it was measured, base frame (m).
    pub position: [f64; 3],
}

/// A ball bar.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallBarIn {
    /// The base-side ball, base frame (m).
    pub base: [f64; 3],
    /// The platform-side ball, platform frame (m, from C).
    pub platform: [f64; 3],
    /// The measured length (m).
    pub length: f64,
}

/// Noise standard deviations; absent: [`Noise::default`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseIn {
    /// Tracker position, per axis (m); default 1e-5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<f64>,
    /// Tracker orientation, per axis (rad); default 2e-5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<f64>,
    /// Ball-bar length (m); default 1e-6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// Encoders, per slider (m); default 1e-6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slider: Option<f64>,
}

impl NoiseIn {
    /// The noise with [`Noise::default`] for each absent value.
    pub fn resolve(&self) -> Noise {
        let d = Noise::default();
        Noise {
            position: self.position.unwrap_or(d.position),
            orientation: self.orientation.unwrap_or(d.orientation),
            length: self.length.unwrap_or(d.length),
            slider: self.slider.unwrap_or(d.slider),
        }
    }
}

/// A parameter group.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GroupIn {
    /// Rail points and directions (4 per leg).
    Rails,
    /// Encoder zeros.
    Zeros,
    /// Platform joints (3 per leg).
    PlatformJoints,
    /// Link lengths.
    LinkLengths,
}

/// The answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrateResponse {
    /// The calibrated robot file (JSON), ready to pass back as `robot` or to save for
    /// `--robot-file`.
    pub robot: RobotFile,
    /// All 54 parameters.
    pub parameters: Vec<ParameterOut>,
    /// Errors as the instruments see them, before and after.
    pub residual: ResidualOut,
    /// Numerical rank of the scaled weighted identification Jacobian.
    pub rank: usize,
    /// Its condition number on the identifiable part.
    pub condition: f64,
    /// Accepted Levenberg-Marquardt iterations.
    pub iterations: usize,
    /// The parameter combinations the data cannot determine (kept at their nominal values).
    pub unidentifiable: Vec<CombinationOut>,
    /// RMS of the noise-weighted residuals, before and after (1: the noise level).
    pub weighted_rms: BeforeAfter<f64>,
}

/// One parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterOut {
    /// E.g. `legs[2].platform_joint[1]`.
    pub name: String,
    /// "m" or "rad".
    pub unit: String,
    /// Nominal value.
    pub nominal: f64,
    /// Calibrated value.
    pub calibrated: f64,
    /// Standard deviation from the covariance (null: not identifiable or not fitted).
    pub std: Option<f64>,
    /// Whether the data determine it.
    pub identifiable: bool,
    /// Whether its group was fitted.
    pub fitted: bool,
}

/// Before and after.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BeforeAfter<T> {
    /// With the nominal robot.
    pub before: T,
    /// With the calibrated robot.
    pub after: T,
}

/// The errors of the fit set and of the validation set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidualOut {
    /// The measurements of the fit.
    pub fit: BeforeAfter<KindErrorsOut>,
    /// The held-out measurements (null without them).
    pub validation: Option<BeforeAfter<KindErrorsOut>>,
}

/// Errors per kind; a kind absent from the set is absent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KindErrorsOut {
    /// Poses: |C_FK - C_measured| (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<StatsOut>,
    /// Poses: the angle of R_FK R_measuredᵀ (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<StatsOut>,
    /// Target points: each point's distance (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<StatsOut>,
    /// Ball bars: |length error| (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_bar: Option<StatsOut>,
    /// Per measurement, in order: a pose's position error, a point set's RMS point error, a ball
    /// bar's length error (m).
    pub per_measurement: Vec<f64>,
}

/// RMS and largest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StatsOut {
    /// Root mean square.
    pub rms: f64,
    /// Largest.
    pub max: f64,
    /// How many values.
    pub count: usize,
}

/// An unidentifiable combination.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CombinationOut {
    /// Parameters and coefficients (largest 1): a step along them changes no residual to first
    /// order.
    pub terms: Vec<TermOut>,
}

/// One term of a combination.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TermOut {
    /// Parameter name.
    pub name: String,
    /// Coefficient (m or rad per unit step).
    pub coefficient: f64,
}

fn stats(s: Option<ErrorStats>) -> Option<StatsOut> {
    s.map(|s| StatsOut { rms: s.rms, max: s.max, count: s.count })
}

fn kind_errors(k: KindErrors) -> KindErrorsOut {
    KindErrorsOut {
        position: stats(k.position),
        orientation: stats(k.orientation),
        point: stats(k.point),
        ball_bar: stats(k.ball_bar),
        per_measurement: k.per_measurement,
    }
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::from(*a)
}

/// The core measurements of a list; `set` names it in errors.
fn measurements(set: &str, ms: &[MeasurementIn]) -> Result<Vec<Measurement>, ApiError> {
    if ms.len() > MAX_MEASUREMENTS {
        return Err(ApiError::invalid(
            set,
            format!("{} measurements are more than the limit of {MAX_MEASUREMENTS}", ms.len()),
        ));
    }
    ms.iter()
        .enumerate()
        .map(|(i, m)| {
            let at = format!("{set}[{i}]");
            let given =
                [m.pose.is_some(), m.points.is_some(), m.ball_bar.is_some()].iter().filter(|b| **b).count();
            if given != 1 {
                return Err(ApiError::invalid(
                    at,
                    format!(
                        "a measurement has exactly one of pose, points or ball_bar; this one has {given}"
                    ),
                ));
            }
            let observation = if let Some(p) = m.pose {
                Observation::Pose(p)
            } else if let Some(points) = &m.points {
                if points.len() > MAX_POINTS {
                    return Err(ApiError::invalid(
                        format!("{at}.points"),
                        format!("{} points are more than the limit of {MAX_POINTS}", points.len()),
                    ));
                }
                Observation::Points(
                    points
                        .iter()
                        .map(|p| PointObservation { target: v3(&p.target), position: v3(&p.position) })
                        .collect(),
                )
            } else {
                let b = m.ball_bar.expect("one of the three");
                Observation::BallBar(BallBar {
                    base: v3(&b.base),
                    platform: v3(&b.platform),
                    length: b.length,
                })
            };
            Ok(Measurement { slider_position: m.slider_position, observation })
        })
        .collect()
}

pub(crate) fn groups(list: &Option<Vec<GroupIn>>) -> Result<Groups, ApiError> {
    let Some(list) = list else { return Ok(Groups::default()) };
    let mut g = Groups { rails: false, zeros: false, platform_joints: false, link_lengths: false };
    for (k, item) in list.iter().enumerate() {
        let slot = match item {
            GroupIn::Rails => &mut g.rails,
            GroupIn::Zeros => &mut g.zeros,
            GroupIn::PlatformJoints => &mut g.platform_joints,
            GroupIn::LinkLengths => &mut g.link_lengths,
        };
        if *slot {
            return Err(ApiError::invalid(format!("parameters[{k}]"), "names a group a second time"));
        }
        *slot = true;
    }
    Ok(g)
}

/// The wire error of a calibration error: a value wrong on its own is 400 (invalid input);
/// a measurement the machine cannot explain, too few equations or no convergence 422.
pub fn calibration_error(e: CalibrationError) -> ApiError {
    let field = e.field();
    let full = e.to_string();
    let message = full.strip_prefix(&format!("{field}: ")).unwrap_or(&full).to_string();
    match e {
        CalibrationError::Invalid { .. } => ApiError::invalid(field, message),
        CalibrationError::Robot(m) => {
            let inner = ApiError::from(m);
            ApiError::infeasible(
                "robot",
                format!("the calibrated geometry is not a valid machine: {}: {}", inner.field, inner.message),
            )
        }
        _ => ApiError::infeasible(field, message),
    }
}

/// Runs a calibration request; `cancel` is asked every iteration.
pub fn calibrate(
    robots: &Robots,
    req: &CalibrateRequest,
    cancel: &Cancel,
) -> Result<CalibrateResponse, ApiError> {
    let nominal = robots.resolve(&req.robot)?;
    let fit = measurements("measurements", &req.measurements)?;
    let validation = measurements("validation", &req.validation)?;
    let noise = req.noise.resolve();
    let max_iterations = req.max_iterations.unwrap_or(calibration::solve::MAX_ITERATIONS);
    if !(1..=MAX_CALIBRATION_ITERATIONS).contains(&max_iterations) {
        return Err(ApiError::invalid(
            "max_iterations",
            format!("must be between 1 and {MAX_CALIBRATION_ITERATIONS}, got {max_iterations}"),
        ));
    }
    let name = match &req.name {
        Some(n) if n.trim().is_empty() => return Err(ApiError::invalid("name", "must not be empty")),
        Some(n) => n.clone(),
        None => format!("{}-calibrated", nominal.name()),
    };
    let opts = Options { noise, groups: groups(&req.parameters)?, max_iterations, ..Options::default() };
    let c: Calibration = calibration::calibrate(nominal.spec(), &fit, &validation, &opts, cancel)
        .map_err(calibration_error)?;
    let mut spec = c.spec;
    spec.name = name;
    let robot = RobotFile::from_spec(&spec);
    let validation = match (c.validation_before, c.validation_after) {
        (Some(b), Some(a)) => Some(BeforeAfter { before: kind_errors(b), after: kind_errors(a) }),
        _ => None,
    };
    Ok(CalibrateResponse {
        robot,
        parameters: c
            .parameters
            .into_iter()
            .map(|p| ParameterOut {
                name: p.name,
                unit: p.unit.to_string(),
                nominal: p.nominal,
                calibrated: p.calibrated,
                std: p.std,
                identifiable: p.identifiable,
                fitted: p.fitted,
            })
            .collect(),
        residual: ResidualOut {
            fit: BeforeAfter { before: kind_errors(c.fit_before), after: kind_errors(c.fit_after) },
            validation,
        },
        rank: c.rank,
        condition: c.condition,
        iterations: c.iterations,
        unidentifiable: c
            .unidentifiable
            .into_iter()
            .map(|k| CombinationOut {
                terms: k.terms.into_iter().map(|(name, coefficient)| TermOut { name, coefficient }).collect(),
            })
            .collect(),
        weighted_rms: BeforeAfter { before: c.weighted_rms.0, after: c.weighted_rms.1 },
    })
}
