//! `hexaslide evaluate` / `POST /v1/evaluate`: inverse kinematics and dynamics of given
//! platform samples. The request and response types here are the JSON contract.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::error::{ApiError, finite_all};
use super::model_file::BodyFile;
use super::robots::{RobotRef, Robots};
use crate::checks::{self, Violation};
use crate::dynamics::{
    Contributions, Dynamics, DynamicsError, DynamicsOptions, FRICTION_MAX_ITERATIONS, FRICTION_TOLERANCE,
    LockedJoint, Wrench, force_contributions, motor_setpoints,
};
use crate::kinematics::forward::singularity_from;
use crate::kinematics::{IkError, Kinematics, LinkModel, PoseState, Singularity};
use crate::model::{LEGS, Robot};

/// Default cap on the number of samples of one request.
pub const DEFAULT_MAX_SAMPLES: usize = 1_000_000;

fn yes() -> bool {
    true
}

/// `link_model` on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkModelDto {
    /// Eq. 19 (default).
    #[default]
    Slender,
    /// Universal-joint frame, spin included.
    Exact,
}

impl From<LinkModelDto> for LinkModel {
    fn from(m: LinkModelDto) -> Self {
        match m {
            LinkModelDto::Slender => LinkModel::Slender,
            LinkModelDto::Exact => LinkModel::Exact,
        }
    }
}

/// An external wrench on the platform, base frame; the force acts at the tool point C.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WrenchDto {
    /// Force (N). Default zero.
    #[serde(default)]
    pub force: [f64; 3],
    /// Moment (N·m). Default zero.
    #[serde(default)]
    pub moment: [f64; 3],
}

impl WrenchDto {
    /// Checks finiteness (naming `field`) and converts.
    pub fn to_core(&self, field: &str) -> Result<Wrench, ApiError> {
        finite_all(&format!("{field}.force"), &self.force)?;
        finite_all(&format!("{field}.moment"), &self.moment)?;
        Ok(Wrench { force: Vector3::from(self.force), moment: Vector3::from(self.moment) })
    }
}

/// Options shared by evaluate and plan: which robot, which model, what to include.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvaluateRequest {
    /// A robot name or an inline robot. Default "paper".
    #[serde(default)]
    pub robot: RobotRef,
    /// "slender" (default) or "exact".
    #[serde(default)]
    pub link_model: LinkModelDto,
    /// Joint friction. Default true.
    #[serde(default = "yes")]
    pub friction: bool,
    /// Link inertia. Default true.
    #[serde(default = "yes")]
    pub link_inertia: bool,
    /// External wrench on the platform, for every sample that does not give its own.
    #[serde(default)]
    pub wrench: Option<WrenchDto>,
    /// Tool or workpiece added to the platform for this request.
    #[serde(default)]
    pub payload: Option<BodyFile>,
    /// Include the split of the forces by source. Default true (with `include`: not given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contributions: Option<bool>,
    /// The optional groups of each sample's answer; absent: every group (contributions as
    /// `contributions` says, friction when on); `[]`: only t, the slider motion and the force.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub include: Option<Vec<Group>>,
    /// Tolerance of the friction fixed point (N). Default 1e-10.
    #[serde(default)]
    pub friction_tolerance: Option<f64>,
    /// The instants to evaluate.
    pub samples: Vec<SampleIn>,
}

/// One instant of platform motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SampleIn {
    /// Time (s), echoed back. Default 0.
    #[serde(default)]
    pub t: f64,
    /// [x, y, z, psi, theta, phi] (m, rad).
    pub pose: [f64; 6],
    /// Time derivative of `pose` (Euler-angle rates). Default zero.
    #[serde(default)]
    pub velocity: [f64; 6],
    /// Second time derivative of `pose`. Default zero.
    #[serde(default)]
    pub acceleration: [f64; 6],
    /// Wrench for this sample, replacing the request's.
    #[serde(default)]
    pub wrench: Option<WrenchDto>,
}

/// Joint reactions of one sample (N, N·m; base frame; one 3-vector per leg).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReactionsOut {
    /// F_A: slider on link, at the universal joint.
    pub f_a: [[f64; 3]; LEGS],
    /// F_B: platform on link, at the spherical joint.
    pub f_b: [[f64; 3]; LEGS],
    /// N: linear guide on slider.
    pub normal: [[f64; 3]; LEGS],
    /// Constraint moment of the universal joint on the link.
    pub u_moment: [[f64; 3]; LEGS],
}

/// Friction at the fixed point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrictionOut {
    /// f_s, along +a (N).
    pub slider: [f64; LEGS],
    /// f_u on the link (N·m).
    pub u_joint: [[f64; 3]; LEGS],
    /// f_p on the link (N·m).
    pub s_joint: [[f64; 3]; LEGS],
    /// Friction evaluations: fixed-point steps, plus Newton steps where it stalled.
    pub iterations: u32,
    /// max |g(x) - x| at the answer (N): how far the reaction magnitudes the friction was
    /// evaluated at are from those it causes.
    pub change: f64,
    /// Which solve found the friction: "fixed_point", "newton" or "continuation".
    pub method: String,
}

/// The force split by source (N); the parts add up to `force`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContributionsOut {
    /// m_s lambdaddot.
    pub slider_inertia: [f64; LEGS],
    /// Link inertia.
    pub link_inertia: [f64; LEGS],
    /// Platform (and payload) inertia.
    pub platform: [f64; LEGS],
    /// Weight of every moving body.
    pub gravity: [f64; LEGS],
    /// External wrench.
    pub wrench: [f64; LEGS],
    /// Slider friction.
    pub slider_friction: [f64; LEGS],
    /// Universal-joint friction.
    pub u_friction: [f64; LEGS],
    /// Spherical-joint friction.
    pub s_friction: [f64; LEGS],
}

impl From<&Contributions> for ContributionsOut {
    fn from(c: &Contributions) -> Self {
        Self {
            slider_inertia: c.slider_inertia,
            link_inertia: c.link_inertia,
            platform: c.platform,
            gravity: c.gravity,
            wrench: c.wrench,
            slider_friction: c.slider_friction,
            u_friction: c.u_friction,
            s_friction: c.s_friction,
        }
    }
}

/// Link motion (base frame).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinksOut {
    /// Unit vectors n from A to B.
    pub direction: [[f64; 3]; LEGS],
    /// Angular velocities (rad/s).
    pub angular_velocity: [[f64; 3]; LEGS],
    /// Angular accelerations (rad/s²).
    pub angular_acceleration: [[f64; 3]; LEGS],
}

/// Singularity measures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SingularityOut {
    /// Condition number of T1 (null if T1 is exactly singular).
    pub t1_condition: Option<f64>,
    /// Smallest |n_i·a_i|.
    pub min_transmission: f64,
    /// Its leg (0-based).
    pub min_transmission_leg: usize,
}

impl From<&Singularity> for SingularityOut {
    fn from(s: &Singularity) -> Self {
        Self {
            t1_condition: s.t1_condition.is_finite().then_some(s.t1_condition),
            min_transmission: s.min_transmission,
            min_transmission_leg: s.min_transmission_leg,
        }
    }
}

/// A broken limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViolationOut {
    /// "stroke", "slider_speed", "slider_acceleration", "force", "u_joint", "s_joint" or
    /// "singularity".
    pub kind: String,
    /// Leg, 0-based (absent for "singularity").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg: Option<usize>,
    /// The offending value.
    pub value: Option<f64>,
    /// The limit.
    pub limit: f64,
}

impl From<&Violation> for ViolationOut {
    fn from(v: &Violation) -> Self {
        Self {
            kind: v.kind.as_str().to_string(),
            leg: v.leg,
            value: v.value.is_finite().then_some(v.value),
            limit: v.limit,
        }
    }
}

/// An optional group of a sample's answer, as `include` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Group {
    /// `reactions`: F_A, F_B, N, the universal joint's constraint moment.
    Reactions,
    /// `friction`: the friction forces and moments (friction on only).
    Friction,
    /// `contributions`: the force split by source.
    Contributions,
    /// `links`: link directions and angular motion.
    Links,
    /// `angles`: `u_angle` and `s_angle`.
    Angles,
    /// `stroke_margin`.
    StrokeMargin,
    /// `singularity`: the T1 condition number (an SVD) and the transmission.
    Singularity,
    /// `violations`: per-sample violations, and `ok` and `violation_count`.
    Violations,
    /// Plans only: `pose`, `velocity` and `acceleration` of each sample.
    PoseState,
}

impl Group {
    /// Every group, in answer order.
    pub const ALL: [Group; 9] = [
        Group::Reactions,
        Group::Friction,
        Group::Contributions,
        Group::Links,
        Group::Angles,
        Group::StrokeMargin,
        Group::Singularity,
        Group::Violations,
        Group::PoseState,
    ];

    /// The wire name.
    pub fn as_str(self) -> &'static str {
        match self {
            Group::Reactions => "reactions",
            Group::Friction => "friction",
            Group::Contributions => "contributions",
            Group::Links => "links",
            Group::Angles => "angles",
            Group::StrokeMargin => "stroke_margin",
            Group::Singularity => "singularity",
            Group::Violations => "violations",
            Group::PoseState => "pose_state",
        }
    }
}

/// A set of [`Group`]s.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Include(u16);

impl Include {
    /// No optional group.
    pub const NONE: Include = Include(0);

    /// This set and `g`.
    pub fn with(self, g: Group) -> Self {
        Self(self.0 | 1 << g as u16)
    }

    /// Whether `g` is in the set.
    pub fn has(self, g: Group) -> bool {
        self.0 & (1 << g as u16) != 0
    }

    /// The groups an evaluate answer carries: `include` if given (`contributions` must then
    /// not be), else today's answer (every group, contributions as `contributions` says,
    /// default on). Friction is carried only with friction on; asking for it with friction off,
    /// or for `pose_state` (plans only), is an error naming the entry.
    pub fn for_evaluate(
        include: Option<&[Group]>,
        contributions: Option<bool>,
        friction: bool,
    ) -> Result<Self, ApiError> {
        let Some(list) = include else {
            let mut set = Include::NONE;
            for g in Group::ALL {
                let skip = match g {
                    Group::Contributions => !contributions.unwrap_or(true),
                    Group::Friction => !friction,
                    Group::PoseState => true,
                    _ => false,
                };
                if !skip {
                    set = set.with(g);
                }
            }
            return Ok(set);
        };
        if contributions.is_some() {
            return Err(ApiError::invalid(
                "contributions",
                "give either `contributions` or `include` (with \"contributions\" in it), not both",
            ));
        }
        Self::from_list(list, friction, &[Group::PoseState], "plan answers only")
    }

    /// The set of `list`, refusing the groups of `refused` (why: `why`) and friction when it
    /// is off.
    pub(crate) fn from_list(
        list: &[Group],
        friction: bool,
        refused: &[Group],
        why: &str,
    ) -> Result<Self, ApiError> {
        let mut set = Include::NONE;
        for (i, &g) in list.iter().enumerate() {
            if refused.contains(&g) {
                return Err(ApiError::invalid(
                    format!("include[{i}]"),
                    format!("\"{}\" is for {why}", g.as_str()),
                ));
            }
            if g == Group::Friction && !friction {
                return Err(ApiError::infeasible(
                    format!("include[{i}]"),
                    "\"friction\" asks for the friction of a request with \"friction\": false",
                ));
            }
            set = set.with(g);
        }
        Ok(set)
    }
}

/// One evaluated sample. The optional groups are absent when not included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleOut {
    /// Time (s), as sent.
    pub t: f64,
    /// lambda (m).
    pub slider_position: [f64; LEGS],
    /// lambdadot (m/s).
    pub slider_velocity: [f64; LEGS],
    /// lambdaddot (m/s²).
    pub slider_acceleration: [f64; LEGS],
    /// Actuator forces tau (N).
    pub force: [f64; LEGS],
    /// Joint reactions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reactions: Option<Box<ReactionsOut>>,
    /// Friction (absent when friction is off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<Box<FrictionOut>>,
    /// Force contributions (absent when not requested).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contributions: Option<Box<ContributionsOut>>,
    /// Link motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub links: Option<Box<LinksOut>>,
    /// Universal-joint deflections (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_angle: Option<[f64; LEGS]>,
    /// Spherical-joint deflections (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s_angle: Option<[f64; LEGS]>,
    /// Distance to the nearer end of the allowed stroke (m), negative outside.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stroke_margin: Option<[f64; LEGS]>,
    /// Singularity measures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub singularity: Option<SingularityOut>,
    /// Limits broken at this sample.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub violations: Option<Vec<ViolationOut>>,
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

/// The answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvaluateResponse {
    /// Robot name.
    pub robot: String,
    /// Link model used.
    pub link_model: LinkModelDto,
    /// Whether friction was included.
    pub friction: bool,
    /// Whether link inertia was included.
    pub link_inertia: bool,
    /// The samples, in request order. Before `ok` and `violation_count`, which sum over them,
    /// so that a long answer can be sent as its samples are computed.
    pub samples: Vec<SampleOut>,
    /// True when no sample broke a limit (absent without the `violations` group).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ok: Option<bool>,
    /// Number of limit violations over all samples (absent without the `violations` group).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub violation_count: Option<usize>,
}

/// Everything decided once per request.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The robot, payload included.
    pub robot: std::sync::Arc<Robot>,
    /// Link model.
    pub link_model: LinkModel,
    /// Dynamics options (wrench = the request's default wrench).
    pub options: DynamicsOptions,
}

/// The request options shared by evaluate and plan.
#[derive(Debug, Clone, Copy)]
pub struct CommonOptions<'a> {
    /// `robot`.
    pub robot: &'a RobotRef,
    /// `link_model`.
    pub link_model: LinkModelDto,
    /// `friction`.
    pub friction: bool,
    /// `link_inertia`.
    pub link_inertia: bool,
    /// `wrench`.
    pub wrench: Option<&'a WrenchDto>,
    /// `payload`.
    pub payload: Option<&'a BodyFile>,
    /// `friction_tolerance`.
    pub friction_tolerance: Option<f64>,
}

/// Resolves the robot, payload, wrench and options shared by evaluate and plan.
pub fn prepare(robots: &Robots, o: &CommonOptions<'_>) -> Result<Prepared, ApiError> {
    let CommonOptions { robot, link_model, friction, link_inertia, wrench, payload, friction_tolerance } = *o;
    let mut robot = robots.resolve(robot)?;
    if let Some(p) = payload {
        p.inertia.check("payload.inertia")?;
        robot = std::sync::Arc::new(robot.with_payload(&p.to_core()).map_err(ApiError::from)?);
    }
    let wrench = match wrench {
        Some(w) => w.to_core("wrench")?,
        None => Wrench::default(),
    };
    let tol = friction_tolerance.unwrap_or(FRICTION_TOLERANCE);
    if !(tol.is_finite() && tol > 0.0) {
        return Err(ApiError::invalid(
            "friction_tolerance",
            format!("must be a finite number > 0, got {tol}"),
        ));
    }
    Ok(Prepared {
        robot,
        link_model: link_model.into(),
        options: DynamicsOptions {
            friction,
            link_inertia,
            wrench,
            friction_tolerance: tol,
            friction_max_iterations: FRICTION_MAX_ITERATIONS,
        },
    })
}

/// The kinematics of one sample, updated in place (for loops over many samples: the answer is
/// written where it lives), with errors naming the sample's field, which `field` builds (e.g.
/// `samples[3]`) only for an error.
pub fn update_kinematics(
    p: &Prepared,
    state: &PoseState,
    kin: &mut Kinematics,
    field: impl FnOnce() -> String,
) -> Result<(), ApiError> {
    kin.update(&p.robot, state, p.link_model).map_err(|e| {
        let field = field();
        match e {
            IkError::NotFinite { field: f, index, value } => ApiError::invalid(
                format!("{field}.{f}[{index}]"),
                format!("must be a finite number, got {value}"),
            ),
            other => ApiError::infeasible(format!("{field}.pose"), other.to_string()),
        }
    })
}

/// A core dynamics error of the sample `field` on the wire. Self-locking details:
/// `{"scale": S, "joints": [{"leg": 0-based, "joint": "universal"|"spherical"}]}`.
pub fn dynamics_error(e: DynamicsError, field: &str) -> ApiError {
    match e {
        DynamicsError::NotFinite { field: f } => ApiError::invalid(format!("{field}.{f}"), e.to_string()),
        DynamicsError::SelfLocking { scale, ref joints } => {
            ApiError::self_locking(format!("{field}.pose"), e.to_string())
                .with_details(lock_details(scale, joints))
        }
        other => ApiError::infeasible(format!("{field}.pose"), other.to_string()),
    }
}

/// The details of a self-locking error: `{"scale": S, "joints": [{"leg", "joint"}]}`.
pub fn lock_details(scale: f64, joints: &[LockedJoint]) -> serde_json::Value {
    let joints: Vec<_> =
        joints.iter().map(|j| serde_json::json!({ "leg": j.leg, "joint": j.joint.as_str() })).collect();
    serde_json::json!({ "scale": scale, "joints": joints })
}

/// The dynamics of one sample, updated in place, with errors naming the sample's field, which
/// `field` builds only for an error.
pub fn update_dynamics(
    p: &Prepared,
    kin: &Kinematics,
    options: &DynamicsOptions,
    d: &mut Dynamics,
    field: impl FnOnce() -> String,
) -> Result<(), ApiError> {
    if let Err(e) = d.update(&p.robot, kin, options) {
        return Err(dynamics_error(e, &field()));
    }
    let finite = d.force.iter().all(|x| x.is_finite())
        && d.f_a.iter().chain(&d.f_b).chain(&d.normal).all(|v| v.iter().all(|x| x.is_finite()));
    if !finite {
        return Err(ApiError::infeasible(
            format!("{}.pose", field()),
            "the forces are not finite: the pose is at (or numerically at) a singularity",
        ));
    }
    Ok(())
}

fn v3s(v: &[Vector3<f64>; LEGS]) -> [[f64; 3]; LEGS] {
    v.map(Into::into)
}

/// Builds a [`SampleOut`] from the core results, with the groups of `include` (the
/// contributions, when included, computed by the caller). The singularity measures (an SVD)
/// are computed only for the `singularity` and `violations` groups.
pub fn sample_out(
    p: &Prepared,
    t: f64,
    kin: &Kinematics,
    dynamics: &Dynamics,
    contributions: Option<&Contributions>,
    include: Include,
) -> SampleOut {
    let robot = &p.robot;
    let has = |g| include.has(g);
    let sing = (has(Group::Singularity) || has(Group::Violations)).then(|| {
        let gb = std::array::from_fn(|i| kin.legs[i].b.pos - kin.g.pos);
        singularity_from(robot, &kin.legs.map(|l| l.n), &gb)
    });
    let violations = has(Group::Violations).then(|| {
        checks::violations(robot, kin, Some(&dynamics.force), sing.as_ref()).iter().map(Into::into).collect()
    });
    let (lambda, lambda_dot, lambda_ddot) = (kin.lambda(), kin.lambda_dot(), kin.lambda_ddot());
    let motor =
        robot.drives().map(|d| motor_setpoints(d, &lambda, &lambda_dot, &lambda_ddot, &dynamics.force));
    SampleOut {
        t,
        slider_position: lambda,
        slider_velocity: lambda_dot,
        slider_acceleration: lambda_ddot,
        force: dynamics.force,
        reactions: has(Group::Reactions).then(|| {
            Box::new(ReactionsOut {
                f_a: v3s(&dynamics.f_a),
                f_b: v3s(&dynamics.f_b),
                normal: v3s(&dynamics.normal),
                u_moment: v3s(&dynamics.u_moment),
            })
        }),
        friction: (p.options.friction && has(Group::Friction)).then(|| {
            Box::new(FrictionOut {
                slider: dynamics.friction.slider,
                u_joint: v3s(&dynamics.friction.u_joint),
                s_joint: v3s(&dynamics.friction.s_joint),
                iterations: dynamics.friction.iterations,
                change: dynamics.friction.change,
                method: dynamics.friction.method.as_str().to_string(),
            })
        }),
        contributions: contributions.filter(|_| has(Group::Contributions)).map(|c| Box::new(c.into())),
        links: has(Group::Links).then(|| {
            Box::new(LinksOut {
                direction: v3s(&kin.legs.map(|l| l.n)),
                angular_velocity: v3s(&kin.legs.map(|l| l.omega)),
                angular_acceleration: v3s(&kin.legs.map(|l| l.omega_dot)),
            })
        }),
        u_angle: has(Group::Angles).then(|| kin.u_angles(robot)),
        s_angle: has(Group::Angles).then(|| kin.s_angles(robot)),
        stroke_margin: has(Group::StrokeMargin).then(|| checks::stroke_margins(robot, kin)),
        singularity: sing.as_ref().filter(|_| has(Group::Singularity)).map(Into::into),
        violations,
        motor_torque: motor.map(|m| m.torque),
        motor_speed: motor.map(|m| m.speed_rpm),
        motor_position: motor.map(|m| m.position_counts),
    }
}

/// Runs an evaluate request.
pub fn evaluate(
    robots: &Robots,
    req: &EvaluateRequest,
    max_samples: usize,
) -> Result<EvaluateResponse, ApiError> {
    evaluate_with(robots, req, max_samples, || Ok(()))
}

/// Samples between two calls of [`evaluate_with`]'s `between`.
pub const CHUNK_SAMPLES: usize = 256;

/// [`evaluate`], calling `between` before every [`CHUNK_SAMPLES`] samples (a service checks
/// its deadline there) and stopping at its first error.
pub fn evaluate_with<E: From<ApiError>>(
    robots: &Robots,
    req: &EvaluateRequest,
    max_samples: usize,
    between: impl FnMut() -> Result<(), E>,
) -> Result<EvaluateResponse, E> {
    let (p, include) = prepare_request(robots, req, max_samples)?;
    let samples = evaluate_samples(&p, include, &req.samples, 0, between)?;
    Ok(response(&p, req, include, samples))
}

/// The checks and options of a request, before any sample.
pub(super) fn prepare_request(
    robots: &Robots,
    req: &EvaluateRequest,
    max_samples: usize,
) -> Result<(Prepared, Include), ApiError> {
    if req.samples.is_empty() {
        return Err(ApiError::invalid("samples", "must hold at least one sample"));
    }
    if req.samples.len() > max_samples {
        return Err(ApiError::invalid(
            "samples",
            format!("{} samples exceed the limit of {max_samples} per request", req.samples.len()),
        ));
    }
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
    let include = Include::for_evaluate(req.include.as_deref(), req.contributions, req.friction)?;
    Ok((p, include))
}

/// The answers of `samples`, the request's samples `first..`: one `Kinematics` and one
/// `Dynamics` updated in place sample after sample, `between` called before every
/// [`CHUNK_SAMPLES`] of them, a sample's field name formatted only for its error.
pub(super) fn evaluate_samples<E: From<ApiError>>(
    p: &Prepared,
    include: Include,
    samples: &[SampleIn],
    first: usize,
    mut between: impl FnMut() -> Result<(), E>,
) -> Result<Vec<SampleOut>, E> {
    let mut out = Vec::with_capacity(samples.len());
    let mut kin = Kinematics::default();
    let mut dynamics = Dynamics::default();
    for (k, s) in samples.iter().enumerate() {
        if k % CHUNK_SAMPLES == 0 {
            between()?;
        }
        let i = first + k;
        let field = || format!("samples[{i}]");
        if !s.t.is_finite() {
            return Err(ApiError::invalid(
                format!("{}.t", field()),
                format!("must be a finite number, got {}", s.t),
            )
            .into());
        }
        let mut options = p.options;
        if let Some(w) = &s.wrench {
            options.wrench = w.to_core(&format!("{}.wrench", field()))?;
        }
        let state = PoseState { pose: s.pose, velocity: s.velocity, acceleration: s.acceleration };
        update_kinematics(p, &state, &mut kin, field)?;
        update_dynamics(p, &kin, &options, &mut dynamics, field)?;
        let contributions = if include.has(Group::Contributions) {
            Some(
                force_contributions(&p.robot, &kin, &options, &dynamics)
                    .map_err(|e| ApiError::infeasible(format!("{}.pose", field()), e.to_string()))?,
            )
        } else {
            None
        };
        out.push(sample_out(p, s.t, &kin, &dynamics, contributions.as_ref(), include));
    }
    Ok(out)
}

pub(super) fn response(
    p: &Prepared,
    req: &EvaluateRequest,
    include: Include,
    samples: Vec<SampleOut>,
) -> EvaluateResponse {
    let violation_count = include
        .has(Group::Violations)
        .then(|| samples.iter().map(|s| s.violations.as_ref().map_or(0, Vec::len)).sum::<usize>());
    EvaluateResponse {
        robot: p.robot.name().to_string(),
        link_model: req.link_model,
        friction: req.friction,
        link_inertia: req.link_inertia,
        ok: violation_count.map(|n| n == 0),
        violation_count,
        samples,
    }
}
