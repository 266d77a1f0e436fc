//! The planning pipeline: time-parametrised trajectory -> limit checks on the analytic
//! trajectory (its knots and a grid of its own, refined: [`super::check`]) -> the violation
//! policy (report, reject, slow down) -> samples at the requested period with inverse
//! kinematics and dynamics at every one.

use crate::checks::ViolationKind;
use crate::kinematics::inverse_kinematics_position;
use crate::model::Robot;

pub use super::check::{
    CHECK_MIN_INTERVALS, CHECK_STEP, CheckLimits, CheckReport, CheckedLimit, LIMIT_TOLERANCE, LimitSource,
    PEAK_BAND, REFINE_FRACTION, REFINE_STEPS, TrajectoryViolation,
};
use super::check::{Evaluator, check, stretched_bindings};
pub use super::sampling::{
    DEFAULT_MAX_SAMPLES, DEFAULT_SAMPLE_PERIOD, PlanError, PlanOptions, PlanSample, ViolationPolicy,
    sample_count, sample_times, samples_over,
};
use super::timing::machine::MachineModel;
use super::trajectory::{PathInput, Trajectory, plan_trajectory, plan_trajectory_machine};
use super::types::{Piece, PieceKind, TimingMode};

/// slow_down stops stretching a piece when the feasible and infeasible factors are this close
/// (relative): the result is at most 0.2% slower than needed.
pub const SLOW_DOWN_RESOLUTION: f64 = 2e-3;
/// Largest time stretch slow_down tries before declaring a limit unfixable by time.
pub const MAX_STRETCH: f64 = 1e3;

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

/// The output samples of a trajectory at `opts.sample_period` (IK and dynamics at each; no
/// checks: those are made on the trajectory, [`check_trajectory`]).
pub fn sample(
    robot: &Robot,
    trajectory: &Trajectory,
    opts: &PlanOptions,
) -> Result<Vec<PlanSample>, PlanError> {
    let duration = trajectory.duration();
    let count = sample_count(duration, opts.sample_period);
    if count > opts.max_samples {
        return Err(PlanError::TooManySamples { samples: count, duration, limit: opts.max_samples });
    }
    let mut ev = Evaluator::new(robot, trajectory, opts);
    let mut samples = Vec::with_capacity(count);
    for t in sample_times(duration, opts.sample_period) {
        samples.push(ev.sample(t)?);
    }
    Ok(samples)
}

/// Checks a trajectory against `limits` (within `window`, the whole trajectory when `None`) on
/// its knots and its own grid, refined ([`super::check`]): the answer does not depend on
/// `opts.sample_period`.
pub fn check_trajectory(
    robot: &Robot,
    trajectory: &Trajectory,
    opts: &PlanOptions,
    limits: &CheckLimits,
    window: Option<(f64, f64)>,
) -> Result<CheckReport, PlanError> {
    check(&mut Evaluator::new(robot, trajectory, opts), limits, window)
}

/// Samples a trajectory at `opts.sample_period` and checks it against the robot's limits,
/// without any policy.
pub fn sample_trajectory(
    robot: &Robot,
    trajectory: &Trajectory,
    opts: &PlanOptions,
) -> Result<(Vec<PlanSample>, CheckReport), PlanError> {
    let report = check_trajectory(robot, trajectory, opts, &CheckLimits::robot(robot), None)?;
    Ok((sample(robot, trajectory, opts)?, report))
}
/// The end waypoint of the piece that holds time `t`.
fn waypoint_at(trajectory: &Trajectory, t: f64) -> usize {
    trajectory.pieces()[trajectory.piece_at(t)].last_waypoint
}

/// Whether a violation can be cured by stretching time.
fn time_fixable(kind: ViolationKind) -> bool {
    matches!(
        kind,
        ViolationKind::SliderSpeed
            | ViolationKind::SliderAcceleration
            | ViolationKind::SliderJerk
            | ViolationKind::Force
    )
}

/// Plans, checks and samples: with machine timing, refusing what time cannot fix; with
/// coordinate timing, applying the violation policy. Either way the checks judge the tighter of
/// the robot's and the request's slider limits, and rapid moves (timed on the sliders) are
/// stretched until they keep them.
pub fn plan(robot: &Robot, input: &PathInput, opts: &PlanOptions) -> Result<Plan, PlanError> {
    // A cancelled plan fails wherever it was (machine timing says so in its own error): the
    // token is the truth.
    plan_uncancelled(robot, input, opts).map_err(|e| match opts.cancel.check() {
        Err(c) => PlanError::Cancelled(c),
        Ok(()) => e,
    })
}

fn plan_uncancelled(robot: &Robot, input: &PathInput, opts: &PlanOptions) -> Result<Plan, PlanError> {
    opts.cancel.check()?;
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
    let limits = CheckLimits::new(robot, &input.limits);
    if opts.timing == TimingMode::Machine {
        // What no timing changes is refused first, with its reason, before any force verdict
        // of the timing (a pose beyond the stroke may also need an absurd force to hold).
        for (index, w) in input.waypoints.iter().enumerate() {
            if let Some(reason) = super::check::pose_beyond_limits(robot, &w.pose, opts.link_model) {
                return Err(PlanError::WaypointBeyondLimits { index, reason });
            }
        }
    }
    let trajectory = if opts.timing == TimingMode::Machine {
        let model = MachineModel {
            link_model: opts.link_model,
            dynamics: opts.dynamics,
            cancel: opts.cancel.clone(),
        };
        plan_trajectory_machine(robot, input, &model)?
    } else {
        plan_trajectory(robot, input, &[])?
    };
    // No sample cap here: a slow-down may stretch the trajectory, and the refusal counts the
    // samples of the plan as answered ([`sample`] refuses them, after the stretches).
    let checks = check_trajectory(robot, &trajectory, opts, &limits, None)?;
    let done =
        |trajectory: Trajectory, time_scale: Vec<f64>, checks: CheckReport| -> Result<Plan, PlanError> {
            let samples = sample(robot, &trajectory, opts)?;
            Ok(Plan { trajectory, time_scale, samples, checks })
        };
    let scale = vec![1.0; trajectory.piece_count()];
    if checks.ok {
        return done(trajectory, scale, checks);
    }
    if opts.timing == TimingMode::Machine {
        let (t, scale, checks) = slow_down(robot, opts, &limits, &trajectory, scale, checks)?;
        return done(t, scale, checks);
    }
    // Coordinate timing: rapid moves are timed on the sliders, so they keep the slider limits
    // whatever the policy; the policy judges the rest.
    let is_rapid = |p: &Piece| p.kind == PieceKind::Rapid;
    let (current, scale, checks) = stretch(robot, opts, &limits, &trajectory, scale, checks, &is_rapid)?;
    match opts.policy {
        ViolationPolicy::Report => done(current, scale, checks),
        ViolationPolicy::Reject if !checks.ok => Err(PlanError::Rejected { violations: checks.violations }),
        ViolationPolicy::Reject => done(current, scale, checks),
        ViolationPolicy::SlowDown if checks.ok => done(current, scale, checks),
        ViolationPolicy::SlowDown => {
            let (t, scale, checks) = slow_down(robot, opts, &limits, &trajectory, scale, checks)?;
            done(t, scale, checks)
        }
    }
}

/// Stretches, piece by piece, every piece that breaks a speed, acceleration or force limit,
/// each by the smallest factor (within [`SLOW_DOWN_RESOLUTION`]) that makes it keep them, and
/// refuses what time cannot fix.
fn slow_down(
    robot: &Robot,
    opts: &PlanOptions,
    limits: &CheckLimits,
    base: &Trajectory,
    scale: Vec<f64>,
    checks: CheckReport,
) -> Result<(Trajectory, Vec<f64>, CheckReport), PlanError> {
    if let Some(v) = checks.violations.iter().find(|v| !time_fixable(v.kind)) {
        return Err(PlanError::Unfixable {
            waypoint: waypoint_at(base, v.first_time),
            reason: format!(
                "a {} violation{} at t = {:.6} s (time does not change the path)",
                v.kind.as_str(),
                v.leg.map(|l| format!(" of leg {}", l + 1)).unwrap_or_default(),
                v.first_time
            ),
            violations: checks.violations,
        });
    }
    let (current, scale, checks) = stretch(robot, opts, limits, base, scale, checks, &|_: &Piece| true)?;
    if !checks.ok {
        return Err(PlanError::Unfixable {
            waypoint: waypoint_at(&current, checks.violations[0].first_time),
            reason: "the limits after stretching every piece (the stretched plan still breaks them)".into(),
            violations: checks.violations,
        });
    }
    Ok((current, scale, checks))
}

/// Stretches each piece `select` accepts that breaks a speed, acceleration or force limit on its
/// own window (pieces are separated by stops, so each piece's limits depend on its own stretch
/// only) by the smallest factor that makes it keep them, then checks the result. Returns the
/// trajectory, its scale and its checks, which may still hold violations of other pieces (or,
/// if the stretched pieces still break a limit, theirs).
fn stretch(
    robot: &Robot,
    opts: &PlanOptions,
    limits: &CheckLimits,
    base: &Trajectory,
    mut scale: Vec<f64>,
    checks: CheckReport,
    select: &dyn Fn(&Piece) -> bool,
) -> Result<(Trajectory, Vec<f64>, CheckReport), PlanError> {
    let current = base.with_time_scale(&scale)?;
    let mut changed = false;
    for piece in 0..base.piece_count() {
        let p = &current.pieces()[piece];
        if !select(p) {
            continue;
        }
        let rep = check_trajectory(robot, &current, opts, limits, Some((p.t_start, p.t_end)))?;
        if !rep.violations.iter().any(|v| time_fixable(v.kind)) {
            continue;
        }
        if p.kind == PieceKind::Dwell {
            return Err(PlanError::Unfixable {
                waypoint: p.last_waypoint,
                reason: format!(
                    "the limits during the dwell at waypoints[{}] (at rest: time does not change them)",
                    p.last_waypoint
                ),
                violations: rep.violations,
            });
        }
        scale[piece] = stretch_piece(robot, opts, limits, base, &mut scale, piece)?;
        changed = true;
    }
    let (mut current, checks) = if changed {
        let current = base.with_time_scale(&scale)?;
        let checks = check_trajectory(robot, &current, opts, limits, None)?;
        (current, checks)
    } else {
        (current, checks)
    };
    // A stretched piece runs at the limit that set its stretch, not at the ones of its timing.
    for piece in 0..current.piece_count() {
        let p = &current.pieces()[piece];
        if p.time_scale > 1.0 && p.kind != PieceKind::Dwell {
            let bindings = stretched_bindings(&mut Evaluator::new(robot, &current, opts), limits, piece)?;
            for (phase, b) in bindings.into_iter().enumerate() {
                current.set_binding(piece, phase, b);
            }
        }
    }
    Ok((current, scale, checks))
}

/// The smallest stretch of one piece (the others as in `scale`) that keeps its speed,
/// acceleration and force limits: bracketing by doubling, then bisection.
fn stretch_piece(
    robot: &Robot,
    opts: &PlanOptions,
    limits: &CheckLimits,
    base: &Trajectory,
    scale: &mut [f64],
    piece: usize,
) -> Result<f64, PlanError> {
    let feasible = |k: f64, scale: &mut [f64]| -> Result<(bool, Vec<TrajectoryViolation>), PlanError> {
        scale[piece] = k;
        let tr = base.with_time_scale(scale)?;
        let p = &tr.pieces()[piece];
        let rep = check_trajectory(robot, &tr, opts, limits, Some((p.t_start, p.t_end)))?;
        let mine: Vec<_> = rep.violations.into_iter().filter(|v| time_fixable(v.kind)).collect();
        Ok((mine.is_empty(), mine))
    };
    let start = scale[piece];
    let (mut lo, mut hi) = (start, start);
    let mut last = Vec::new();
    loop {
        let k = hi * 2.0;
        if k > MAX_STRETCH {
            return Err(PlanError::Unfixable {
                waypoint: base.pieces()[piece].last_waypoint,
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
