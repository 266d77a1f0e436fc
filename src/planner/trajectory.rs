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
//!   jerk) when jerk limits are given, blended pieces never.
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
use super::timing::machine::{MachineModel, MachineTiming, time_path};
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
        for (field, given) in
            [("limits.jerk", l.jerk.is_some()), ("slider_limits.jerk", l.slider_jerk.is_some())]
        {
            if given {
                return Err(TrajectoryError::Unsupported {
                    field: field.into(),
                    reason: "jerk limits are not enforced by timing \"machine\" yet: leave them out, or use timing \"coordinate\"".into(),
                });
            }
        }
    } else if let Some(j) = l.slider_jerk.filter(|_| rapid) {
        check_limit(|| "slider_limits.jerk".into(), j)?;
    }
    let tol = input.blend_tolerance;
    check_finite(|| "blend_tolerance".into(), tol, MAX_COORDINATE)?;
    if tol < 0.0 {
        return Err(TrajectoryError::Negative { field: "blend_tolerance".into(), value: tol });
    }
    for i in 1..wps.len() {
        let (a, b) = (&wps[i - 1].pose, &wps[i].pose);
        let same = (0..6).all(|k| (b[k] - a[k]).abs() <= MIN_MOVE);
        let full_circle = matches!(wps[i].motion, Move::Arc { turns, .. } if turns > 0);
        if same && !full_circle {
            return Err(TrajectoryError::CoincidentWaypoints {
                field: format!("waypoints[{i}].pose"),
                index: i,
            });
        }
    }
    Ok(())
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
}

impl Trajectory {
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
    let wps = &input.waypoints;
    let lim = &input.limits;
    let single = |last: usize| -> Result<Planned, TrajectoryError> {
        let first = last - 1;
        match wps[last].motion {
            Move::Linear => plan_line(&wps[first].pose, &wps[last].pose, lim, last),
            Move::Arc { center, normal, turns } => {
                let spec = ArcSpec { start: wps[first].pose, end: wps[last].pose, center, normal, turns };
                plan_arc(&spec, lim, last)
            }
            Move::Rapid => plan_rapid(robot, &wps[first].pose, &wps[last].pose, lim, last),
        }
    };
    let blended = |first: usize, last: usize| plan_blended(wps, first, last, lim, input.blend_tolerance);
    let units = build_units(input, single, blended)?;
    assemble(units, wps[0].pose, wps[wps.len() - 1].pose, time_scale)
}

/// Plans the trajectory through `input.waypoints` with machine timing
/// ([`crate::planner::timing::machine`]): every linear move, arc and blended chain is timed
/// time-optimally under the slider speed, acceleration and force limits of `input.limits`
/// (the force from the full inverse dynamics of `model`), the feed and any coordinate limits
/// given; rapid moves keep their per-slider profiles (the planner stretches one that breaks
/// the force limit). A blended chain is never slower than its moves with exact stops.
pub fn plan_trajectory_machine(
    robot: &Robot,
    input: &PathInput,
    model: &MachineModel,
) -> Result<Trajectory, TrajectoryError> {
    validate_for(input, TimingMode::Machine)?;
    let wps = &input.waypoints;
    let lim = &input.limits;
    let timed = |geom: PathGeom, kind: PieceKind, last: usize| -> Result<Planned, TrajectoryError> {
        let timing = time_path(robot, &geom, lim, model).map_err(|e| TrajectoryError::Infeasible {
            field: format!("waypoints[{last}]"),
            reason: e.reason,
            percent: 100.0 * e.fraction,
            pose: e.pose,
        })?;
        let phases = timing.phases();
        Ok((kind, Motion::Machine(Box::new((geom, timing))), phases, false))
    };
    let single = |last: usize| -> Result<Planned, TrajectoryError> {
        let first = last - 1;
        match wps[last].motion {
            Move::Linear => timed(PathGeom::line(&wps[first].pose, &wps[last].pose), PieceKind::Linear, last),
            Move::Arc { center, normal, turns } => {
                let spec = ArcSpec { start: wps[first].pose, end: wps[last].pose, center, normal, turns };
                timed(PathGeom::Arc(arc_path(&spec, last)?), PieceKind::Arc, last)
            }
            Move::Rapid => plan_rapid(robot, &wps[first].pose, &wps[last].pose, lim, last),
        }
    };
    let blended = |first: usize, last: usize| {
        let poses: Vec<Pose> = wps[first..=last].iter().map(|w| w.pose).collect();
        let path = build_blended_path(&poses, input.blend_tolerance);
        timed(PathGeom::Blended(path), PieceKind::Blended, last).ok()
    };
    let units = build_units(input, single, blended)?;
    assemble(units, wps[0].pose, wps[wps.len() - 1].pose, &[])
}

impl Trajectory {
    /// The same trajectory with other time-scale factors (one per piece, `>= 1`, or none for
    /// all 1), relative to the time-optimal timing: equal to [`plan_trajectory`] with that
    /// `time_scale`, without planning again (for the slow-down loop).
    pub fn with_time_scale(&self, time_scale: &[f64]) -> Result<Trajectory, TrajectoryError> {
        assemble(self.units.clone(), self.start, self.end, time_scale)
    }
}

/// Applies the time scaling and lays the pieces out in time.
fn assemble(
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
        let k = time_scale.get(index).copied().unwrap_or(1.0);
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
    Ok(Trajectory { units, pieces, ends, start, end, duration: t })
}

type Planned = (PieceKind, Motion, LocalPhases, bool);

/// The unscaled pieces of `input`: each move planned by `single(last waypoint)`, each blended
/// chain by `blended(first, last)` unless that fails or is slower than the chain's moves with
/// exact stops (a blended chain is never slower than G61).
fn build_units(
    input: &PathInput,
    single: impl Fn(usize) -> Result<Planned, TrajectoryError>,
    blended: impl Fn(usize, usize) -> Option<Planned>,
) -> Result<Vec<Unit>, TrajectoryError> {
    let mut built = Vec::new();
    for (first, last) in layout(input) {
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
    }
    Ok(built
        .into_iter()
        .map(|(first, last, (kind, motion, phases, jerk_limited))| Unit {
            first,
            last,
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
    }
}

/// The pieces as waypoint ranges `(first, last)`: a blended chain spans several moves, every
/// other piece one.
fn layout(input: &PathInput) -> Vec<(usize, usize)> {
    let wps = &input.waypoints;
    let n = wps.len();
    let mut out = Vec::new();
    let mut i = 1;
    while i < n {
        if input.blend_tolerance > 0.0 && wps[i].motion == Move::Linear {
            let mut j = i;
            while j + 1 < n && wps[j + 1].motion == Move::Linear {
                j += 1;
            }
            // Moves i..=j are linear: split the chain where a corner cannot be rounded.
            let mut first = i - 1;
            for c in i..j {
                if !super::blend::can_blend(&wps[c - 1].pose, &wps[c].pose, &wps[c + 1].pose) {
                    out.push((first, c));
                    first = c;
                }
            }
            out.push((first, j));
            i = j + 1;
        } else {
            out.push((i - 1, i));
            i += 1;
        }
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
fn plan_blended(
    wps: &[Waypoint],
    first: usize,
    last: usize,
    lim: &PathLimits,
    tolerance: f64,
) -> Option<Planned> {
    let poses: Vec<Pose> = wps[first..=last].iter().map(|w| w.pose).collect();
    let path = build_blended_path(&poses, tolerance);
    let timing = Timing::new(&path, lim)?;
    let phases = timing.phases();
    Some((PieceKind::Blended, Motion::Blended(Box::new((path, timing))), phases, false))
}
