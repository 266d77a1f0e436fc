//! What a machine can do with a payload: the datasheet figures at a reference pose (travel per
//! pose coordinate, speed, acceleration, load) and workspace maps over a grid of poses, each
//! figure with the limit that ends it and the leg it ends on.
//!
//! Pure like the rest of the core: everything here is computed from the [`Robot`]'s geometry,
//! mass properties and limits by inverse kinematics ([`crate::kinematics`]) and the inverse
//! dynamics at rest ([`crate::dynamics`]).
//!
//! * [`travel`](fn@travel): the largest excursion from the reference pose along each coordinate, the other
//!   five held: a scan outward, then a bisection on the first limit met (stroke, joint angle,
//!   singularity, reach).
//! * [`load`]: speed (slider speed limit through the Jacobian), acceleration from rest, payload
//!   mass and tool force or moment, all within the actuator force limit. At rest every one of
//!   these is affine in its unknown (the Coulomb friction terms vanish at zero speed), so each
//!   figure is the exact root of one affine bound per leg.
//! * [`workspace`](fn@workspace): reachability and limit measures on a grid of positions or tilts, summaries.
//! * [`heatmap`]: an SVG picture of a two-dimensional map.

pub mod heatmap;
pub mod load;
pub mod travel;
pub mod workspace;

use crate::checks::stroke_margins;
use crate::dynamics::{DynamicsError, DynamicsOptions, inverse_dynamics};
use crate::kinematics::forward::t1_matrix;
use crate::kinematics::{IkError, Kinematics, LinkModel, PoseState};
use crate::model::{LEGS, MassProperties, Pose, Robot};

pub use load::{Load, acceleration_limits, load_limits, speed_limits};
pub use travel::{TRAVEL_TOLERANCE, travel, travel_limits};
pub use workspace::{
    Axis, Detail, Grid, GridPoint, Summary, WorkspaceMap, reachable_flags, workspace, workspace_summary,
    workspace_with,
};

/// The limit that ends a capacity figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Limit {
    /// The slider reaches an end of its allowed stroke [margin, stroke - margin].
    Stroke,
    /// The universal-joint deflection reaches its limit.
    UJoint,
    /// The spherical-joint deflection reaches its limit.
    SJoint,
    /// The condition number of T1 (Eq. 26) reaches `limits.max_condition`.
    Singularity,
    /// The link cannot reach its platform joint (the discriminant of Eq. 8 vanishes).
    Unreachable,
    /// The link lies along the universal joint's fixed axis (the joint locks).
    UJointLocked,
    /// A slider reaches the slider speed limit.
    SliderSpeed,
    /// A slider reaches the slider acceleration limit.
    SliderAcceleration,
    /// An actuator reaches the force limit.
    Force,
    /// No limit within the searched range ([`travel::TRAVEL_RANGE_LINEAR`],
    /// [`travel::TRAVEL_RANGE_ANGULAR`]): the figure is the range, not a limit.
    SearchRange,
}

impl Limit {
    /// The wire name (snake_case).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Stroke => "stroke",
            Self::UJoint => "u_joint",
            Self::SJoint => "s_joint",
            Self::Singularity => "singularity",
            Self::Unreachable => "unreachable",
            Self::UJointLocked => "u_joint_locked",
            Self::SliderSpeed => "slider_speed",
            Self::SliderAcceleration => "slider_acceleration",
            Self::Force => "force",
            Self::SearchRange => "search_range",
        }
    }
}

/// A limit and the leg it binds on (`None` for the singularity measure and the search range,
/// which belong to the whole machine).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    /// Which limit.
    pub limit: Limit,
    /// The leg, 0-based.
    pub leg: Option<usize>,
}

impl Binding {
    fn leg(limit: Limit, leg: usize) -> Self {
        Self { limit, leg: Some(leg) }
    }
}

/// One capacity figure: its value and what ends it. `value` is infinite (and `binding` `None`)
/// when no limit bounds it (a leg whose force does not change with the quantity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// The figure (m, rad, m/s, rad/s, m/s², rad/s², kg, N or N·m).
    pub value: f64,
    /// The limit that ends it.
    pub binding: Option<Binding>,
}

/// The figures in the + and - direction of one quantity (both >= 0: magnitudes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Along +.
    pub plus: Bound,
    /// Along -.
    pub minus: Bound,
}

/// Why a datasheet or map cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CapacityError {
    /// The reference pose itself breaks a limit: nothing can be measured from it.
    #[error("the reference pose breaks a limit: {} (value {value}, limit {limit})", describe(binding))]
    ReferenceOutside {
        /// The limit broken.
        binding: Binding,
        /// The offending value (NaN where there is none, e.g. an unreachable leg).
        value: f64,
        /// The limit.
        limit: f64,
    },
    /// Holding the reference pose at rest already takes more than the force limit.
    #[error(
        "holding the reference pose at rest takes {force:.3} N on leg {}, over the force limit {limit} N", .leg + 1
    )]
    CannotHold {
        /// The leg, 0-based.
        leg: usize,
        /// Its actuator force (N).
        force: f64,
        /// The limit (N).
        limit: f64,
    },
    /// The payload is invalid.
    #[error("{0}")]
    Payload(#[from] crate::model::ModelError),
    /// Inverse kinematics failed (a non-finite number).
    #[error("{0}")]
    Kinematics(#[from] IkError),
    /// The inverse dynamics failed (a parallel singularity).
    #[error("{0}")]
    Dynamics(#[from] DynamicsError),
}

fn describe(b: &Binding) -> String {
    match b.leg {
        Some(l) => format!("{} of leg {}", b.limit.as_str(), l + 1),
        None => b.limit.as_str().to_string(),
    }
}

/// What the capacity computations include.
#[derive(Debug, Clone, PartialEq)]
pub struct CapacityOptions {
    /// Link model of the inverse kinematics (it only changes the joint-locked check at rest).
    pub link_model: LinkModel,
    /// Options of the inverse dynamics at rest. At zero speed the Coulomb and viscous friction
    /// terms vanish, so `friction` does not change any figure; `wrench` is a constant external
    /// wrench included in every force figure.
    pub dynamics: DynamicsOptions,
    /// A workspace map stops early when it trips (its remaining points unmeasured: the caller
    /// asks the token and discards the map).
    pub cancel: crate::cancel::Cancel,
}

impl Default for CapacityOptions {
    fn default() -> Self {
        Self {
            link_model: LinkModel::Slender,
            dynamics: DynamicsOptions::default(),
            cancel: crate::cancel::Cancel::default(),
        }
    }
}

/// The geometric limit measures of a pose at rest: everything that decides whether the pose is
/// reachable (stroke, joint deflections, T1 condition).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseMeasures {
    /// Distance to the nearer end of the allowed stroke, per leg (m); negative outside.
    pub stroke_margin: [f64; LEGS],
    /// Universal-joint deflections (rad).
    pub u_angle: [f64; LEGS],
    /// Spherical-joint deflections (rad).
    pub s_angle: [f64; LEGS],
    /// 2-norm condition number of T1 (infinite at a parallel singularity).
    pub t1_condition: f64,
}

/// The kinematics and [`PoseMeasures`] of `pose` at rest, or the reach failure (`Unreachable`
/// or `UJointLocked` on the first failing leg) when inverse kinematics has no answer.
pub fn pose_measures(
    robot: &Robot,
    pose: &Pose,
    link_model: LinkModel,
    kin: &mut Kinematics,
) -> Result<PoseMeasures, Binding> {
    match kin.update(robot, &PoseState::at_rest(*pose), link_model) {
        Ok(()) => {}
        Err(IkError::Unreachable { legs }) => {
            return Err(Binding::leg(Limit::Unreachable, legs.first().map_or(0, |u| u.leg)));
        }
        Err(IkError::UJointLocked { leg }) => return Err(Binding::leg(Limit::UJointLocked, leg)),
        Err(IkError::NotFinite { index, .. }) => return Err(Binding::leg(Limit::Unreachable, index)),
    }
    let gb: [_; LEGS] = std::array::from_fn(|i| kin.legs[i].b.pos - kin.g.pos);
    let t1 = t1_matrix(&kin.legs.map(|l| l.n), &gb);
    Ok(PoseMeasures {
        stroke_margin: stroke_margins(robot, kin),
        u_angle: kin.u_angles(robot),
        s_angle: kin.s_angles(robot),
        t1_condition: condition_number(&t1),
    })
}

/// Whether the 2-norm condition number of `a` is at most `limit`, from the 1-norm condition
/// number of one LU factorisation when that decides it (for a 6x6 matrix cond₁/6 <= cond₂ <=
/// 6 cond₁), else from [`condition_number`]. Returns the exact value when it was computed.
pub fn condition_within(a: &[[f64; 6]; 6], limit: f64) -> (bool, Option<f64>) {
    let Ok(lu) = crate::linalg::Lu6::factor(*a) else { return (false, None) };
    let norm1 = (0..6).map(|c| (0..6).map(|r| a[r][c].abs()).sum::<f64>()).fold(0.0_f64, f64::max);
    let cond1 = norm1 * lu.inverse_norm1();
    if cond1.is_finite() && 6.0 * cond1 <= limit {
        return (true, None);
    }
    if !(cond1 / 6.0 <= limit) {
        return (false, None);
    }
    let exact = condition_number(a);
    (exact <= limit, exact.is_finite().then_some(exact))
}

/// The 2-norm condition number of a 6x6 matrix A (row-major): the ratio of its largest and
/// smallest singular values (nalgebra's SVD, about 1.9 µs; a Jacobi eigen-solve of AᵀA was
/// tried and was slower). Infinite when A is singular.
pub fn condition_number(a: &[[f64; 6]; 6]) -> f64 {
    let sv = nalgebra::Matrix6::from_fn(|r, c| a[r][c]).singular_values();
    let (max, min) = (sv.max(), sv.min());
    if min > 0.0 { max / min } else { f64::INFINITY }
}

impl PoseMeasures {
    /// Every geometric limit with its margin (>= 0 kept, < 0 broken) in the limit's own unit
    /// (m, rad, condition number), in the order stroke, U joint, S joint (legs 0..5 each), then
    /// the singularity measure.
    pub fn margins(&self, robot: &Robot) -> impl Iterator<Item = (Binding, f64)> + '_ {
        let lim = robot.limits();
        let (u, s) = (lim.u_angle, lim.s_angle);
        let stroke = (0..LEGS).map(|i| (Binding::leg(Limit::Stroke, i), self.stroke_margin[i]));
        let uj = (0..LEGS).map(move |i| (Binding::leg(Limit::UJoint, i), u - self.u_angle[i]));
        let sj = (0..LEGS).map(move |i| (Binding::leg(Limit::SJoint, i), s - self.s_angle[i]));
        let cond = if self.t1_condition.is_finite() { lim.max_condition - self.t1_condition } else { -1.0 };
        stroke
            .chain(uj)
            .chain(sj)
            .chain(std::iter::once((Binding { limit: Limit::Singularity, leg: None }, cond)))
    }

    /// The first broken limit (in the order of [`PoseMeasures::margins`]), or `None` when the
    /// pose keeps every geometric limit.
    pub fn first_broken(&self, robot: &Robot) -> Option<Binding> {
        self.margins(robot).find(|(_, m)| !(*m >= 0.0)).map(|(b, _)| b)
    }

    /// The offending value and the limit of `binding` (for error messages).
    pub fn value_and_limit(&self, robot: &Robot, binding: &Binding) -> (f64, f64) {
        let lim = robot.limits();
        let leg = binding.leg.unwrap_or(0);
        match binding.limit {
            Limit::Stroke => (self.stroke_margin[leg], 0.0),
            Limit::UJoint => (self.u_angle[leg], lim.u_angle),
            Limit::SJoint => (self.s_angle[leg], lim.s_angle),
            Limit::Singularity => (self.t1_condition, lim.max_condition),
            _ => (f64::NAN, f64::NAN),
        }
    }

    /// The largest joint deflection, universal or spherical, over the legs (rad).
    pub fn max_joint_angle(&self) -> f64 {
        self.u_angle.iter().chain(&self.s_angle).fold(0.0_f64, |m, &a| m.max(a))
    }

    /// The least stroke margin over the legs (m).
    pub fn min_stroke_margin(&self) -> f64 {
        self.stroke_margin.iter().fold(f64::INFINITY, |m, &a| m.min(a))
    }
}

/// The actuator forces at rest at `pose` (N), with `opts.dynamics` (its wrench included).
pub fn holding_force(
    robot: &Robot,
    pose: &Pose,
    opts: &CapacityOptions,
) -> Result<[f64; LEGS], CapacityError> {
    let kin = crate::kinematics::inverse_kinematics(robot, &PoseState::at_rest(*pose), opts.link_model)?;
    Ok(inverse_dynamics(robot, &kin, &opts.dynamics)?.force)
}

/// The largest s >= 0 with |c_i + s a_i| <= limit for every leg, and the leg that ends it
/// (`None`, s infinite, when no a_i is non-zero). Requires |c_i| <= limit.
pub fn affine_limit(c: &[f64; LEGS], a: &[f64; LEGS], limit: f64) -> (f64, Option<usize>) {
    let mut best = (f64::INFINITY, None);
    for i in 0..LEGS {
        let s = if a[i] > 0.0 {
            (limit - c[i]) / a[i]
        } else if a[i] < 0.0 {
            (limit + c[i]) / -a[i]
        } else {
            continue;
        };
        let s = s.max(0.0);
        if s < best.0 {
            best = (s, Some(i));
        }
    }
    best
}

/// A point mass of 1 kg at C, or `payload` scaled to 1 kg (its CG kept, its inertia per kg):
/// the shape along which the payload mass capacity is measured.
pub fn unit_payload(payload: Option<&MassProperties>) -> MassProperties {
    match payload {
        Some(p) if p.mass > 0.0 => MassProperties { mass: 1.0, cg: p.cg, inertia: p.inertia / p.mass },
        Some(p) => MassProperties { mass: 1.0, cg: p.cg, inertia: nalgebra::Matrix3::zeros() },
        None => {
            MassProperties { mass: 1.0, cg: nalgebra::Vector3::zeros(), inertia: nalgebra::Matrix3::zeros() }
        }
    }
}

/// The datasheet of a machine at a reference pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Datasheet {
    /// The reference pose.
    pub reference: Pose,
    /// Actuator forces holding the reference pose at rest, payload included (N).
    pub holding_force: [f64; LEGS],
    /// Travel from the reference along each pose coordinate, the other five held (m, rad).
    pub travel: [Range; 6],
    /// Largest platform speed along each coordinate at the reference (m/s, rad/s: pose
    /// rates), by the slider speed limit; the same in both directions.
    pub speed: [Bound; 6],
    /// Largest acceleration from rest along each coordinate (m/s², rad/s²), by the force and
    /// slider acceleration limits.
    pub acceleration: [Range; 6],
    /// Load capacity at rest.
    pub load: Load,
}

/// The datasheet of `robot` (without payload) carrying `payload` at `reference`.
///
/// Every figure comes from the robot with the payload rigidly added, except the payload mass
/// capacity, which scales the payload (its CG and inertia per kg kept; a point mass at C
/// without one) from zero.
pub fn datasheet(
    robot: &Robot,
    payload: Option<&MassProperties>,
    reference: &Pose,
    opts: &CapacityOptions,
) -> Result<Datasheet, CapacityError> {
    let loaded = match payload {
        Some(p) => robot.with_payload(p)?,
        None => robot.clone(),
    };
    let travel = travel_limits(&loaded, reference, opts.link_model)?;
    let holding = holding_force(&loaded, reference, opts)?;
    check_holding(&loaded, &holding)?;
    Ok(Datasheet {
        reference: *reference,
        holding_force: holding,
        travel,
        speed: speed_limits(&loaded, reference)?,
        acceleration: acceleration_limits(&loaded, reference, opts)?,
        load: load_limits(robot, payload, reference, opts)?,
    })
}

/// Refuses a pose whose holding forces exceed the force limit.
pub fn check_holding(robot: &Robot, force: &[f64; LEGS]) -> Result<(), CapacityError> {
    let limit = robot.limits().force;
    for (leg, &f) in force.iter().enumerate() {
        if !(f.abs() <= limit) {
            return Err(CapacityError::CannotHold { leg, force: f, limit });
        }
    }
    Ok(())
}
