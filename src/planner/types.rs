//! The planner's shared vocabulary: waypoints, moves, limits, the description of a planned
//! trajectory (pieces, phases, bindings) and the errors, used by the geometry ([`super::path`],
//! [`super::blend`]), the timings ([`super::timing`], [`super::rapid`]) and the assembly
//! ([`super::trajectory`]). It depends on none of them.

use core::fmt;

use crate::dynamics::LockedJoint;
use crate::kinematics::{ForwardKinematicsError, IkError};
use crate::model::{Pose, Robot};

use super::profile::{AxisProfile, Limit, ProfileError};
/// Two consecutive poses closer than this in every coordinate (m or rad) are coincident.
pub const MIN_MOVE: f64 = 1e-12;
/// Largest accepted magnitude of a pose coordinate, an arc centre coordinate or a blend
/// tolerance (m or rad): anything larger is a unit mistake.
pub const MAX_COORDINATE: f64 = 1e6;
/// Largest accepted limit (any unit): anything larger is a unit mistake (use a large but
/// sensible number for "unlimited").
pub const MAX_LIMIT: f64 = 1e12;
/// Smallest radius (m) of an arc: a start point closer to the axis defines no circle.
pub const ARC_TOLERANCE: f64 = 1e-6;
/// Default of [`Waypoint::radius_tolerance`] (m): LinuxCNC's rule for programs in mm,
/// `2 × 0.01 mm × √2`.
pub const DEFAULT_RADIUS_TOLERANCE: f64 = 2.0 * 1e-5 * core::f64::consts::SQRT_2;
/// Largest accepted dwell (s): about eleven days; anything longer is a unit mistake.
pub const MAX_DWELL: f64 = 1e6;

// ---------------------------------------------------------------------------
// Input
// ---------------------------------------------------------------------------

/// How the platform gets from the previous waypoint to this one.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Move {
    /// Straight line in pose space (G1).
    #[default]
    Linear,
    /// Circular arc of the tool point C (G2/G3), orientation linear in the Euler angles.
    Arc {
        /// A point on the circle's axis (m, base frame); normally the circle's centre.
        center: [f64; 3],
        /// Axis direction; the arc turns about it by the right-hand rule (any length > 0).
        normal: [f64; 3],
        /// Extra full turns beyond the arc from start to end (a full circle when the start and
        /// end points coincide and `turns >= 1`).
        turns: u32,
    },
    /// Slider-space move (G0): each slider on its own profile, all synchronised.
    Rapid,
}

/// One waypoint, the move that reaches it and what happens there.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Waypoint {
    /// Pose `[x, y, z, psi, theta, phi]` (m, rad).
    pub pose: Pose,
    /// How to get here from the previous waypoint (ignored for the first one).
    pub motion: Move,
    /// Feed (path speed cap of C, m/s) of the linear or arc move that reaches this waypoint,
    /// in place of [`PathLimits::feed`]; `None`: the path's. Not on the first waypoint nor on a
    /// rapid move (neither has a feed).
    pub feed: Option<f64>,
    /// Corner tolerance at this waypoint (m, pose space, see [`crate::planner::blend`]) in
    /// place of [`PathInput::blend_tolerance`]; `None`: the path's. It rounds a corner only
    /// between two linear moves; 0 is an exact stop (G61).
    pub blend_tolerance: Option<f64>,
    /// Rest at this waypoint (s, >= 0) before the next move: an exact stop. 0: no dwell.
    pub dwell: f64,
    /// Arc moves only: the largest accepted difference `e` of the start and end radii about
    /// the centre (m), by LinuxCNC's rule: accepted if `e ≤ t`, or if `e ≤ 100 t` and `e` is at
    /// most 0.1% of the larger radius. `None`: [`DEFAULT_RADIUS_TOLERANCE`]. An accepted
    /// difference is spread linearly over the turning angle (the centre is kept).
    pub radius_tolerance: Option<f64>,
}

impl Waypoint {
    /// A waypoint with the path's feed and corner tolerance, no dwell.
    pub fn new(pose: Pose, motion: Move) -> Self {
        Self { pose, motion, ..Self::default() }
    }
}

/// Something the planner changed in the request, or chose for it, that the client should know.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanWarning {
    /// Machine-readable: "duplicate_waypoint", or "not_jerk_limited" (a piece that the
    /// requested `limits.jerk` does not bound: a blended chain, or a rapid move without a
    /// slider jerk limit, under coordinate timing).
    pub code: &'static str,
    /// The field it concerns, e.g. `waypoints[3]`.
    pub field: String,
    /// What happened.
    pub message: String,
}

/// Limits of a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathLimits {
    /// Per pose coordinate velocity limits (m/s, rad/s), > 0; finite for coordinate timing,
    /// `f64::INFINITY` (no limit) accepted by machine timing.
    pub velocity: [f64; 6],
    /// Per pose coordinate acceleration limits (m/s², rad/s²), > 0; finite for coordinate
    /// timing, `f64::INFINITY` (no limit) accepted by machine timing.
    pub acceleration: [f64; 6],
    /// Per pose coordinate jerk limits (m/s³, rad/s³); `None`: acceleration-limited profiles.
    pub jerk: Option<[f64; 6]>,
    /// Path speed of the tool point C on linear and arc moves (m/s).
    pub feed: Option<f64>,
    /// Slider speed limit (m/s): rapid moves, and every move under machine timing.
    pub slider_velocity: f64,
    /// Slider acceleration limit (m/s²): rapid moves, and every move under machine timing.
    pub slider_acceleration: f64,
    /// Slider jerk limit for rapid moves (m/s³); `None`: trapezoidal slider profiles.
    pub slider_jerk: Option<f64>,
    /// Actuator force limit (N) of machine timing (|τᵢ| from the full inverse dynamics), and of
    /// rapid moves under machine timing.
    pub slider_force: f64,
}

impl PathLimits {
    /// Machine timing's limits: no coordinate limits and no feed, the slider limits of the
    /// robot (speed, acceleration, force), no jerk limit.
    pub fn machine(robot: &Robot) -> Self {
        let l = robot.limits();
        Self {
            velocity: [f64::INFINITY; 6],
            acceleration: [f64::INFINITY; 6],
            jerk: None,
            feed: None,
            slider_velocity: l.slider_speed,
            slider_acceleration: l.slider_acceleration,
            slider_jerk: None,
            slider_force: l.force,
        }
    }
}

/// How a plan is timed along its path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TimingMode {
    /// Time-optimal under the machine's own limits: slider speed, slider acceleration and
    /// actuator force from the full inverse dynamics, plus the feed and any coordinate limits
    /// given ([`crate::planner::timing::machine`]).
    #[default]
    Machine,
    /// Time-optimal under the per-pose-coordinate limits and the feed (closed forms on lines
    /// and arcs, [`crate::planner::timing::coordinate`] on blended chains); the machine's
    /// limits are only checked afterwards.
    Coordinate,
}

impl TimingMode {
    /// "machine" or "coordinate".
    pub fn name(self) -> &'static str {
        match self {
            Self::Machine => "machine",
            Self::Coordinate => "coordinate",
        }
    }
}

impl PathLimits {
    /// Pose limits as given, no feed, slider limits from the robot's defaults
    /// ([`crate::model::LimitsSpec`]), jerk-limited sliders only if `jerk` is given.
    pub fn new(robot: &Robot, velocity: [f64; 6], acceleration: [f64; 6], jerk: Option<[f64; 6]>) -> Self {
        let l = robot.limits();
        Self {
            velocity,
            acceleration,
            jerk,
            feed: None,
            slider_velocity: l.slider_speed,
            slider_acceleration: l.slider_acceleration,
            slider_jerk: jerk.map(|_| l.slider_jerk),
            slider_force: l.force,
        }
    }
}

/// Everything [`plan_trajectory`](crate::planner::trajectory::plan_trajectory) needs.
#[derive(Debug, Clone, PartialEq)]
pub struct PathInput {
    /// At least two waypoints.
    pub waypoints: Vec<Waypoint>,
    /// Limits.
    pub limits: PathLimits,
    /// Corner rounding of consecutive linear moves: the largest distance of the blended path
    /// from the programmed polyline, in pose space (m and rad as their own units, see
    /// [`crate::planner::blend`]), at every waypoint that sets none of its own
    /// ([`Waypoint::blend_tolerance`]). 0: exact stop (G61).
    pub blend_tolerance: f64,
}

// ---------------------------------------------------------------------------
// Output description
// ---------------------------------------------------------------------------

/// What a piece is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PieceKind {
    /// One linear move.
    Linear,
    /// One arc.
    Arc,
    /// One rapid (slider-space) move.
    Rapid,
    /// Several linear moves with rounded corners, timed as one.
    Blended,
    /// A rest at a waypoint ([`Waypoint::dwell`]); never time-scaled.
    Dwell,
}

impl PieceKind {
    /// Lower-case name: "linear", "arc", "rapid", "blended", "dwell".
    pub fn name(self) -> &'static str {
        match self {
            Self::Linear => "linear",
            Self::Arc => "arc",
            Self::Rapid => "rapid",
            Self::Blended => "blended",
            Self::Dwell => "dwell",
        }
    }
}

/// What the path speed does during a phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PhaseKind {
    /// Speed rising (for a jerk-limited profile, each of its three acceleration sub-phases).
    Accelerate,
    /// Speed constant, or held on a velocity limit curve (blended pieces).
    Cruise,
    /// Speed falling.
    Decelerate,
    /// At rest (a dwell piece).
    Dwell,
}

impl PhaseKind {
    /// Lower-case name: "accelerate", "cruise", "decelerate", "dwell".
    pub fn name(self) -> &'static str {
        match self {
            Self::Accelerate => "accelerate",
            Self::Cruise => "cruise",
            Self::Decelerate => "decelerate",
            Self::Dwell => "dwell",
        }
    }
}

/// Which limit a binding refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LimitSource {
    /// Pose coordinate `0..6` (x, y, z, psi, theta, phi).
    Coordinate(usize),
    /// The path feed of C.
    Feed,
    /// Slider (leg) `0..6`, for rapid moves.
    Slider(usize),
}

impl fmt::Display for LimitSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Coordinate(k) => match ["x", "y", "z", "psi", "theta", "phi"].get(*k) {
                Some(name) => write!(f, "coordinate {name}"),
                None => write!(f, "coordinate {k}"),
            },
            Self::Feed => f.write_str("feed"),
            // Human-readable: legs and sliders 1..6, like the paper.
            Self::Slider(i) => write!(f, "slider {}", i + 1),
        }
    }
}

/// The limit that bounds a phase: its source and whether it is a velocity, acceleration or
/// jerk limit. A stretched piece (time scale above 1) names the slider limit its stretch runs
/// at, or none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Binding {
    /// Which coordinate, feed or slider.
    pub source: LimitSource,
    /// Velocity, acceleration or jerk.
    pub limit: Limit,
}

/// One phase of a piece's timing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    /// Start time (s, trajectory clock).
    pub t_start: f64,
    /// End time (s).
    pub t_end: f64,
    /// What the speed does.
    pub kind: PhaseKind,
    /// The limit that is active: for a jerk-limited profile the jerk limit in the ramps of
    /// the acceleration and the acceleration limit between them; for an arc a coordinate's
    /// acceleration limit may bound the cruise (the centripetal acceleration). `None` when no
    /// limit is active (a blended piece's last approach to rest may be bounded only by the
    /// stop itself).
    pub binding: Option<Binding>,
}

/// One independently timed piece: starts and ends at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// Position in [`Trajectory::pieces`](crate::planner::trajectory::Trajectory::pieces).
    pub index: usize,
    /// Start time (s).
    pub t_start: f64,
    /// End time (s).
    pub t_end: f64,
    /// Index of the waypoint the piece starts at.
    pub first_waypoint: usize,
    /// Index of the waypoint the piece ends at.
    pub last_waypoint: usize,
    /// What kind of piece.
    pub kind: PieceKind,
    /// Time stretch factor applied (1 = time-optimal).
    pub time_scale: f64,
    /// `true` if the jerk limits are enforced on this piece (jerk limits given and the piece is
    /// not blended: blended chains are time-optimal under velocity and acceleration only).
    pub jerk_limited: bool,
    /// The phases, in time order, covering `[t_start, t_end]`.
    pub phases: Vec<Phase>,
}

impl Piece {
    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.t_end - self.t_start
    }
}

// ---------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------

/// Why no trajectory was planned. Every variant names the offending field of the input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// Fewer than two waypoints.
    #[error("{field}: at least two waypoints are needed, got {count}")]
    TooFewWaypoints {
        /// "waypoints".
        field: String,
        /// How many were given.
        count: usize,
    },
    /// A NaN or infinite number.
    #[error("{field}: must be a finite number, got {value}")]
    NotFinite {
        /// Field path, e.g. `waypoints[2].pose[1]`.
        field: String,
        /// The value.
        value: f64,
    },
    /// A number too large to be meant (a unit mistake).
    #[error("{field}: magnitude must be at most {limit}, got {value}")]
    OutOfRange {
        /// Field path.
        field: String,
        /// The value.
        value: f64,
        /// The largest accepted magnitude.
        limit: f64,
    },
    /// A limit that is zero, negative or not finite.
    #[error("{field}: limit must be finite and > 0, got {value}")]
    InvalidLimit {
        /// Field path, e.g. `limits.velocity[2]`.
        field: String,
        /// The value.
        value: f64,
    },
    /// A negative tolerance or dwell.
    #[error("{field}: must be >= 0, got {value}")]
    Negative {
        /// "blend_tolerance", `waypoints[i].blend_tolerance` or `waypoints[i].dwell`.
        field: String,
        /// The value.
        value: f64,
    },
    /// Every waypoint coincides with the first and none dwells: nothing to plan (coincident
    /// waypoints are otherwise dropped with a [`PlanWarning`]).
    #[error("{field}: every waypoint coincides with the first and none has a dwell: nothing to plan")]
    NoMotion {
        /// "waypoints".
        field: String,
    },
    /// A field on a waypoint whose move cannot use it (a feed on a rapid move or on the first
    /// waypoint, a radius tolerance off an arc, a corner tolerance on a dwell).
    #[error("{field}: {reason}")]
    Misplaced {
        /// `waypoints[i].<field>`.
        field: String,
        /// Why it does not apply.
        reason: String,
    },
    /// An arc that is not one: zero normal, start and end not on one circle about the axis,
    /// start on the axis.
    #[error("{field}: {reason}")]
    InvalidArc {
        /// `waypoints[i]` (the arc's end waypoint) or one of its fields.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A rapid move whose end pose the machine cannot take.
    #[error("{field}: {source}")]
    Unreachable {
        /// `waypoints[i].pose`.
        field: String,
        /// Why the inverse kinematics failed.
        source: IkError,
    },
    /// Forward kinematics failed along a rapid move (near a singularity or out of reach).
    #[error("{field}: forward kinematics failed at t = {t} s of the rapid move: {source}")]
    ForwardKinematics {
        /// `waypoints[i]` (the move's end waypoint).
        field: String,
        /// Time (s) from the start of the move.
        t: f64,
        /// Why.
        source: ForwardKinematicsError,
    },
    /// Machine timing found no admissible motion along a move (a limit that time cannot
    /// satisfy, the path leaving the workspace or meeting a singularity), at the named place.
    #[error("{field}: machine timing: {reason} at {percent:.1}% of the piece, pose {pose:?}")]
    Infeasible {
        /// `waypoints[i]`: the end waypoint of the piece.
        field: String,
        /// What is wrong.
        reason: String,
        /// Where on the piece (percent of its path parameter).
        percent: f64,
        /// The pose there.
        pose: Pose,
        /// When the cause is a friction lock: the fraction of the Coulomb coefficients up to
        /// which a consistent friction exists, and the joints involved.
        locked: Option<Box<(f64, Vec<LockedJoint>)>>,
    },
    /// A valid option that the chosen timing does not support.
    #[error("{field}: {reason}")]
    Unsupported {
        /// The option.
        field: String,
        /// Why, and what to do instead.
        reason: String,
    },
    /// Wrong number of time-scale factors.
    #[error("{field}: expected {expected} factors (one per piece) or none, got {got}")]
    TimeScaleCount {
        /// "time_scale".
        field: String,
        /// Number of pieces.
        expected: usize,
        /// Number given.
        got: usize,
    },
    /// A time-scale factor below 1 or not finite.
    #[error("{field}: a time-scale factor must be finite and >= 1, got {value}")]
    InvalidTimeScale {
        /// `time_scale[i]`.
        field: String,
        /// The value.
        value: f64,
    },
    /// The inputs are valid one by one but their combination leaves the range of `f64`
    /// (e.g. a limit of 1e-300 with a move of 1e6).
    #[error("{field}: {source}")]
    Profile {
        /// The move's end waypoint, `waypoints[i]`.
        field: String,
        /// What the profile calculator said.
        source: ProfileError,
    },
}

impl TrajectoryError {
    /// Whether this is a check across fields or against the machine (a misplaced option, an
    /// arc that is not one, an option the timing does not support, no motion, an unreachable
    /// or infeasible move, a profile out of range) rather than a check of one value against
    /// its own bounds (count, finite, magnitude, > 0, >= 0).
    pub fn is_cross_field(&self) -> bool {
        !matches!(
            self,
            Self::TooFewWaypoints { .. }
                | Self::NotFinite { .. }
                | Self::OutOfRange { .. }
                | Self::InvalidLimit { .. }
                | Self::Negative { .. }
                | Self::TimeScaleCount { .. }
                | Self::InvalidTimeScale { .. }
        )
    }
}

impl TrajectoryError {
    /// The path of the offending field.
    pub fn field(&self) -> &str {
        match self {
            Self::TooFewWaypoints { field, .. }
            | Self::NotFinite { field, .. }
            | Self::OutOfRange { field, .. }
            | Self::InvalidLimit { field, .. }
            | Self::Negative { field, .. }
            | Self::NoMotion { field, .. }
            | Self::Misplaced { field, .. }
            | Self::InvalidArc { field, .. }
            | Self::Unreachable { field, .. }
            | Self::ForwardKinematics { field, .. }
            | Self::TimeScaleCount { field, .. }
            | Self::InvalidTimeScale { field, .. }
            | Self::Profile { field, .. }
            | Self::Infeasible { field, .. }
            | Self::Unsupported { field, .. } => field,
        }
    }
}

/// Phase list in piece-local unscaled time: (start, end, kind, binding).
pub(crate) type LocalPhases = Vec<(f64, f64, PhaseKind, Option<Binding>)>;

/// Which limit binds each derived limit of a path-parameter profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileBindings {
    /// What bounds the path speed.
    pub velocity: Option<Binding>,
    /// What bounds the path acceleration.
    pub acceleration: Option<Binding>,
    /// What bounds the path jerk.
    pub jerk: Option<Binding>,
}

/// The phases of a rest-to-rest profile with the bindings of its limits.
pub(crate) fn profile_phases(p: &AxisProfile, b: &ProfileBindings) -> LocalPhases {
    let mut out: LocalPhases = Vec::with_capacity(7);
    let mut push = |a: f64, e: f64, kind, binding| {
        if e > a {
            out.push((a, e, kind, binding));
        }
    };
    use PhaseKind::{Accelerate as A, Cruise as C, Decelerate as D};
    match p {
        AxisProfile::Trapezoid(tp) => {
            let t = tp.phase_boundaries();
            push(t[0], t[1], A, b.acceleration);
            push(t[1], t[2], C, b.velocity);
            push(t[2], t[3], D, b.acceleration);
        }
        AxisProfile::JerkLimited(jp) => {
            let t = jp.phase_boundaries();
            let kinds = [A, A, A, C, D, D, D];
            let binds = [b.jerk, b.acceleration, b.jerk, b.velocity, b.jerk, b.acceleration, b.jerk];
            for i in 0..7 {
                push(t[i], t[i + 1], kinds[i], binds[i]);
            }
        }
    }
    out
}

/// Keeps the smallest candidate and its binding.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MinLimit {
    pub value: f64,
    pub binding: Option<Binding>,
}

impl MinLimit {
    pub const NONE: Self = Self { value: f64::INFINITY, binding: None };

    pub fn offer(&mut self, value: f64, source: LimitSource, limit: Limit) {
        if value < self.value {
            self.value = value;
            self.binding = Some(Binding { source, limit });
        }
    }
}
