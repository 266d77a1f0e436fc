//! The limit checks of a plan, on the analytic trajectory rather than on its output samples.
//!
//! Between two [knots](Trajectory::knots) (piece ends, profile phase boundaries, the cells and
//! grid intervals of the path timings) the motion is smooth. Every such span is checked on a
//! grid of its own: both of its ends (the one-sided values at its knots, [`KNOT_OFFSET`]
//! inside), and interior points at most [`CHECK_STEP`] apart, at least
//! [`CHECK_MIN_INTERVALS`] intervals per span. Every interior local maximum of a channel's load
//! (|value| over its limit) that may break the limit (at least [`REFINE_FRACTION`] of it), or
//! that may be the channel's reported peak (within [`PEAK_BAND`] of the channel's largest grid
//! value), is refined: by the vertex of the parabola through it and its neighbours (third order
//! in the grid step in a smooth span), and by golden-section search between its neighbours where
//! that vertex comes within [`CLOSE_TO_LIMIT`] of the limit or a slider reverses in the bracket
//! (its Coulomb friction jumps there); the first time beyond a limit by bisection. The grid does not
//! depend on the plan's `sample_period`: the checks and the peaks are properties of the
//! trajectory, and the output samples are only what the client asked to see.

use crate::checks::ViolationKind;
use crate::dynamics::Dynamics;
use crate::kinematics::forward::singularity_from;
use crate::kinematics::{Kinematics, inverse_kinematics};
use crate::model::{LEGS, Robot};

pub use super::sampling::{LimitSource, TrajectoryViolation};
use super::sampling::{PlanError, PlanOptions, PlanSample};
use super::trajectory::Trajectory;
use super::types::PathLimits;

/// A local peak at or above this fraction of its limit is refined between its grid neighbours.
pub const REFINE_FRACTION: f64 = 0.9;
/// A local peak within this fraction of its channel's largest grid value is refined too, so that
/// the reported peaks (`peak_slider_speed`, `peak_force`, `min_stroke_margin`) are the
/// trajectory's, not the grid's.
pub const PEAK_BAND: f64 = 0.02;
/// Relative slack on every limit, so that a profile that runs exactly at a limit (as
/// time-optimal ones do) is not reported for a rounding error: a value counts as breaking its
/// limit when it exceeds it by more than this fraction.
pub const LIMIT_TOLERANCE: f64 = 1e-9;
/// Largest spacing (s) of the check grid inside a smooth span.
pub const CHECK_STEP: f64 = 5e-3;
/// Least number of grid intervals per smooth span.
pub const CHECK_MIN_INTERVALS: usize = 4;
/// How far (s) inside its span a knot's one-sided value is taken.
pub const KNOT_OFFSET: f64 = 1e-9;
/// A local peak whose parabolic estimate comes within this fraction of its limit is refined by
/// golden-section search (it may break the limit); below it the parabola's vertex is the peak.
pub const CLOSE_TO_LIMIT: f64 = 2e-4;
/// Golden-section steps of a refinement (the bracket shrinks by 0.618 per step: 30 steps take a
/// 4 ms bracket below 1 ns).
pub const REFINE_STEPS: usize = 30;
/// Step (s) of the finite differences of the slider accelerations that give the slider jerk
/// (central inside a span, one-sided second order at its ends; at most a quarter of a short
/// span). Inside a span the motion is smooth, so the error is O(h²) of the fifth derivative:
/// far below 1e-6 of any limit, and above the rounding of λ̈ divided by h.
pub const JERK_STEP: f64 = 1e-5;

/// One checked limit and where it comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckedLimit {
    /// The value (m/s, m/s², N).
    pub value: f64,
    /// Robot or request.
    pub source: LimitSource,
}

/// The slider limits a plan is judged against: for each, the tighter of the robot's and the
/// request's. The stroke, joint-angle and singularity limits are the robot's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckLimits {
    /// |λ̇| (m/s).
    pub slider_speed: CheckedLimit,
    /// |λ̈| (m/s²).
    pub slider_acceleration: CheckedLimit,
    /// |τ| (N).
    pub force: CheckedLimit,
    /// |d³λ/dt³| (m/s³), checked on jerk-limited pieces when the path has a slider jerk limit.
    pub slider_jerk: Option<CheckedLimit>,
}

impl CheckLimits {
    /// The robot's own limits.
    pub fn robot(robot: &Robot) -> Self {
        let l = robot.limits();
        let own = |value| CheckedLimit { value, source: LimitSource::Robot };
        Self {
            slider_speed: own(l.slider_speed),
            slider_acceleration: own(l.slider_acceleration),
            force: own(l.force),
            slider_jerk: None,
        }
    }

    /// The tighter of the robot's limits and a path's slider limits.
    pub fn new(robot: &Robot, path: &PathLimits) -> Self {
        let l = robot.limits();
        let pick = |own: f64, req: f64| {
            if req < own {
                CheckedLimit { value: req, source: LimitSource::Request }
            } else {
                CheckedLimit { value: own, source: LimitSource::Robot }
            }
        };
        Self {
            slider_speed: pick(l.slider_speed, path.slider_velocity),
            slider_acceleration: pick(l.slider_acceleration, path.slider_acceleration),
            force: pick(l.force, path.slider_force),
            // The robot's slider jerk is the default of a jerk-limited plan, not a ceiling: the
            // path's own limit is checked, attributed to the robot when it is the robot's value.
            slider_jerk: path.slider_jerk.map(|value| CheckedLimit {
                value,
                source: if value == l.slider_jerk { LimitSource::Robot } else { LimitSource::Request },
            }),
        }
    }

    /// Where the limit of `kind` comes from.
    pub fn source(&self, kind: ViolationKind) -> LimitSource {
        match kind {
            ViolationKind::SliderSpeed => self.slider_speed.source,
            ViolationKind::SliderAcceleration => self.slider_acceleration.source,
            ViolationKind::Force => self.force.source,
            ViolationKind::SliderJerk => self.slider_jerk.map_or(LimitSource::Robot, |j| j.source),
            _ => LimitSource::Robot,
        }
    }
}

/// The checks of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// No violation.
    pub ok: bool,
    /// Every broken limit, ordered by first time.
    pub violations: Vec<TrajectoryViolation>,
    /// Peak |lambdadot| per leg (m/s), on the trajectory.
    pub peak_slider_speed: [f64; LEGS],
    /// Peak |tau| per leg (N), on the trajectory.
    pub peak_force: [f64; LEGS],
    /// Least distance to the allowed stroke's ends per leg (m), negative outside.
    pub min_stroke_margin: [f64; LEGS],
    /// Largest condition number of T1 met on the check grid.
    pub max_condition: f64,
}

/// The monitored quantities of one instant, per leg. The stroke is checked as two-sided; the
/// others on their absolute value.
#[derive(Clone, Copy)]
struct Channels {
    lambda: [f64; LEGS],
    speed: [f64; LEGS],
    accel: [f64; LEGS],
    /// Zero where the slider jerk is not checked.
    jerk: [f64; LEGS],
    force: [f64; LEGS],
    u: [f64; LEGS],
    s: [f64; LEGS],
    condition: f64,
}

const PER_LEG: [ViolationKind; 7] = [
    ViolationKind::Stroke,
    ViolationKind::SliderSpeed,
    ViolationKind::SliderAcceleration,
    ViolationKind::SliderJerk,
    ViolationKind::Force,
    ViolationKind::UJoint,
    ViolationKind::SJoint,
];

impl Channels {
    fn leg_value(&self, kind: ViolationKind, leg: usize) -> f64 {
        match kind {
            ViolationKind::Stroke => self.lambda[leg],
            ViolationKind::SliderSpeed => self.speed[leg],
            ViolationKind::SliderAcceleration => self.accel[leg],
            ViolationKind::SliderJerk => self.jerk[leg],
            ViolationKind::Force => self.force[leg],
            ViolationKind::UJoint => self.u[leg],
            ViolationKind::SJoint => self.s[leg],
            ViolationKind::Singularity => self.condition,
        }
    }
}

/// How one channel is normalised against its limit: load = |value - offset| / scale, so that
/// a load above 1 breaks the limit.
#[derive(Clone, Copy)]
struct Norm {
    offset: f64,
    scale: f64,
    /// The limit in the quantity's own unit (the stroke's is chosen by the side, see
    /// [`Norm::limit`]).
    limit: f64,
    /// For the stroke: the lower end (the upper end is `limit`).
    lower: f64,
}

impl Norm {
    fn new(robot: &Robot, limits: &CheckLimits, kind: ViolationKind, leg: usize) -> Self {
        let lim = robot.limits();
        let plain = |scale: f64, limit: f64| Norm { offset: 0.0, scale, limit, lower: 0.0 };
        match kind {
            ViolationKind::Stroke => {
                // 1 at either end of the allowed range, 0 in its middle.
                let (lo, hi) = robot.legs()[leg].lambda_range(lim.stroke_margin);
                Norm { offset: 0.5 * (lo + hi), scale: 0.5 * (hi - lo), limit: hi, lower: lo }
            }
            ViolationKind::SliderSpeed => plain(limits.slider_speed.value, limits.slider_speed.value),
            ViolationKind::SliderAcceleration => {
                plain(limits.slider_acceleration.value, limits.slider_acceleration.value)
            }
            ViolationKind::Force => plain(limits.force.value, limits.force.value),
            ViolationKind::SliderJerk => {
                let j = limits.slider_jerk.map_or(f64::INFINITY, |j| j.value);
                plain(j, j)
            }
            // The joint channels hold 1 - cos(angle).
            ViolationKind::UJoint => plain(1.0 - lim.u_angle.cos(), lim.u_angle),
            ViolationKind::SJoint => plain(1.0 - lim.s_angle.cos(), lim.s_angle),
            ViolationKind::Singularity => plain(lim.max_condition, lim.max_condition),
        }
    }

    #[inline]
    fn load(&self, value: f64) -> f64 {
        (value - self.offset).abs() / self.scale
    }

    /// The limit crossed by `value` (for the stroke, the nearer end).
    fn limit(&self, value: f64) -> f64 {
        if self.offset != 0.0 && value < self.offset { self.lower } else { self.limit }
    }
}

/// Evaluates instants of a trajectory: IK and inverse dynamics, reusing their buffers.
pub(crate) struct Evaluator<'a> {
    robot: &'a Robot,
    trajectory: &'a Trajectory,
    opts: &'a PlanOptions,
    /// Reused between instants ([`Kinematics::update`]); `None` before the first.
    kin: Option<Kinematics>,
    /// Reused between instants ([`Dynamics::update_with_condition`]).
    dynamics: Dynamics,
    /// The finite differences of the slider jerk ([`Evaluator::slider_jerk`]).
    kin_jerk: Kinematics,
    /// Evaluations since the cancellation token was last asked.
    ticks: u32,
}

/// Evaluations (IK and inverse dynamics, some µs each) between two questions to the plan's
/// cancellation token.
const CANCEL_EVERY: u32 = 64;

impl<'a> Evaluator<'a> {
    pub(crate) fn new(robot: &'a Robot, trajectory: &'a Trajectory, opts: &'a PlanOptions) -> Self {
        Self {
            robot,
            trajectory,
            opts,
            kin: None,
            dynamics: Dynamics::default(),
            kin_jerk: Kinematics::default(),
            ticks: 0,
        }
    }

    /// The sample at time t, and the condition estimate of T1 (1-norm) when asked for.
    fn eval(&mut self, t: f64, condition: bool) -> Result<(PlanSample, f64), PlanError> {
        self.ticks += 1;
        if self.ticks >= CANCEL_EVERY {
            self.ticks = 0;
            self.opts.cancel.check()?;
        }
        let state = self.trajectory.state_at(self.robot, t)?;
        let unreachable = |source| PlanError::Unreachable { t, source };
        let kin = match &mut self.kin {
            Some(k) => {
                k.update(self.robot, &state, self.opts.link_model).map_err(unreachable)?;
                k
            }
            None => self
                .kin
                .insert(inverse_kinematics(self.robot, &state, self.opts.link_model).map_err(unreachable)?),
        };
        let d = &mut self.dynamics;
        let dynamics_error = |source| PlanError::Dynamics { t, source };
        let cond1 = if condition {
            d.update_with_condition(self.robot, kin, &self.opts.dynamics).map_err(dynamics_error)?
        } else {
            d.update(self.robot, kin, &self.opts.dynamics).map_err(dynamics_error)?;
            0.0
        };
        let s = PlanSample {
            t,
            state,
            slider_position: kin.lambda(),
            slider_velocity: kin.lambda_dot(),
            slider_acceleration: kin.lambda_ddot(),
            force: d.force,
        };
        Ok((s, cond1))
    }

    /// The output sample at time t.
    pub(crate) fn sample(&mut self, t: f64) -> Result<PlanSample, PlanError> {
        Ok(self.eval(t, false)?.0)
    }

    /// The monitored channels at time t; the slider jerk when `span` (the smooth span that
    /// holds t) is given, else zero.
    fn channels(&mut self, t: f64, span: Option<(f64, f64)>) -> Result<Channels, PlanError> {
        let jerk = match span {
            Some(span) => self.slider_jerk(t, span)?,
            None => [0.0; LEGS],
        };
        let (s, cond1) = self.eval(t, true)?;
        let kin = self.kin.as_ref().expect("evaluated");
        Ok(channels(self.robot, kin, &s, cond1, jerk))
    }

    /// The value of one channel at time t.
    fn value(&mut self, t: f64, kind: ViolationKind, leg: usize, spans: &Spans) -> Result<f64, PlanError> {
        if kind == ViolationKind::SliderJerk {
            return Ok(match spans.jerk_span(t) {
                Some(span) => self.slider_jerk(t, span)?[leg],
                None => 0.0,
            });
        }
        Ok(self.channels(t, None)?.leg_value(kind, leg))
    }

    /// The slider accelerations at time t (inverse kinematics only).
    fn slider_acceleration(&mut self, t: f64) -> Result<[f64; LEGS], PlanError> {
        let state = self.trajectory.state_at(self.robot, t)?;
        self.kin_jerk
            .update(self.robot, &state, self.opts.link_model)
            .map_err(|source| PlanError::Unreachable { t, source })?;
        Ok(self.kin_jerk.lambda_ddot())
    }

    /// The slider jerk d³λ/dt³ at time t inside the smooth span `(a, b)`: finite differences
    /// of the slider accelerations at [`JERK_STEP`] (at most a quarter of the span), central
    /// where both neighbours lie in the span, else one-sided of second order into it.
    fn slider_jerk(&mut self, t: f64, (a, b): (f64, f64)) -> Result<[f64; LEGS], PlanError> {
        let h = JERK_STEP.min(0.25 * (b - a));
        let combine = |w: [f64; 3], f: [[f64; LEGS]; 3]| -> [f64; LEGS] {
            std::array::from_fn(|i| (w[0] * f[0][i] + w[1] * f[1][i] + w[2] * f[2][i]) / h)
        };
        if t - a >= h && b - t >= h {
            let (lo, hi) = (self.slider_acceleration(t - h)?, self.slider_acceleration(t + h)?);
            return Ok(std::array::from_fn(|i| (hi[i] - lo[i]) / (2.0 * h)));
        }
        // Forward at the span's start, backward at its end: (∓3f(t) ± 4f(t±h) ∓ f(t±2h)) / 2h.
        let side = if t - a < h { 1.0 } else { -1.0 };
        let f = [
            self.slider_acceleration(t)?,
            self.slider_acceleration(t + side * h)?,
            self.slider_acceleration(t + side * 2.0 * h)?,
        ];
        Ok(combine([-1.5 * side, 2.0 * side, -0.5 * side], f))
    }
}

/// The smooth spans of a check grid, and where the slider jerk is checked: on the jerk-limited
/// pieces, when the limits hold a slider jerk limit (elsewhere an acceleration may step, and a
/// trapezoid's jerk is unbounded by design).
struct Spans {
    bounds: Vec<(f64, f64)>,
    jerk: Vec<bool>,
}

impl Spans {
    fn new(trajectory: &Trajectory, bounds: Vec<(f64, f64)>, limits: &CheckLimits) -> Self {
        let jerk = bounds
            .iter()
            .map(|&(a, b)| {
                limits.slider_jerk.is_some()
                    && trajectory.pieces()[trajectory.piece_at(0.5 * (a + b))].jerk_limited
            })
            .collect();
        Self { bounds, jerk }
    }

    /// The span of index `i` when its slider jerk is checked.
    fn jerk_of(&self, i: usize) -> Option<(f64, f64)> {
        self.jerk[i].then(|| self.bounds[i])
    }

    /// The span that holds t when its slider jerk is checked.
    fn jerk_span(&self, t: f64) -> Option<(f64, f64)> {
        let i = self.bounds.partition_point(|&(_, b)| b < t);
        (i < self.bounds.len()).then_some(i).and_then(|i| self.jerk_of(i))
    }
}

/// The monitored quantities. The singularity channel is the 1-norm condition number of T1
/// divided by 6, a lower bound of the 2-norm one, which is computed (by SVD) only when the
/// bound says the limit might be broken. The joint channels hold 1 - cos(deflection), which
/// orders like the angle and costs no trigonometry; [`joint_angle`] turns it back.
fn channels(robot: &Robot, kin: &Kinematics, s: &PlanSample, cond1: f64, jerk: [f64; LEGS]) -> Channels {
    let bound = cond1 / 6.0;
    let condition = if bound * 36.0 > robot.limits().max_condition {
        let n = kin.legs.map(|l| l.n);
        let gb = std::array::from_fn(|i| kin.legs[i].b.pos - kin.g.pos);
        singularity_from(robot, &n, &gb).t1_condition
    } else {
        bound
    };
    let (u, sj) = joint_channels(robot, kin);
    Channels {
        lambda: s.slider_position,
        speed: s.slider_velocity,
        accel: s.slider_acceleration,
        jerk,
        force: s.force,
        u,
        s: sj,
        condition,
    }
}

/// The joint channels, 1 - cos(deflection) per leg: universal joints (seen from the slider) and
/// spherical joints (seen from the platform).
fn joint_channels(robot: &Robot, kin: &Kinematics) -> ([f64; LEGS], [f64; LEGS]) {
    let rt = kin.platform.r.transpose();
    let legs = robot.legs();
    (
        std::array::from_fn(|i| 1.0 - kin.legs[i].n.dot(&legs[i].home_dir)),
        std::array::from_fn(|i| 1.0 - (rt * kin.legs[i].n).dot(&legs[i].home_dir_platform)),
    )
}

/// Why a pose at rest breaks a limit that no timing changes (the stroke, a joint angle), or
/// `None` when it keeps them (or cannot be evaluated: the planner's own errors say why).
pub(crate) fn pose_beyond_limits(
    robot: &Robot,
    pose: &crate::model::Pose,
    link_model: crate::kinematics::LinkModel,
) -> Option<String> {
    let state = crate::kinematics::PoseState::at_rest(*pose);
    let kin = inverse_kinematics(robot, &state, link_model).ok()?;
    let lim = robot.limits();
    let lambda = kin.lambda();
    let (uj, sj) = joint_channels(robot, &kin);
    for (i, leg) in robot.legs().iter().enumerate() {
        let (lo, hi) = leg.lambda_range(lim.stroke_margin);
        let x = lambda[i];
        if x < lo - LIMIT_TOLERANCE * (lo.abs() + 1.0) || x > hi + LIMIT_TOLERANCE * hi.abs() {
            let (end, by) = if x < lo { ("start", lo - x) } else { ("end", x - hi) };
            return Some(format!(
                "beyond the stroke of leg {}: slider position {x:.6} m, {by:.6} m past the {end} of the allowed range [{lo}, {hi:.6}] m",
                i + 1
            ));
        }
        let u = joint_angle(uj[i]);
        if u > lim.u_angle * (1.0 + LIMIT_TOLERANCE) {
            return Some(format!(
                "the universal joint of leg {} deflects {u:.6} rad, over its limit {} rad",
                i + 1,
                lim.u_angle
            ));
        }
        let sa = joint_angle(sj[i]);
        if sa > lim.s_angle * (1.0 + LIMIT_TOLERANCE) {
            return Some(format!(
                "the spherical joint of leg {} deflects {sa:.6} rad, over its limit {} rad",
                i + 1,
                lim.s_angle
            ));
        }
    }
    None
}

/// The deflection angle (rad) of a joint channel value 1 - cos(angle).
fn joint_angle(one_minus_cos: f64) -> f64 {
    (1.0 - one_minus_cos).clamp(-1.0, 1.0).acos()
}

/// The check grid of `trajectory` within `[w0, w1]`: per smooth span between two knots, its
/// two ends ([`KNOT_OFFSET`] inside) and interior points at most [`CHECK_STEP`] apart (at
/// least [`CHECK_MIN_INTERVALS`] intervals). Returns the times, per time its span's index, and
/// the spans' bounds.
/// The work is bounded by `budget` points (the plan's sample cap): a longer window is checked
/// at its length over `budget` (a step set by the trajectory and the server, never by the
/// sample period), and with more spans than a sixth of the budget each gets one interval.
pub fn check_grid(
    trajectory: &Trajectory,
    (w0, w1): (f64, f64),
    budget: usize,
) -> (Vec<f64>, Vec<u32>, Vec<(f64, f64)>) {
    let mut knots: Vec<f64> = trajectory.knots().into_iter().filter(|&t| t > w0 && t < w1).collect();
    knots.insert(0, w0.max(0.0));
    knots.push(w1.min(trajectory.duration()));
    let budget = budget.max(1) as f64;
    let step = CHECK_STEP.max((knots[knots.len() - 1] - knots[0]) / budget);
    let min_intervals = if 6.0 * knots.len() as f64 > budget { 1 } else { CHECK_MIN_INTERVALS };
    let mut times = Vec::new();
    let mut spans = Vec::new();
    let mut bounds = Vec::new();
    for w in knots.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = b - a;
        if !(len > 0.0) {
            continue;
        }
        let i = bounds.len();
        bounds.push((a, b));
        let n = ((len / step).ceil() as usize).max(min_intervals);
        let edge = KNOT_OFFSET.min(len / (4.0 * n as f64));
        times.push(a + edge);
        for j in 1..n {
            times.push(a + len * j as f64 / n as f64);
        }
        times.push(b - edge);
        spans.resize(times.len(), i as u32);
    }
    (times, spans, bounds)
}

/// Checks `trajectory` within `window` (the whole trajectory when `None`) against `limits`:
/// first and worst violation per (kind, leg), and the peaks, on the check grid with its
/// refinements (module documentation).
pub(crate) fn check(
    ev: &mut Evaluator<'_>,
    limits: &CheckLimits,
    window: Option<(f64, f64)>,
) -> Result<CheckReport, PlanError> {
    let robot = ev.robot;
    let window = window.unwrap_or((0.0, ev.trajectory.duration()));
    let (times, spans, bounds) = check_grid(ev.trajectory, window, ev.opts.max_samples);
    let span_set = Spans::new(ev.trajectory, bounds, limits);
    let mut ch = Vec::with_capacity(times.len());
    for (&t, &i) in times.iter().zip(&spans) {
        ch.push(ev.channels(t, span_set.jerk_of(i as usize))?);
    }
    let mut violations = Vec::new();
    let mut peak_slider_speed = [0.0_f64; LEGS];
    let mut peak_force = [0.0_f64; LEGS];
    let mut min_stroke_margin = [f64::INFINITY; LEGS];
    let mut max_condition = 0.0_f64;
    let mut series = vec![0.0; times.len()];
    let mut loads = vec![0.0; times.len()];
    let n = times.len();
    let kinds = PER_LEG.iter().flat_map(|&k| (0..LEGS).map(move |l| (k, Some(l))));
    for (kind, leg) in kinds.chain(std::iter::once((ViolationKind::Singularity, None))) {
        if kind == ViolationKind::SliderJerk && limits.slider_jerk.is_none() {
            continue;
        }
        let l = leg.unwrap_or(0);
        let norm = Norm::new(robot, limits, kind, l);
        let mut top = 0.0_f64;
        for ((v, ld), c) in series.iter_mut().zip(loads.iter_mut()).zip(&ch) {
            *v = c.leg_value(kind, l);
            *ld = norm.load(*v);
            top = top.max(*ld);
        }
        // Peaks that may break the limit, and (for the reported statistics) peaks that may be
        // the channel's largest.
        let stat = matches!(kind, ViolationKind::SliderSpeed | ViolationKind::Force | ViolationKind::Stroke);
        let threshold = if stat { REFINE_FRACTION.min(top * (1.0 - PEAK_BAND)) } else { REFINE_FRACTION };
        let refine = kind != ViolationKind::Singularity;
        // The first instant found beyond the limit, and the last one before it found within.
        let mut first: Option<(f64, f64)> = None;
        let (mut worst_t, mut worst_v, mut worst_load) = (0.0, 0.0, f64::NEG_INFINITY);
        for k in 0..n {
            let ld = loads[k];
            if ld > 1.0 + LIMIT_TOLERANCE && first.is_none() {
                first = Some((if k > 0 { times[k - 1] } else { times[0] }, times[k]));
            }
            let (mut t_best, mut v_best, mut ld_best) = (times[k], series[k], ld);
            // An interior local maximum of its span (on a plateau only its two ends count: each
            // has a lower neighbour). A span's ends are its knots' one-sided values: exact.
            let inner = k > 0 && k + 1 < n && spans[k - 1] == spans[k] && spans[k + 1] == spans[k];
            if refine && inner && ld >= threshold {
                let (left, right) = (loads[k - 1], loads[k + 1]);
                if left <= ld && right <= ld && (left < ld || right < ld) {
                    let (a, b) = (times[k - 1], times[k + 1]);
                    // The parabola through the three loads: within a smooth span its vertex is the
                    // peak to third order in the grid step. Golden-section search where the
                    // peak may break the limit, or where a slider reverses in the bracket (a
                    // Coulomb force jumps there).
                    let (tp, lp) = parabola_peak((a, left), (times[k], ld), (b, right));
                    let reverses = ch[k - 1].speed[l].signum() != ch[k + 1].speed[l].signum();
                    let (t, v) = if lp >= 1.0 - CLOSE_TO_LIMIT || (reverses && ld >= REFINE_FRACTION) {
                        refine_peak(ev, &norm, (kind, l), &span_set, a, b)?
                    } else {
                        let side = if series[k] >= norm.offset { 1.0 } else { -1.0 };
                        (tp, norm.offset + side * lp * norm.scale)
                    };
                    let ld_r = norm.load(v);
                    if ld_r > ld_best {
                        (t_best, v_best, ld_best) = (t, v, ld_r);
                    }
                    if ld_r > 1.0 + LIMIT_TOLERANCE && first.is_none_or(|(_, f)| t < f) {
                        first = Some((a, t));
                    }
                }
            }
            if ld_best > worst_load {
                (worst_t, worst_v, worst_load) = (t_best, v_best, ld_best);
            }
            match kind {
                ViolationKind::SliderSpeed => peak_slider_speed[l] = peak_slider_speed[l].max(v_best.abs()),
                ViolationKind::Force => peak_force[l] = peak_force[l].max(v_best.abs()),
                ViolationKind::Stroke => {
                    let lim = robot.limits();
                    let margin = robot.legs()[l].stroke_margin(lim.stroke_margin, v_best);
                    min_stroke_margin[l] = min_stroke_margin[l].min(margin);
                }
                ViolationKind::Singularity => max_condition = max_condition.max(v_best),
                _ => {}
            }
        }
        if let Some(bracket) = first {
            let first_time = first_crossing(ev, &norm, (kind, l), &span_set, bracket)?;
            let limit = norm.limit(worst_v);
            if matches!(kind, ViolationKind::UJoint | ViolationKind::SJoint) {
                worst_v = joint_angle(worst_v);
            }
            violations.push(TrajectoryViolation {
                kind,
                leg,
                first_time,
                worst_time: worst_t,
                worst_value: worst_v,
                limit,
                limit_source: limits.source(kind),
            });
        }
    }
    violations.sort_by(|a, b| a.first_time.total_cmp(&b.first_time).then(a.kind.cmp(&b.kind)));
    Ok(CheckReport {
        ok: violations.is_empty(),
        violations,
        peak_slider_speed,
        peak_force,
        min_stroke_margin,
        max_condition,
    })
}

/// A stretched piece's phase is bound by the slider limit (speed, acceleration, jerk or force)
/// that comes within this fraction of its limit in the phase, the nearest one (the stretch is
/// the least that keeps them, to [`super::plan::SLOW_DOWN_RESOLUTION`] in time).
pub const BIND_BAND: f64 = 0.01;

/// The bindings of the phases of a stretched piece `piece` of `ev`'s trajectory: per phase, the
/// slider limit among `limits` that runs nearest to its limit there (within [`BIND_BAND`]), or
/// `None` where none does (a stretched piece's other limits are scaled away from theirs).
pub(crate) fn stretched_bindings(
    ev: &mut Evaluator<'_>,
    limits: &CheckLimits,
    piece: usize,
) -> Result<Vec<Option<super::types::Binding>>, PlanError> {
    use super::profile::Limit;
    use super::types::{Binding, LimitSource as Source};
    let tight = |l: CheckedLimit| CheckedLimit { value: l.value * (1.0 - BIND_BAND), ..l };
    let near = CheckLimits {
        slider_speed: tight(limits.slider_speed),
        slider_acceleration: tight(limits.slider_acceleration),
        force: tight(limits.force),
        slider_jerk: limits.slider_jerk.map(tight),
    };
    let phases = ev.trajectory.pieces()[piece].phases.clone();
    let mut out = Vec::with_capacity(phases.len());
    for ph in phases {
        let rep = check(ev, &near, Some((ph.t_start, ph.t_end)))?;
        let binding = rep
            .violations
            .iter()
            .filter_map(|v| {
                let (limit, full) = match v.kind {
                    ViolationKind::SliderSpeed => (Limit::Velocity, limits.slider_speed.value),
                    ViolationKind::SliderAcceleration => {
                        (Limit::Acceleration, limits.slider_acceleration.value)
                    }
                    ViolationKind::SliderJerk => (Limit::Jerk, limits.slider_jerk?.value),
                    ViolationKind::Force => (Limit::Force, limits.force.value),
                    _ => return None,
                };
                Some((v.worst_value.abs() / full, Binding { source: Source::Slider(v.leg?), limit }))
            })
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, b)| b);
        out.push(binding);
    }
    Ok(out)
}

/// The vertex `(t, load)` of the parabola through three grid points around a local maximum
/// (the middle one, clamped to the bracket; the middle point itself where the three are not
/// concave).
fn parabola_peak((t0, f0): (f64, f64), (t1, f1): (f64, f64), (t2, f2): (f64, f64)) -> (f64, f64) {
    let (x0, x2, g0, g2) = (t0 - t1, t2 - t1, f0 - f1, f2 - f1);
    let det = x0 * x2 * (x0 - x2);
    let a = (g0 * x2 - g2 * x0) / det;
    let b = (x0 * x0 * g2 - x2 * x2 * g0) / det;
    if !(a < 0.0) {
        return (t1, f1);
    }
    let x = (-b / (2.0 * a)).clamp(x0, x2);
    let peak = f1 + x * (b + a * x);
    if peak.is_finite() { (t1 + x, peak.max(f1)) } else { (t1, f1) }
}

/// Bisection steps of [`first_crossing`] (a 4 ms bracket below 1 ps).
const CROSSING_STEPS: usize = 32;

/// The first time a channel breaks its limit, by bisection of `(ok, bad)`: `ok` the last
/// instant found within the limit before `bad`, the first found beyond it (equal when the
/// trajectory starts beyond it).
fn first_crossing(
    ev: &mut Evaluator<'_>,
    norm: &Norm,
    (kind, leg): (ViolationKind, usize),
    spans: &Spans,
    (mut ok, mut bad): (f64, f64),
) -> Result<f64, PlanError> {
    for _ in 0..CROSSING_STEPS {
        if bad - ok <= 0.0 {
            break;
        }
        let mid = 0.5 * (ok + bad);
        if norm.load(ev.value(mid, kind, leg, spans)?) > 1.0 + LIMIT_TOLERANCE {
            bad = mid;
        } else {
            ok = mid;
        }
    }
    Ok(bad)
}

/// Golden-section search for the largest load of one channel in [a, b].
fn refine_peak(
    ev: &mut Evaluator<'_>,
    norm: &Norm,
    (kind, leg): (ViolationKind, usize),
    spans: &Spans,
    a: f64,
    b: f64,
) -> Result<(f64, f64), PlanError> {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (a, b);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let mut vc = ev.value(c, kind, leg, spans)?;
    let mut vd = ev.value(d, kind, leg, spans)?;
    for _ in 0..REFINE_STEPS {
        if norm.load(vc) >= norm.load(vd) {
            (b, d, vd) = (d, c, vc);
            c = b - g * (b - a);
            vc = ev.value(c, kind, leg, spans)?;
        } else {
            (a, c, vc) = (c, d, vd);
            d = a + g * (b - a);
            vd = ev.value(d, kind, leg, spans)?;
        }
    }
    Ok(if norm.load(vc) >= norm.load(vd) { (c, vc) } else { (d, vd) })
}
