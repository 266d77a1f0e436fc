//! The frames' conventions that the robot model and the kinematics share: the orientation of a
//! pose (Eq. 1). A leaf module, so that the model ([`crate::model`]) and the kinematics
//! ([`crate::kinematics`]) both build on it without depending on each other.

use nalgebra::Matrix3;

/// Eq. 1: R = R_Y(theta) R_X(psi) R_z(phi): about base X by psi, then base Y by theta, then
/// about the mobile z by phi.
pub fn rotation(psi: f64, theta: f64, phi: f64) -> Matrix3<f64> {
    let (sp, cp) = psi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sf, cf) = phi.sin_cos();
    rotation_from(sp, cp, st, ct, sf, cf)
}

/// [`rotation`] from the sines and cosines of psi, theta and phi (for a caller that needs
/// them too).
#[inline]
pub fn rotation_from(sp: f64, cp: f64, st: f64, ct: f64, sf: f64, cf: f64) -> Matrix3<f64> {
    Matrix3::new(
        ct * cf + sp * st * sf,
        -ct * sf + sp * st * cf,
        cp * st,
        cp * sf,
        cp * cf,
        -sp,
        -st * cf + sp * ct * sf,
        st * sf + sp * ct * cf,
        cp * ct,
    )
}
