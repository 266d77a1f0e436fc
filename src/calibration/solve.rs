//! The weighted least-squares fit of the parameters to the measurements.
//!
//! Weights: each measurement's residuals have the covariance of [`super::residual::Block`]
//! (the instrument's noise plus the encoder noise propagated through the model), evaluated at
//! the nominal machine and held fixed during the fit; the residuals are whitened by the inverse
//! Cholesky factor of it, so the weighted residuals have unit variance.
//!
//! Identifiability: the whitened Jacobian is column-scaled to unit column norms (each
//! parameter in units of its own effect), and its SVD gives the numerical rank (singular
//! values above [`Options::rank_tolerance`] times the largest), the condition number of the
//! identifiable part, and the null space: the parameter combinations the data cannot
//! determine.
//!
//! Gauge: every step is the minimum-norm Gauss-Newton (Levenberg-Marquardt when damped) step
//! in the scaled parameters, and it also removes any null-space component of the change from
//! the nominal. The answer is therefore the fitting machine nearest to the nominal one in the
//! scaled parameters: unidentifiable combinations stay at their nominal values, never drift.
//!
//! Covariance: (J̃ᵀ J̃)⁺ restricted to the identifiable part (the whitened residuals have unit
//! variance, so the noise given scales it), mapped back to the parameters' units.

use nalgebra::{DMatrix, DVector};

use super::CalibrationError;
use super::params::{self, COUNT, Groups, Parameters};
use super::residual::{Block, Measurement, Noise, Observation, errors, linearize};
use crate::cancel::Cancel;
use crate::kinematics::{FkOptions, forward_kinematics, inverse_kinematics_position};
use crate::model::{LEGS, Pose, Robot, RobotSpec};

/// Default iteration budget of the fit.
pub const MAX_ITERATIONS: usize = 50;
/// Default convergence tolerance: the fit stops when a step changes no parameter by more than
/// this (m or rad).
pub const TOLERANCE: f64 = 1e-11;
/// Default relative singular value below which a direction counts as unidentifiable.
pub const RANK_TOLERANCE: f64 = 1e-6;
/// A measurement further than this (m, or m of slider position) from what the nominal machine
/// predicts is refused as implausible: calibration corrects tenths of a millimetre to
/// millimetres, not a wrong target, frame or unit.
pub const PLAUSIBLE_DEVIATION: f64 = 0.05;
/// A null-space vector's component below this (relative to its largest) is not listed.
const COMBINATION_CUTOFF: f64 = 1e-3;
/// A parameter whose scaled unit vector has a null-space component above this is reported
/// unidentifiable.
const IDENTIFIABLE_CUTOFF: f64 = 1e-3;

/// Options of [`calibrate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The noise, for the weights and the uncertainties.
    pub noise: Noise,
    /// The parameter groups to fit; the others stay nominal.
    pub groups: Groups,
    /// Iteration budget.
    pub max_iterations: usize,
    /// Convergence tolerance on the largest parameter change of a step (m or rad).
    pub tolerance: f64,
    /// Relative singular value below which a direction is unidentifiable.
    pub rank_tolerance: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            noise: Noise::default(),
            groups: Groups::default(),
            max_iterations: MAX_ITERATIONS,
            tolerance: TOLERANCE,
            rank_tolerance: RANK_TOLERANCE,
        }
    }
}

/// One parameter's result.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterReport {
    /// E.g. `legs[2].platform_joint[1]`.
    pub name: String,
    /// "m" or "rad".
    pub unit: &'static str,
    /// Nominal value.
    pub nominal: f64,
    /// Calibrated value.
    pub calibrated: f64,
    /// Standard deviation from the covariance; `None` when not identifiable or not fitted.
    pub std: Option<f64>,
    /// Whether the data determine it.
    pub identifiable: bool,
    /// Whether its group was fitted.
    pub fitted: bool,
}

/// RMS and largest value of an error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorStats {
    /// Root mean square.
    pub rms: f64,
    /// Largest.
    pub max: f64,
    /// How many values.
    pub count: usize,
}

impl ErrorStats {
    fn of(v: &[f64]) -> Option<Self> {
        if v.is_empty() {
            return None;
        }
        let rms = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        Some(Self { rms, max: v.iter().fold(0.0_f64, |m, x| m.max(*x)), count: v.len() })
    }
}

/// The errors of a set of measurements, per kind, as the instruments see them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct KindErrors {
    /// Poses: |C_FK - C_measured| (m).
    pub position: Option<ErrorStats>,
    /// Poses: angle of R_FK R_measuredᵀ (rad).
    pub orientation: Option<ErrorStats>,
    /// Target points: distance of each (m).
    pub point: Option<ErrorStats>,
    /// Ball bars: |length error| (m).
    pub ball_bar: Option<ErrorStats>,
    /// Per measurement, in order: the position error of a pose, the RMS point error of a set
    /// of points, the length error of a ball bar (m).
    pub per_measurement: Vec<f64>,
}

/// A parameter combination the data cannot determine: a step of `coefficient` (m or rad) in
/// every named parameter changes no residual to first order (the largest coefficient is 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Combination {
    /// (parameter name, coefficient), largest first.
    pub terms: Vec<(String, f64)>,
}

/// A calibration's answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The calibrated machine.
    pub spec: RobotSpec,
    /// All 54 parameters, in the order of [`params::name`].
    pub parameters: Vec<ParameterReport>,
    /// The fit set's errors with the nominal machine.
    pub fit_before: KindErrors,
    /// The fit set's errors with the calibrated machine.
    pub fit_after: KindErrors,
    /// The validation set's errors with the nominal machine (none without a validation set).
    pub validation_before: Option<KindErrors>,
    /// The validation set's errors with the calibrated machine.
    pub validation_after: Option<KindErrors>,
    /// Numerical rank of the scaled weighted Jacobian.
    pub rank: usize,
    /// Its condition number on the identifiable part.
    pub condition: f64,
    /// Accepted iterations.
    pub iterations: usize,
    /// Unidentifiable combinations (empty when every fitted parameter is determined).
    pub unidentifiable: Vec<Combination>,
    /// RMS of the weighted residuals before and after (1 is the noise level).
    pub weighted_rms: (f64, f64),
}

fn invalid(field: String, reason: impl Into<String>) -> CalibrationError {
    CalibrationError::Invalid { field, reason: reason.into() }
}

fn finite(field: impl FnOnce() -> String, v: f64) -> Result<(), CalibrationError> {
    if v.is_finite() { Ok(()) } else { Err(invalid(field(), format!("must be a finite number, got {v}"))) }
}

/// Checks every number of a measurement set and its plausibility against the nominal machine.
pub(crate) fn check_measurements(
    robot: &Robot,
    set: &str,
    ms: &[Measurement],
) -> Result<(), CalibrationError> {
    // The reach of the machine: no platform point lies further from C than this.
    let reach = robot.legs().iter().map(|l| l.platform_joint.norm() + l.link_length).fold(0.0_f64, f64::max)
        + robot.legs().iter().map(|l| l.stroke).fold(0.0_f64, f64::max);
    for (i, m) in ms.iter().enumerate() {
        let at = |what: &str| format!("{set}[{i}].{what}");
        for (k, v) in m.slider_position.iter().enumerate() {
            finite(|| at(&format!("slider_position[{k}]")), *v)?;
        }
        let vec3 = |what: String, v: &nalgebra::Vector3<f64>| -> Result<(), CalibrationError> {
            for k in 0..3 {
                finite(|| format!("{what}[{k}]"), v[k])?;
            }
            Ok(())
        };
        match &m.observation {
            Observation::Pose(p) => {
                for (k, v) in p.iter().enumerate() {
                    finite(|| at(&format!("pose[{k}]")), *v)?;
                }
                let (lambda, _) =
                    inverse_kinematics_position(robot, p).map_err(|e| CalibrationError::Unreachable {
                        field: at("pose"),
                        reason: format!("the nominal robot: {e}"),
                    })?;
                for (k, (read, want)) in m.slider_position.iter().zip(lambda).enumerate() {
                    let dev = (read - want).abs();
                    if dev > PLAUSIBLE_DEVIATION {
                        return Err(CalibrationError::Implausible {
                            field: at(&format!("slider_position[{k}]")),
                            reason: format!(
                                "is {dev:.4} m from the nominal robot's slider position for the measured pose (more than {PLAUSIBLE_DEVIATION} m: a wrong pose, frame, unit or leg order?)"
                            ),
                        });
                    }
                }
            }
            Observation::Points(points) => {
                if points.is_empty() {
                    return Err(invalid(at("points"), "must list at least one target point"));
                }
                for (k, p) in points.iter().enumerate() {
                    vec3(at(&format!("points[{k}].target")), &p.target)?;
                    vec3(at(&format!("points[{k}].position")), &p.position)?;
                    if p.target.norm() > reach {
                        return Err(CalibrationError::Implausible {
                            field: at(&format!("points[{k}].target")),
                            reason: format!(
                                "is {:.3} m from C, beyond the machine's reach of {reach:.3} m",
                                p.target.norm()
                            ),
                        });
                    }
                }
            }
            Observation::BallBar(b) => {
                vec3(at("ball_bar.base"), &b.base)?;
                vec3(at("ball_bar.platform"), &b.platform)?;
                finite(|| at("ball_bar.length"), b.length)?;
                if !(b.length > 0.0) {
                    return Err(invalid(at("ball_bar.length"), format!("must be > 0, got {}", b.length)));
                }
                if b.platform.norm() > reach {
                    return Err(CalibrationError::Implausible {
                        field: at("ball_bar.platform"),
                        reason: format!(
                            "is {:.3} m from C, beyond the machine's reach of {reach:.3} m",
                            b.platform.norm()
                        ),
                    });
                }
            }
        }
        if !matches!(m.observation, Observation::Pose(_)) {
            let (errs, _) = errors(robot, m, None)
                .map_err(|e| CalibrationError::Unreachable { field: at("slider_position"), reason: e })?;
            for (k, e) in errs.iter().enumerate() {
                if *e > PLAUSIBLE_DEVIATION {
                    let field = match &m.observation {
                        Observation::Points(_) => at(&format!("points[{k}].position")),
                        _ => at("ball_bar.length"),
                    };
                    return Err(CalibrationError::Implausible {
                        field,
                        reason: format!(
                            "is {e:.4} m from what the nominal robot predicts at these slider positions (more than {PLAUSIBLE_DEVIATION} m: a wrong target, frame or unit?)"
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

pub(crate) fn check_noise(n: &Noise) -> Result<(), CalibrationError> {
    for (name, v) in
        [("position", n.position), ("orientation", n.orientation), ("length", n.length), ("slider", n.slider)]
    {
        if !(v.is_finite() && v > 0.0) {
            return Err(invalid(
                format!("noise.{name}"),
                format!("a standard deviation must be finite and > 0, got {v}"),
            ));
        }
    }
    Ok(())
}

/// Every measurement linearised for `params` (built as `robot`); `guesses` carries the poses of
/// forward kinematics from one call to the next.
fn linearize_all(
    robot: &Robot,
    params: &Parameters,
    ms: &[Measurement],
    guesses: &mut [Option<Pose>],
    noise: &Noise,
) -> Result<Vec<Block>, CalibrationError> {
    ms.iter()
        .enumerate()
        .map(|(i, m)| {
            let b = linearize(robot, params, m, "measurements", i, guesses[i], noise)?;
            guesses[i] = Some(b.pose);
            Ok(b)
        })
        .collect()
}

/// The whitened residuals and Jacobian (selected columns).
fn whitened(blocks: &[Block], whiten: &[DMatrix<f64>], sel: &[usize]) -> (DVector<f64>, DMatrix<f64>) {
    let m: usize = blocks.iter().map(|b| b.residual.len()).sum();
    let mut r = DVector::zeros(m);
    let mut j = DMatrix::zeros(m, sel.len());
    let mut at = 0;
    for (b, w) in blocks.iter().zip(whiten) {
        let n = b.residual.len();
        r.rows_mut(at, n).copy_from(&(w * &b.residual));
        let wj = w * &b.jacobian;
        for (c, &s) in sel.iter().enumerate() {
            j.view_mut((at, c), (n, 1)).copy_from(&wj.column(s));
        }
        at += n;
    }
    (r, j)
}

fn weighted_cost(blocks: &[Block], whiten: &[DMatrix<f64>]) -> f64 {
    blocks.iter().zip(whiten).map(|(b, w)| (w * &b.residual).norm_squared()).sum()
}

/// SVD with singular values in decreasing order: (U, sigma, V) with V's columns the right
/// singular vectors.
fn sorted_svd(a: DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>, DMatrix<f64>) {
    let svd = a.svd(true, true);
    let (u, vt) = (svd.u.expect("u"), svd.v_t.expect("v_t"));
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let sigma = order.iter().map(|&k| svd.singular_values[k]).collect();
    let u = DMatrix::from_fn(u.nrows(), order.len(), |r, c| u[(r, order[c])]);
    let v = DMatrix::from_fn(vt.ncols(), order.len(), |r, c| vt[(order[c], r)]);
    (u, sigma, v)
}

/// The errors of a set for `robot`, per kind.
fn kind_errors(robot: &Robot, set: &str, ms: &[Measurement]) -> Result<KindErrors, CalibrationError> {
    let (mut pos, mut ori, mut pts, mut bars, mut per) = (vec![], vec![], vec![], vec![], vec![]);
    for (i, m) in ms.iter().enumerate() {
        let (e, o) = errors(robot, m, None).map_err(|reason| CalibrationError::Unreachable {
            field: format!("{set}[{i}].slider_position"),
            reason: format!("forward kinematics of the calibrated robot: {reason}"),
        })?;
        match m.observation {
            Observation::Pose(_) => {
                pos.push(e[0]);
                ori.push(o[0]);
                per.push(e[0]);
            }
            Observation::Points(_) => {
                per.push((e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt());
                pts.extend(e);
            }
            Observation::BallBar(_) => {
                bars.push(e[0]);
                per.push(e[0]);
            }
        }
    }
    Ok(KindErrors {
        position: ErrorStats::of(&pos),
        orientation: ErrorStats::of(&ori),
        point: ErrorStats::of(&pts),
        ball_bar: ErrorStats::of(&bars),
        per_measurement: per,
    })
}

/// Fits the geometry of `nominal` to `fit` (see the module documentation), and reports the
/// errors of `validation` (never used in the fit) before and after. `cancel` is checked every
/// iteration.
pub fn calibrate(
    nominal: &RobotSpec,
    fit: &[Measurement],
    validation: &[Measurement],
    opts: &Options,
    cancel: &Cancel,
) -> Result<Calibration, CalibrationError> {
    check_noise(&opts.noise)?;
    let robot0 = Robot::new(nominal.clone()).map_err(CalibrationError::Robot)?;
    if fit.is_empty() {
        return Err(invalid("measurements".into(), "must list at least one measurement"));
    }
    check_measurements(&robot0, "measurements", fit)?;
    check_measurements(&robot0, "validation", validation)?;
    let sel = opts.groups.indices();
    if sel.is_empty() {
        return Err(invalid("parameters".into(), "must name at least one parameter group"));
    }
    let equations: usize = fit.iter().map(|m| m.observation.rows()).sum();
    if equations < sel.len() {
        return Err(CalibrationError::TooFewEquations { equations, parameters: sel.len() });
    }

    let start = Parameters::nominal(nominal);
    let mut params = start.clone();
    let mut guesses = vec![None; fit.len()];
    let mut blocks = linearize_all(&robot0, &params, fit, &mut guesses, &opts.noise)?;
    // The whitening matrices L⁻¹ (Σ = L Lᵀ), fixed at the nominal machine.
    let whiten: Vec<DMatrix<f64>> = blocks
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let l = b.covariance.clone().cholesky().ok_or_else(|| {
                invalid(format!("measurements[{i}]"), "the residual covariance is not positive definite")
            })?;
            let n = b.residual.len();
            Ok(l.l().solve_lower_triangular(&DMatrix::identity(n, n)).expect("non-singular Cholesky factor"))
        })
        .collect::<Result<_, CalibrationError>>()?;
    let (_, j0) = whitened(&blocks, &whiten, &sel);
    // Column scaling: each parameter in units of its own effect on the weighted residuals.
    let scale: Vec<f64> = (0..sel.len())
        .map(|c| {
            let n = j0.column(c).norm();
            if n > 0.0 { 1.0 / n } else { 1.0 }
        })
        .collect();
    let mut cost = weighted_cost(&blocks, &whiten);
    let cost0 = cost;
    let mut mu = 0.0;
    let mut iterations = 0;
    let mut last_step = f64::INFINITY;
    let mut converged = false;
    'outer: for _ in 0..opts.max_iterations {
        cancel.check()?;
        let (r, j) = whitened(&blocks, &whiten, &sel);
        let js = DMatrix::from_fn(j.nrows(), j.ncols(), |a, b| j[(a, b)] * scale[b]);
        let (u, sigma, v) = sorted_svd(js);
        let rank = sigma.iter().filter(|s| **s > opts.rank_tolerance * sigma[0]).count();
        let delta: DVector<f64> = DVector::from_iterator(
            sel.len(),
            sel.iter().enumerate().map(|(c, &p)| (params.get(p) - start.get(p)) / scale[c]),
        );
        let vn = v.columns(rank, sigma.len() - rank);
        let gauge = vn * (vn.transpose() * &delta);
        let coef: Vec<f64> = (0..rank).map(|k| u.column(k).dot(&r)).collect();
        for _ in 0..40 {
            let mut step = -gauge.clone();
            for k in 0..rank {
                step -= v.column(k) * (sigma[k] / (sigma[k] * sigma[k] + mu) * coef[k]);
            }
            let phys: Vec<f64> = (0..sel.len()).map(|c| step[c] * scale[c]).collect();
            let max_step = phys.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            if max_step <= opts.tolerance {
                converged = true;
                break 'outer;
            }
            let mut trial = params.clone();
            trial.add(&sel, &phys);
            let accepted = Robot::new(trial.spec()).ok().and_then(|robot| {
                let mut g = guesses.clone();
                let b = linearize_all(&robot, &trial, fit, &mut g, &opts.noise).ok()?;
                let c = weighted_cost(&b, &whiten);
                (c <= cost).then_some((b, g, c))
            });
            match accepted {
                Some((b, g, c)) => {
                    params = trial;
                    blocks = b;
                    guesses = g;
                    cost = c;
                    mu *= 0.1;
                    iterations += 1;
                    last_step = max_step;
                    continue 'outer;
                }
                None => mu = if mu == 0.0 { 1e-6 * sigma[0] * sigma[0] } else { mu * 10.0 },
            }
        }
        // No step reduces the cost: a minimum to rounding.
        converged = true;
        break;
    }
    let m_rows = equations as f64;
    if !converged {
        return Err(CalibrationError::NotConverged {
            iterations,
            rms: (cost / m_rows).sqrt(),
            step: last_step,
        });
    }

    // The answer's identification: at the calibrated machine.
    let (_, j) = whitened(&blocks, &whiten, &sel);
    let js = DMatrix::from_fn(j.nrows(), j.ncols(), |a, b| j[(a, b)] * scale[b]);
    let (_, sigma, v) = sorted_svd(js);
    let rank = sigma.iter().filter(|s| **s > opts.rank_tolerance * sigma[0]).count();
    let condition = if rank > 0 { sigma[0] / sigma[rank - 1] } else { f64::INFINITY };
    let vn = v.columns(rank, sigma.len() - rank);
    let mut reports: Vec<ParameterReport> = (0..COUNT)
        .map(|p| ParameterReport {
            name: params::name(p),
            unit: params::unit(p),
            nominal: start.get(p),
            calibrated: params.get(p),
            std: None,
            identifiable: false,
            fitted: false,
        })
        .collect();
    for (c, &p) in sel.iter().enumerate() {
        let null_part = vn.row(c).norm();
        let var: f64 = (0..rank).map(|k| (v[(c, k)] / sigma[k]).powi(2)).sum();
        let rep = &mut reports[p];
        rep.fitted = true;
        rep.identifiable = null_part < IDENTIFIABLE_CUTOFF;
        rep.std = rep.identifiable.then(|| var.sqrt() * scale[c]);
    }
    let unidentifiable = (0..vn.ncols())
        .map(|k| {
            let w: Vec<f64> = (0..sel.len()).map(|c| vn[(c, k)] * scale[c]).collect();
            let big = w.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            let mut terms: Vec<(String, f64)> = sel
                .iter()
                .zip(&w)
                .filter(|(_, x)| x.abs() >= COMBINATION_CUTOFF * big)
                .map(|(&p, x)| (params::name(p), x / big))
                .collect();
            terms.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            Combination { terms }
        })
        .collect();
    let spec = params.spec();
    let robot = Robot::new(spec.clone()).map_err(CalibrationError::Robot)?;
    let fit_before = kind_errors(&robot0, "measurements", fit)?;
    let fit_after = kind_errors(&robot, "measurements", fit)?;
    let (validation_before, validation_after) = if validation.is_empty() {
        (None, None)
    } else {
        (
            Some(kind_errors(&robot0, "validation", validation)?),
            Some(kind_errors(&robot, "validation", validation)?),
        )
    };
    Ok(Calibration {
        spec,
        parameters: reports,
        fit_before,
        fit_after,
        validation_before,
        validation_after,
        rank,
        condition,
        iterations,
        unidentifiable,
        weighted_rms: ((cost0 / m_rows).sqrt(), (cost / m_rows).sqrt()),
    })
}

/// Forward kinematics of encoder readings with a calibrated (or any) machine: the pose a
/// measurement's slider positions put the platform in.
pub fn pose_of(robot: &Robot, slider_position: &[f64; LEGS]) -> Option<Pose> {
    forward_kinematics(robot, slider_position, &FkOptions::default()).ok().map(|s| s.pose)
}
