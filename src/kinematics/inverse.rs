//! Inverse kinematics, per leg: the slider coordinate and its derivatives (Eqs. 6-11), the link
//! direction and centre of mass (Eq. 12), and the link's angular motion, slender (Eq. 19) or
//! exact (from the universal-joint frame of Eq. 13).

use nalgebra::{Matrix3, Vector3};

use super::platform::{PlatformMotion, PointMotion, PoseState};
use crate::model::{LEGS, Pose, Robot};

/// Smallest discriminant k (m²) treated as reachable. At k = 0 the link is perpendicular to the
/// rail (a serial singularity: lambdadot = .../sqrt(k) is unbounded); below this the pose is
/// reported unreachable rather than returning enormous or infinite rates.
pub const MIN_DISCRIMINANT: f64 = 1e-12;

/// Smallest |n x alpha| for which the universal-joint frame of Eq. 13 is defined.
pub const MIN_U_JOINT_SINE: f64 = 1e-9;

/// How the link's angular velocity is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinkModel {
    /// The paper's Eq. 19: omega_l = n x ndot, no spin about the link axis.
    #[default]
    Slender,
    /// From the universal-joint frame (omega_l^x = Rdot_l R_lᵀ): includes the spin about n that
    /// the joint imposes.
    Exact,
}

/// A leg whose pose is out of reach: the discriminant of Eq. 8 is negative (or zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnreachableLeg {
    /// Leg index, 0-based.
    pub leg: usize,
    /// k = (a·d)² - d·d + l² (m²).
    pub discriminant: f64,
}

/// Why inverse kinematics has no answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// An input number is NaN or infinite.
    #[error("{field}[{index}] must be a finite number, got {value}")]
    NotFinite {
        /// "pose", "velocity" or "acceleration".
        field: &'static str,
        /// Index 0..6.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The links of these legs cannot reach their platform joints.
    #[error("pose unreachable for {}", describe(.legs))]
    Unreachable {
        /// Every leg that cannot reach, in order.
        legs: Vec<UnreachableLeg>,
    },
    /// The link of this leg lies along the universal joint's fixed axis: the joint is locked.
    #[error("leg {}: the link is parallel to its universal joint's fixed axis (joint locked)", .leg + 1)]
    UJointLocked {
        /// Leg index, 0-based.
        leg: usize,
    },
}

fn describe(legs: &[UnreachableLeg]) -> String {
    legs.iter()
        .map(|u| format!("leg {} (discriminant {:.6e} m², must be > 0)", u.leg + 1, u.discriminant))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The motion of one leg.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegMotion {
    /// lambda: slider position along the rail from the encoder zero A0 + zero a (m).
    pub lambda: f64,
    /// dlambda/dt (m/s), Eq. 9.
    pub lambda_dot: f64,
    /// d²lambda/dt² (m/s²), Eq. 10.
    pub lambda_ddot: f64,
    /// Discriminant k of Eq. 8 (m²); sqrt(k) = l (n·a), the transmission of the leg.
    pub discriminant: f64,
    /// Universal-joint centre A = A0 + (zero + lambda) a (Eq. 11).
    pub a: Vector3<f64>,
    /// Spherical-joint centre B and its motion (Eq. 4).
    pub b: PointMotion,
    /// Unit link vector n = (B - A)/l.
    pub n: Vector3<f64>,
    /// dn/dt.
    pub n_dot: Vector3<f64>,
    /// d²n/dt².
    pub n_ddot: Vector3<f64>,
    /// Acceleration of the link's centre of mass P (Eq. 12).
    pub p_ddot: Vector3<f64>,
    /// Link orientation R_l = [x y n] of Eq. 13.
    pub link_frame: Matrix3<f64>,
    /// Link angular velocity (rad/s), per the chosen [`LinkModel`].
    pub omega: Vector3<f64>,
    /// Link angular acceleration (rad/s²).
    pub omega_dot: Vector3<f64>,
}

/// The whole machine's motion at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kinematics {
    /// The platform.
    pub platform: PlatformMotion,
    /// The platform's centre of gravity G (Eq. 5).
    pub g: PointMotion,
    /// The six legs.
    pub legs: [LegMotion; LEGS],
    /// The link model used for the links' angular motion.
    pub link_model: LinkModel,
}

impl Kinematics {
    /// Slider positions lambda_i (m).
    pub fn lambda(&self) -> [f64; LEGS] {
        self.legs.map(|l| l.lambda)
    }

    /// Slider velocities (m/s).
    pub fn lambda_dot(&self) -> [f64; LEGS] {
        self.legs.map(|l| l.lambda_dot)
    }

    /// Slider accelerations (m/s²).
    pub fn lambda_ddot(&self) -> [f64; LEGS] {
        self.legs.map(|l| l.lambda_ddot)
    }

    /// Universal-joint deflection of each leg: the angle between the link and its home
    /// direction, seen from the slider (which only translates, so in the base frame) (rad).
    pub fn u_angles(&self, robot: &Robot) -> [f64; LEGS] {
        std::array::from_fn(|i| angle_between(&self.legs[i].n, &robot.legs()[i].home_dir))
    }

    /// Spherical-joint deflection of each leg: the angle between the link and its home
    /// direction, both seen in the platform frame (rad).
    pub fn s_angles(&self, robot: &Robot) -> [f64; LEGS] {
        let rt = self.platform.r.transpose();
        std::array::from_fn(|i| angle_between(&(rt * self.legs[i].n), &robot.legs()[i].home_dir_platform))
    }
}

/// Angle between two vectors, accurate near 0 and pi.
pub fn angle_between(u: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    u.cross(v).norm().atan2(u.dot(v))
}

fn check_finite(s: &PoseState) -> Result<(), IkError> {
    // Fast path: the sum of the magnitudes is finite exactly when every number is (summed in
    // pairs: a chain of 18 dependent additions would hold up what follows).
    let pairs =
        |v: &[f64; 6]| (v[0].abs() + v[1].abs()) + (v[2].abs() + v[3].abs()) + (v[4].abs() + v[5].abs());
    let sum = pairs(&s.pose) + pairs(&s.velocity) + pairs(&s.acceleration);
    if sum.is_finite() {
        return Ok(());
    }
    for (field, v) in [("pose", &s.pose), ("velocity", &s.velocity), ("acceleration", &s.acceleration)] {
        for (index, &value) in v.iter().enumerate() {
            if !value.is_finite() {
                return Err(IkError::NotFinite { field, index, value });
            }
        }
    }
    Ok(())
}

/// Slider positions only (Eq. 8), with the link directions. For forward kinematics.
pub fn inverse_kinematics_position(
    robot: &Robot,
    pose: &Pose,
) -> Result<([f64; LEGS], [Vector3<f64>; LEGS]), IkError> {
    check_finite(&PoseState::at_rest(*pose))?;
    let pm = PlatformMotion::new(&PoseState::at_rest(*pose));
    let mut lambda = [0.0; LEGS];
    let mut n = [Vector3::zeros(); LEGS];
    let mut bad = Vec::new();
    for (i, leg) in robot.legs().iter().enumerate() {
        let b = pm.c + pm.r * leg.platform_joint;
        let d = b - leg.lambda_origin;
        let ad = leg.rail_axis.dot(&d);
        let k = ad * ad - d.dot(&d) + leg.link_length * leg.link_length;
        if !(k > MIN_DISCRIMINANT) {
            bad.push(UnreachableLeg { leg: i, discriminant: k });
            continue;
        }
        lambda[i] = ad - k.sqrt();
        n[i] = (d - lambda[i] * leg.rail_axis) / leg.link_length;
    }
    if bad.is_empty() { Ok((lambda, n)) } else { Err(IkError::Unreachable { legs: bad }) }
}

/// Inverse kinematics of the whole machine at one instant (Eqs. 1-19).
pub fn inverse_kinematics(
    robot: &Robot,
    state: &PoseState,
    link_model: LinkModel,
) -> Result<Kinematics, IkError> {
    let mut kin = Kinematics::default();
    kin.update(robot, state, link_model)?;
    Ok(kin)
}

impl Kinematics {
    /// [`inverse_kinematics`] in place, for loops over many samples: the ~2 KB answer is
    /// written where it lives instead of being moved. On error the contents are unspecified.
    pub fn update(&mut self, robot: &Robot, state: &PoseState, link_model: LinkModel) -> Result<(), IkError> {
        check_finite(state)?;
        self.platform = PlatformMotion::new(state);
        self.g = self.platform.point(&robot.platform().cg);
        self.link_model = link_model;
        let status = legs_motion(robot, &self.platform, link_model, &mut self.legs);
        check_legs(&status, &self.legs)
    }
}

#[derive(Clone, Copy, PartialEq)]
enum LegStatus {
    Ok,
    Unreachable,
    Locked,
}

fn check_legs(status: &[LegStatus; LEGS], legs: &[LegMotion; LEGS]) -> Result<(), IkError> {
    if status.iter().all(|s| *s == LegStatus::Ok) {
        return Ok(());
    }
    let bad: Vec<_> = (0..LEGS)
        .filter(|&i| status[i] == LegStatus::Unreachable)
        .map(|i| UnreachableLeg { leg: i, discriminant: legs[i].discriminant })
        .collect();
    if !bad.is_empty() {
        return Err(IkError::Unreachable { legs: bad });
    }
    let leg = status.iter().position(|s| *s == LegStatus::Locked).unwrap_or(0);
    Err(IkError::UJointLocked { leg })
}

/// The six legs' motion (Eqs. 4, 6-13, 19), in three stages over all legs with the square
/// roots and divisions of the six legs between them: each stage's long-latency operations
/// are then independent of one another and overlap, where one leg after the other would wait
/// for each in turn. Always computes numbers (clamped where a leg fails) and returns each
/// leg's status; the caller turns a failed status into an error, so the clamped numbers never
/// escape.
#[inline]
fn legs_motion(
    robot: &Robot,
    pm: &PlatformMotion,
    model: LinkModel,
    out: &mut [LegMotion; LEGS],
) -> [LegStatus; LEGS] {
    let legs = robot.legs();
    let mut status = [LegStatus::Ok; LEGS];
    // Stage 1, Eqs. 4 and 8: B and the discriminant k = (a·d)² - d·d + l² with d = B - A0.
    for (leg, o) in legs.iter().zip(out.iter_mut()) {
        o.b = pm.point(&leg.platform_joint);
        let d = o.b.pos - leg.lambda_origin;
        let ad = leg.rail_axis.dot(&d);
        o.discriminant = ad * ad - d.dot(&d) + leg.link_length * leg.link_length;
    }
    let mut sk = [0.0; LEGS];
    let mut inv_sk = [0.0; LEGS];
    for i in 0..LEGS {
        let k = out[i].discriminant;
        if !(k > MIN_DISCRIMINANT) {
            status[i] = LegStatus::Unreachable;
        }
        sk[i] = k.max(MIN_DISCRIMINANT).sqrt();
        inv_sk[i] = 1.0 / sk[i];
    }
    // Stage 2, Eqs. 9-12: the slider's motion, the link direction and its derivatives.
    let mut u = [Vector3::zeros(); LEGS];
    let mut s2 = [0.0; LEGS];
    for i in 0..LEGS {
        let (leg, o) = (&legs[i], &mut out[i]);
        let a = &leg.rail_axis;
        let l = leg.link_length;
        // The lambda origin is fixed, so ddot = Bdot and dddot = Bddot.
        let d = o.b.pos - leg.lambda_origin;
        let (dd, ddd) = (o.b.vel, o.b.acc);
        let ad = a.dot(&d);
        let a_dd = a.dot(&dd);
        let a_ddd = a.dot(&ddd);
        let k_dot = 2.0 * ad * a_dd - 2.0 * d.dot(&dd);
        let k_ddot = 2.0 * a_dd * a_dd + 2.0 * ad * a_ddd - 2.0 * dd.dot(&dd) - 2.0 * d.dot(&ddd);
        let lambda = ad - sk[i];
        // Eq. 10 as corrected, lambdaddot = a·dddot - (2 kddot k - kdot²) / (4 k sqrt(k)), written
        // with one division.
        let inv = inv_sk[i];
        let lambda_dot = a_dd - 0.5 * k_dot * inv;
        let lambda_ddot = a_ddd - 0.5 * k_ddot * inv + 0.25 * k_dot * k_dot * inv * inv * inv;
        // Link direction and its derivatives: l n = d - lambda a.
        let inv_l = 1.0 / l;
        o.lambda = lambda;
        o.lambda_dot = lambda_dot;
        o.lambda_ddot = lambda_ddot;
        o.a = leg.lambda_origin + lambda * a;
        o.n = (d - lambda * a) * inv_l;
        o.n_dot = (dd - lambda_dot * a) * inv_l;
        o.n_ddot = (ddd - lambda_ddot * a) * inv_l;
        // Eq. 12.
        o.p_ddot = lambda_ddot * a + (0.5 * l) * o.n_ddot;
        u[i] = o.n.cross(&leg.u_axis);
        s2[i] = u[i].norm_squared();
    }
    let mut inv_s = [0.0; LEGS];
    for i in 0..LEGS {
        if !(s2[i] > MIN_U_JOINT_SINE * MIN_U_JOINT_SINE) && status[i] == LegStatus::Ok {
            status[i] = LegStatus::Locked;
        }
        inv_s[i] = 1.0 / s2[i].max(MIN_U_JOINT_SINE * MIN_U_JOINT_SINE).sqrt();
    }
    // Stage 3, Eqs. 13 and 19: the link frame and the link's angular motion.
    for i in 0..LEGS {
        let (leg, o) = (&legs[i], &mut out[i]);
        let (n, n_dot, n_ddot) = (o.n, o.n_dot, o.n_ddot);
        // Eq. 13: y = unit(n x alpha), x = y x n, z = n.
        let y = u[i] * inv_s[i];
        let x = y.cross(&n);
        o.link_frame = Matrix3::from_columns(&[x, y, n]);
        // Eq. 19: the part of omega_l normal to the link.
        let mut omega = n.cross(&n_dot);
        let mut omega_dot = n.cross(&n_ddot);
        if model == LinkModel::Exact {
            // Spin about n imposed by the universal joint. With p = n·alpha, u = n x alpha,
            // w = u·ndot: sigma = x·ydot... = -p w / |u|², and its derivative follows from
            // pdot = ndot·alpha, wdot = u·nddot (because (ndot x alpha)·ndot = 0), d|u|²/dt = -2 p pdot.
            let p = n.dot(&leg.u_axis);
            let p_dot = n_dot.dot(&leg.u_axis);
            let w = u[i].dot(&n_dot);
            let w_dot = u[i].dot(&n_ddot);
            let inv_s2 = inv_s[i] * inv_s[i];
            let sigma = -p * w * inv_s2;
            let sigma_dot = -(p_dot * w + p * w_dot) * inv_s2 - 2.0 * p * p * p_dot * w * inv_s2 * inv_s2;
            omega += sigma * n;
            omega_dot += sigma_dot * n + sigma * n_dot;
        }
        o.omega = omega;
        o.omega_dot = omega_dot;
    }
    status
}
