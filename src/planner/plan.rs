//! The planning pipeline: time-parametrised trajectory -> samples at the requested period ->
//! inverse kinematics and dynamics at every sample -> limit checks over the whole trajectory
//! (refined between samples) -> the violation policy (report, reject, slow down).

use crate::checks::ViolationKind;
use crate::dynamics::{Dynamics, DynamicsError, DynamicsOptions};
use crate::kinematics::forward::singularity_from;
use crate::kinematics::{
    IkError, Kinematics, LinkModel, PoseState, inverse_kinematics, inverse_kinematics_position,
};
use crate::model::{LEGS, Robot};

use super::timing::machine::MachineModel;
use super::trajectory::{PathInput, Trajectory, TrajectoryError, plan_trajectory, plan_trajectory_machine};
use super::types::{PieceKind, TimingMode};

/// Default sample period (s).
pub const DEFAULT_SAMPLE_PERIOD: f64 = 1e-3;
/// Default cap on the number of samples of one plan.
pub const DEFAULT_MAX_SAMPLES: usize = 1_000_000;
/// A sampled local peak at or above this fraction of its limit is refined between its
/// neighbouring samples, so that a peak between samples is not missed.
pub const REFINE_FRACTION: f64 = 0.9;
/// Relative slack on every limit, so that a profile that runs exactly at a limit (as
/// time-optimal ones do) is not reported for a rounding error: a value counts as breaking its
/// limit when it exceeds it by more than this fraction.
pub const LIMIT_TOLERANCE: f64 = 1e-9;
/// Distance (s) kept from the ends of a piece when it is checked alone.
const WINDOW_EDGE: f64 = 1e-9;
/// Golden-section steps of a refinement (the bracket shrinks by 0.618 per step: 30 steps take a
/// 2 ms bracket below 1 ns).
pub const REFINE_STEPS: usize = 30;
/// slow_down stops stretching a piece when the feasible and infeasible factors are this close
/// (relative): the result is at most 0.2% slower than needed.
pub const SLOW_DOWN_RESOLUTION: f64 = 2e-3;
/// Largest time stretch slow_down tries before declaring a limit unfixable by time.
pub const MAX_STRETCH: f64 = 1e3;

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

/// Options of [`plan`].
#[derive(Debug, Clone, Copy, PartialEq)]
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

/// A limit broken somewhere on the trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryViolation {
    /// Which limit.
    pub kind: ViolationKind,
    /// The leg (None for the singularity measure).
    pub leg: Option<usize>,
    /// First sample time at which it is broken (s).
    pub first_time: f64,
    /// Time of the worst value, refined between samples (s).
    pub worst_time: f64,
    /// The worst value (signed, in the quantity's unit).
    pub worst_value: f64,
    /// The limit (for the stroke: the end of the allowed range crossed).
    pub limit: f64,
}

/// The checks of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// No violation.
    pub ok: bool,
    /// Every broken limit, ordered by first time.
    pub violations: Vec<TrajectoryViolation>,
    /// Peak |lambdadot| per leg (m/s), refined.
    pub peak_slider_speed: [f64; LEGS],
    /// Peak |tau| per leg (N), refined.
    pub peak_force: [f64; LEGS],
    /// Least distance to the allowed stroke's ends per leg (m), negative outside.
    pub min_stroke_margin: [f64; LEGS],
    /// Largest condition number of T1 met at a sample.
    pub max_condition: f64,
}

/// A finished plan.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The analytic trajectory (query it at any time).
    pub trajectory: Trajectory,
    /// Time stretch applied to each piece (all 1 unless slow_down stretched some).
    pub time_scale: Vec<f64>,
    /// The samples.
    pub samples: Vec<PlanSample>,
    /// The checks.
    pub checks: CheckReport,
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
    /// Policy "slow_down" and a limit that slowing down cannot fix.
    #[error("slowing down cannot fix {reason}")]
    Unfixable {
        /// Why.
        reason: String,
        /// The violations left.
        violations: Vec<TrajectoryViolation>,
    },
}

/// The monitored quantities of one instant, per leg: value and limit. The stroke is checked as
/// two-sided; the others on their absolute value.
#[derive(Clone, Copy)]
struct Channels {
    lambda: [f64; LEGS],
    speed: [f64; LEGS],
    accel: [f64; LEGS],
    force: [f64; LEGS],
    u: [f64; LEGS],
    s: [f64; LEGS],
    condition: f64,
}

const PER_LEG: [ViolationKind; 6] = [
    ViolationKind::Stroke,
    ViolationKind::SliderSpeed,
    ViolationKind::SliderAcceleration,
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
    fn new(robot: &Robot, kind: ViolationKind, leg: usize) -> Self {
        let lim = robot.limits();
        let plain = |scale: f64, limit: f64| Norm { offset: 0.0, scale, limit, lower: 0.0 };
        match kind {
            ViolationKind::Stroke => {
                // 1 at either end of the allowed range, 0 in its middle.
                let (lo, hi) = (lim.stroke_margin, robot.legs()[leg].stroke - lim.stroke_margin);
                Norm { offset: 0.5 * (lo + hi), scale: 0.5 * (hi - lo), limit: hi, lower: lo }
            }
            ViolationKind::SliderSpeed => plain(lim.slider_speed, lim.slider_speed),
            ViolationKind::SliderAcceleration => plain(lim.slider_acceleration, lim.slider_acceleration),
            ViolationKind::Force => plain(lim.force, lim.force),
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

/// How far `value` is beyond its limit, as a fraction of the limit (> 1 is a violation), and
/// the limit crossed.
fn load(robot: &Robot, kind: ViolationKind, leg: usize, value: f64) -> (f64, f64) {
    let n = Norm::new(robot, kind, leg);
    (n.load(value), n.limit(value))
}

/// Evaluates one instant of a trajectory.
struct Evaluator<'a> {
    robot: &'a Robot,
    trajectory: &'a Trajectory,
    opts: &'a PlanOptions,
    /// Reused between samples ([`Kinematics::update`]); `None` before the first.
    kin: Option<Kinematics>,
    /// Reused between samples ([`Dynamics::update_with_condition`]).
    dynamics: Dynamics,
}

impl<'a> Evaluator<'a> {
    fn new(robot: &'a Robot, trajectory: &'a Trajectory, opts: &'a PlanOptions) -> Self {
        Self { robot, trajectory, opts, kin: None, dynamics: Dynamics::default() }
    }

    fn sample(&mut self, t: f64) -> Result<(PlanSample, Channels), PlanError> {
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
        let cond1 = d
            .update_with_condition(self.robot, kin, &self.opts.dynamics)
            .map_err(|source| PlanError::Dynamics { t, source })?;
        let s = PlanSample {
            t,
            state,
            slider_position: kin.lambda(),
            slider_velocity: kin.lambda_dot(),
            slider_acceleration: kin.lambda_ddot(),
            force: d.force,
        };
        let c = channels(self.robot, kin, &s, cond1);
        Ok((s, c))
    }

    /// The value of one channel at time t.
    fn value(&mut self, t: f64, kind: ViolationKind, leg: usize) -> Result<f64, PlanError> {
        let (_, c) = self.sample(t)?;
        Ok(c.leg_value(kind, leg))
    }
}

/// The monitored quantities. The singularity channel is the 1-norm condition number of T1
/// divided by 6, a lower bound of the 2-norm one, which is computed (by SVD) only when the
/// bound says the limit might be broken. The joint channels hold 1 - cos(deflection), which
/// orders like the angle and costs no trigonometry; [`joint_angle`] turns it back.
fn channels(robot: &Robot, kin: &Kinematics, s: &PlanSample, cond1: f64) -> Channels {
    let bound = cond1 / 6.0;
    let condition = if bound * 36.0 > robot.limits().max_condition {
        let n = kin.legs.map(|l| l.n);
        let gb = std::array::from_fn(|i| kin.legs[i].b.pos - kin.g.pos);
        singularity_from(robot, &n, &gb).t1_condition
    } else {
        bound
    };
    let rt = kin.platform.r.transpose();
    let legs = robot.legs();
    Channels {
        lambda: s.slider_position,
        speed: s.slider_velocity,
        accel: s.slider_acceleration,
        force: s.force,
        u: std::array::from_fn(|i| 1.0 - kin.legs[i].n.dot(&legs[i].home_dir)),
        s: std::array::from_fn(|i| 1.0 - (rt * kin.legs[i].n).dot(&legs[i].home_dir_platform)),
        condition,
    }
}

/// The deflection angle (rad) of a joint channel value 1 - cos(angle).
fn joint_angle(one_minus_cos: f64) -> f64 {
    (1.0 - one_minus_cos).clamp(-1.0, 1.0).acos()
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

/// Samples a trajectory and checks it. `window` restricts the samples and the checks to times
/// strictly inside (start, end): one piece without the instants it shares with its
/// neighbours (where the acceleration jumps from one piece's to the next's).
fn sample_and_check(
    robot: &Robot,
    trajectory: &Trajectory,
    opts: &PlanOptions,
    window: Option<(f64, f64)>,
) -> Result<(Vec<PlanSample>, CheckReport), PlanError> {
    let duration = trajectory.duration();
    let count = sample_count(duration, opts.sample_period);
    if count > opts.max_samples {
        return Err(PlanError::TooManySamples { samples: count, duration, limit: opts.max_samples });
    }
    let mut ev = Evaluator::new(robot, trajectory, opts);
    let mut samples = Vec::with_capacity(count);
    let mut channels = Vec::with_capacity(count);
    let (w0, w1) = window.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
    for t in sample_times(duration, opts.sample_period) {
        if window.is_some() && !(t > w0 + WINDOW_EDGE && t < w1 - WINDOW_EDGE) {
            continue;
        }
        let (s, c) = ev.sample(t)?;
        channels.push(c);
        samples.push(s);
    }
    let report = check(&mut ev, &samples, &channels, (w0 + WINDOW_EDGE, w1 - WINDOW_EDGE))?;
    Ok((samples, report))
}

/// Samples a trajectory at `opts.sample_period` and checks it, without any policy: what
/// [`plan`] does for one candidate timing.
pub fn sample_trajectory(
    robot: &Robot,
    trajectory: &Trajectory,
    opts: &PlanOptions,
) -> Result<(Vec<PlanSample>, CheckReport), PlanError> {
    sample_and_check(robot, trajectory, opts, None)
}

/// Trajectory-wide checks: first and worst violation per (kind, leg), refined between samples
/// around every sampled local peak at or above [`REFINE_FRACTION`] of its limit.
fn check(
    ev: &mut Evaluator<'_>,
    samples: &[PlanSample],
    ch: &[Channels],
    (w0, w1): (f64, f64),
) -> Result<CheckReport, PlanError> {
    let robot = ev.robot;
    let mut violations = Vec::new();
    let mut peak_slider_speed = [0.0_f64; LEGS];
    let mut peak_force = [0.0_f64; LEGS];
    let mut min_stroke_margin = [f64::INFINITY; LEGS];
    let mut max_condition = 0.0_f64;
    let mut series = vec![0.0; samples.len()];
    let mut loads = vec![0.0; samples.len()];
    let kinds = PER_LEG.iter().flat_map(|&k| (0..LEGS).map(move |l| (k, Some(l))));
    for (kind, leg) in kinds.chain(std::iter::once((ViolationKind::Singularity, None))) {
        let l = leg.unwrap_or(0);
        let norm = Norm::new(robot, kind, l);
        // The largest |value - offset| first (no division per sample): most channels stay far
        // from their limits and need nothing else.
        let mut max_dev = 0.0_f64;
        for (v, c) in series.iter_mut().zip(ch) {
            *v = c.leg_value(kind, l);
            max_dev = max_dev.max((*v - norm.offset).abs());
        }
        if max_dev / norm.scale < REFINE_FRACTION {
            // Nothing to refine and nothing broken (most channels): the statistics are plain
            // extrema of the samples, exactly what the loop below finds without refinement.
            let lim = robot.limits();
            match kind {
                ViolationKind::SliderSpeed => {
                    peak_slider_speed[l] = series.iter().fold(peak_slider_speed[l], |m, v| m.max(v.abs()))
                }
                ViolationKind::Force => {
                    peak_force[l] = series.iter().fold(peak_force[l], |m, v| m.max(v.abs()))
                }
                ViolationKind::Stroke => {
                    let top = robot.legs()[l].stroke - lim.stroke_margin;
                    min_stroke_margin[l] = series
                        .iter()
                        .fold(min_stroke_margin[l], |m, &v| m.min((v - lim.stroke_margin).min(top - v)));
                }
                ViolationKind::Singularity => {
                    max_condition = series.iter().fold(max_condition, |m, &v| m.max(v))
                }
                _ => {}
            }
            continue;
        }
        for (ld, v) in loads.iter_mut().zip(&series) {
            *ld = norm.load(*v);
        }
        let mut first = None;
        let (mut worst_t, mut worst_v, mut worst_load) = (0.0, 0.0, f64::NEG_INFINITY);
        for k in 0..series.len() {
            let ld = loads[k];
            if ld > 1.0 + LIMIT_TOLERANCE && first.is_none() {
                first = Some(samples[k].t);
            }
            let (mut t_best, mut v_best, mut ld_best) = (samples[k].t, series[k], ld);
            // A local maximum; on a plateau only its two ends count (each has a lower neighbour).
            let left = if k == 0 { f64::NEG_INFINITY } else { loads[k - 1] };
            let right = if k + 1 == series.len() { f64::NEG_INFINITY } else { loads[k + 1] };
            let is_peak = left <= ld && right <= ld && (left < ld || right < ld);
            if is_peak && ld >= REFINE_FRACTION && series.len() > 1 && kind != ViolationKind::Singularity {
                let a = samples[k.saturating_sub(1)].t.max(w0);
                let b = samples[(k + 1).min(series.len() - 1)].t.min(w1);
                let (t, v) = refine_peak(ev, kind, l, a, b)?;
                let (ld_r, _) = load(robot, kind, l, v);
                if ld_r > ld_best {
                    (t_best, v_best, ld_best) = (t, v, ld_r);
                }
                if ld_r > 1.0 + LIMIT_TOLERANCE && first.is_none_or(|f| t < f) {
                    first = Some(t);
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
                    let margin =
                        (v_best - lim.stroke_margin).min(robot.legs()[l].stroke - lim.stroke_margin - v_best);
                    min_stroke_margin[l] = min_stroke_margin[l].min(margin);
                }
                ViolationKind::Singularity => max_condition = max_condition.max(v_best),
                _ => {}
            }
        }
        if let Some(first_time) = first {
            let (_, limit) = load(robot, kind, l, worst_v);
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

/// Golden-section search for the largest load of one channel in [a, b].
fn refine_peak(
    ev: &mut Evaluator<'_>,
    kind: ViolationKind,
    leg: usize,
    a: f64,
    b: f64,
) -> Result<(f64, f64), PlanError> {
    let robot = ev.robot;
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (a, b);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let mut vc = ev.value(c, kind, leg)?;
    let mut vd = ev.value(d, kind, leg)?;
    for _ in 0..REFINE_STEPS {
        if load(robot, kind, leg, vc).0 >= load(robot, kind, leg, vd).0 {
            (b, d, vd) = (d, c, vc);
            c = b - g * (b - a);
            vc = ev.value(c, kind, leg)?;
        } else {
            (a, c, vc) = (c, d, vd);
            d = a + g * (b - a);
            vd = ev.value(d, kind, leg)?;
        }
    }
    Ok(if load(robot, kind, leg, vc).0 >= load(robot, kind, leg, vd).0 { (c, vc) } else { (d, vd) })
}

/// Whether a violation can be cured by stretching time.
fn time_fixable(kind: ViolationKind) -> bool {
    matches!(kind, ViolationKind::SliderSpeed | ViolationKind::SliderAcceleration | ViolationKind::Force)
}

/// Plans, samples and checks: with machine timing, refusing what time cannot fix; with
/// coordinate timing, applying the violation policy.
pub fn plan(robot: &Robot, input: &PathInput, opts: &PlanOptions) -> Result<Plan, PlanError> {
    if !(opts.sample_period.is_finite() && opts.sample_period > 0.0) {
        return Err(PlanError::InvalidOption {
            field: "sample_period",
            reason: format!("must be a finite number > 0 s, got {}", opts.sample_period),
        });
    }
    // An unreachable waypoint gets its own error rather than whatever the path meets first
    // on its way there (near the edge of the workspace, unbounded slider speeds).
    for (index, w) in input.waypoints.iter().enumerate() {
        if w.pose.iter().all(|x| x.is_finite()) {
            inverse_kinematics_position(robot, &w.pose)
                .map_err(|source| PlanError::UnreachableWaypoint { index, source })?;
        }
    }
    if opts.timing == TimingMode::Machine {
        return plan_machine(robot, input, opts);
    }
    let trajectory = plan_trajectory(robot, input, &[])?;
    let pieces = trajectory.piece_count();
    let (samples, checks) = sample_and_check(robot, &trajectory, opts, None)?;
    match opts.policy {
        ViolationPolicy::Report => Ok(Plan { trajectory, time_scale: vec![1.0; pieces], samples, checks }),
        ViolationPolicy::Reject if !checks.ok => Err(PlanError::Rejected { violations: checks.violations }),
        ViolationPolicy::Reject => Ok(Plan { trajectory, time_scale: vec![1.0; pieces], samples, checks }),
        ViolationPolicy::SlowDown => {
            if checks.ok {
                return Ok(Plan { trajectory, time_scale: vec![1.0; pieces], samples, checks });
            }
            slow_down(robot, opts, &trajectory, checks)
        }
    }
}

/// Machine timing: plan, sample, check; refuse what time cannot fix; stretch what still
/// breaks a limit (a rapid move's force, or a machine-timed piece whose rounds did not settle).
fn plan_machine(robot: &Robot, input: &PathInput, opts: &PlanOptions) -> Result<Plan, PlanError> {
    let model = MachineModel { link_model: opts.link_model, dynamics: opts.dynamics };
    let trajectory = plan_trajectory_machine(robot, input, &model)?;
    let pieces = trajectory.piece_count();
    let (samples, checks) = sample_and_check(robot, &trajectory, opts, None)?;
    if checks.ok {
        return Ok(Plan { trajectory, time_scale: vec![1.0; pieces], samples, checks });
    }
    slow_down(robot, opts, &trajectory, checks)
}

/// Stretches, piece by piece, every piece that breaks a speed, acceleration or force limit,
/// each by the smallest factor (within [`SLOW_DOWN_RESOLUTION`]) that makes it keep them; the
/// checks are repeated on the result until no piece breaks a limit (a check names only the
/// first and the worst instance of each limit, so a piece that breaks a limit no worse than
/// another one is found in a later round).
fn slow_down(
    robot: &Robot,
    opts: &PlanOptions,
    base: &Trajectory,
    checks: CheckReport,
) -> Result<Plan, PlanError> {
    if let Some(v) = checks.violations.iter().find(|v| !time_fixable(v.kind)) {
        return Err(PlanError::Unfixable {
            reason: format!(
                "a {} violation{} at t = {:.6} s (time does not change the path)",
                v.kind.as_str(),
                v.leg.map(|l| format!(" of leg {l}")).unwrap_or_default(),
                v.first_time
            ),
            violations: checks.violations,
        });
    }
    let n = base.piece_count();
    let mut scale = vec![1.0; n];
    let mut stretched = vec![false; n];
    let mut current = base.clone();
    let mut checks = checks;
    loop {
        // Pieces are separated by stops, so each piece's limits depend on its own stretch only.
        let mut bad: Vec<usize> = Vec::new();
        for v in &checks.violations {
            for t in [v.first_time, v.worst_time] {
                let p = current.piece_at(t);
                if !stretched[p] && !bad.contains(&p) {
                    bad.push(p);
                }
            }
        }
        if bad.is_empty() {
            return Err(PlanError::Unfixable {
                reason: "the limits after stretching every piece (the stretched plan still breaks them)"
                    .into(),
                violations: checks.violations,
            });
        }
        for piece in bad {
            let p = &base.pieces()[piece];
            if p.kind == PieceKind::Dwell {
                return Err(PlanError::Unfixable {
                    reason: format!(
                        "the limits during the dwell at waypoint {} (at rest: time does not change them)",
                        p.last_waypoint
                    ),
                    violations: checks.violations,
                });
            }
            scale[piece] = stretch_piece(robot, opts, base, &mut scale, piece)?;
            stretched[piece] = true;
        }
        current = base.with_time_scale(&scale)?;
        let (samples, c) = sample_and_check(robot, &current, opts, None)?;
        if c.ok {
            return Ok(Plan { trajectory: current, time_scale: scale, samples, checks: c });
        }
        checks = c;
    }
}

/// The smallest stretch of one piece (the others as in `scale`) that keeps its speed,
/// acceleration and force limits: bracketing by doubling, then bisection.
fn stretch_piece(
    robot: &Robot,
    opts: &PlanOptions,
    base: &Trajectory,
    scale: &mut [f64],
    piece: usize,
) -> Result<f64, PlanError> {
    let feasible = |k: f64, scale: &mut [f64]| -> Result<(bool, Vec<TrajectoryViolation>), PlanError> {
        scale[piece] = k;
        let tr = base.with_time_scale(scale)?;
        let p = &tr.pieces()[piece];
        let (_, rep) = sample_and_check(robot, &tr, opts, Some((p.t_start, p.t_end)))?;
        let mine: Vec<_> = rep.violations.into_iter().filter(|v| time_fixable(v.kind)).collect();
        Ok((mine.is_empty(), mine))
    };
    let (mut lo, mut hi) = (1.0, 1.0);
    let mut last = Vec::new();
    loop {
        let k = hi * 2.0;
        if k > MAX_STRETCH {
            return Err(PlanError::Unfixable {
                reason: format!(
                    "the limits of piece {piece} even when it is stretched {MAX_STRETCH}x in time (a force gravity alone exceeds?)"
                ),
                violations: last,
            });
        }
        let (ok, v) = feasible(k, scale)?;
        if ok {
            hi = k;
            break;
        }
        lo = k;
        hi = k;
        last = v;
    }
    while hi / lo > 1.0 + SLOW_DOWN_RESOLUTION {
        let mid = (lo * hi).sqrt();
        if feasible(mid, scale)?.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(hi)
}
