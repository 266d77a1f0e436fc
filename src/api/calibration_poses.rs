//! `hexaslide calibration-poses` / `POST /v1/calibration/poses` (issue 22): poses to measure
//! for a calibration, chosen to keep every limit and to make the identification well
//! conditioned ([`crate::calibration::poses`]).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::calibration::{GroupIn, NoiseIn, calibration_error, groups};
use super::error::ApiError;
use super::robots::{RobotRef, Robots};
use crate::calibration::poses::{Probe, Region, SelectOptions, select_poses};
use crate::cancel::Cancel;

/// Most poses a request may ask for.
pub const MAX_POSE_COUNT: usize = 1000;
/// Most candidates a request may ask for.
pub const MAX_CANDIDATES: usize = 5000;
/// Default candidates: this many, or `count` if more.
pub const DEFAULT_CANDIDATES: usize = 300;
/// Default ball bar: its base ball this far (m) below the home pose's C, its platform ball at C.
pub const DEFAULT_BALL_BAR_DROP: f64 = 0.4;

/// What will be measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KindIn {
    /// Tracker poses (the default).
    #[default]
    Pose,
    /// Target points.
    Points,
    /// Ball-bar lengths.
    BallBar,
}

/// A box of the six pose coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionIn {
    /// Lower corner `[x, y, z, psi, theta, phi]`.
    pub min: [f64; 6],
    /// Upper corner.
    pub max: [f64; 6],
}

/// The ball bar of a `ball_bar` selection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallBarSetup {
    /// Base-side ball, base frame (m).
    pub base: [f64; 3],
    /// Platform-side ball, platform frame (m, from C).
    pub platform: [f64; 3],
}

/// A pose-selection request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PosesRequest {
    /// The nominal robot; default "paper".
    #[serde(default)]
    pub robot: RobotRef,
    /// Poses wanted (1..=1000).
    pub count: usize,
    /// What will be measured; default `pose`.
    #[serde(default)]
    pub kind: KindIn,
    /// Where to look; default the home pose ± [0.08, 0.08, 0.04, 0.12, 0.12, 0.12].
    #[serde(default)]
    pub region: Option<RegionIn>,
    /// Kind `points`: the targets (platform frame, m); default the platform joints of legs 1,
    /// 3 and 5.
    #[serde(default)]
    pub targets: Option<Vec<[f64; 3]>>,
    /// Kind `ball_bar`: the bar; default base 0.4 m below home's C, platform ball at C.
    #[serde(default)]
    pub ball_bar: Option<BallBarSetup>,
    /// Noise, for the weights.
    #[serde(default)]
    pub noise: NoiseIn,
    /// The parameter groups the calibration will fit; default all.
    #[serde(default)]
    pub parameters: Option<Vec<GroupIn>>,
    /// Random candidates within every limit to choose from; default max(300, count).
    #[serde(default)]
    pub candidates: Option<usize>,
    /// Seed of the candidates; default 0.
    #[serde(default)]
    pub seed: Option<u64>,
}

/// The chosen poses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PosesResponse {
    /// The robot's name.
    pub robot: String,
    /// The measurement kind.
    pub kind: KindIn,
    /// `count` poses `[x, y, z, psi, theta, phi]`.
    pub poses: Vec<[f64; 6]>,
    /// Condition number of the identification with them (what `calibrate` reports).
    pub condition: f64,
    /// Its rank.
    pub rank: usize,
    /// Condition number with `count` random poses of the region within every limit.
    pub random_condition: f64,
    /// Rank with them.
    pub random_rank: usize,
}

/// Runs a pose-selection request; `cancel` is asked at every step.
pub fn calibration_poses(
    robots: &Robots,
    req: &PosesRequest,
    cancel: &Cancel,
) -> Result<PosesResponse, ApiError> {
    let robot = robots.resolve(&req.robot)?;
    if !(1..=MAX_POSE_COUNT).contains(&req.count) {
        return Err(ApiError::invalid(
            "count",
            format!("must be between 1 and {MAX_POSE_COUNT}, got {}", req.count),
        ));
    }
    let candidates = req.candidates.unwrap_or(DEFAULT_CANDIDATES.max(req.count));
    if !(req.count..=MAX_CANDIDATES).contains(&candidates) {
        return Err(ApiError::invalid(
            "candidates",
            format!("must be between count ({}) and {MAX_CANDIDATES}, got {candidates}", req.count),
        ));
    }
    if req.targets.is_some() && req.kind != KindIn::Points {
        return Err(ApiError::invalid("targets", "belongs to kind \"points\" only"));
    }
    if req.ball_bar.is_some() && req.kind != KindIn::BallBar {
        return Err(ApiError::invalid("ball_bar", "belongs to kind \"ball_bar\" only"));
    }
    let home = robot.home();
    let probe = match req.kind {
        KindIn::Pose => Probe::Pose,
        KindIn::Points => match &req.targets {
            Some(t) if t.is_empty() => {
                return Err(ApiError::invalid("targets", "must list at least one target"));
            }
            Some(t) => Probe::Points(t.iter().map(|v| Vector3::from(*v)).collect()),
            None => Probe::Points([0, 2, 4].iter().map(|&i| robot.legs()[i].platform_joint).collect()),
        },
        KindIn::BallBar => match &req.ball_bar {
            Some(b) => Probe::BallBar { base: Vector3::from(b.base), platform: Vector3::from(b.platform) },
            None => Probe::BallBar {
                base: Vector3::new(home[0], home[1], home[2] - DEFAULT_BALL_BAR_DROP),
                platform: Vector3::zeros(),
            },
        },
    };
    let region = match req.region {
        Some(r) => Region { min: r.min, max: r.max },
        None => Region::about(&home),
    };
    let opts = SelectOptions {
        count: req.count,
        probe,
        region,
        noise: req.noise.resolve(),
        groups: groups(&req.parameters)?,
        candidates,
        seed: req.seed.unwrap_or(0),
    };
    let s = select_poses(robot.spec(), &opts, cancel).map_err(calibration_error)?;
    Ok(PosesResponse {
        robot: robot.name().to_string(),
        kind: req.kind,
        poses: s.poses,
        condition: s.condition,
        rank: s.rank,
        random_condition: s.random_condition,
        random_rank: s.random_rank,
    })
}
