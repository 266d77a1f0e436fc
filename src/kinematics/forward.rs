//! Forward kinematics (slider positions -> pose) by Newton-Raphson on the analytic Jacobian,
//! the Jacobian itself, and the singularity measures.

use nalgebra::{Matrix6, Vector3};

use super::inverse::{IkError, inverse_kinematics_position};
use super::platform::{euler_rate_matrix, rotation};
use crate::linalg::Lu6;
use crate::model::{LEGS, Pose, Robot};

/// Default convergence tolerance on the slider residual max_i |lambda_i(X) - lambda_i| (m).
pub const FK_TOLERANCE: f64 = 1e-12;
/// Default iteration budget.
pub const FK_MAX_ITERATIONS: usize = 50;

/// Options of [`forward_kinematics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkOptions {
    /// Starting guess (the robot's home pose if `None`).
    pub initial: Option<Pose>,
    /// Stop when max_i |residual_i| <= tolerance (m).
    pub tolerance: f64,
    /// Give up after this many Newton steps.
    pub max_iterations: usize,
}

impl Default for FkOptions {
    fn default() -> Self {
        Self { initial: None, tolerance: FK_TOLERANCE, max_iterations: FK_MAX_ITERATIONS }
    }
}

/// A converged forward-kinematics solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkSolution {
    /// The pose.
    pub pose: Pose,
    /// Newton steps taken.
    pub iterations: usize,
    /// Final max |lambda_i(pose) - lambda_i| (m).
    pub residual: f64,
}

/// Why forward kinematics found no pose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ForwardKinematicsError {
    /// A slider position is NaN or infinite.
    #[error("slider_position[{index}] must be a finite number, got {value}")]
    NotFinite {
        /// Leg index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The starting guess cannot be evaluated.
    #[error("initial pose: {0}")]
    BadInitial(IkError),
    /// The Jacobian became singular along the way.
    #[error("the Jacobian is singular at iteration {iteration} (near a singular pose)")]
    Singular {
        /// Iteration at which it happened.
        iteration: usize,
    },
    /// No convergence within the budget.
    #[error(
        "did not converge in {iterations} iterations (residual {residual:.3e} m > tolerance {tolerance:.1e} m)"
    )]
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// Last residual (m).
        residual: f64,
        /// Requested tolerance (m).
        tolerance: f64,
    },
}

/// The analytic Jacobian J = d lambda / d X (6x6, rows = legs, columns = pose coordinates),
/// so that lambdadot = J Xdot. From |B - A|² = l²: lambdadot_i = n_i·Bdot_i / (n_i·a_i) with
/// Bdot_i = Cdot + omega x (R CB'_i) and omega = E(psi, theta) [psidot, thetadot, phidot].
pub fn jacobian(robot: &Robot, pose: &Pose) -> Result<Matrix6<f64>, IkError> {
    let (_, n) = inverse_kinematics_position(robot, pose)?;
    let r = rotation(pose[3], pose[4], pose[5]);
    let e = euler_rate_matrix(pose[3], pose[4]);
    let mut j = Matrix6::zeros();
    for (i, leg) in robot.legs().iter().enumerate() {
        let inv = 1.0 / n[i].dot(&leg.rail_axis);
        let rb = r * leg.platform_joint;
        let ang = e.transpose() * rb.cross(&n[i]);
        for c in 0..3 {
            j[(i, c)] = n[i][c] * inv;
            j[(i, 3 + c)] = ang[c] * inv;
        }
    }
    Ok(j)
}

/// Slider positions -> pose, by Newton-Raphson on [`jacobian`].
pub fn forward_kinematics(
    robot: &Robot,
    lambda: &[f64; LEGS],
    opts: &FkOptions,
) -> Result<FkSolution, ForwardKinematicsError> {
    for (index, &value) in lambda.iter().enumerate() {
        if !value.is_finite() {
            return Err(ForwardKinematicsError::NotFinite { index, value });
        }
    }
    let mut x = opts.initial.unwrap_or(robot.home());
    let residual_at = |x: &Pose| -> Result<([f64; LEGS], f64), IkError> {
        let (l, _) = inverse_kinematics_position(robot, x)?;
        let r: [f64; LEGS] = std::array::from_fn(|i| l[i] - lambda[i]);
        Ok((r, r.iter().fold(0.0_f64, |m, v| m.max(v.abs()))))
    };
    let (mut res, mut norm) = residual_at(&x).map_err(ForwardKinematicsError::BadInitial)?;
    for iteration in 0..opts.max_iterations {
        if norm <= opts.tolerance {
            return Ok(FkSolution { pose: x, iterations: iteration, residual: norm });
        }
        let j = jacobian(robot, &x).map_err(ForwardKinematicsError::BadInitial)?;
        let rows: [[f64; 6]; 6] = std::array::from_fn(|r| std::array::from_fn(|c| j[(r, c)]));
        let lu = Lu6::factor(rows).map_err(|_| ForwardKinematicsError::Singular { iteration })?;
        let step = lu.solve(&res);
        // Damped step: halve until the residual decreases and the pose stays reachable.
        let mut t = 1.0;
        loop {
            let trial: Pose = std::array::from_fn(|k| x[k] - t * step[k]);
            match residual_at(&trial) {
                Ok((r, nrm)) if nrm < norm || t < 1e-3 => {
                    x = trial;
                    res = r;
                    norm = nrm;
                    break;
                }
                _ if t < 1e-3 => {
                    return Err(ForwardKinematicsError::NotConverged {
                        iterations: iteration + 1,
                        residual: norm,
                        tolerance: opts.tolerance,
                    });
                }
                _ => t *= 0.5,
            }
        }
    }
    if norm <= opts.tolerance {
        return Ok(FkSolution { pose: x, iterations: opts.max_iterations, residual: norm });
    }
    Err(ForwardKinematicsError::NotConverged {
        iterations: opts.max_iterations,
        residual: norm,
        tolerance: opts.tolerance,
    })
}

/// Singularity measures at a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Singularity {
    /// 2-norm condition number of T1 = [n_i ; GB_i x n_i] (Eq. 26): large near a parallel
    /// (platform) singularity, infinite at one.
    pub t1_condition: f64,
    /// Smallest leg transmission |n_i·a_i| = sqrt(k_i)/l: zero at a serial singularity, where a
    /// link is perpendicular to its rail.
    pub min_transmission: f64,
    /// The leg with the smallest transmission.
    pub min_transmission_leg: usize,
}

/// Condition number of T1 and the leg transmissions, for a pose whose link directions `n` and
/// joint vectors `gb` (B_i - G) are known.
pub fn singularity_from(robot: &Robot, n: &[Vector3<f64>; LEGS], gb: &[Vector3<f64>; LEGS]) -> Singularity {
    let rows = t1_matrix(n, gb);
    let sv = Matrix6::from_fn(|r, c| rows[r][c]).singular_values();
    let (max, min) = (sv.max(), sv.min());
    let t1_condition = if min > 0.0 { max / min } else { f64::INFINITY };
    let (mut min_transmission, mut min_transmission_leg) = (f64::INFINITY, 0);
    for (i, leg) in robot.legs().iter().enumerate() {
        let t = n[i].dot(&leg.rail_axis).abs();
        if t < min_transmission {
            min_transmission = t;
            min_transmission_leg = i;
        }
    }
    Singularity { t1_condition, min_transmission, min_transmission_leg }
}

/// T1 of Eq. 26, row-major: column i is [n_i ; GB_i x n_i].
pub fn t1_matrix(n: &[Vector3<f64>; LEGS], gb: &[Vector3<f64>; LEGS]) -> [[f64; 6]; 6] {
    let mut t1 = [[0.0; 6]; 6];
    for i in 0..LEGS {
        let m = gb[i].cross(&n[i]);
        for c in 0..3 {
            t1[c][i] = n[i][c];
            t1[3 + c][i] = m[c];
        }
    }
    t1
}

/// Singularity measures at `pose`.
pub fn singularity(robot: &Robot, pose: &Pose) -> Result<Singularity, IkError> {
    let (_, n) = inverse_kinematics_position(robot, pose)?;
    let r = rotation(pose[3], pose[4], pose[5]);
    let c = Vector3::new(pose[0], pose[1], pose[2]);
    let g = c + r * robot.platform().cg;
    let gb = std::array::from_fn(|i| c + r * robot.legs()[i].platform_joint - g);
    Ok(singularity_from(robot, &n, &gb))
}
