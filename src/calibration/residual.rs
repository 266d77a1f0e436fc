//! Measurement residuals and their analytic Jacobian in the 54 parameters.
//!
//! The IK is closed form (Eq. 8, minus root): with O = A0 + zero a, d = B - O,
//! k = (a·d)² - d·d + l² and s = sqrt(k) = l (n·a),
//!
//! lambda = a·d - s.
//!
//! Differentiating (g = n / (n·a), the leg's row of the pose Jacobian):
//! - d lambda / d B = g, so d lambda / d CB' = Rᵀ g and d lambda / d A0 = -g;
//! - d lambda / d a = -lambda d / s - zero g (d fixed, then d's own dependence on a through O);
//! - d lambda / d zero = -g·a = -1;
//! - d lambda / d l = -l / s.
//!
//! Full poses (a tracker with a 6-DOF probe) use inverse calibration: the residual is
//! lambda_measured - lambda_IK(pose), no forward kinematics. Target points and ball bars leave
//! the pose unknown: it comes from forward kinematics of the encoder readings with the current
//! parameters, and its derivative in the parameters from the implicit function theorem on
//! lambda(xi, theta) = lambda_measured: A dxi + J_theta dtheta = 0, with xi = (dC, dphi) a small
//! translation and rotation vector of the platform (base frame) and A the 6x6 matrix of rows
//! [g_iᵀ, ((R CB'_i) x g_i)ᵀ].

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Rotation3, Vector3};

use super::CalibrationError;
use super::params::{
    COUNT, LINK_LENGTH, PER_LEG, PLATFORM_JOINT, Parameters, RAIL_DIRECTION, RAIL_POINT, ZERO,
};
use crate::frames::rotation;
use crate::kinematics::{FkOptions, forward_kinematics, inverse_kinematics_position};
use crate::model::{LEGS, Pose, Robot};

/// Convergence tolerance of the forward kinematics inside calibration (m of slider residual):
/// tighter than the default so that finite differences of the residuals stay clean.
const FK_TOLERANCE: f64 = 1e-13;

/// A reflector on the platform seen by a tracker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointObservation {
    /// The target in the platform frame (m, from C).
    pub target: Vector3<f64>,
    /// Where it was measured, base frame (m).
    pub position: Vector3<f64>,
}

/// A telescopic ball bar between a base point and a platform point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallBar {
    /// The base-side ball, base frame (m).
    pub base: Vector3<f64>,
    /// The platform-side ball, platform frame (m, from C).
    pub platform: Vector3<f64>,
    /// The measured distance between the two ball centres (m).
    pub length: f64,
}

/// What was measured besides the encoders.
#[derive(Debug, Clone, PartialEq)]
pub enum Observation {
    /// The pose of C, `[x, y, z, psi, theta, phi]`.
    Pose(Pose),
    /// Target points on the platform.
    Points(Vec<PointObservation>),
    /// A ball-bar length.
    BallBar(BallBar),
}

impl Observation {
    /// "pose", "points" or "ball_bar".
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Pose(_) => "pose",
            Self::Points(_) => "points",
            Self::BallBar(_) => "ball_bar",
        }
    }

    /// Residual rows this observation contributes: 6 (slider space), 3 per point, or 1.
    pub fn rows(&self) -> usize {
        match self {
            Self::Pose(_) => LEGS,
            Self::Points(p) => 3 * p.len(),
            Self::BallBar(_) => 1,
        }
    }
}

/// One measurement: the six encoder readings and what the external instrument saw.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// The six slider positions read by the encoders (m).
    pub slider_position: [f64; LEGS],
    /// The instrument's reading.
    pub observation: Observation,
}

/// Standard deviations of the measurement noise; they weight the fit and scale the reported
/// uncertainties.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// Tracker position noise, per base axis (m): poses and points.
    pub position: f64,
    /// Tracker orientation noise: a small rotation about each base axis (rad).
    pub orientation: f64,
    /// Ball-bar length noise (m).
    pub length: f64,
    /// Encoder noise, per slider (m).
    pub slider: f64,
}

impl Default for Noise {
    /// 10 µm and 20 µrad on the tracker, 1 µm on the ball bar and on the encoders.
    fn default() -> Self {
        Self { position: 1e-5, orientation: 2e-5, length: 1e-6, slider: 1e-6 }
    }
}

/// One leg linearised at a pose.
#[derive(Debug, Clone, Copy)]
struct LegRow {
    lambda: f64,
    /// d lambda / d(dC, dphi).
    pose: [f64; 6],
    /// d lambda / d(the leg's nine parameters).
    params: [f64; PER_LEG],
}

/// The six legs at `pose` for the machine `params` (whose spec built `robot`).
fn leg_rows(
    robot: &Robot,
    params: &Parameters,
    pose: &Pose,
) -> Result<[LegRow; LEGS], crate::kinematics::IkError> {
    let (lambda, n) = inverse_kinematics_position(robot, pose)?;
    let r = rotation(pose[3], pose[4], pose[5]);
    Ok(std::array::from_fn(|i| {
        let g = params.leg(i);
        let a = g.rail_axis;
        let l = g.link_length;
        let s = l * n[i].dot(&a);
        let grad = n[i] / n[i].dot(&a);
        let rb = r * g.platform_joint;
        let ang = rb.cross(&grad);
        let d = l * n[i] + lambda[i] * a;
        let d_lambda_d_a = -lambda[i] / s * d - g.zero * grad;
        let project = Matrix3::identity() - a * a.transpose();
        let mut p = [0.0; PER_LEG];
        let (u1, u2) = g.basis;
        p[RAIL_POINT] = -grad.dot(&u1);
        p[RAIL_POINT + 1] = -grad.dot(&u2);
        p[RAIL_DIRECTION] = d_lambda_d_a.dot(&(project * u1)) / g.direction_norm;
        p[RAIL_DIRECTION + 1] = d_lambda_d_a.dot(&(project * u2)) / g.direction_norm;
        p[ZERO] = -1.0;
        let rtg = r.transpose() * grad;
        for c in 0..3 {
            p[PLATFORM_JOINT + c] = rtg[c];
        }
        p[LINK_LENGTH] = -l / s;
        LegRow { lambda: lambda[i], pose: [grad[0], grad[1], grad[2], ang[0], ang[1], ang[2]], params: p }
    }))
}

/// One measurement linearised: raw residuals (measured - predicted, in m), their Jacobian in
/// the 54 parameters, and their covariance from the noise.
#[derive(Debug, Clone)]
pub struct Block {
    /// Residuals (m).
    pub residual: DVector<f64>,
    /// d residual / d parameters (rows x [`COUNT`]).
    pub jacobian: DMatrix<f64>,
    /// Covariance of the residuals (m²).
    pub covariance: DMatrix<f64>,
    /// The pose the prediction used: the measured one, or forward kinematics' answer.
    pub pose: Pose,
}

/// The skew matrix [v]x.
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Linearises measurement `m` (index `index` of the set called `set`, for error paths) for
/// the machine `params`, built as `robot`. `guess` is forward kinematics' starting pose.
pub(crate) fn linearize(
    robot: &Robot,
    params: &Parameters,
    m: &Measurement,
    set: &str,
    index: usize,
    guess: Option<Pose>,
    noise: &Noise,
) -> Result<Block, CalibrationError> {
    let legs_at = |pose: &Pose, field: &str| {
        leg_rows(robot, params, pose).map_err(|e| CalibrationError::Unreachable {
            field: format!("{set}[{index}].{field}"),
            reason: e.to_string(),
        })
    };
    if let Observation::Pose(pose) = &m.observation {
        let rows = legs_at(pose, "pose")?;
        let mut residual = DVector::zeros(LEGS);
        let mut jacobian = DMatrix::zeros(LEGS, COUNT);
        let mut gp = DMatrix::zeros(LEGS, 3);
        let mut go = DMatrix::zeros(LEGS, 3);
        for (i, row) in rows.iter().enumerate() {
            residual[i] = m.slider_position[i] - row.lambda;
            for (k, v) in row.params.iter().enumerate() {
                jacobian[(i, i * PER_LEG + k)] = -v;
            }
            for c in 0..3 {
                gp[(i, c)] = row.pose[c];
                go[(i, c)] = row.pose[3 + c];
            }
        }
        let covariance = DMatrix::identity(LEGS, LEGS) * noise.slider.powi(2)
            + &gp * gp.transpose() * noise.position.powi(2)
            + &go * go.transpose() * noise.orientation.powi(2);
        return Ok(Block { residual, jacobian, covariance, pose: *pose });
    }
    let opts = FkOptions { initial: guess, tolerance: FK_TOLERANCE, ..FkOptions::default() };
    let fk =
        forward_kinematics(robot, &m.slider_position, &opts).map_err(|e| CalibrationError::Unreachable {
            field: format!("{set}[{index}].slider_position"),
            reason: e.to_string(),
        })?;
    let pose = fk.pose;
    let rows = legs_at(&pose, "slider_position")?;
    let a = Matrix6::from_fn(|i, c| rows[i].pose[c]);
    let a_inv = a.try_inverse().ok_or_else(|| CalibrationError::Unreachable {
        field: format!("{set}[{index}].slider_position"),
        reason: "the pose of these slider positions is singular (the Jacobian has no inverse)".into(),
    })?;
    // d xi / d theta = -A⁻¹ J_theta, with J_theta sparse: leg i's row has its nine parameters.
    let mut j_theta = DMatrix::zeros(LEGS, COUNT);
    for (i, row) in rows.iter().enumerate() {
        for (k, v) in row.params.iter().enumerate() {
            j_theta[(i, i * PER_LEG + k)] = *v;
        }
    }
    let a_inv = DMatrix::from_fn(6, 6, |r, c| a_inv[(r, c)]);
    let dxi = -(&a_inv * j_theta);
    let r = rotation(pose[3], pose[4], pose[5]);
    let c = Vector3::new(pose[0], pose[1], pose[2]);
    // d p / d xi for a platform point t: [1, -[R t]x].
    let point_map = |t: &Vector3<f64>| {
        let rt = r * t;
        let mut mm = DMatrix::zeros(3, 6);
        let sk = -skew(&rt);
        for i in 0..3 {
            mm[(i, i)] = 1.0;
            for j in 0..3 {
                mm[(i, 3 + j)] = sk[(i, j)];
            }
        }
        (c + rt, mm)
    };
    let (residual, map, own) = match &m.observation {
        Observation::Points(points) => {
            let mut residual = DVector::zeros(3 * points.len());
            let mut map = DMatrix::zeros(3 * points.len(), 6);
            for (k, p) in points.iter().enumerate() {
                let (pred, mm) = point_map(&p.target);
                for i in 0..3 {
                    residual[3 * k + i] = p.position[i] - pred[i];
                }
                map.view_mut((3 * k, 0), (3, 6)).copy_from(&mm);
            }
            let own = DMatrix::identity(3 * points.len(), 3 * points.len()) * noise.position.powi(2);
            (residual, map, own)
        }
        Observation::BallBar(bar) => {
            let (pred, mm) = point_map(&bar.platform);
            let v = pred - bar.base;
            let len = v.norm();
            let u = DMatrix::from_row_slice(1, 3, (v / len).as_slice());
            let residual = DVector::from_element(1, bar.length - len);
            (residual, u * mm, DMatrix::from_element(1, 1, noise.length.powi(2)))
        }
        Observation::Pose(_) => unreachable!("handled above"),
    };
    // residual = measured - predicted, predicted moves by map dxi.
    let jacobian = -(&map * dxi);
    let through = &map * &a_inv;
    let covariance = own + &through * through.transpose() * noise.slider.powi(2);
    Ok(Block { residual, jacobian, covariance, pose })
}

/// The raw residuals (measured - predicted, m) of `measurements` for the machine `params`, and
/// their Jacobian in the 54 parameters (rows x 54): rows in measurement order, 6 per pose
/// (slider space), 3 per target point, 1 per ball bar.
pub fn residuals(
    params: &Parameters,
    measurements: &[Measurement],
) -> Result<(DVector<f64>, DMatrix<f64>), CalibrationError> {
    let robot = Robot::new(params.spec()).map_err(CalibrationError::Robot)?;
    let rows: usize = measurements.iter().map(|m| m.observation.rows()).sum();
    let mut r = DVector::zeros(rows);
    let mut j = DMatrix::zeros(rows, COUNT);
    let mut at = 0;
    for (i, m) in measurements.iter().enumerate() {
        let b = linearize(&robot, params, m, "measurements", i, None, &Noise::default())?;
        let n = b.residual.len();
        r.rows_mut(at, n).copy_from(&b.residual);
        j.view_mut((at, 0), (n, COUNT)).copy_from(&b.jacobian);
        at += n;
    }
    Ok((r, j))
}

/// The errors of one measurement as the instrument sees them, for the machine `robot`: for a
/// pose, (position error |dC| (m), orientation error (rad)) between forward kinematics of the
/// encoder readings and the measured pose; for points, each point's distance error (m); for a
/// ball bar, |measured - predicted length| (m).
pub(crate) fn errors(
    robot: &Robot,
    m: &Measurement,
    guess: Option<Pose>,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let opts = FkOptions { initial: guess, tolerance: FK_TOLERANCE, ..FkOptions::default() };
    let fk = forward_kinematics(robot, &m.slider_position, &opts).map_err(|e| e.to_string())?;
    let x = fk.pose;
    let r = rotation(x[3], x[4], x[5]);
    let c = Vector3::new(x[0], x[1], x[2]);
    Ok(match &m.observation {
        Observation::Pose(p) => {
            let rm = rotation(p[3], p[4], p[5]);
            let dc = (c - Vector3::new(p[0], p[1], p[2])).norm();
            let angle = rotation_angle(&(r * rm.transpose()));
            (vec![dc], vec![angle])
        }
        Observation::Points(points) => {
            (points.iter().map(|p| (c + r * p.target - p.position).norm()).collect(), vec![])
        }
        Observation::BallBar(b) => (vec![((c + r * b.platform - b.base).norm() - b.length).abs()], vec![]),
    })
}

/// The angle of a rotation matrix, atan2(sin, cos) with sin from its skew part: exact near
/// zero, where acos((trace - 1) / 2) loses half the digits and turns NaN once rounding puts
/// its argument above 1.
pub fn rotation_angle(m: &Matrix3<f64>) -> f64 {
    let v = Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]);
    (0.5 * v.norm()).atan2(0.5 * (m.trace() - 1.0))
}

/// A small rotation vector applied to a pose's orientation (base frame), as the Euler angles of
/// Eq. 1: the orientation noise of a simulated tracker, and the tests' way to perturb a pose.
pub fn rotate_pose(pose: &Pose, rotation_vector: &Vector3<f64>) -> Pose {
    let r = Rotation3::from_scaled_axis(*rotation_vector).matrix() * rotation(pose[3], pose[4], pose[5]);
    let [psi, theta, phi] = crate::capacity::workspace::euler_angles(&r);
    [pose[0], pose[1], pose[2], psi, theta, phi]
}
