//! Platform motion: angular velocity and acceleration (Eqs. 2-3) and the motion of points
//! fixed to the platform such as B_i and G (Eqs. 4-5). The orientation of Eq. 1 is
//! [`crate::frames::rotation`] (re-exported here), which the robot model uses too.

use nalgebra::{Matrix3, Vector3};

pub use crate::frames::rotation;
use crate::model::Pose;

/// A pose and its first two time derivatives. The rates of the angles are Euler-angle rates
/// (psidot, thetadot, phidot), as in the paper, not an angular velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoseState {
    /// [x, y, z, psi, theta, phi] (m, rad).
    pub pose: Pose,
    /// d/dt of `pose` (m/s, rad/s).
    pub velocity: Pose,
    /// d²/dt² of `pose` (m/s², rad/s²).
    pub acceleration: Pose,
}

impl PoseState {
    /// A pose at rest.
    pub fn at_rest(pose: Pose) -> Self {
        Self { pose, velocity: [0.0; 6], acceleration: [0.0; 6] }
    }
}

/// The matrix E(psi, theta) of Eq. 2: omega = E [psidot, thetadot, phidot]ᵀ. Its columns are
/// the base X axis turned by theta about Y, the base Y axis, and the mobile z axis.
pub fn euler_rate_matrix(psi: f64, theta: f64) -> Matrix3<f64> {
    let (sp, cp) = psi.sin_cos();
    let (st, ct) = theta.sin_cos();
    Matrix3::new(ct, 0.0, st * cp, 0.0, 1.0, -sp, -st, 0.0, ct * cp)
}

/// Everything about the platform's motion that the legs and the dynamics need.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlatformMotion {
    /// Tool point C (base frame, m) and its velocity and acceleration.
    pub c: Vector3<f64>,
    /// dC/dt (m/s).
    pub c_dot: Vector3<f64>,
    /// d²C/dt² (m/s²).
    pub c_ddot: Vector3<f64>,
    /// Orientation R (Eq. 1).
    pub r: Matrix3<f64>,
    /// Angular velocity omega (Eq. 2), base frame (rad/s).
    pub omega: Vector3<f64>,
    /// Angular acceleration omegadot (Eq. 3), base frame (rad/s²).
    pub omega_dot: Vector3<f64>,
}

impl PlatformMotion {
    /// Eqs. 1-3 from a pose and its Euler-angle rates.
    pub fn new(s: &PoseState) -> Self {
        let [x, y, z, psi, theta, phi] = s.pose;
        let [_, _, _, dpsi, dtheta, dphi] = s.velocity;
        let [_, _, _, ddpsi, ddtheta, ddphi] = s.acceleration;
        let (sp, cp) = psi.sin_cos();
        let (st, ct) = theta.sin_cos();
        let (sf, cf) = phi.sin_cos();
        let r = crate::frames::rotation_from(sp, cp, st, ct, sf, cf);
        // Eq. 2.
        let omega = Vector3::new(dpsi * ct + dphi * st * cp, dtheta - dphi * sp, -dpsi * st + dphi * ct * cp);
        // Eq. 3 (as corrected): omegadot = E(ddot) + Edot(dot).
        let omega_dot = Vector3::new(
            ddpsi * ct - dtheta * dpsi * st + ddphi * st * cp - dphi * dpsi * st * sp
                + dphi * dtheta * ct * cp,
            ddtheta - ddphi * sp - dphi * dpsi * cp,
            -ddpsi * st - dpsi * dtheta * ct + ddphi * ct * cp
                - dphi * dtheta * st * cp
                - dphi * dpsi * ct * sp,
        );
        Self {
            c: Vector3::new(x, y, z),
            c_dot: Vector3::new(s.velocity[0], s.velocity[1], s.velocity[2]),
            c_ddot: Vector3::new(s.acceleration[0], s.acceleration[1], s.acceleration[2]),
            r,
            omega,
            omega_dot,
        }
    }

    /// Eqs. 4-5: position, velocity and acceleration of the platform point whose coordinates in
    /// the platform frame are `p` (relative to C). Also returns R p.
    #[inline]
    pub fn point(&self, p: &Vector3<f64>) -> PointMotion {
        let rp = self.r * p;
        let w_rp = self.omega.cross(&rp);
        PointMotion {
            rel: rp,
            pos: self.c + rp,
            vel: self.c_dot + w_rp,
            acc: self.c_ddot + self.omega_dot.cross(&rp) + self.omega.cross(&w_rp),
        }
    }
}

/// Motion of a point fixed to the platform (base frame).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PointMotion {
    /// R p: the point relative to C.
    pub rel: Vector3<f64>,
    /// Position (m).
    pub pos: Vector3<f64>,
    /// Velocity (m/s).
    pub vel: Vector3<f64>,
    /// Acceleration (m/s²).
    pub acc: Vector3<f64>,
}
