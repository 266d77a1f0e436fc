//! The plan's options, its samples and its errors, and the sample times: what the pipeline
//! ([`super::plan`]) and the checks ([`super::check`]) share.

use crate::cancel::{Cancel, Cancelled};
use crate::dynamics::{DynamicsError, DynamicsOptions};
use crate::kinematics::{IkError, LinkModel, PoseState};
use crate::model::LEGS;

use super::trajectory::TrajectoryError;
use super::types::TimingMode;
use crate::checks::ViolationKind;

/// Default sample period (s).
pub const DEFAULT_SAMPLE_PERIOD: f64 = 1e-3;
/// Default cap on the number of samples of one plan.
pub const DEFAULT_MAX_SAMPLES: usize = 1_000_000;

/// What to do when the trajectory breaks a limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ViolationPolicy {
    /// Return the trajectory with the violations.
    #[default]
    Report,
    /// Refuse the plan, with the violations.
    Reject,
    /// Stretch time per piece until speed, acceleration and force limits hold; refuse what
    /// time cannot fix (stroke, joint angles, singularity, a force gravity alone exceeds).
    SlowDown,
}

/// Options of [`plan`](crate::planner::plan::plan).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    /// Link model of the inverse kinematics and dynamics.
    pub link_model: LinkModel,
    /// What the dynamics includes.
    pub dynamics: DynamicsOptions,
    /// Sample period (s), > 0.
    pub sample_period: f64,
    /// Violation policy of coordinate timing. Machine timing keeps the speed, acceleration and
    /// force limits by construction (stretching a piece whose timing did not settle) and
    /// refuses what time cannot fix, whatever the policy.
    pub policy: ViolationPolicy,
    /// Largest number of samples accepted.
    pub max_samples: usize,
    /// How the path is timed: at the machine's own limits (the default) or at the
    /// per-coordinate limits of the input.
    pub timing: TimingMode,
    /// Stops the planning early ([`PlanError::Cancelled`]); the default never does.
    pub cancel: Cancel,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            link_model: LinkModel::Slender,
            dynamics: DynamicsOptions::default(),
            sample_period: DEFAULT_SAMPLE_PERIOD,
            policy: ViolationPolicy::Report,
            max_samples: DEFAULT_MAX_SAMPLES,
            timing: TimingMode::Machine,
            cancel: Cancel::default(),
        }
    }
}

/// One sample of a plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanSample {
    /// Time (s).
    pub t: f64,
    /// Platform pose and its rates.
    pub state: PoseState,
    /// lambda (m).
    pub slider_position: [f64; LEGS],
    /// lambdadot (m/s).
    pub slider_velocity: [f64; LEGS],
    /// lambdaddot (m/s²).
    pub slider_acceleration: [f64; LEGS],
    /// Feedforward actuator forces (N).
    pub force: [f64; LEGS],
}

/// Why there is no plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The path or its timing is invalid.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// A bad option.
    #[error("{field}: {reason}")]
    InvalidOption {
        /// Field path.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The options' cancellation token tripped (a deadline, a client gone).
    #[error("{0}")]
    Cancelled(#[from] Cancelled),
    /// More samples than allowed.
    #[error("sample_period: {} exceed the limit of {limit}", samples_over(*samples, *duration))]
    TooManySamples {
        /// Samples the request would produce.
        samples: usize,
        /// Trajectory duration (s).
        duration: f64,
        /// The limit.
        limit: usize,
    },
    /// A waypoint is out of reach.
    #[error("waypoints[{index}].pose: {source}")]
    UnreachableWaypoint {
        /// Waypoint index.
        index: usize,
        /// The IK failure (names the legs).
        source: IkError,
    },
    /// The path leaves the workspace.
    #[error("at t = {t:.6} s: {source}")]
    Unreachable {
        /// Time (s).
        t: f64,
        /// The IK failure (names the legs).
        source: IkError,
    },
    /// The dynamics failed (singular pose, friction did not converge).
    #[error("at t = {t:.6} s: {source}")]
    Dynamics {
        /// Time (s).
        t: f64,
        /// Cause.
        source: DynamicsError,
    },
    /// Policy "reject" and the plan breaks limits.
    #[error("the trajectory breaks {} limit(s)", .violations.len())]
    Rejected {
        /// The violations.
        violations: Vec<TrajectoryViolation>,
    },
    /// A waypoint's pose is beyond a limit no timing changes (the stroke, a joint angle).
    #[error("waypoints[{index}].pose: {reason}")]
    WaypointBeyondLimits {
        /// Waypoint index.
        index: usize,
        /// Which limit, on which leg, by how much.
        reason: String,
    },
    /// Policy "slow_down" (or machine timing's fallback) and a limit that slowing down cannot fix.
    #[error("slowing down cannot fix {reason}")]
    Unfixable {
        /// The end waypoint of the piece where it happens (the request's numbering).
        waypoint: usize,
        /// Why.
        reason: String,
        /// The violations left.
        violations: Vec<TrajectoryViolation>,
    },
}

/// The sample times: every `period` from 0, and the end exactly (no second sample within
/// 1e-9 s of it).
pub fn sample_times(duration: f64, period: f64) -> impl Iterator<Item = f64> {
    let n = (duration / period - 1e-9).ceil().max(0.0) as usize;
    (0..n).map(move |k| k as f64 * period).chain(std::iter::once(duration))
}

/// Number of samples [`sample_times`] yields.
pub fn sample_count(duration: f64, period: f64) -> usize {
    // Saturating: a tiny period gives usize::MAX samples (refused by the sample cap), never a
    // wrap to 0 (fuzzing found it: tests/data/fuzz/grpc_request/).
    ((duration / period - 1e-9).ceil().max(0.0) as usize).saturating_add(1)
}

/// "N samples over D s", readable however long the trajectory: counts from a billion and
/// durations from a million seconds in scientific notation (a near-infinite duration's count
/// saturates at `usize::MAX`, twenty digits that told nothing).
pub fn samples_over(samples: usize, duration: f64) -> String {
    let samples =
        if samples < 1_000_000_000 { samples.to_string() } else { format!("{:.3e}", samples as f64) };
    let duration = if duration.abs() < 1e6 { format!("{duration:.6}") } else { format!("{duration:.3e}") };
    format!("{samples} samples over {duration} s")
}

/// Which limit a check judged against: the robot's own, or a tighter one of the request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LimitSource {
    /// The robot file's limit.
    #[default]
    Robot,
    /// The request's `slider_limits`, tighter than the robot's.
    Request,
}

impl LimitSource {
    /// The wire name: `"robot"` or `"slider_limits"` (the request field that set it).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Robot => "robot",
            Self::Request => "slider_limits",
        }
    }
}

/// A limit broken somewhere on the trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryViolation {
    /// Which limit.
    pub kind: ViolationKind,
    /// The leg (None for the singularity measure).
    pub leg: Option<usize>,
    /// First time at which it is broken (s): a check-grid point or a refined peak.
    pub first_time: f64,
    /// Time of the worst value, refined (s).
    pub worst_time: f64,
    /// The worst value (signed, in the quantity's unit).
    pub worst_value: f64,
    /// The limit (for the stroke: the end of the allowed range crossed).
    pub limit: f64,
    /// Whose limit it is.
    pub limit_source: LimitSource,
}
