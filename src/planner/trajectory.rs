//! Time-parametrised platform trajectories through waypoints (issue 3, items 1-3).
//!
//! The shape follows Ruckig's *input → calculator → analytic object*: a [`PathInput`]
//! (waypoints, limits, blend tolerance) goes through [`plan_trajectory`] and comes back as a
//! [`Trajectory`] that is queried with [`Trajectory::state_at`] at any time. Sampling at a
//! period is the caller's job.
//!
//! A trajectory is a sequence of independently timed [`Piece`]s that start and end at rest
//! (exact stops between them):
//!
//! * a **linear** move (G1): the straight line in pose space, all six coordinates driven by one
//!   normalised path parameter `u ∈ [0, 1]` whose rest-to-rest profile is time-optimal
//!   (trapezoid, or the seven-phase jerk-limited profile when jerk limits are given) under
//!   `v_u = min_k v_k/|Δ_k|` (and `feed/|ΔC|`), `a_u = min_k a_k/|Δ_k|`, `j_u = min_k j_k/|Δ_k|`;
//! * an **arc** (G2/G3): a circular arc of the tool point C about an axis (right-hand rule about
//!   `normal`), orientation linear in the Euler angles, timed by a rest-to-rest profile of the
//!   turning angle whose limits are chosen analytically so that every coordinate limit holds
//!   (see [`crate::planner::path::ArcPath`]);
//! * a **rapid** move (G0): each slider on its own profile, all six synchronised
//!   ([`Synchronized6`](crate::planner::Synchronized6)); the pose is the forward kinematics of the slider positions;
//! * a **blended** chain: consecutive linear moves with a positive `blend_tolerance`, corners
//!   rounded by circular blends in pose space (Kunz & Stilman) and the whole chain timed by a
//!   phase-plane time-optimal parametrisation ([`crate::planner::timing::coordinate`]).
//!
//! Time scaling (for the slow-down policy): a piece with factor `k ≥ 1` runs the same path
//! with the time-optimal timing stretched uniformly, `s_k(t) = s(t/k)`; its duration is `k`
//! times longer, velocities are `1/k`, accelerations `1/k²` and jerks `1/k³` of the unscaled
//! ones — exactly the time-optimal profile for limits scaled that way (every constraint is
//! homogeneous under time scaling). [`Trajectory::with_time_scale`] restretches a plan
//! without planning it again.
//!
//! # Guarantees and limitations
//!
//! * Limits hold everywhere (not only at samples): analytically for linear moves and arcs,
//!   with margins that bound the excess between grid points for blended pieces (see
//!   [`crate::planner::timing::coordinate`]).
//! * **Jerk and blending**: blended pieces are time-optimal under the velocity and
//!   acceleration limits and the feed only; the jerk limits are *not* enforced on them (their
//!   path acceleration is piecewise constant, with steps). [`Piece::jerk_limited`] says which
//!   pieces respect the jerk limits: linear and arc pieces (and rapid pieces for the slider
//!   jerk) when jerk limits are given, blended pieces never; with `limits.jerk` each blended
//!   piece (and each rapid piece without a slider jerk limit) gets a `not_jerk_limited`
//!   warning naming its waypoints.
//! * A blended chain is never slower than the same moves with exact stops: if its timing
//!   comes out slower (a tiny blend at a sharp corner is crawled through at √(a r)), or fails,
//!   the chain is planned with exact stops instead. A corner that reverses the path is always
//!   an exact stop.
//! * Blended durations are within about 0.15% of the exact time-optimal parametrisation of
//!   the same path (first-order discretisation on the blend arcs; lines are exact).
//! * Arc speed limits use the bound of a full circle for each coordinate (`ρ √(1 − n_k²)`),
//!   which is exact over a full turn and conservative for a short arc whose tangent never
//!   lines up with a coordinate axis.
//! * A rapid move's pose needs forward kinematics at each query (Newton's method warm-started
//!   from stored knots, one or two steps): a few microseconds per `state_at`, and it can fail
//!   near a singularity.

use crate::kinematics::PoseState;
use crate::model::{Pose, Robot};

use super::blend::{BlendedPath, build_blended_path};
use super::geometry::PathGeom;
use super::path::{ArcPath, ArcSpec};
use super::profile::{AxisLimits, AxisProfile, Limit, MotionProfile, ProfileError};
use super::rapid::RapidMotion;
use super::timing::coordinate::Timing;
use super::timing::jerk::time_path_jerk;
use super::timing::machine::{MachineModel, MachineTiming, TimingError, time_path};
pub use super::types::*;

fn check_finite(field: impl Fn() -> String, value: f64, max: f64) -> Result<(), TrajectoryError> {
    if !value.is_finite() {
        return Err(TrajectoryError::NotFinite { field: field(), value });
    }
    if value.abs() > max {
        return Err(TrajectoryError::OutOfRange { field: field(), value, limit: max });
    }
    Ok(())
}

fn check_limit(field: impl Fn() -> String, value: f64) -> Result<(), TrajectoryError> {
    if !(value > 0.0 && value.is_finite()) {
        return Err(TrajectoryError::InvalidLimit { field: field(), value });
    }
    if value > MAX_LIMIT {
        return Err(TrajectoryError::OutOfRange { field: field(), value, limit: MAX_LIMIT });
    }
    Ok(())
}

fn validate(input: &PathInput) -> Result<(), TrajectoryError> {
    validate_for(input, TimingMode::Coordinate)
}

/// Checks the input for a timing: machine timing accepts `f64::INFINITY` (no limit) for the
/// coordinate limits, needs the slider limits (force included) on every path and refuses jerk
/// limits (it does not enforce them: nothing a client sends is silently dropped).
fn validate_for(input: &PathInput, mode: TimingMode) -> Result<(), TrajectoryError> {
    let machine = mode == TimingMode::Machine;
    let wps = &input.waypoints;
    if wps.len() < 2 {
        return Err(TrajectoryError::TooFewWaypoints { field: "waypoints".into(), count: wps.len() });
    }
    for (i, w) in wps.iter().enumerate() {
        for (k, &x) in w.pose.iter().enumerate() {
            check_finite(|| format!("waypoints[{i}].pose[{k}]"), x, MAX_COORDINATE)?;
        }
        if i > 0
            && let Move::Arc { center, normal, .. } = w.motion
        {
            for k in 0..3 {
                check_finite(|| format!("waypoints[{i}].center[{k}]"), center[k], MAX_COORDINATE)?;
                check_finite(|| format!("waypoints[{i}].normal[{k}]"), normal[k], f64::MAX)?;
            }
        }
    }
    let l = &input.limits;
    for k in 0..6 {
        for (name, v) in [("velocity", l.velocity[k]), ("acceleration", l.acceleration[k])] {
            if !(machine && v == f64::INFINITY) {
                check_limit(|| format!("limits.{name}[{k}]"), v)?;
            }
        }
        if let Some(j) = &l.jerk {
            check_limit(|| format!("limits.jerk[{k}]"), j[k])?;
        }
    }
    if let Some(f) = l.feed {
        check_limit(|| "limits.feed".into(), f)?;
    }
    // The slider limits bound rapid moves, and every move under machine timing.
    let rapid = wps.iter().skip(1).any(|w| w.motion == Move::Rapid);
    if rapid || machine {
        check_limit(|| "slider_limits.velocity".into(), l.slider_velocity)?;
        check_limit(|| "slider_limits.acceleration".into(), l.slider_acceleration)?;
    }
    if machine {
        check_limit(|| "slider_limits.force".into(), l.slider_force)?;
        if l.jerk.is_some() {
            return Err(TrajectoryError::Unsupported {
                field: "limits.jerk".into(),
                reason: "pose-coordinate jerk limits are not enforced by timing \"machine\": limit the sliders' jerk with slider_limits.jerk, or use timing \"coordinate\"".into(),
            });
        }
        if let Some(j) = l.slider_jerk {
            check_limit(|| "slider_limits.jerk".into(), j)?;
        }
    } else if let Some(j) = l.slider_jerk.filter(|_| rapid) {
        check_limit(|| "slider_limits.jerk".into(), j)?;
    }
    let tol = input.blend_tolerance;
    check_finite(|| "blend_tolerance".into(), tol, MAX_COORDINATE)?;
    if tol < 0.0 {
        return Err(TrajectoryError::Negative { field: "blend_tolerance".into(), value: tol });
    }
    for (i, w) in wps.iter().enumerate() {
        validate_waypoint_options(i, w)?;
    }
    Ok(())
}

/// The per-waypoint options: feed, corner tolerance, dwell, radius tolerance.
fn validate_waypoint_options(i: usize, w: &Waypoint) -> Result<(), TrajectoryError> {
    let misplaced = |name: &str, reason: &str| TrajectoryError::Misplaced {
        field: format!("waypoints[{i}].{name}"),
        reason: reason.into(),
    };
    if let Some(f) = w.feed {
        if i == 0 {
            return Err(misplaced("feed", "the first waypoint has no move to feed (set it on the next)"));
        }
        if w.motion == Move::Rapid {
            return Err(misplaced(
                "feed",
                "a rapid move has no feed (its sliders run on their own profiles): leave it out, or use a linear move",
            ));
        }
        check_limit(|| format!("waypoints[{i}].feed"), f)?;
    }
    if let Some(t) = w.blend_tolerance {
        check_finite(|| format!("waypoints[{i}].blend_tolerance"), t, MAX_COORDINATE)?;
        if t < 0.0 {
            return Err(TrajectoryError::Negative {
                field: format!("waypoints[{i}].blend_tolerance"),
                value: t,
            });
        }
        if t > 0.0 && w.dwell > 0.0 {
            return Err(misplaced(
                "blend_tolerance",
                "a waypoint with a dwell is an exact stop: its corner cannot be rounded (leave blend_tolerance out or 0)",
            ));
        }
    }
    check_finite(|| format!("waypoints[{i}].dwell"), w.dwell, MAX_DWELL)?;
    if w.dwell < 0.0 {
        return Err(TrajectoryError::Negative { field: format!("waypoints[{i}].dwell"), value: w.dwell });
    }
    if let Some(t) = w.radius_tolerance {
        if i == 0 || !matches!(w.motion, Move::Arc { .. }) {
            return Err(misplaced("radius_tolerance", "belongs to arc moves only"));
        }
        check_limit(|| format!("waypoints[{i}].radius_tolerance"), t)?;
        check_finite(|| format!("waypoints[{i}].radius_tolerance"), t, MAX_COORDINATE)?;
    }
    Ok(())
}

/// The waypoints that are planned: the input's, without each one that coincides with the one
/// kept before it (a zero-length move, not a full circle), with the input index of each.
#[derive(Debug, Clone)]
struct Kept {
    wps: Vec<Waypoint>,
    index: Vec<usize>,
    warnings: Vec<PlanWarning>,
}

/// Drops coincident waypoints, each with a warning; a dropped waypoint's dwell is added to the
/// kept one's.
fn keep_distinct(input: &PathInput) -> Kept {
    let mut kept =
        Kept { wps: Vec::with_capacity(input.waypoints.len()), index: Vec::new(), warnings: Vec::new() };
    for (i, w) in input.waypoints.iter().enumerate() {
        let Some(prev) = kept.wps.last_mut() else {
            kept.wps.push(*w);
            kept.index.push(i);
            continue;
        };
        let same = (0..6).all(|k| (w.pose[k] - prev.pose[k]).abs() <= MIN_MOVE);
        let full_circle = matches!(w.motion, Move::Arc { turns, .. } if turns > 0);
        if !same || full_circle {
            kept.wps.push(*w);
            kept.index.push(i);
            continue;
        }
        let k = kept.index[kept.index.len() - 1];
        let mut message = format!("coincides with waypoints[{k}] (a move of zero length): dropped");
        if w.dwell > 0.0 {
            prev.dwell += w.dwell;
            message.push_str(&format!("; its dwell of {} s is added to waypoints[{k}]", w.dwell));
        }
        let unused: Vec<&str> = [
            ("feed", w.feed.is_some()),
            ("blend_tolerance", w.blend_tolerance.is_some()),
            ("radius_tolerance", w.radius_tolerance.is_some()),
        ]
        .into_iter()
        .filter_map(|(n, given)| given.then_some(n))
        .collect();
        if !unused.is_empty() {
            message.push_str(&format!("; its {} had no move to apply to", unused.join(" and ")));
        }
        kept.warnings.push(PlanWarning {
            code: "duplicate_waypoint",
            field: format!("waypoints[{i}]"),
            message,
        });
    }
    kept
}

/// The corner tolerance at a waypoint: 0 at a dwell, else its own or the path's.
fn corner_tolerance(w: &Waypoint, path: f64) -> f64 {
    if w.dwell > 0.0 { 0.0 } else { w.blend_tolerance.unwrap_or(path) }
}

/// The limits of the move that reaches `w`: the path's with the waypoint's feed, if it has one.
fn move_limits(w: &Waypoint, lim: &PathLimits) -> PathLimits {
    PathLimits { feed: w.feed.or(lim.feed), ..*lim }
}

/// The poses, corner tolerances and move feeds of the chain `first..=last` of `wps`.
fn chain(wps: &[Waypoint], first: usize, last: usize, input: &PathInput) -> BlendedPath {
    let part = &wps[first..=last];
    let poses: Vec<Pose> = part.iter().map(|w| w.pose).collect();
    let tolerance: Vec<f64> = part.iter().map(|w| corner_tolerance(w, input.blend_tolerance)).collect();
    let feed: Vec<Option<f64>> = part[1..].iter().map(|w| w.feed.or(input.limits.feed)).collect();
    build_blended_path(&poses, &tolerance, &feed)
}

// ---------------------------------------------------------------------------
// The trajectory
// ---------------------------------------------------------------------------

/// A straight line in pose space timed by a profile of the normalised parameter `u ∈ [0, 1]`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LineMotion {
    start: Pose,
    end: Pose,
    delta: Pose,
    profile: AxisProfile,
}

/// An arc timed by a profile of its turning angle.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ArcMotion {
    path: ArcPath,
    profile: AxisProfile,
}

/// How one piece moves, on its own clock `tau ∈ [0, T0]` (unscaled).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Motion {
    Line(LineMotion),
    Arc(Box<ArcMotion>),
    Blended(Box<(BlendedPath, Timing)>),
    Rapid(Box<RapidMotion>),
    /// Machine timing of a line, an arc or a blended chain.
    Machine(Box<(PathGeom, MachineTiming)>),
    /// Jerk-limited machine timing: a profile of the path parameter.
    Profiled(Box<(PathGeom, AxisProfile)>),
    /// At rest at a pose for a time (s).
    Dwell(Pose, f64),
}

/// One planned piece before time scaling.
#[derive(Debug, Clone, PartialEq)]
struct Unit {
    first: usize,
    last: usize,
    kind: PieceKind,
    motion: Motion,
    /// Phases in unscaled piece time.
    phases: LocalPhases,
    jerk_limited: bool,
}

/// A planned trajectory: query it with [`Trajectory::state_at`].
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    units: Vec<Unit>,
    pieces: Vec<Piece>,
    /// Piece end times, for the binary search of [`Trajectory::state_at`].
    ends: Vec<f64>,
    start: Pose,
    end: Pose,
    duration: f64,
    warnings: Vec<PlanWarning>,
}

impl Trajectory {
    /// What the planner changed in the input (e.g. a dropped coincident waypoint).
    pub fn warnings(&self) -> &[PlanWarning] {
        &self.warnings
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The independently timed pieces, in time order.
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces
    }

    /// Number of pieces (the length `time_scale` must have when it is not empty).
    pub fn piece_count(&self) -> usize {
        self.pieces.len()
    }

    /// Sets the binding of phase `phase` of piece `piece` (for a stretched piece, the limit its
    /// stretch runs at: [`super::check::stretched_bindings`]).
    pub(crate) fn set_binding(&mut self, piece: usize, phase: usize, binding: Option<Binding>) {
        self.pieces[piece].phases[phase].binding = binding;
    }

    /// Index of the piece that contains time `t` (s); a time on the boundary of two pieces
    /// belongs to the earlier one. `t` is clamped to `[0, T]`.
    pub fn piece_at(&self, t: f64) -> usize {
        let t = clamp(t, self.duration);
        self.ends.partition_point(|&e| e < t).min(self.pieces.len() - 1)
    }

    /// Pose, pose velocity and pose acceleration (Euler-angle rates, as [`PoseState`]
    /// documents) at time `t` (s), analytic. `t` is clamped to `[0, duration]`; NaN is taken
    /// as 0. Only a rapid move can fail (its pose is a forward kinematics solution).
    pub fn state_at(&self, robot: &Robot, t: f64) -> Result<PoseState, TrajectoryError> {
        let t = clamp(t, self.duration);
        if t <= 0.0 {
            return Ok(PoseState::at_rest(self.start));
        }
        if t >= self.duration {
            return Ok(PoseState::at_rest(self.end));
        }
        let i = self.piece_at(t);
        let piece = &self.pieces[i];
        if t >= piece.t_end {
            // Piece boundaries are exact stops at the waypoint.
            return Ok(PoseState::at_rest(self.units[i].motion.end_pose()));
        }
        let k = piece.time_scale;
        let tau = (t - piece.t_start) / k;
        let mut s = match &self.units[i].motion {
            Motion::Line(m) => Ok(m.state(tau)),
            Motion::Arc(m) => Ok(m.state(tau)),
            Motion::Blended(b) => Ok(b.1.state(&b.0, tau)),
            Motion::Machine(m) => Ok(m.1.state(&m.0, tau)),
            Motion::Profiled(m) => Ok(profiled_state(&m.0, &m.1, tau)),
            Motion::Dwell(pose, _) => Ok(PoseState::at_rest(*pose)),
            Motion::Rapid(r) => {
                r.state(robot, tau).map_err(|(tt, source)| TrajectoryError::ForwardKinematics {
                    field: format!("waypoints[{}]", piece.last_waypoint),
                    t: tt * k,
                    source,
                })
            }
        }?;
        if k != 1.0 {
            let (ik, ik2) = (1.0 / k, 1.0 / (k * k));
            for c in 0..6 {
                s.velocity[c] *= ik;
                s.acceleration[c] *= ik2;
            }
        }
        Ok(s)
    }
}

/// The state of a path timed by a profile of its parameter.
fn profiled_state(geom: &PathGeom, profile: &AxisProfile, tau: f64) -> PoseState {
    if tau >= profile.duration() {
        return PoseState::at_rest(geom.end_pose());
    }
    let st = profile.at(tau);
    geom.state(geom.segment_at(st.p), st.p, st.v, st.a)
}

impl Trajectory {
    /// The times (s) at which piece `piece` passes the interior corners of its chain of
    /// linear moves (the middle of each corner's blend arc, or the corner itself where the
    /// lines join straight), in path order: one per interior waypoint the chain kept. Empty
    /// for a piece that is not a blended chain.
    pub fn corner_times(&self, piece: usize) -> Vec<f64> {
        let (Some(unit), Some(p)) = (self.units.get(piece), self.pieces.get(piece)) else {
            return Vec::new();
        };
        // Path parameter at piece-local unscaled time tau, and that time's span.
        let (path, s_at, duration): (&BlendedPath, Box<dyn Fn(f64) -> f64 + '_>, f64) = match &unit.motion {
            Motion::Blended(b) => (&b.0, Box::new(|tau| b.1.parameter(tau).0), b.1.duration()),
            Motion::Machine(m) => match &m.0 {
                PathGeom::Blended(path) => (path, Box::new(|tau| m.1.parameter(tau).0), m.1.duration()),
                _ => return Vec::new(),
            },
            Motion::Profiled(m) => match &m.0 {
                PathGeom::Blended(path) => (path, Box::new(|tau| m.1.at(tau).p), m.1.duration()),
                _ => return Vec::new(),
            },
            _ => return Vec::new(),
        };
        let mut lo = 0.0;
        path.corner_parameters()
            .iter()
            .map(|&target| {
                // s(tau) is non-decreasing: bisection for the first tau with s >= target.
                let (mut a, mut b) = (lo, duration);
                for _ in 0..80 {
                    let mid = 0.5 * (a + b);
                    if s_at(mid) >= target { b = mid } else { a = mid }
                }
                lo = b;
                p.t_start + b * p.time_scale
            })
            .collect()
    }
}

#[inline]
fn clamp(t: f64, duration: f64) -> f64 {
    if t > 0.0 { t.min(duration) } else { 0.0 }
}

impl LineMotion {
    fn state(&self, tau: f64) -> PoseState {
        if tau >= self.profile.duration() {
            return PoseState::at_rest(self.end);
        }
        let st = self.profile.at(tau);
        let mut out = PoseState::default();
        for c in 0..6 {
            out.pose[c] = self.start[c] + st.p * self.delta[c];
            out.velocity[c] = st.v * self.delta[c];
            out.acceleration[c] = st.a * self.delta[c];
        }
        out
    }
}

impl ArcMotion {
    fn state(&self, tau: f64) -> PoseState {
        if tau >= self.profile.duration() {
            return PoseState::at_rest(self.path.end_pose());
        }
        let st = self.profile.at(tau);
        self.path.state(st.p, st.v, st.a)
    }
}

// ---------------------------------------------------------------------------
// Planning
// ---------------------------------------------------------------------------

/// Plans the trajectory through `input.waypoints`.
///
/// `time_scale`: one factor `>= 1` per piece (see [`Trajectory::piece_count`]; an empty slice
/// means all 1): the piece's timing is stretched uniformly so that its duration is multiplied
/// by the factor. The pieces are determined by the waypoints, the moves and the blend
/// tolerance only, so their number does not depend on `time_scale`.
pub fn plan_trajectory(
    robot: &Robot,
    input: &PathInput,
    time_scale: &[f64],
) -> Result<Trajectory, TrajectoryError> {
    validate(input)?;
    let kept = keep_distinct(input);
    let (wps, lim) = (&kept.wps, &input.limits);
    let single = |last: usize| -> Result<Planned, TrajectoryError> {
        let (first, name) = (last - 1, kept.index[last]);
        let lim = &move_limits(&wps[last], lim);
        match wps[last].motion {
            Move::Linear => plan_line(&wps[first].pose, &wps[last].pose, lim, name),
            Move::Arc { center, normal, turns } => {
                plan_arc(&arc_spec(wps, last, center, normal, turns), lim, name)
            }
            Move::Rapid => plan_rapid(robot, &wps[first].pose, &wps[last].pose, lim, name),
        }
    };
    let blended = |first: usize, last: usize| plan_blended(chain(wps, first, last, input), lim);
    let units = build_units(input, &kept, single, blended)?;
    let mut kept = kept;
    kept.warnings.extend(jerk_warnings(&units, lim));
    assemble(units, kept, time_scale)
}

/// A `not_jerk_limited` warning for each piece of a coordinate-timed plan that a requested
/// jerk limit does not bound: with `limits.jerk`, a blended chain (timed under the velocity
/// and acceleration limits only) and a rapid move without `slider_limits.jerk` (it runs on its
/// sliders' profiles, which the pose-coordinate limits do not bound). Nothing else can lose a
/// jerk limit: lines and arcs keep `limits.jerk`, rapid moves `slider_limits.jerk`, and
/// machine timing refuses `limits.jerk` and keeps `slider_limits.jerk` on every piece.
///
/// Without `limits.jerk`, a `slider_limits.jerk` bounds the rapid moves only: one warning names
/// the first of the other moves (lines, arcs, blended chains: acceleration-limited profiles,
/// their slider jerk unbounded) and their count.
fn jerk_warnings(units: &[Unit], lim: &PathLimits) -> Vec<PlanWarning> {
    if lim.jerk.is_none() {
        let Some(j) = lim.slider_jerk else { return Vec::new() };
        let mut free = units
            .iter()
            .filter(|u| !u.jerk_limited && !matches!(u.kind, PieceKind::Rapid | PieceKind::Dwell));
        let Some(first) = free.next() else { return Vec::new() };
        let count = 1 + free.count();
        return vec![PlanWarning {
            code: "not_jerk_limited",
            field: format!("waypoints[{}]", first.last),
            message: format!(
                "slider_limits.jerk ({j} m/s³) bounds the rapid moves only under timing \"coordinate\" without limits.jerk: {count} other move(s), the first ending at waypoints[{}], run acceleration-limited profiles whose slider jerk it does not bound; set limits.jerk (jerk-limited moves, their slider jerk then checked against slider_limits.jerk), or use timing \"machine\"",
                first.last
            ),
        }];
    }
    let warn = |u: &Unit, message: String| PlanWarning {
        code: "not_jerk_limited",
        field: format!("waypoints[{}]", u.last),
        message,
    };
    units
        .iter()
        .filter(|u| !u.jerk_limited)
        .filter_map(|u| match u.kind {
            PieceKind::Blended => Some(warn(
                u,
                format!(
                    "the blended chain waypoints[{}..{}] is timed under the velocity and acceleration limits and the feeds only: limits.jerk does not bound it (its path acceleration steps); for jerk-limited motion use blend_tolerance 0 there (exact stops), or timing \"machine\" with slider_limits.jerk",
                    u.first, u.last
                ),
            )),
            PieceKind::Rapid => Some(warn(
                u,
                format!(
                    "the rapid move to waypoints[{}] runs on its sliders' profiles, which limits.jerk (pose coordinates) does not bound, and without slider_limits.jerk it is not jerk-limited: set slider_limits.jerk, or use a linear move",
                    u.last
                ),
            )),
            _ => None,
        })
        .collect()
}

/// The arc move that reaches waypoint `last` of `wps`.
fn arc_spec(wps: &[Waypoint], last: usize, center: [f64; 3], normal: [f64; 3], turns: u32) -> ArcSpec {
    ArcSpec {
        start: wps[last - 1].pose,
        end: wps[last].pose,
        center,
        normal,
        turns,
        radius_tolerance: wps[last].radius_tolerance.unwrap_or(DEFAULT_RADIUS_TOLERANCE),
    }
}

/// Plans the trajectory through `input.waypoints` with machine timing
/// ([`crate::planner::timing::machine`]): every linear move, arc and blended chain is timed
/// time-optimally under the slider speed, acceleration and force limits of `input.limits`
/// (the force from the full inverse dynamics of `model`), the feed and any coordinate limits
/// given; rapid moves keep their per-slider profiles (the planner stretches one that breaks
/// the force limit). With a slider jerk limit the pieces get the jerk-limited profile of
/// [`crate::planner::timing::jerk`] instead. A blended chain is never slower than its moves
/// with exact stops.
pub fn plan_trajectory_machine(
    robot: &Robot,
    input: &PathInput,
    model: &MachineModel,
) -> Result<Trajectory, TrajectoryError> {
    validate_for(input, TimingMode::Machine)?;
    let kept = keep_distinct(input);
    let (wps, lim) = (&kept.wps, &input.limits);
    let timed = |geom: PathGeom,
                 kind: PieceKind,
                 last: usize,
                 lim: &PathLimits|
     -> Result<Planned, TrajectoryError> {
        let infeasible = |e: TimingError| TrajectoryError::Infeasible {
            field: format!("waypoints[{}]", kept.index[last]),
            reason: e.reason,
            percent: 100.0 * e.fraction,
            pose: e.pose,
            locked: e.locked.map(Box::new),
        };
        if let Some(jerk) = lim.slider_jerk {
            let (profile, bindings) = time_path_jerk(robot, &geom, lim, model, jerk).map_err(infeasible)?;
            let phases = profile_phases(&profile, &bindings);
            return Ok((kind, Motion::Profiled(Box::new((geom, profile))), phases, true));
        }
        let timing = time_path(robot, &geom, lim, model).map_err(infeasible)?;
        let phases = timing.phases();
        Ok((kind, Motion::Machine(Box::new((geom, timing))), phases, false))
    };
    let single = |last: usize| -> Result<Planned, TrajectoryError> {
        let (first, name) = (last - 1, kept.index[last]);
        let lim = &move_limits(&wps[last], lim);
        match wps[last].motion {
            Move::Linear => {
                timed(PathGeom::line(&wps[first].pose, &wps[last].pose), PieceKind::Linear, last, lim)
            }
            Move::Arc { center, normal, turns } => {
                let path = arc_path(&arc_spec(wps, last, center, normal, turns), name)?;
                timed(PathGeom::Arc(path), PieceKind::Arc, last, lim)
            }
            Move::Rapid => plan_rapid(robot, &wps[first].pose, &wps[last].pose, lim, name),
        }
    };
    let blended = |first: usize, last: usize| {
        timed(PathGeom::Blended(chain(wps, first, last, input)), PieceKind::Blended, last, lim).ok()
    };
    let units = build_units(input, &kept, single, blended)?;
    assemble(units, kept, &[])
}

impl Trajectory {
    /// The same trajectory with other time-scale factors (one per piece, `>= 1`, or none for
    /// all 1), relative to the time-optimal timing: equal to [`plan_trajectory`] with that
    /// `time_scale`, without planning again (for the slow-down loop).
    pub fn with_time_scale(&self, time_scale: &[f64]) -> Result<Trajectory, TrajectoryError> {
        let mut t = assemble_units(self.units.clone(), self.start, self.end, time_scale)?;
        t.warnings = self.warnings.clone();
        Ok(t)
    }
}

/// Lays the pieces of `kept` out in time, with its warnings.
fn assemble(units: Vec<Unit>, kept: Kept, time_scale: &[f64]) -> Result<Trajectory, TrajectoryError> {
    let (start, end) = (kept.wps[0].pose, kept.wps[kept.wps.len() - 1].pose);
    let mut t = assemble_units(units, start, end, time_scale)?;
    t.warnings = kept.warnings;
    Ok(t)
}

/// Applies the time scaling (not to dwells: their time is the client's) and lays the pieces
/// out in time.
fn assemble_units(
    units: Vec<Unit>,
    start: Pose,
    end: Pose,
    time_scale: &[f64],
) -> Result<Trajectory, TrajectoryError> {
    if !time_scale.is_empty() && time_scale.len() != units.len() {
        return Err(TrajectoryError::TimeScaleCount {
            field: "time_scale".into(),
            expected: units.len(),
            got: time_scale.len(),
        });
    }
    for (i, &k) in time_scale.iter().enumerate() {
        if !(k >= 1.0 && k.is_finite()) {
            return Err(TrajectoryError::InvalidTimeScale { field: format!("time_scale[{i}]"), value: k });
        }
    }
    let mut pieces = Vec::with_capacity(units.len());
    let mut ends = Vec::with_capacity(units.len());
    let mut t = 0.0;
    for (index, u) in units.iter().enumerate() {
        let k = if u.kind == PieceKind::Dwell { 1.0 } else { time_scale.get(index).copied().unwrap_or(1.0) };
        let t0 = t;
        let phases = u
            .phases
            .iter()
            .map(|&(a, b, kind, binding)| Phase { t_start: t0 + k * a, t_end: t0 + k * b, kind, binding })
            .collect();
        t = t0 + k * motion_duration(&u.motion);
        if !t.is_finite() {
            return Err(TrajectoryError::Profile {
                field: format!("waypoints[{}]", u.last),
                source: ProfileError::Overflow,
            });
        }
        pieces.push(Piece {
            index,
            t_start: t0,
            t_end: t,
            first_waypoint: u.first,
            last_waypoint: u.last,
            kind: u.kind,
            time_scale: k,
            jerk_limited: u.jerk_limited,
            phases,
        });
        ends.push(t);
    }
    Ok(Trajectory { units, pieces, ends, start, end, duration: t, warnings: Vec::new() })
}

type Planned = (PieceKind, Motion, LocalPhases, bool);

/// The unscaled pieces of `kept` (the distinct waypoints of `input`): each move planned by
/// `single(last waypoint)`, each blended chain by `blended(first, last)` unless that fails or
/// is slower than the chain's moves with exact stops (a blended chain is never slower than
/// G61), and a dwell piece after every waypoint with a dwell (the first one included). Piece
/// waypoint indices are the input's.
fn build_units(
    input: &PathInput,
    kept: &Kept,
    single: impl Fn(usize) -> Result<Planned, TrajectoryError>,
    blended: impl Fn(usize, usize) -> Option<Planned>,
) -> Result<Vec<Unit>, TrajectoryError> {
    let wps = &kept.wps;
    let mut built = Vec::new();
    let dwell = |i: usize, built: &mut Vec<(usize, usize, Planned)>| {
        let d = wps[i].dwell;
        if d > 0.0 {
            let phases = vec![(0.0, d, PhaseKind::Dwell, None)];
            built.push((i, i, (PieceKind::Dwell, Motion::Dwell(wps[i].pose, d), phases, false)));
        }
    };
    dwell(0, &mut built);
    for (first, last) in layout(wps, input.blend_tolerance) {
        if last - first >= 2 {
            let mut exact = Vec::with_capacity(last - first);
            let mut t_exact = 0.0;
            for i in first + 1..=last {
                let p = single(i)?;
                t_exact += motion_duration(&p.1);
                exact.push((i - 1, i, p));
            }
            match blended(first, last) {
                Some(p) if motion_duration(&p.1) <= t_exact => built.push((first, last, p)),
                _ => built.extend(exact),
            }
        } else {
            built.push((first, last, single(last)?));
        }
        dwell(last, &mut built);
    }
    if built.is_empty() {
        return Err(TrajectoryError::NoMotion { field: "waypoints".into() });
    }
    Ok(built
        .into_iter()
        .map(|(first, last, (kind, motion, phases, jerk_limited))| Unit {
            first: kept.index[first],
            last: kept.index[last],
            kind,
            motion,
            phases,
            jerk_limited,
        })
        .collect())
}

impl Motion {
    fn end_pose(&self) -> Pose {
        match self {
            Self::Line(l) => l.end,
            Self::Arc(a) => a.path.end_pose(),
            Self::Blended(b) => b.0.end(),
            Self::Rapid(r) => r.end_pose(),
            Self::Machine(m) => m.0.end_pose(),
            Self::Profiled(m) => m.0.end_pose(),
            Self::Dwell(pose, _) => *pose,
        }
    }
}

fn motion_duration(m: &Motion) -> f64 {
    match m {
        Motion::Line(l) => l.profile.duration(),
        Motion::Arc(a) => a.profile.duration(),
        Motion::Blended(b) => b.1.duration(),
        Motion::Rapid(r) => r.duration(),
        Motion::Machine(m) => m.1.duration(),
        Motion::Profiled(m) => m.1.duration(),
        Motion::Dwell(_, d) => *d,
    }
}

/// The pieces as waypoint ranges `(first, last)` of `wps`: a blended chain spans several
/// linear moves whose corners have a positive tolerance (`path_tolerance` unless the waypoint
/// sets its own; 0 at a dwell) and can be rounded; every other piece is one move.
fn layout(wps: &[Waypoint], path_tolerance: f64) -> Vec<(usize, usize)> {
    let n = wps.len();
    let mut out = Vec::new();
    let mut i = 1;
    while i < n {
        let mut j = i;
        if wps[i].motion == Move::Linear {
            while j + 1 < n
                && wps[j + 1].motion == Move::Linear
                && corner_tolerance(&wps[j], path_tolerance) > 0.0
                && super::blend::can_blend(&wps[j - 1].pose, &wps[j].pose, &wps[j + 1].pose)
            {
                j += 1;
            }
        }
        out.push((i - 1, j));
        i = j + 1;
    }
    out
}

fn profile_err(last: usize) -> impl Fn(ProfileError) -> TrajectoryError {
    move |source| TrajectoryError::Profile { field: format!("waypoints[{last}]"), source }
}

fn plan_line(start: &Pose, end: &Pose, lim: &PathLimits, last: usize) -> Result<Planned, TrajectoryError> {
    let delta: Pose = core::array::from_fn(|c| end[c] - start[c]);
    let (mut v, mut a, mut j) = (MinLimit::NONE, MinLimit::NONE, MinLimit::NONE);
    for c in 0..6 {
        let d = delta[c].abs();
        if d > 0.0 {
            v.offer(lim.velocity[c] / d, LimitSource::Coordinate(c), Limit::Velocity);
            a.offer(lim.acceleration[c] / d, LimitSource::Coordinate(c), Limit::Acceleration);
            if let Some(jl) = &lim.jerk {
                j.offer(jl[c] / d, LimitSource::Coordinate(c), Limit::Jerk);
            }
        }
    }
    let dc = (delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2]).sqrt();
    if let Some(f) = lim.feed
        && dc > 0.0
    {
        v.offer(f / dc, LimitSource::Feed, Limit::Velocity);
    }
    let limits = AxisLimits { v_max: v.value, a_max: a.value, j_max: lim.jerk.map(|_| j.value) };
    let profile = AxisProfile::new(1.0, &limits).map_err(profile_err(last))?;
    let phases = profile_phases(
        &profile,
        &ProfileBindings { velocity: v.binding, acceleration: a.binding, jerk: j.binding },
    );
    let motion = Motion::Line(LineMotion { start: *start, end: *end, delta, profile });
    Ok((PieceKind::Linear, motion, phases, lim.jerk.is_some()))
}

/// The arc of the move ending at waypoint `last`.
fn arc_path(spec: &ArcSpec, last: usize) -> Result<ArcPath, TrajectoryError> {
    ArcPath::new(spec)
        .map_err(|reason| TrajectoryError::InvalidArc { field: format!("waypoints[{last}]"), reason })
}

fn plan_arc(spec: &ArcSpec, lim: &PathLimits, last: usize) -> Result<Planned, TrajectoryError> {
    let path = arc_path(spec, last)?;
    let (limits, bindings) = path.profile_limits(lim);
    let profile = AxisProfile::new(path.angle(), &limits).map_err(profile_err(last))?;
    let phases = profile_phases(&profile, &bindings);
    let motion = Motion::Arc(Box::new(ArcMotion { path, profile }));
    Ok((PieceKind::Arc, motion, phases, lim.jerk.is_some()))
}

fn plan_rapid(
    robot: &Robot,
    start: &Pose,
    end: &Pose,
    lim: &PathLimits,
    last: usize,
) -> Result<Planned, TrajectoryError> {
    let r = RapidMotion::new(robot, start, end, lim, last)?;
    let phases = r.phases();
    Ok((PieceKind::Rapid, Motion::Rapid(Box::new(r)), phases, lim.slider_jerk.is_some()))
}

/// A blended chain; `None` if its timing fails (then the chain is planned with exact stops).
fn plan_blended(path: BlendedPath, lim: &PathLimits) -> Option<Planned> {
    let timing = Timing::new(&path, lim)?;
    let phases = timing.phases();
    Some((PieceKind::Blended, Motion::Blended(Box::new((path, timing))), phases, false))
}

/// Phase boundaries (s, from the profile's start) of a profile of either kind.
fn profile_knots(p: &AxisProfile, out: &mut Vec<f64>) {
    match p {
        AxisProfile::Trapezoid(t) => out.extend(t.phase_boundaries()),
        AxisProfile::JerkLimited(j) => out.extend(j.phase_boundaries()),
    }
}

impl Trajectory {
    /// The knots of the trajectory: every time (s, trajectory clock, sorted, from 0 to the
    /// duration) at which the pose acceleration (or, for a jerk-limited profile, the jerk) may
    /// jump: piece ends, the phase boundaries of every profile (a rapid move's six sliders'),
    /// the cells of a blended chain's timing and the grid intervals of machine timing (both
    /// constant in path acceleration, and ending at the chain's segment junctions), and where a
    /// jerk-limited profile of a blended chain crosses a junction (the curvature jumps there).
    /// Between two consecutive knots the motion is smooth: the checks sample each such span on
    /// a grid of their own (see [`crate::planner::check`]).
    pub fn knots(&self) -> Vec<f64> {
        let mut out = vec![0.0];
        let mut local = Vec::new();
        for (unit, piece) in self.units.iter().zip(&self.pieces) {
            local.clear();
            match &unit.motion {
                Motion::Line(m) => profile_knots(&m.profile, &mut local),
                Motion::Arc(m) => profile_knots(&m.profile, &mut local),
                Motion::Blended(b) => local.extend_from_slice(b.1.knots()),
                Motion::Machine(m) => local.extend_from_slice(m.1.knots()),
                Motion::Rapid(r) => {
                    for p in r.profiles().profiles() {
                        profile_knots(p, &mut local);
                    }
                }
                Motion::Profiled(m) => {
                    profile_knots(&m.1, &mut local);
                    let (geom, profile) = (&m.0, &m.1);
                    let mut lo = 0.0;
                    for seg in 1..geom.segment_count() {
                        let target = geom.segment_range(seg).0;
                        let (mut a, mut b) = (lo, profile.duration());
                        for _ in 0..80 {
                            let mid = 0.5 * (a + b);
                            if profile.at(mid).p >= target { b = mid } else { a = mid }
                        }
                        lo = b;
                        local.push(b);
                    }
                }
                Motion::Dwell(..) => {}
            }
            let k = piece.time_scale;
            out.extend(
                local
                    .iter()
                    .map(|&tau| piece.t_start + k * tau)
                    .filter(|&t| t > piece.t_start && t < piece.t_end),
            );
            out.push(piece.t_end);
        }
        out.sort_by(f64::total_cmp);
        out.dedup_by(|a, b| *a - *b <= 1e-12 * b.abs().max(1.0));
        out
    }
}
