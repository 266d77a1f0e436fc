//! `hexaslide plan` / `POST /v1/plan`: waypoints in, a time-parametrised trajectory with slider
//! motion, feedforward forces and limit checks out. The types here are the JSON contract.

use serde::{Deserialize, Serialize};

use super::error::{ApiError, finite_all};
use super::evaluate::{CommonOptions, Group, Include, LinkModelDto, WrenchDto, lock_details, prepare};
use super::gcode::{BlockOut, GcodeOptionsDto};
use super::model_file::BodyFile;
use super::robots::{RobotRef, Robots};
pub use super::waypoint::{MoveDto, WaypointDto};
use crate::dynamics::{DynamicsError, motor_setpoints};
use crate::model::{Drive, LEGS};
use crate::planner::plan::{
    DEFAULT_MAX_SAMPLES, DEFAULT_SAMPLE_PERIOD, Plan, PlanError, PlanOptions, PlanSample,
    TrajectoryViolation, ViolationPolicy, plan, sample_count,
};
use crate::planner::trajectory::{Move, PathInput, PathLimits, Waypoint};
use crate::planner::types::TimingMode;
use crate::planner::types::TrajectoryError;

fn zero() -> f64 {
    0.0
}

fn yes() -> bool {
    true
}

/// How the path is timed (`timing`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimingDto {
    /// Time-optimal under the machine's own limits: slider speed, slider acceleration and
    /// actuator force (the default), plus the feed and any coordinate limits given.
    #[default]
    Machine,
    /// Time-optimal under the per-coordinate limits (`limits.velocity` and
    /// `limits.acceleration`, then required) and the feed; the machine's limits are only
    /// checked afterwards.
    Coordinate,
}

impl From<TimingDto> for TimingMode {
    fn from(t: TimingDto) -> Self {
        match t {
            TimingDto::Machine => TimingMode::Machine,
            TimingDto::Coordinate => TimingMode::Coordinate,
        }
    }
}

impl From<TimingMode> for TimingDto {
    fn from(t: TimingMode) -> Self {
        match t {
            TimingMode::Machine => TimingDto::Machine,
            TimingMode::Coordinate => TimingDto::Coordinate,
        }
    }
}

/// Pose-coordinate limits. Under `"timing": "coordinate"` `velocity` and `acceleration` are
/// required; under `"timing": "machine"` each is optional (absent: no limit on any coordinate)
/// and, when given, an extra limit on top of the machine's.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsDto {
    /// Per coordinate (m/s, rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 6]>,
    /// Per coordinate (m/s², rad/s²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<[f64; 6]>,
    /// Per coordinate (m/s³, rad/s³); selects jerk-limited profiles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jerk: Option<[f64; 6]>,
    /// Path speed of C for linear and arc moves (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feed: Option<f64>,
}

/// Slider limits (default: the robot's): of every move under machine timing (at most the
/// robot's own), of rapid moves only under coordinate timing.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SliderLimitsDto {
    /// m/s.
    #[serde(default)]
    pub velocity: Option<f64>,
    /// m/s².
    #[serde(default)]
    pub acceleration: Option<f64>,
    /// m/s³; selects jerk-limited profiles: for rapid moves, and under machine timing for every move.
    #[serde(default)]
    pub jerk: Option<f64>,
    /// Actuator force limit (N) of machine timing; unused under coordinate timing.
    #[serde(default)]
    pub force: Option<f64>,
}

/// `on_violation`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OnViolationDto {
    /// Return the trajectory with ok = false and the violations (default).
    #[default]
    Report,
    /// An error (HTTP 422) carrying the violations.
    Reject,
    /// Stretch time per piece until speed, acceleration and force limits hold.
    SlowDown,
}

/// A plan request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanRequest {
    /// Robot name or inline robot; default "paper".
    #[serde(default)]
    pub robot: RobotRef,
    /// At least two waypoints; or, in their place, `gcode` (exactly one of the two).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waypoints: Option<Vec<WaypointDto>>,
    /// A G-code program in place of `waypoints` (see `crate::api::gcode`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gcode: Option<String>,
    /// How `gcode` is read; only with `gcode`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gcode_options: Option<GcodeOptionsDto>,
    /// "machine" (default) or "coordinate".
    #[serde(default)]
    pub timing: TimingDto,
    /// Pose-coordinate limits: required under coordinate timing, optional extra limits under
    /// machine timing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<LimitsDto>,
    /// Slider limits.
    #[serde(default)]
    pub slider_limits: Option<SliderLimitsDto>,
    /// Corner-rounding tolerance between consecutive linear moves (0, the default: exact stop).
    #[serde(default = "zero")]
    pub blend_tolerance: f64,
    /// Sample period (s), default 0.001.
    #[serde(default)]
    pub sample_period: Option<f64>,
    /// "report" (default), "reject" or "slow_down".
    #[serde(default)]
    pub on_violation: OnViolationDto,
    /// "slender" (default) or "exact".
    #[serde(default)]
    pub link_model: LinkModelDto,
    /// Joint friction; default true.
    #[serde(default = "yes")]
    pub friction: bool,
    /// Link inertia; default true.
    #[serde(default = "yes")]
    pub link_inertia: bool,
    /// External wrench on the platform (base frame, force at C) during the whole motion.
    #[serde(default)]
    pub wrench: Option<WrenchDto>,
    /// Tool or workpiece added to the platform.
    #[serde(default)]
    pub payload: Option<BodyFile>,
    /// Tolerance of the friction fixed point (N).
    #[serde(default)]
    pub friction_tolerance: Option<f64>,
    /// The optional groups of each sample: `["pose_state"]` (the default) or `[]` (only t, the
    /// slider motion and the force).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub include: Option<Vec<Group>>,
}

/// One plan sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanSampleOut {
    /// s.
    pub t: f64,
    /// [x, y, z, psi, theta, phi] (absent without the `pose_state` group).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<[f64; 6]>,
    /// d pose / dt (absent without `pose_state`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 6]>,
    /// d² pose / dt² (absent without `pose_state`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<[f64; 6]>,
    /// lambda (m).
    pub slider_position: [f64; LEGS],
    /// m/s.
    pub slider_velocity: [f64; LEGS],
    /// m/s².
    pub slider_acceleration: [f64; LEGS],
    /// Feedforward forces (N).
    pub force: [f64; LEGS],
    /// Motor torque feedforward per leg (N·m); present when the robot has drives.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_torque: Option<[f64; LEGS]>,
    /// Motor speed per leg (rpm); present when the robot has drives.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_speed: Option<[f64; LEGS]>,
    /// Motor position per leg (encoder counts from lambda = 0); present when the robot has
    /// drives.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_position: Option<[f64; LEGS]>,
}

impl PlanSampleOut {
    /// The wire form of a planned sample: the pose state with `pose_state`, the motor
    /// setpoints with `drives`.
    pub fn new(s: &PlanSample, pose_state: bool, drives: Option<&[Drive; LEGS]>) -> Self {
        let motor = drives.map(|d| {
            motor_setpoints(d, &s.slider_position, &s.slider_velocity, &s.slider_acceleration, &s.force)
        });
        Self {
            t: s.t,
            pose: pose_state.then_some(s.state.pose),
            velocity: pose_state.then_some(s.state.velocity),
            acceleration: pose_state.then_some(s.state.acceleration),
            slider_position: s.slider_position,
            slider_velocity: s.slider_velocity,
            slider_acceleration: s.slider_acceleration,
            force: s.force,
            motor_torque: motor.map(|m| m.torque),
            motor_speed: motor.map(|m| m.speed_rpm),
            motor_position: motor.map(|m| m.position_counts),
        }
    }
}

/// A violation over the trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryViolationOut {
    /// "stroke", "slider_speed", "slider_acceleration", "slider_jerk" (jerk-limited pieces of a
    /// plan with a slider jerk limit), "force", "u_joint", "s_joint", "singularity".
    pub kind: String,
    /// Leg, 0-based (absent for "singularity").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg: Option<usize>,
    /// First time broken (s).
    pub first_time: f64,
    /// Time of the worst value (s).
    pub worst_time: f64,
    /// Worst value (null if infinite, at an exact singularity).
    pub worst_value: Option<f64>,
    /// The limit.
    pub limit: f64,
    /// Whose limit: "robot" (the robot file's) or "slider_limits" (the request's, tighter).
    #[serde(default)]
    pub limit_source: String,
}

impl From<&TrajectoryViolation> for TrajectoryViolationOut {
    fn from(v: &TrajectoryViolation) -> Self {
        Self {
            kind: v.kind.as_str().to_string(),
            leg: v.leg,
            first_time: v.first_time,
            worst_time: v.worst_time,
            worst_value: v.worst_value.is_finite().then_some(v.worst_value),
            limit: v.limit,
            limit_source: v.limit_source.as_str().to_string(),
        }
    }
}

/// The checks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChecksOut {
    /// No violation.
    pub ok: bool,
    /// Every broken limit, by first time.
    pub violations: Vec<TrajectoryViolationOut>,
    /// Peak |slider velocity| per leg (m/s).
    pub peak_slider_speed: [f64; LEGS],
    /// Peak |force| per leg (N).
    pub peak_force: [f64; LEGS],
    /// Least stroke margin per leg (m).
    pub min_stroke_margin: [f64; LEGS],
    /// Largest T1 condition number met (exact near the limit, a lower bound elsewhere).
    pub max_condition: Option<f64>,
}

/// Something the planner changed in the request, or chose for it; in a G-code plan also the
/// translation's warnings (field "gcode", with line, column and count).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WarningOut {
    /// Machine-readable: "duplicate_waypoint", "not_jerk_limited", or a G-code warning's code.
    pub code: String,
    /// The field it concerns, e.g. `"waypoints[3]"`, or `"gcode"`.
    pub field: String,
    /// What happened.
    pub message: String,
    /// G-code warnings: the first line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// G-code warnings: its column.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<usize>,
    /// G-code warnings: occurrences.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
}

/// The trajectory's description: enough to re-evaluate it at another rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryOut {
    /// Independently timed pieces.
    pub pieces: Vec<serde_json::Value>,
    /// Time stretch of each piece (1 unless slow_down stretched it).
    pub time_scale: Vec<f64>,
}

/// A plan answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanResponse {
    /// Robot name.
    pub robot: String,
    /// The timing used: "machine" or "coordinate".
    pub timing: TimingDto,
    /// Duration (s).
    pub duration: f64,
    /// Sample period used (s).
    pub sample_period: f64,
    /// Number of samples.
    pub sample_count: usize,
    /// The samples.
    pub samples: Vec<PlanSampleOut>,
    /// The checks.
    pub checks: ChecksOut,
    /// The trajectory.
    pub trajectory: TrajectoryOut,
    /// What the planner changed in the request (e.g. a dropped coincident waypoint); empty
    /// when nothing.
    pub warnings: Vec<WarningOut>,
    /// G-code plans only: the time span of every program line that moves or dwells.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocks: Option<Vec<BlockOut>>,
}

/// Violations as a JSON array, for error details.
pub fn violations_json(v: &[TrajectoryViolation]) -> serde_json::Value {
    serde_json::to_value(v.iter().map(TrajectoryViolationOut::from).collect::<Vec<_>>()).unwrap_or_default()
}

/// Each of `v` finite and > 0 (the words of the core's own check).
fn positive_all(field: &str, v: &[f64]) -> Result<(), ApiError> {
    for (i, &x) in v.iter().enumerate() {
        if !(x.is_finite() && x > 0.0) {
            return Err(ApiError::invalid(
                format!("{field}[{i}]"),
                format!("limit must be finite and > 0, got {x}"),
            ));
        }
    }
    Ok(())
}

/// A given slider limit: finite, > 0 and at most the robot's own limit (a request may tighten
/// the machine's limits, never raise them: the checks judge the tighter of the two).
fn slider_limit(
    field: &str,
    value: Option<f64>,
    unit: &str,
    robot_limit: (&str, f64),
) -> Result<Option<f64>, ApiError> {
    let Some(x) = value else { return Ok(None) };
    if !(x.is_finite() && x > 0.0) {
        return Err(ApiError::invalid(field, format!("limit must be finite and > 0, got {x}")));
    }
    let (what, limit) = robot_limit;
    if x > limit {
        // A check against the robot (another field): 422.
        return Err(ApiError::infeasible(
            field,
            format!(
                "{x} {unit} exceeds the robot's {what} limit {limit} {unit} (a request may only tighten the robot's limits)"
            ),
        ));
    }
    Ok(Some(x))
}

/// A per-coordinate limit array: as given (validated), or under machine timing when absent no
/// limit (infinity in every entry); under coordinate timing it is required.
fn coordinate_limits(field: &str, value: Option<[f64; 6]>, timing: TimingDto) -> Result<[f64; 6], ApiError> {
    match value {
        Some(v) => {
            positive_all(field, &v)?;
            Ok(v)
        }
        None if timing == TimingDto::Machine => Ok([f64::INFINITY; 6]),
        None => Err(ApiError::invalid(field, "required with \"timing\": \"coordinate\"")),
    }
}

/// The path limits of a request (validated where the core does not: presence by timing, slider
/// limits against the robot's).
fn path_limits(req: &PlanRequest, robot: &crate::model::LimitsSpec) -> Result<PathLimits, ApiError> {
    let timing = req.timing;
    let none = LimitsDto::default();
    let l = match (&req.limits, timing) {
        (Some(l), _) => l,
        (None, TimingDto::Machine) => &none,
        (None, TimingDto::Coordinate) => {
            return Err(ApiError::invalid("limits", "required with \"timing\": \"coordinate\""));
        }
    };
    let velocity = coordinate_limits("limits.velocity", l.velocity, timing)?;
    let acceleration = coordinate_limits("limits.acceleration", l.acceleration, timing)?;
    let sl = req.slider_limits.clone().unwrap_or_default();
    let slider_velocity =
        slider_limit("slider_limits.velocity", sl.velocity, "m/s", ("slider speed", robot.slider_speed))?;
    let slider_acceleration = slider_limit(
        "slider_limits.acceleration",
        sl.acceleration,
        "m/s²",
        ("slider acceleration", robot.slider_acceleration),
    )?;
    let slider_force = slider_limit("slider_limits.force", sl.force, "N", ("force", robot.force))?;
    if let Some(j) = sl.jerk
        && !(j.is_finite() && j > 0.0)
    {
        return Err(ApiError::invalid(
            "slider_limits.jerk",
            format!("limit must be finite and > 0, got {j}"),
        ));
    }
    Ok(PathLimits {
        velocity,
        acceleration,
        jerk: l.jerk,
        feed: l.feed,
        slider_velocity: slider_velocity.unwrap_or(robot.slider_speed),
        slider_acceleration: slider_acceleration.unwrap_or(robot.slider_acceleration),
        slider_jerk: sl.jerk,
        slider_force: slider_force.unwrap_or(robot.force),
    })
}

/// A request converted into the core's inputs, with the translation of its program.
#[derive(Debug, Clone)]
pub struct PreparedPlan {
    /// Robot and dynamics options.
    pub prepared: super::evaluate::Prepared,
    /// The path.
    pub input: PathInput,
    /// The plan options.
    pub opts: PlanOptions,
    /// A G-code plan's translation (source map and warnings).
    pub gcode: Option<crate::gcode::Translation>,
    /// Whether the samples carry the pose state (`include`).
    pub pose_state: bool,
}

impl PreparedPlan {
    /// Plans it (the core planner), errors mapped onto the wire and, for a G-code plan, naming
    /// the program line of a waypoint.
    pub fn plan(&self) -> Result<Plan, ApiError> {
        plan(&self.prepared.robot, &self.input, &self.opts).map_err(|e| self.error(plan_error(e)))
    }

    /// A planner error of this request: for a G-code plan, naming the line of the waypoint.
    pub fn error(&self, e: ApiError) -> ApiError {
        match &self.gcode {
            Some(t) => super::gcode::locate(e, t),
            None => e,
        }
    }

    /// The answer to this request.
    pub fn response(&self, plan: &Plan) -> PlanResponse {
        let robot = &self.prepared.robot;
        let mut r = response(robot.name(), plan, &self.opts, self.pose_state, robot.drives());
        if let Some(t) = &self.gcode {
            let gw = t.warnings.iter().map(|w| WarningOut {
                code: w.code.to_string(),
                field: "gcode".into(),
                message: w.message.clone(),
                line: Some(w.line),
                column: Some(w.column),
                count: Some(w.count),
            });
            r.warnings = gw.chain(r.warnings).collect();
            r.blocks = Some(super::gcode::blocks_out(&crate::gcode::block_times(t, &plan.trajectory)));
        }
        r
    }
}

/// Converts a request into the core's inputs (validated).
pub fn to_core(
    robots: &Robots,
    req: &PlanRequest,
    max_samples: usize,
) -> Result<(super::evaluate::Prepared, PathInput, PlanOptions), ApiError> {
    let p = prepare_plan(robots, req, max_samples, None)?;
    Ok((p.prepared, p.input, p.opts))
}

/// The waypoints of a G-code plan: the translation's, with each feed capped by the request's
/// `limits.feed` (which then caps no other move: a G0 runs at the machine's limits).
fn gcode_waypoints(
    robot: &crate::model::Robot,
    req: &PlanRequest,
    text: &str,
    max_moves: Option<usize>,
) -> Result<(Vec<Waypoint>, crate::gcode::Translation), ApiError> {
    let t = super::gcode::translate_program(robot, text, req.gcode_options.as_ref(), max_moves)?;
    let cap = req.limits.as_ref().and_then(|l| l.feed);
    if let Some(c) = cap
        && !(c.is_finite() && c > 0.0)
    {
        return Err(ApiError::invalid("limits.feed", format!("limit must be finite and > 0, got {c}")));
    }
    let wps = t
        .waypoints
        .iter()
        .map(|w| Waypoint { feed: w.feed.map(|f| cap.map_or(f, |c| f.min(c))), ..*w })
        .collect();
    Ok((wps, t))
}

/// Converts a request into the core's inputs (validated), translating its program if it has
/// one; a program with more than `max_moves` moves (`None`: no limit) is refused (413) as soon
/// as its translation passes the limit.
pub fn prepare_plan(
    robots: &Robots,
    req: &PlanRequest,
    max_samples: usize,
    max_moves: Option<usize>,
) -> Result<PreparedPlan, ApiError> {
    let p = prepare(
        robots,
        &CommonOptions {
            robot: &req.robot,
            link_model: req.link_model,
            friction: req.friction,
            link_inertia: req.link_inertia,
            wrench: req.wrench.as_ref(),
            payload: req.payload.as_ref(),
            friction_tolerance: req.friction_tolerance,
        },
    )?;
    let (dtos, gcode) = match (&req.waypoints, &req.gcode) {
        (Some(_), Some(_)) => {
            return Err(ApiError::invalid("gcode", "give either waypoints or gcode, not both"));
        }
        (None, None) => {
            return Err(ApiError::invalid(
                "waypoints",
                "missing: give waypoints, or a G-code program in gcode",
            ));
        }
        (Some(w), None) => {
            if req.gcode_options.is_some() {
                return Err(ApiError::invalid("gcode_options", "belongs to a G-code plan (gcode) only"));
            }
            (w.as_slice(), None)
        }
        (None, Some(text)) => (&[][..], Some(gcode_waypoints(&p.robot, req, text, max_moves)?)),
    };
    if gcode.is_none() && dtos.len() < 2 {
        return Err(ApiError::invalid("waypoints", format!("need at least 2 waypoints, got {}", dtos.len())));
    }
    let mut waypoints = Vec::with_capacity(dtos.len());
    for (i, w) in dtos.iter().enumerate() {
        let f = format!("waypoints[{i}]");
        finite_all(&format!("{f}.pose"), &w.pose)?;
        // The bound the API description states, before any reachability check (422).
        let max = crate::planner::types::MAX_COORDINATE;
        if let Some(k) = w.pose.iter().position(|x| x.abs() > max) {
            return Err(ApiError::invalid(
                format!("{f}.pose[{k}]"),
                format!("magnitude must be at most {max}, got {}", w.pose[k]),
            ));
        }
        let arc_fields =
            w.center.is_some() || w.normal.is_some() || w.turns.is_some() || w.radius_tolerance.is_some();
        let motion = match w.motion {
            MoveDto::Linear | MoveDto::Rapid if arc_fields => {
                return Err(ApiError::invalid(
                    format!("{f}.move"),
                    "center, normal, turns and radius_tolerance belong to \"arc\" moves only",
                ));
            }
            MoveDto::Linear => Move::Linear,
            MoveDto::Rapid => Move::Rapid,
            MoveDto::Arc => {
                let center = w
                    .center
                    .ok_or_else(|| ApiError::invalid(format!("{f}.center"), "an arc needs its centre"))?;
                let normal = w.normal.unwrap_or([0.0, 0.0, 1.0]);
                finite_all(&format!("{f}.center"), &center)?;
                finite_all(&format!("{f}.normal"), &normal)?;
                Move::Arc { center, normal, turns: w.turns.unwrap_or(0) }
            }
        };
        for (name, v) in [
            ("feed", w.feed),
            ("blend_tolerance", w.blend_tolerance),
            ("dwell", w.dwell),
            ("radius_tolerance", w.radius_tolerance),
        ] {
            if let Some(x) = v.filter(|x| !x.is_finite()) {
                return Err(ApiError::invalid(
                    format!("{f}.{name}"),
                    format!("must be a finite number, got {x}"),
                ));
            }
        }
        waypoints.push(Waypoint {
            pose: w.pose,
            motion,
            feed: w.feed,
            blend_tolerance: w.blend_tolerance,
            dwell: w.dwell.unwrap_or(0.0),
            radius_tolerance: w.radius_tolerance,
        });
    }
    let mut limits = path_limits(req, p.robot.limits())?;
    let translation = match gcode {
        Some((wps, t)) => {
            waypoints = wps;
            // The feed cap is in every feed waypoint already; G0 has none.
            limits.feed = None;
            if waypoints.len() < 2 {
                if waypoints[0].dwell == 0.0 {
                    return Err(ApiError::invalid(
                        "gcode",
                        "the program has no move and no dwell: nothing to plan",
                    ));
                }
                // Dwells only: the planner needs two waypoints (it drops the copy, keeping the dwell).
                waypoints.push(Waypoint::new(waypoints[0].pose, Move::Linear));
            }
            Some(t)
        }
        None => None,
    };
    if !(req.blend_tolerance.is_finite() && req.blend_tolerance >= 0.0) {
        return Err(ApiError::invalid(
            "blend_tolerance",
            format!("must be a finite number >= 0, got {}", req.blend_tolerance),
        ));
    }
    let sample_period = req.sample_period.unwrap_or(DEFAULT_SAMPLE_PERIOD);
    if !(sample_period.is_finite() && sample_period > 0.0) {
        return Err(ApiError::invalid(
            "sample_period",
            format!("must be a finite number > 0 s, got {sample_period}"),
        ));
    }
    let input = PathInput { waypoints, limits, blend_tolerance: req.blend_tolerance };
    let opts = PlanOptions {
        link_model: p.link_model,
        dynamics: p.options,
        sample_period,
        policy: match req.on_violation {
            OnViolationDto::Report => ViolationPolicy::Report,
            OnViolationDto::Reject => ViolationPolicy::Reject,
            OnViolationDto::SlowDown => ViolationPolicy::SlowDown,
        },
        max_samples,
        timing: req.timing.into(),
        // The service sets the request's token (its deadline, its client).
        cancel: crate::cancel::Cancel::default(),
    };
    let pose_state = match &req.include {
        None => true,
        Some(list) => {
            let why = "evaluate answers (plan samples carry only \"pose_state\" of the optional groups; evaluate the samples for the others)";
            let refused: Vec<Group> = Group::ALL.into_iter().filter(|&g| g != Group::PoseState).collect();
            Include::from_list(list, true, &refused, why)?.has(Group::PoseState)
        }
    };
    Ok(PreparedPlan { prepared: p, input, opts, gcode: translation, pose_state })
}

/// Maps a core planning error onto the wire error.
pub fn plan_error(e: PlanError) -> ApiError {
    match e {
        PlanError::Trajectory(TrajectoryError::Infeasible { ref field, locked: Some(ref lock), .. }) => {
            let (field, (scale, joints)) = (field.clone(), (lock.0, &lock.1));
            let full = e.to_string();
            let message = full.strip_prefix(&format!("{field}: ")).unwrap_or(&full).to_string();
            ApiError::self_locking(field, message).with_details(lock_details(scale, joints))
        }
        PlanError::Trajectory(t) => {
            let (field, full) = (t.field().to_string(), t.to_string());
            let message = full.strip_prefix(&format!("{field}: ")).unwrap_or(&full).to_string();
            // A value out of its own bounds (the API description states each) is invalid
            // input; a check across fields (a misplaced option, an arc that is not one, an
            // option the timing does not support, no motion) or against the machine (machine
            // timing finding no admissible motion, an unreachable rapid move) is infeasible.
            if t.is_cross_field() {
                ApiError::infeasible(field, message)
            } else {
                ApiError::invalid(field, message)
            }
        }
        PlanError::InvalidOption { field, reason } => ApiError::invalid(field, reason),
        // The service answers a cancelled request with its deadline's error; a library caller
        // that cancels gets this.
        PlanError::Cancelled(c) => ApiError::infeasible("request", c.to_string()),
        PlanError::TooManySamples { samples, duration, limit } => ApiError::invalid(
            "sample_period",
            format!("{} exceed the limit of {limit}", crate::planner::plan::samples_over(samples, duration)),
        ),
        PlanError::UnreachableWaypoint { index, ref source } => {
            ApiError::infeasible(format!("waypoints[{index}].pose"), source.to_string())
        }
        PlanError::Unreachable { .. } => ApiError::infeasible("waypoints", e.to_string()),
        PlanError::Dynamics { t, source: DynamicsError::SelfLocking { scale, ref joints } } => {
            // One violation "self_locking" per leg involved, at the instant of the lock.
            let mut legs: Vec<usize> = joints.iter().map(|j| j.leg).collect();
            legs.sort_unstable();
            legs.dedup();
            let d: Vec<_> = legs
                .iter()
                .map(|&leg| {
                    let names: Vec<_> =
                        joints.iter().filter(|j| j.leg == leg).map(|j| j.joint.as_str()).collect();
                    serde_json::json!({
                        "kind": "self_locking", "leg": leg, "joints": names, "first_time": t,
                        "worst_time": t, "worst_value": scale, "limit": 1.0,
                    })
                })
                .collect();
            ApiError::self_locking("waypoints", e.to_string()).with_details(serde_json::Value::Array(d))
        }
        PlanError::Dynamics { .. } => ApiError::infeasible("waypoints", e.to_string()),
        PlanError::Rejected { ref violations } => {
            let d = violations_json(violations);
            ApiError::infeasible("on_violation", e.to_string()).with_details(d)
        }
        PlanError::Unfixable { ref violations, waypoint, .. } => {
            // The place, not the policy: the request may not have set on_violation at all.
            let d = violations_json(violations);
            ApiError::infeasible(format!("waypoints[{waypoint}]"), e.to_string()).with_details(d)
        }
        PlanError::WaypointBeyondLimits { index, ref reason } => {
            ApiError::infeasible(format!("waypoints[{index}].pose"), reason.clone())
        }
    }
}

/// Runs a plan request.
pub fn run_plan(robots: &Robots, req: &PlanRequest, max_samples: usize) -> Result<PlanResponse, ApiError> {
    let p = prepare_plan(robots, req, max_samples, None)?;
    let result = p.plan()?;
    Ok(p.response(&result))
}

/// Builds the answer (`opts`: the options it was planned with).
pub fn response(
    robot: &str,
    plan: &Plan,
    opts: &PlanOptions,
    pose_state: bool,
    drives: Option<&[Drive; LEGS]>,
) -> PlanResponse {
    let c = &plan.checks;
    PlanResponse {
        robot: robot.to_string(),
        timing: opts.timing.into(),
        duration: plan.trajectory.duration(),
        sample_period: opts.sample_period,
        sample_count: plan.samples.len(),
        samples: plan.samples.iter().map(|s| PlanSampleOut::new(s, pose_state, drives)).collect(),
        checks: ChecksOut {
            ok: c.ok,
            violations: c.violations.iter().map(Into::into).collect(),
            peak_slider_speed: c.peak_slider_speed,
            peak_force: c.peak_force,
            min_stroke_margin: c.min_stroke_margin,
            max_condition: c.max_condition.is_finite().then_some(c.max_condition),
        },
        trajectory: TrajectoryOut {
            pieces: plan.trajectory.pieces().iter().map(piece_json).collect(),
            time_scale: plan.time_scale.clone(),
        },
        warnings: warnings(plan),
        blocks: None,
    }
}

/// The plan's warnings on the wire.
pub fn warnings(plan: &Plan) -> Vec<WarningOut> {
    plan.trajectory
        .warnings()
        .iter()
        .map(|w| WarningOut {
            code: w.code.to_string(),
            field: w.field.clone(),
            message: w.message.clone(),
            line: None,
            column: None,
            count: None,
        })
        .collect()
}

fn piece_json(p: &crate::planner::trajectory::Piece) -> serde_json::Value {
    use crate::planner::profile::Limit;
    use crate::planner::trajectory::LimitSource;
    let phases: Vec<_> = p
        .phases
        .iter()
        .map(|ph| {
            let binding = ph.binding.map(|b| {
                let (source, index) = match b.source {
                    LimitSource::Coordinate(k) => ("coordinate", Some(k)),
                    LimitSource::Feed => ("feed", None),
                    LimitSource::Slider(i) => ("slider", Some(i)),
                };
                let limit = match b.limit {
                    Limit::Velocity => "velocity",
                    Limit::Acceleration => "acceleration",
                    Limit::Jerk => "jerk",
                    Limit::Force => "force",
                };
                serde_json::json!({ "source": source, "index": index, "limit": limit })
            });
            serde_json::json!({
                "t_start": ph.t_start, "t_end": ph.t_end, "kind": ph.kind.name(), "binding": binding,
            })
        })
        .collect();
    serde_json::json!({
        "index": p.index,
        "kind": p.kind.name(),
        "t_start": p.t_start,
        "t_end": p.t_end,
        "first_waypoint": p.first_waypoint,
        "last_waypoint": p.last_waypoint,
        "time_scale": p.time_scale,
        "jerk_limited": p.jerk_limited,
        "phases": phases,
    })
}

/// Samples a request would produce, for limits checked before any work (the trajectory's
/// duration is needed, so the path is planned; that is cheap next to the sampling).
pub fn planned_sample_count(duration: f64, sample_period: f64) -> usize {
    sample_count(duration, sample_period)
}

/// The default cap on samples.
pub const MAX_SAMPLES: usize = DEFAULT_MAX_SAMPLES;
